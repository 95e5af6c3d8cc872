// What each case key means: unit, valid range, allowed words, description, all from the JSON Schema
// (assets/schema/case.schema.json, which tests/test_schema.cpp generates from what the case reader reads), so
// the editor's ranges are the reader's. Only the names offered for presets and surfaces come from assets/.
#pragma once
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "editor/document.h"

namespace crashsim::editor {

struct FieldInfo {
  std::string unit;                  // the schema's "x-unit": "km/h" for speed_kmh
  std::optional<double> lo, hi;      // valid range, when known
  bool lo_open = false, hi_open = false;
  std::vector<std::string> choices;  // allowed strings, when the key is a choice
  std::vector<std::string> suggestions;  // known good strings (presets), offered but not enforced
  std::string description;
  bool nullable = false;
  std::string type;    // the schema's "type" when it names one: number, integer, string, boolean, array, object
  Json default_value;  // the schema's "default", null if none
};

// "/road/patches/3/polygon_m/0" -> "/road/patches/*/polygon_m/*": the catalogue's key for any array element.
std::string pattern_of(const std::string& pointer);

class Catalogue {
 public:
  Catalogue() = default;  // knows no key: the reader still checks everything
  // Adds what a JSON Schema (draft 2020-12 / 07 style: properties, items, prefixItems, additionalProperties,
  // minimum, maximum, exclusive*, enum, const, type, default, description, x-unit, $ref into $defs/definitions,
  // allOf/anyOf/oneOf) says. Returns false, leaving the catalogue as it was, if the file is missing or unreadable.
  bool merge_schema_file(const std::string& path);
  void merge_schema(const Json& schema);

  // Never fails: a key the catalogue does not know gets an empty FieldInfo (no unit, no range).
  FieldInfo lookup(const std::string& pointer) const;
  // "" when the value fits; else what is wrong ("expected a number in [0, 300] km/h (got -5)").
  std::string check(const std::string& pointer, const Json& value) const;
  // One line for the UI: "km/h, [0, 300]".
  std::string describe_range(const FieldInfo& f) const;

  size_t size() const { return fields_.size(); }
  const std::map<std::string, FieldInfo>& fields() const { return fields_; }  // pattern -> info
  // Keys the catalogue knows directly under an object ("/initial" -> heading_deg, speed_kmh, ...), sorted.
  std::vector<std::string> child_keys(const std::string& object_pointer) const;

  // Vehicle presets (assets/vehicles/*.json) become suggestions for /vehicle/preset, and the surface names of
  // assets/surfaces.json the library offered for every "surface" key (with the case's own surfaces).
  void add_asset_names(const std::string& assets_dir);
  const std::vector<std::string>& surface_library() const { return surface_library_; }
  const std::string& assets_dir() const { return assets_dir_; }

 private:
  std::map<std::string, FieldInfo> fields_;  // pattern -> info
  std::vector<std::string> surface_library_;
  std::string assets_dir_;
  void walk(const Json& node, const Json& root, const std::string& pattern, int depth);
};

}  // namespace crashsim::editor
