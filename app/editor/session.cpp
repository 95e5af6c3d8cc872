#include "editor/session.h"

#include "crashsim/files.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace crashsim::editor {
namespace fs = std::filesystem;

Session::Session(EngineLink& engine, Catalogue catalogue) : engine_(engine), catalogue_(std::move(catalogue)) {}

Session::~Session() {
  if (worker_.joinable()) worker_.join();
}

void Session::open(const std::string& path) {
  doc_ = Document(load_json_file(path));
  path_ = path;
  validation_ = Validation{};
  road_.reset();
  status_ = "opened " + fs::path(path).filename().string();
}

std::string Session::scratch_path(const char* purpose) const {
  const fs::path p(path_.empty() ? "case.json" : path_);
  fs::path dir = p.parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  // Beside the case, so "file" keys relative to it resolve; the temp directory if that is read-only.
  const fs::path name = "." + p.stem().string() + ".crashsim-edit-" + purpose + ".json";
  if (fs::is_directory(dir, ec) && (fs::status(dir, ec).permissions() & fs::perms::owner_write) != fs::perms::none)
    return (dir / name).string();
  return (fs::temp_directory_path() / name).string();
}

std::string Session::own_path(std::string message, const std::string& scratch) const {
  for (size_t at = message.find(scratch); at != std::string::npos; at = message.find(scratch, at + path_.size()))
    message.replace(at, scratch.size(), path_);
  return message;
}

const Validation& Session::validate() {
  const bool reader_due = validation_.engine_pending && !doc_.editing();
  if (validation_.revision == doc_.revision() && !reader_due) return validation_;
  Validation v;
  v.revision = doc_.revision();
  // Walk every leaf; the catalogue knows ranges and choices.
  const Json flat = Json(doc_.tree()).flatten();
  for (auto it = flat.begin(); it != flat.end(); ++it) {
    const std::string what = catalogue_.check(it.key(), it.value());
    if (!what.empty()) v.field_errors[it.key()] = what;
  }
  if (v.field_errors.empty() && doc_.editing()) {
    v.engine_pending = true;
  } else if (v.field_errors.empty()) {
    const std::string scratch = scratch_path("check");
    try {
      write_file_atomic(scratch, format_case(doc_.tree()));
      auto road = std::make_shared<SceneInput>();
      v.engine_error = own_path(engine_.check(scratch, road.get()), scratch);
      if (v.engine_error.empty()) road_ = std::move(road);
    } catch (const std::exception& e) {
      v.engine_error = e.what();
    }
    std::error_code ec;
    fs::remove(scratch, ec);
    // "FILE: /json/pointer: what" -> the pointer, to mark the field.
    const std::string head = path_ + ": /";
    if (v.engine_error.rfind(head, 0) == 0) {
      const size_t end = v.engine_error.find(": ", head.size() - 1);
      v.engine_pointer = v.engine_error.substr(head.size() - 1, end - (head.size() - 1));
    }
  }
  validation_ = std::move(v);
  return validation_;
}

std::string Session::error_at(const std::string& pointer) const {
  if (auto it = validation_.field_errors.find(pointer); it != validation_.field_errors.end()) return it->second;
  if (!validation_.engine_pointer.empty() && validation_.engine_pointer == pointer) {
    const size_t at = validation_.engine_error.find(pointer + ": ");
    return at == std::string::npos ? validation_.engine_error
                                   : validation_.engine_error.substr(at + pointer.size() + 2);
  }
  return "";
}

const Json& Session::preset() const {
  const Json* name = doc_.find("/vehicle/preset");
  const std::string wanted = name && name->is_string() ? name->get<std::string>() : "";
  if (wanted != preset_name_) {
    preset_name_ = wanted;
    preset_ = Json::object();
    try {
      if (!wanted.empty() && !catalogue_.assets_dir().empty())
        preset_ = load_json_file(catalogue_.assets_dir() + "/vehicles/" + wanted + ".json");
    } catch (const std::exception&) {
      // An unknown preset: the reader reports it; nothing to offer here.
    }
  }
  return preset_;
}

