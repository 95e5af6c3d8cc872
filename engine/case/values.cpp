// Case values set at JSON pointers before a case is read (reconstruction unknowns, uncertain inputs).
#include "case/source.h"

namespace crashsim {
namespace {

// A library surface named in a pointer gets its own entry in the case's "surfaces" map, so one key of it can be
// overridden; the reader then checks the entry like any other (a name not in the library needs all five keys).
void make_surface_entry(Json& j, const Json::json_pointer& p) {
  const Json::json_pointer parent = p.parent_pointer();
  if (parent.empty() || parent.parent_pointer().to_string() != "/surfaces") return;
  if (!j.contains("surfaces")) j["surfaces"] = Json::object();
  Json& map = j["surfaces"];
  if (map.is_object() && !map.contains(parent.back())) map[parent.back()] = Json::object();
}

void set_value(Json& j, const CaseValue& v, const std::string& file) {
  Json::json_pointer p;
  try {
    p = Json::json_pointer(v.pointer);
  } catch (const Json::exception& e) {
    fail(file, v.pointer, std::string("expected a JSON pointer such as /initial/speed_kmh (") + e.what() + ")");
  }
  if (p.empty()) fail(file, v.pointer, "expected a pointer to a number, not the whole case");
  if (!j.is_object()) fail(file, "", "expected an object (got " + describe(j) + ")");
  make_surface_entry(j, p);
  const Json::json_pointer parent = p.parent_pointer();
  if (!j.contains(parent)) fail(file, parent.to_string(), "expected this to exist, to set " + v.pointer);
  Json& container = j[parent];
  if (container.is_array()) {
    const std::string& index = p.back();
    const bool digits = !index.empty() && index.find_first_not_of("0123456789") == std::string::npos;
    if (!digits || index.size() > 9 || std::stoull(index) >= container.size())
      fail(file, v.pointer, "expected an index of the list (it has " + std::to_string(container.size()) + " items)");
  } else if (!container.is_object()) {
    fail(file, parent.to_string(), "expected an object or a list, to set " + v.pointer + " (got " +
                                       describe(container) + ")");
  }
  if (j.contains(p) && !j[p].is_number())
    fail(file, v.pointer, "expected a number to replace (got " + describe(j[p]) + ")");
  j[p] = v.value;
}

// A vehicle's "brakes" section (made when the case leaves it to the preset) gets the lines' scheme; anything
// that is not an object is left for the reader to refuse.
void set_lines(Json& vehicle, const char* scheme) {
  if (!vehicle.is_object()) return;
  if (!vehicle.contains("brakes")) vehicle["brakes"] = Json::object();
  if (vehicle["brakes"].is_object()) vehicle["brakes"]["lines"] = scheme;
}

}  // namespace

Json apply_values(const CaseSource& source, const std::vector<CaseValue>& values, BrakeLines lines) {
  Json j = source.json;
  for (const CaseValue& v : values) set_value(j, v, source.path);
  if (lines == BrakeLines::as_case || !j.is_object()) return j;
  const char* scheme = lines == BrakeLines::lumped ? "lumped" : "distributed";
  if (j.contains("vehicles") && j["vehicles"].is_array()) {
    for (Json& v : j["vehicles"]) set_lines(v, scheme);
  } else {
    set_lines(j, scheme);
  }
  return j;
}

}  // namespace crashsim
