// assets/schema/case.schema.json is generated from what the parser actually reads, so it cannot drift:
// this test rebuilds it from every shipped case plus tests/data/all_keys.json (which uses every optional
// section) and compares. Update after a parser change with: CRASHSIM_UPDATE_SCHEMA=1 build/bin/test_schema
#include <doctest/doctest.h>

#include <cstdlib>
#include <map>
#include <set>

#include "case/reader.h"
#include "support.h"

using namespace crashsim;
using namespace crashsim::test;
using nlohmann::ordered_json;

namespace {

// Objects whose keys are names chosen by the user, not fixed keys.
const std::set<std::string> kMaps = {"/surfaces", "/road/import/materials"};
// A vehicle's sections, read by the same code at the top level (one vehicle) and in each item of "vehicles":
// one definition each ($defs), referenced from both places.
const std::set<std::string> kVehicleSections = {"vehicle", "initial", "driver", "brakes"};

// What a key means, for people (editors show it as a tooltip); units and ranges come from the reader's record.
// Keyed by pattern: "*" for any list item or user-chosen name. Every entry must name a key the reader reads.
const std::vector<std::pair<std::string, std::string>> kDescriptions = {
    {"/schema", "case format version"},
    {"/name", "title of the case, shown in pictures and summary.json"},
    {"/description", "what the case shows, free text"},
    {"/simulation/duration_s", "longest simulated time"},
    {"/simulation/dt_s", "fixed RK4 step; use steps that divide the 2 ms ABS period"},
    {"/simulation/output_hz", "rows per second in timeseries.csv, at most 1/dt_s"},
    {"/simulation/stop_at_rest", "end the run once the vehicle is at rest"},
    {"/surfaces/*/mu_long_peak", "peak longitudinal friction coefficient"},
    {"/surfaces/*/mu_long_slide", "sliding longitudinal friction coefficient, not above the peak"},
    {"/surfaces/*/mu_lat_peak", "peak lateral friction coefficient"},
    {"/surfaces/*/mu_lat_slide", "sliding lateral friction coefficient, not above the peak"},
    {"/surfaces/*/slip_peak", "longitudinal slip ratio at peak friction"},
    {"/vehicle/preset", "vehicle preset in assets/vehicles/"},
    {"/vehicle/mass_kg", "total mass (overrides the preset)"},
    {"/road/generator", "how the road mesh is generated"},
    {"/road/length_m", "road length"},
    {"/road/width_m", "carriageway width"},
    {"/road/node_spacing_m", "finite-element node spacing"},
    {"/road/bumps/*/length_m", "bump length along the road"},
    {"/road/patches/*/polygon_m", "polygon of a surface patch, road coordinates [s, t]"},
    {"/guardrails/*/nodes_m", "guardrail nodes [x, y, z], plan coordinates"},
    {"/initial/x_m", "start position of the CG along the road"},
    {"/initial/y_m", "start position of the CG across the road (0 = centre line, + left)"},
    {"/initial/heading_deg", "start heading, counter-clockwise from the road's +x"},
    {"/initial/speed_kmh", "start speed (wheels rolling freely)"},
    {"/initial/yaw_rate_degps", "start yaw rate"},
    {"/driver/brake/*/t_s", "time of the schedule point (strictly increasing)"},
    {"/driver/brake/*/pedal_force_N", "brake pedal force (piecewise linear, last value held)"},
    {"/driver/steer/*/t_s", "time of the schedule point (strictly increasing)"},
    {"/driver/steer/*/steering_wheel_deg", "steering-wheel angle, + turns left"},
    {"/brakes/failed_circuit", "hydraulic circuit that has failed, or null"},
    {"/brakes/air_fraction", "volume fraction of air in the brake fluid"},
};

std::vector<std::string> split(const std::string& pointer) {
  std::vector<std::string> out;
  size_t i = 1;
  while (i <= pointer.size()) {
    const size_t j = pointer.find('/', i);
    out.push_back(pointer.substr(i, j == std::string::npos ? std::string::npos : j - i));
    if (j == std::string::npos) break;
    i = j + 1;
  }
  return out;
}

bool is_index(const std::string& s) { return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos; }

ordered_json& object_node(ordered_json& n) {
  if (!n.contains("type")) n["type"] = "object";
  if (n["type"] == "object" && !n.contains("additionalProperties")) n["additionalProperties"] = false;
  return n;
}

// The schema node for a pointer, creating objects, arrays (items), maps (additionalProperties) and the shared
// vehicle sections ($defs) on the way.
// `canonical` gets the node's own pointer form: list items as /0, map names as /*, vehicle sections at the top.
ordered_json& node_for(ordered_json& root, const std::string& pointer, std::string* last_key,
                       ordered_json** parent, std::string* canonical = nullptr) {
  ordered_json* n = &root;
  std::string path;
  *parent = nullptr;
  for (const std::string& seg : split(pointer)) {
    *parent = n;
    if (is_index(seg)) {
      (*n)["type"] = "array";
      n = &(*n)["items"];
      path += "/0";
    } else if (kMaps.count(path)) {
      ordered_json& m = *n;
      m["type"] = "object";
      if (!m["additionalProperties"].is_object()) m["additionalProperties"] = ordered_json::object();
      n = &m["additionalProperties"];
      path += "/*";
      *last_key = "*";  // a user-chosen name: never a required key
      continue;
    } else if ((path.empty() || path == "/vehicles/0") && kVehicleSections.count(seg)) {
      object_node(*n)["properties"][seg] = {{"$ref", "#/$defs/" + seg}};
      n = &root["$defs"][seg];
      path = "/" + seg;
    } else {
      n = &object_node(*n)["properties"][seg];
      path += "/" + seg;
    }
    *last_key = seg;
  }
  if (canonical) *canonical = path;
  return *n;
}

void apply(ordered_json& root, const ReadRecord& r) {
  if (r.kind == "required" || r.kind == "refused") return;  // about the object holding the key: collect_reads
  std::string key;
  ordered_json* parent = nullptr;
  ordered_json& n = node_for(root, r.pointer, &key, &parent);
  auto bounds = [&](ordered_json& x) {
    if (r.range.lo_open) x["exclusiveMinimum"] = r.range.lo; else x["minimum"] = r.range.lo;
    x["maximum"] = r.range.hi;
    if (!r.unit.empty()) x["x-unit"] = r.unit;
  };
  if (r.kind == "number" || r.kind == "integer") {
    n["type"] = r.kind;
    bounds(n);
  } else if (r.kind == "boolean" || r.kind == "string") {
    n["type"] = r.kind;
  } else if (r.kind == "nullable_string") {
    n["type"] = {"string", "null"};
  } else if (r.kind == "choice") {
    n["enum"] = r.choices;
  } else if (r.kind == "object") {
    object_node(n);
  } else if (r.kind == "array") {
    n["type"] = "array";
    n["minItems"] = r.range.lo;
    if (r.range.hi < 1e6) n["maxItems"] = r.range.hi;
  } else if (r.kind == "vec2" || r.kind == "vec3") {
    const int k = r.kind == "vec2" ? 2 : 3;
    n = {{"type", "array"}, {"minItems", k}, {"maxItems", k}, {"items", {{"type", "number"}}}};
    bounds(n["items"]);
  } else if (n.is_null()) {  // "any": no constraint
    n = ordered_json::object();
  }
}

// The node a description pattern names, through $refs; throws if the schema has no such key.
ordered_json& described_node(ordered_json& root, const std::string& pattern) {
  ordered_json* n = &root;
  for (const std::string& seg : split(pattern)) {
    if (n->contains("$ref")) n = &root.at(ordered_json::json_pointer((*n)["$ref"].get<std::string>().substr(1)));
    if (seg == "*") n = n->contains("items") ? &n->at("items") : &n->at("additionalProperties");
    else n = &n->at("properties").at(seg);
  }
  return *n;
}

// The keys of one object as the reader read it: those it required, and those it refused.
struct ObjectRead {
  std::vector<std::string> required;
  std::vector<std::string> refused;
};

// Every object of every file the reader read, by the canonical pointer of its schema node.
using ObjectReads = std::map<std::string, std::vector<ObjectRead>>;

void collect_reads(ordered_json& root, const std::vector<ReadRecord>& records, ObjectReads& out) {
  std::map<std::string, ObjectRead> objects;  // this file's, by their own pointer
  for (const ReadRecord& r : records) {
    const size_t slash = r.pointer.rfind('/');
    const std::string parent = r.pointer.substr(0, slash), key = r.pointer.substr(slash + 1);
    if (is_index(key)) continue;  // a list item: lists have no required keys
    ObjectRead& o = objects[parent];
    std::vector<std::string>& list = r.kind == "refused" ? o.refused : o.required;
    if ((r.required || r.kind == "required" || r.kind == "refused") && std::find(list.begin(), list.end(), key) == list.end())
      list.push_back(key);
  }
  for (auto& [pointer, o] : objects) {
    std::string key, canonical;
    ordered_json* parent = nullptr;
    node_for(root, pointer, &key, &parent, &canonical);
    out[canonical].push_back(std::move(o));
  }
}

// The keys required in every object read there: a key some file may leave out (`length_m` of an imported road,
// `radius_m` of a straight section) is not required, whatever other files needed.
std::vector<std::string> always_required(const std::vector<ObjectRead>& reads) {
  std::vector<std::string> out = reads.front().required;
  for (const ObjectRead& o : reads)
    out.erase(std::remove_if(out.begin(), out.end(), [&](const std::string& k) {
                return std::find(o.required.begin(), o.required.end(), k) == o.required.end();
              }), out.end());
  return out;
}

// The top level's forms (one vehicle, or a "vehicles" list): the keys required in every file are required; each
// distinct set of further required keys is a form, refusing what its files' reader refused and what the other
// forms require.
void top_level_forms(ordered_json& root, const std::vector<ObjectRead>& files) {
  const std::vector<std::string> common = always_required(files);
  std::vector<ObjectRead> forms;  // required: the form's own keys
  for (const ObjectRead& f : files) {
    std::vector<std::string> own;
    for (const auto& k : f.required)
      if (std::find(common.begin(), common.end(), k) == common.end()) own.push_back(k);
    const std::set<std::string> own_set(own.begin(), own.end());
    auto it = std::find_if(forms.begin(), forms.end(), [&](const ObjectRead& x) {
      return std::set<std::string>(x.required.begin(), x.required.end()) == own_set;
    });
    if (it == forms.end()) it = forms.insert(forms.end(), ObjectRead{own, {}});
    for (const auto& k : f.refused)
      if (std::find(it->refused.begin(), it->refused.end(), k) == it->refused.end()) it->refused.push_back(k);
  }
  root["required"] = common;
  if (forms.size() < 2) return;
  ordered_json one_of = ordered_json::array();
  for (const ObjectRead& form : forms) {
    std::vector<std::string> refused = form.refused;
    for (const ObjectRead& other : forms)
      for (const auto& k : other.required)
        if (&other != &form && std::find(refused.begin(), refused.end(), k) == refused.end()) refused.push_back(k);
    ordered_json any = ordered_json::array();
    for (const auto& k : refused) any.push_back({{"required", {k}}});
    one_of.push_back({{"required", form.required}, {"not", {{"anyOf", any}}}});
  }
  root["oneOf"] = one_of;
}

std::vector<std::string> schema_files() {
  std::vector<std::string> files = {source_path("tests/data/all_keys.json")};
  for (const auto& e : std::filesystem::recursive_directory_iterator(source_path("cases")))
    if (e.path().extension() == ".json") files.push_back(e.path().string());
  std::sort(files.begin() + 1, files.end());
  return files;
}

ordered_json generate() {
  ordered_json root = {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
                       {"$id", "https://crashsim.org/schema/crashsim-case-1.json"},
                       {"title", "crashsim case (crashsim-case/1)"},
                       {"description", "Generated by tests/test_schema.cpp from the parser; see docs/case-format.md"}};
  object_node(root);
  std::vector<std::vector<ReadRecord>> per_file;
  for (const auto& f : schema_files()) {
    std::vector<ReadRecord> records;
    set_read_recorder(&records);
    load_case(f, case_options());
    set_read_recorder(nullptr);
    records.erase(std::remove_if(records.begin(), records.end(), [&](const ReadRecord& r) { return r.file != f; }),
                  records.end());  // presets' own records
    for (const auto& r : records) apply(root, r);
    per_file.push_back(std::move(records));
  }
  root["properties"]["schema"]["const"] = "crashsim-case/1";
  // Required keys once the schema's shape is complete (adding them moves no node any more).
  ObjectReads reads;
  for (const auto& records : per_file) collect_reads(root, records, reads);
  for (const auto& [canonical, objects] : reads) {
    if (canonical.empty()) continue;
    std::string key;
    ordered_json* parent = nullptr;
    const std::vector<std::string> required = always_required(objects);
    if (!required.empty()) node_for(root, canonical, &key, &parent)["required"] = required;
  }
  top_level_forms(root, reads.at(""));
  for (const auto& [pattern, text] : kDescriptions) described_node(root, pattern)["description"] = text;
  return root;
}

}  // namespace