std::vector<std::string> Session::addable_keys(const std::string& object_pointer) const {
  const Json* here = doc_.find(object_pointer);
  if (!here || !here->is_object()) return {};
  std::vector<std::string> keys = catalogue_.child_keys(object_pointer);
  if (object_pointer == "/vehicle" && preset().is_object())
    for (auto it = preset().begin(); it != preset().end(); ++it)
      if (it.key() != "schema" && it.key() != "name" && it.key() != "description" && it.key() != "source")
        keys.push_back(it.key());
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  keys.erase(std::remove_if(keys.begin(), keys.end(), [&](const std::string& k) { return here->contains(k); }),
             keys.end());
  return keys;
}

Json Session::new_value(const std::string& pointer) const {
  const std::string key = pointer.substr(pointer.rfind('/') + 1);
  if (pointer.rfind("/vehicle/", 0) == 0 && pointer.find('/', 9) == std::string::npos && preset().contains(key))
    return preset()[key];
  const FieldInfo f = catalogue_.lookup(pointer);
  if (!f.default_value.is_null()) return f.default_value;
  if (!f.choices.empty()) return f.choices.front();
  if (f.type == "string") return "";
  if (f.type == "boolean") return false;
  if (f.type == "array") return Json::array();
  if (f.type == "object") return Json::object();
  if (f.nullable) return nullptr;
  // A number: inside its range when there is one.
  if (f.lo && f.hi) return (*f.lo + *f.hi) / 2;
  if (f.lo) return f.lo_open ? *f.lo + 1 : *f.lo;
  if (f.hi) return f.hi_open ? *f.hi - 1 : *f.hi;
  return 0;
}

bool Session::save(std::string* why) { return save_as(path_, why); }

bool Session::save_as(const std::string& path, std::string* why) {
  doc_.end_group();  // saving ends a typing or a drag: the reader must see the value
  const std::string old = path_;
  path_ = path;  // errors name the file being written
  const Validation& v = validate();
  if (!v.ok()) {
    const std::string reason = !v.field_errors.empty()
                                   ? path + ": " + v.field_errors.begin()->first + ": " + v.field_errors.begin()->second
                                   : v.engine_error;
    if (path != old) validation_.revision = -1;  // its messages name `path`: re-check under the old name
    path_ = old;
    status_ = "not saved: " + reason;
    if (why) *why = reason;
    return false;
  }
  try {
    write_file_atomic(path, format_case(doc_.tree()));
  } catch (const std::exception& e) {
    path_ = old;
    status_ = std::string("not saved: ") + e.what();
    if (why) *why = e.what();
    return false;
  }
  doc_.mark_saved();
  status_ = "saved " + path;
  return true;
}

bool Session::start_run() {
  if (running_) return false;
  if (worker_.joinable()) worker_.join();
  const std::string scratch = scratch_path("run");
  try {
    write_file_atomic(scratch, format_case(doc_.tree()));
  } catch (const std::exception& e) {
    status_ = std::string("run: ") + e.what();
    return false;
  }
  running_ = true;
  progress_ = 0.0;
  status_ = "running";
  worker_ = std::thread([this, scratch] {
    auto out = std::make_shared<RunOutput>(engine_.run(scratch, [this](double f) { progress_ = f; }));
    out->error = own_path(out->error, scratch);
    std::error_code ec;
    fs::remove(scratch, ec);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      finished_ = std::move(out);
    }
    running_ = false;
  });
  return true;
}

void Session::poll() {
  std::shared_ptr<const RunOutput> done;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    done = std::move(finished_);
    finished_.reset();
  }
  if (!done) return;
  current_ = std::move(done);
  char done_text[96];
  std::snprintf(done_text, sizeof done_text, "run done: %s at t = %.2f s", to_string(current_->results.end_reason),
                current_->results.t_end_s);
  status_ = current_->ok ? std::string(done_text) : "run failed: " + current_->error;
}

void Session::wait() {
  if (worker_.joinable()) worker_.join();
  poll();
}

}  // namespace crashsim::editor
