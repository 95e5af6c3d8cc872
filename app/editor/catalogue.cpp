#include "editor/catalogue.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <sstream>


namespace crashsim::editor {

std::string pattern_of(const std::string& pointer) {
  std::string out;
  size_t i = 0;
  while (i < pointer.size()) {
    const size_t next = pointer.find('/', i + 1);
    const std::string token = pointer.substr(i + 1, next == std::string::npos ? std::string::npos : next - i - 1);
    const bool index = !token.empty() && token.find_first_not_of("0123456789") == std::string::npos;
    out += "/" + (index ? std::string("*") : token);
    if (next == std::string::npos) break;
    i = next;
  }
  return out;
}

namespace {
std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

void Catalogue::add_asset_names(const std::string& assets_dir) {
  assets_dir_ = assets_dir;
  std::error_code ec;
  std::vector<std::string> presets;
  for (const auto& e : std::filesystem::directory_iterator(assets_dir + "/vehicles", ec))
    if (e.path().extension() == ".json") presets.push_back(e.path().stem().string());
  std::sort(presets.begin(), presets.end());
  fields_["/vehicle/preset"].suggestions = presets;
  try {
    const Json lib = load_json_file(assets_dir + "/surfaces.json");
    surface_library_.clear();
    for (auto it = lib.at("surfaces").begin(); it != lib.at("surfaces").end(); ++it) surface_library_.push_back(it.key());
  } catch (const std::exception&) {
    // No library: surface keys are plain text fields.
  }
}

bool Catalogue::merge_schema_file(const std::string& path) {
  try {
    merge_schema(load_json_file(path));
    return true;
  } catch (const std::exception&) {
    return false;  // no schema, or a broken one
  }
}

void Catalogue::merge_schema(const Json& schema) {
  std::map<std::string, FieldInfo> before = fields_;
  try {
    walk(schema, schema, "", 0);
  } catch (const std::exception&) {
    fields_ = std::move(before);
    throw;
  }
}

void Catalogue::walk(const Json& node_in, const Json& root, const std::string& pattern, int depth) {
  if (depth > 32 || !node_in.is_object()) return;  // cyclic $ref guard
  const Json* node = &node_in;
  if (node->contains("$ref") && (*node)["$ref"].is_string()) {
    const std::string ref = (*node)["$ref"];
    if (ref.rfind("#", 0) != 0) return;
    const Json::json_pointer p(ref.substr(1));
    if (!root.contains(p)) return;
    walk(root.at(p), root, pattern, depth + 1);
  }
  for (const char* combo : {"allOf", "anyOf", "oneOf"})
    if (node->contains(combo) && (*node)[combo].is_array())
      for (const auto& sub : (*node)[combo]) walk(sub, root, pattern, depth + 1);
  if (!pattern.empty()) {
    FieldInfo& f = fields_[pattern];
    if (node->contains("x-unit") && (*node)["x-unit"].is_string()) f.unit = (*node)["x-unit"];
    auto number = [&](const char* k) -> std::optional<double> {
      if (node->contains(k) && (*node)[k].is_number()) return (*node)[k].get<double>();
      return std::nullopt;
    };
    if (auto v = number("minimum")) f.lo = v, f.lo_open = false;
    if (auto v = number("exclusiveMinimum")) f.lo = v, f.lo_open = true;
    if (auto v = number("maximum")) f.hi = v, f.hi_open = false;
    if (auto v = number("exclusiveMaximum")) f.hi = v, f.hi_open = true;
    if (node->contains("description") && (*node)["description"].is_string()) f.description = (*node)["description"];
    if (node->contains("enum") && (*node)["enum"].is_array()) {
      f.choices.clear();
      for (const auto& e : (*node)["enum"]) {
        if (e.is_string()) f.choices.push_back(e);
        if (e.is_null()) f.nullable = true;
      }
    }
    if (node->contains("const") && (*node)["const"].is_string()) f.choices = {(*node)["const"].get<std::string>()};
    if (node->contains("default")) f.default_value = (*node)["default"];
    if (node->contains("type")) {
      const Json& t = (*node)["type"];
      if (t.is_string()) f.type = t.get<std::string>();
      if (t == "null" || (t.is_array() && std::find(t.begin(), t.end(), Json("null")) != t.end())) f.nullable = true;
    }
  }
  if (node->contains("properties") && (*node)["properties"].is_object())
    for (auto it = (*node)["properties"].begin(); it != (*node)["properties"].end(); ++it)
      walk(it.value(), root, pattern + "/" + it.key(), depth + 1);
  if (node->contains("additionalProperties")) walk((*node)["additionalProperties"], root, pattern + "/*", depth + 1);
  if (node->contains("items")) {
    const Json& items = (*node)["items"];
    if (items.is_array())  // tuple form: every position alike for our purposes
      for (const auto& sub : items) walk(sub, root, pattern + "/*", depth + 1);
    else
      walk(items, root, pattern + "/*", depth + 1);
  }
  if (node->contains("prefixItems") && (*node)["prefixItems"].is_array())
    for (const auto& sub : (*node)["prefixItems"]) walk(sub, root, pattern + "/*", depth + 1);
}

std::vector<std::string> Catalogue::child_keys(const std::string& object_pointer) const {
  const std::string prefix = pattern_of(object_pointer) + "/";
  std::vector<std::string> out;
  for (auto it = fields_.lower_bound(prefix); it != fields_.end() && it->first.rfind(prefix, 0) == 0; ++it) {
    const std::string key = it->first.substr(prefix.size());
    if (key.find('/') == std::string::npos && key != "*") out.push_back(key);
  }
  return out;  // std::map order: sorted
}

FieldInfo Catalogue::lookup(const std::string& pointer) const {
  const std::string p = pattern_of(pointer);
  if (auto it = fields_.find(p); it != fields_.end()) return it->second;
  // Named surfaces and similar maps: "/surfaces/my_wet/mu_long_peak" -> "/surfaces/*/mu_long_peak".
  const size_t a = p.find('/', 1);
  if (a != std::string::npos) {
    const size_t b = p.find('/', a + 1);
    if (b != std::string::npos) {
      const std::string wild = p.substr(0, a) + "/*" + p.substr(b);
      if (auto it = fields_.find(wild); it != fields_.end()) return it->second;
    }
  }
  return {};
}

namespace {
std::string interval(const FieldInfo& f) {
  if (!f.lo && !f.hi) return "";
  return std::string((f.lo && !f.lo_open) ? "[" : "(") + (f.lo ? num(*f.lo) : "-inf") + ", " +
         (f.hi ? num(*f.hi) : "inf") + ((f.hi && !f.hi_open) ? "]" : ")");
}
}  // namespace

std::string Catalogue::describe_range(const FieldInfo& f) const {
  const std::string i = interval(f);
  return f.unit.empty() ? i : i.empty() ? f.unit : f.unit + ", " + i;
}

std::string Catalogue::check(const std::string& pointer, const Json& value) const {
  const FieldInfo f = lookup(pointer);
  if (value.is_null()) return "";  // whether null is allowed is the reader's call; it reports the pointer
  if (value.is_number()) {
    const double v = value.get<double>();
    const bool below = f.lo && (f.lo_open ? v <= *f.lo : v < *f.lo);
    const bool above = f.hi && (f.hi_open ? v >= *f.hi : v > *f.hi);
    if (!std::isfinite(v) || below || above)
      return "expected a number in " + interval(f) + (f.unit.empty() ? "" : " " + f.unit) + " (got " + num(v) + ")";
  }
  if (value.is_string() && !f.choices.empty() &&
      std::find(f.choices.begin(), f.choices.end(), value.get<std::string>()) == f.choices.end()) {
    std::string list;
    for (const auto& c : f.choices) list += (list.empty() ? "" : ", ") + c;
    return "expected one of " + list + " (got \"" + value.get<std::string>() + "\")";
  }
  return "";
}

}  // namespace crashsim::editor