TEST_CASE("the committed JSON Schema is the one the parser implies") {
  const ordered_json schema = generate();
  const std::string path = source_path("assets/schema/case.schema.json");
  if (std::getenv("CRASHSIM_UPDATE_SCHEMA")) write_text(path, schema.dump(2) + "\n");
  REQUIRE(std::filesystem::exists(path));
  CHECK(read_json(path) == schema);
}

TEST_CASE("the schema lists the keys of the default case with their units") {
  const ordered_json s = read_json(source_path("assets/schema/case.schema.json"));
  const auto& p = s["properties"];
  CHECK(p["simulation"]["properties"]["dt_s"]["maximum"] == 0.01);
  CHECK(p["simulation"]["properties"]["dt_s"]["minimum"] == 1e-5);  // the smallest step (issue 16)
  CHECK(p["simulation"]["properties"]["dt_s"]["x-unit"] == "s");
  CHECK(p["initial"] == ordered_json{{"$ref", "#/$defs/initial"}});
  CHECK(p["vehicles"]["items"]["properties"]["initial"] == p["initial"]);  // one definition for both forms
  const auto& initial = s["$defs"]["initial"]["properties"];
  CHECK(initial["speed_kmh"]["x-unit"] == "km/h");
  CHECK(initial["speed_kmh"]["description"] == "start speed (wheels rolling freely)");
  CHECK(p["road"]["properties"]["patches"]["items"]["properties"].contains("polygon_m"));
  CHECK(s["$defs"]["vehicle"]["properties"]["mass_kg"]["x-unit"] == "kg");
  // The reader's bounds, open where the reader's are: slip_peak is (0, 0.5].
  const auto& slip = p["surfaces"]["additionalProperties"]["properties"]["slip_peak"];
  CHECK(slip["exclusiveMinimum"] == 0.0);
  CHECK(slip["maximum"] == 0.5);
  CHECK_FALSE(slip.contains("minimum"));
  CHECK_FALSE(slip.contains("x-unit"));  // a plain ratio
  CHECK(s["additionalProperties"] == false);
}

