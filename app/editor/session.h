// One editing session: the document, its validation, saving, and background runs. Everything the UI and the
// scripts do goes through here, so it is tested without a window.
#pragma once
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "editor/catalogue.h"
#include "editor/document.h"
#include "editor/engine_link.h"

namespace crashsim::editor {

struct Validation {
  long revision = -1;                             // document revision this describes
  std::map<std::string, std::string> field_errors;  // pointer -> what is wrong (catalogue ranges)
  std::string engine_error;                       // the reader's line for the whole case, with the case's own path
  std::string engine_pointer;                     // the JSON pointer in that line, if any
  bool engine_pending = false;                    // the reader has not seen this revision yet (still editing)
  bool ok() const { return field_errors.empty() && engine_error.empty(); }
};

class Session {
 public:
  Session(EngineLink& engine, Catalogue catalogue);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  void open(const std::string& path);  // throws std::runtime_error
  const std::string& path() const { return path_; }
  Document& doc() { return doc_; }
  const Document& doc() const { return doc_; }
  const Catalogue& catalogue() const { return catalogue_; }

  // Re-checks when the document changed since the last call: ranges first, then the full reader (load_case)
  // through a temporary file beside the case, so relative paths in it still resolve. The reader (up to a few
  // hundred ms for a large road) waits while a field is being typed into or a handle dragged.
  const Validation& validate();
  const Validation& validation() const { return validation_; }
  // The road of the last document the reader accepted, as the engine compiled it (no vehicles); null before.
  std::shared_ptr<const SceneInput> road() const { return road_; }
  // The error for one field (range or the reader's), "" if none.
  std::string error_at(const std::string& pointer) const;

  // Keys that may be added to the object at `pointer`: the catalogue's, and under /vehicle the preset's (any
  // preset value may be overridden); those present already are left out. Sorted.
  std::vector<std::string> addable_keys(const std::string& object_pointer) const;
  // A starting value for a new key: the preset's value, the schema's default, or a value of the right kind.
  Json new_value(const std::string& pointer) const;

  // Saves only a valid document; returns false and says why otherwise. The file on disk is then untouched.
  bool save(std::string* why = nullptr);
  bool save_as(const std::string& path, std::string* why = nullptr);

  // Starts a simulation of the current document in a worker thread; false if one is already running.
  bool start_run();
  bool running() const { return running_; }
  double progress() const { return progress_; }
  void poll();  // takes a finished run's output; call once per frame
  void wait();  // blocks until the running simulation (if any) has finished, then polls
  const RunOutput* current() const { return current_.get(); }
  const RunOutput* kept() const { return kept_.get(); }
  void keep_current() { kept_ = current_; }  // the current run becomes the comparison run
  void clear_kept() { kept_.reset(); }
  std::string status() const { return status_; }

 private:
  EngineLink& engine_;
  Catalogue catalogue_;
  Document doc_;
  std::string path_;
  Validation validation_;
  std::shared_ptr<const SceneInput> road_;
  std::string status_;

  std::thread worker_;
  std::atomic<bool> running_{false};
  std::atomic<double> progress_{0.0};
  std::mutex mutex_;
  std::shared_ptr<const RunOutput> finished_;  // handed over by the worker under mutex_
  std::shared_ptr<const RunOutput> current_, kept_;

  mutable std::string preset_name_;  // the preset file last read, cached for addable_keys/new_value
  mutable Json preset_;
  const Json& preset() const;
  std::string scratch_path(const char* purpose) const;
  std::string own_path(std::string message, const std::string& scratch) const;
};

}  // namespace crashsim::editor