namespace {

// Unit suffixes of the case format (docs/case-format.md: "Every key carries its unit") and the unit each names,
// longest first: the test's own table, so a suffix the reader's vocabulary lacks shows up here.
const std::vector<std::pair<std::string, std::string>> kSuffixes = {
    {"_mm3_per_MPa_m", "mm^3/(MPa m)"}, {"_per_load_per_rad", "1/rad"}, {"_bar_per_cm3", "bar/cm^3"},
    {"_mm3_per_MPa", "mm^3/MPa"}, {"_Nm_per_rad", "N m/rad"}, {"_bar_per_s", "bar/s"}, {"_Ns_per_m2", "N s/m^2"},
    {"_Ns_per_m", "N s/m"}, {"_N_per_m", "N/m"}, {"_kg_m3", "kg/m^3"}, {"_mm2_s", "mm^2/s"}, {"_cm3_s", "cm^3/s"},
    {"_kgm2", "kg m^2"}, {"_mps2", "m/s^2"}, {"_degps", "deg/s"}, {"_mps", "m/s"}, {"_kmh", "km/h"},
    {"_deg", "deg"}, {"_pct", "%"}, {"_mm2", "mm^2"}, {"_cm3", "cm^3"}, {"_m2", "m^2"}, {"_MPa", "MPa"},
    {"_GPa", "GPa"}, {"_bar", "bar"}, {"_kg", "kg"}, {"_mm", "mm"}, {"_hz", "Hz"}, {"_rpm", "rpm"}, {"_l", "l"},
    {"_m", "m"}, {"_s", "s"}, {"_N", "N"}};
// Keys without a unit: ratios, coefficients, counts, indices, and the statistics of another key's value.
const std::set<std::string> kPlainWords = {
    "resistance", "peak", "slide", "ratio", "gain", "share", "efficiency", "throttle", "fraction", "friction",
    "mu", "coeff", "sensitivity", "release", "reapply", "position", "factor", "scale", "lanes", "seed",
    "guardrail", "min", "max", "mean", "sd", "mode", "spearman", "restitution"};

struct NumericKey {
  std::string pointer, key;
  const ordered_json* node;
};

// Every number or integer of the schema with the key it belongs to (a point's coordinates: the point list's key).
void numeric_keys(const ordered_json& root, const ordered_json& n, const std::string& at, const std::string& key,
                  std::vector<NumericKey>& out) {
  if (!n.is_object()) return;
  if (n.contains("$ref")) return numeric_keys(root, root.at(ordered_json::json_pointer(n["$ref"].get<std::string>().substr(1))), at, key, out);
  const ordered_json type = n.value("type", ordered_json());
  if (type == "number" || type == "integer") out.push_back({at, key, &n});
  if (n.contains("properties"))
    for (auto it = n["properties"].begin(); it != n["properties"].end(); ++it)
      numeric_keys(root, it.value(), at + "/" + it.key(), it.key(), out);
  if (n.contains("items")) numeric_keys(root, n["items"], at + "/*", key, out);
  if (n.contains("additionalProperties")) numeric_keys(root, n["additionalProperties"], at + "/*", key, out);
}

}  // namespace

TEST_CASE("every numeric key with a unit suffix has that unit in the schema, and no other key has one") {
  const ordered_json s = read_json(source_path("assets/schema/case.schema.json"));
  std::vector<NumericKey> keys;
  numeric_keys(s, s, "", "", keys);
  CHECK(keys.size() > 150);
  int with_unit = 0;
  for (const NumericKey& k : keys) {
    INFO(k.pointer);
    auto suffix = std::find_if(kSuffixes.begin(), kSuffixes.end(), [&](const auto& x) {
      return k.key.size() > x.first.size() && k.key.compare(k.key.size() - x.first.size(), x.first.size(), x.first) == 0;
    });
    if (suffix != kSuffixes.end()) {
      CHECK(k.node->value("x-unit", "") == suffix->second);
      ++with_unit;
    } else {
      CHECK_FALSE(k.node->contains("x-unit"));
      CHECK(kPlainWords.count(k.key.substr(k.key.rfind('_') + 1)) == 1);  // a unit suffix nobody knows
    }
  }
  CHECK(with_unit > 120);
}

namespace {

// A validator for the part of JSON Schema the generator writes ($ref, type, enum, const, bounds, item counts,
// properties, additionalProperties, required, items, oneOf, anyOf, not): each failure as "pointer: what".
void validate(const ordered_json& root, const ordered_json& s, const ordered_json& v, const std::string& at,
              std::vector<std::string>& errors) {
  if (!s.is_object()) return;
  auto fail = [&](const std::string& what) { errors.push_back((at.empty() ? "/" : at) + ": " + what); };
  if (s.contains("$ref"))
    validate(root, root.at(ordered_json::json_pointer(s["$ref"].get<std::string>().substr(1))), v, at, errors);
  if (s.contains("type")) {
    auto is = [&](const std::string& t) {
      return t == "object" ? v.is_object() : t == "array" ? v.is_array() : t == "string" ? v.is_string()
             : t == "boolean" ? v.is_boolean() : t == "null" ? v.is_null() : t == "integer" ? v.is_number_integer()
             : t == "number" && v.is_number();
    };
    const ordered_json types = s["type"].is_array() ? s["type"] : ordered_json::array({s["type"]});
    if (std::none_of(types.begin(), types.end(), [&](const ordered_json& t) { return is(t.get<std::string>()); }))
      return fail("expected type " + s["type"].dump());
  }
  if (s.contains("enum") && std::find(s["enum"].begin(), s["enum"].end(), v) == s["enum"].end()) fail("not in enum");
  if (s.contains("const") && s["const"] != v) fail("expected " + s["const"].dump());
  if (v.is_number()) {
    const double x = v.get<double>();
    if (s.contains("minimum") && x < s["minimum"].get<double>()) fail("below minimum");
    if (s.contains("exclusiveMinimum") && x <= s["exclusiveMinimum"].get<double>()) fail("not above exclusiveMinimum");
    if (s.contains("maximum") && x > s["maximum"].get<double>()) fail("above maximum");
  }
  if (v.is_array()) {
    if (s.contains("minItems") && v.size() < s["minItems"].get<size_t>()) fail("too few items");
    if (s.contains("maxItems") && v.size() > s["maxItems"].get<size_t>()) fail("too many items");
    if (s.contains("items"))
      for (size_t i = 0; i < v.size(); ++i) validate(root, s["items"], v[i], at + "/" + std::to_string(i), errors);
  }
  if (v.is_object()) {
    for (const auto& k : s.value("required", ordered_json::array()))
      if (!v.contains(k.get<std::string>())) fail("missing required " + k.dump());
    for (auto it = v.begin(); it != v.end(); ++it) {
      const std::string where = at + "/" + it.key();
      if (s.contains("properties") && s["properties"].contains(it.key()))
        validate(root, s["properties"][it.key()], it.value(), where, errors);
      else if (s.contains("additionalProperties") && s["additionalProperties"] == false)
        errors.push_back(where + ": unknown key");
      else if (s.contains("additionalProperties"))
        validate(root, s["additionalProperties"], it.value(), where, errors);
    }
  }
  auto passes = [&](const ordered_json& sub) {
    std::vector<std::string> e;
    validate(root, sub, v, at, e);
    return e.empty();
  };
  if (s.contains("oneOf") && std::count_if(s["oneOf"].begin(), s["oneOf"].end(), passes) != 1)
    fail("expected exactly one of oneOf");
  if (s.contains("anyOf") && std::none_of(s["anyOf"].begin(), s["anyOf"].end(), passes)) fail("expected one of anyOf");
  if (s.contains("not") && passes(s["not"])) fail("matches not");
}

// The failures, one per line ("" when the value is valid).
std::string schema_errors(const ordered_json& schema, const ordered_json& value) {
  std::vector<std::string> errors;
  validate(schema, schema, value, "", errors);
  std::string out;
  for (const auto& e : errors) out += e + "\n";
  return out;
}

}  // namespace

TEST_CASE("every shipped case, single- or multi-vehicle, validates against the schema; either form, never both") {
  const ordered_json s = read_json(source_path("assets/schema/case.schema.json"));
  CHECK(s["required"] == ordered_json({"schema", "name", "road"}));
  REQUIRE(s["oneOf"].size() == 2);  // one vehicle at the top level, or the vehicles list
  int multi = 0;
  for (const auto& f : schema_files()) {
    INFO(f);
    const ordered_json c = read_json(f);
    multi += c.contains("vehicles");
    CHECK(schema_errors(s, c) == "");
  }
  CHECK(multi >= 3);
  // What the reader refuses, the schema refuses: both forms, neither, a form without its start, a key of the
  // other form, a value out of range, an unknown key.
  const ordered_json single = read_json(source_path("cases/default.json"));
  const ordered_json pair = read_json(source_path("cases/collision/rear_end_braking.json"));
  ordered_json both = pair;
  both["vehicle"] = single["vehicle"], both["initial"] = single["initial"];
  ordered_json neither = single;
  neither.erase("vehicle");
  neither.erase("initial");
  ordered_json no_start = single;
  no_start.erase("initial");
  ordered_json mixed = pair;
  mixed["driver"] = single["driver"];
  ordered_json fast = single;
  fast["initial"]["speed_kmh"] = 301;
  ordered_json typo = single;
  typo["road"]["widht_m"] = 7;
  for (const ordered_json* bad : {&both, &neither, &no_start, &mixed, &fast, &typo}) {
    CHECK_FALSE(schema_errors(s, *bad).empty());
    test::write_text(test::scratch_dir("schema_refused") + "/case.json", bad->dump());
    CHECK_THROWS_AS(load_case(test::scratch_dir("schema_refused") + "/case.json", case_options()), InputError);
  }
  CHECK(schema_errors(s, fast) == "/initial/speed_kmh: above maximum\n");
}
