// The case's inputs as an expert's report lists them: every value the case sets that differs from its preset's,
// with the unit its key names, and the presets and surfaces used with the sources their asset files cite.
#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "case/reader.h"

namespace crashsim {
namespace {

using Ordered = nlohmann::ordered_json;

Ordered read_ordered(const std::string& path) { return Ordered::parse(read_file_bytes(path)); }

// Keys that document rather than configure.
bool is_documentation(const std::string& key) {
  return key == "schema" || key == "name" || key == "description" || key == "comment" || key == "source" ||
         key == "sources";
}

// A value shown as one cell: strings bare, everything else as JSON with a space after each comma (so that a
// long list can wrap).
std::string cell(const Ordered& v) {
  if (v.is_string()) return v.get<std::string>();
  if (!v.is_array()) return v.dump();
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + (v[i].is_string() ? v[i].dump() : cell(v[i]));
  return s + "]";
}

// Arrays of numbers or of number arrays (polygons, node lists) are one value; arrays of objects are walked.
bool is_leaf(const Ordered& v) {
  if (v.is_object()) return false;
  if (!v.is_array()) return true;
  return std::none_of(v.begin(), v.end(), [](const Ordered& e) { return e.is_object(); });
}

bool same_value(const Ordered& a, const Ordered& b) {
  if (a.is_number() && b.is_number()) return a.get<double>() == b.get<double>();
  return a == b;
}

// One preset laid under a part of the case: case pointers below `prefix` are compared with `preset`'s.
struct Overlay {
  std::string prefix;
  Ordered preset;
};

struct Walk {
  std::vector<Overlay> overlays;
  std::vector<CaseInput> out;

  void leaf(const std::string& ptr, const std::string& key, const Ordered& v) {
    CaseInput in{ptr, cell(v), v.is_number() || v.is_array() ? unit_of_key(key) : "", ""};
    for (const Overlay& o : overlays) {
      if (ptr.compare(0, o.prefix.size() + 1, o.prefix + "/") != 0) continue;
      const Ordered::json_pointer rest(ptr.substr(o.prefix.size()));
      if (!o.preset.contains(rest)) break;  // the preset has no such value: the built-in default applies
      const Ordered& p = o.preset.at(rest);
      if (same_value(p, v)) return;
      in.preset = cell(p);
      break;
    }
    out.push_back(in);
  }

  void node(const std::string& ptr, const std::string& key, const Ordered& v) {
    if (is_leaf(v)) return leaf(ptr, key, v);
    if (v.is_array()) {
      for (size_t i = 0; i < v.size(); ++i) node(ptr + "/" + std::to_string(i), key, v[i]);
      return;
    }
    for (auto it = v.begin(); it != v.end(); ++it)
      if (!is_documentation(it.key())) node(ptr + "/" + it.key(), it.key(), it.value());
  }
};

std::string string_at(const Ordered& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : "";
}

std::vector<std::pair<std::string, std::string>> sources_of(const Ordered& j) {
  std::vector<std::pair<std::string, std::string>> s;
  if (j.contains("sources") && j["sources"].is_object())
    for (auto it = j["sources"].begin(); it != j["sources"].end(); ++it) s.emplace_back(it.key(), cell(it.value()));
  return s;
}

// Surface names the case refers to ("surface" keys and imported "materials"), in order of first use.
void surfaces_used(const Ordered& j, const std::string& key, std::vector<std::string>& names) {
  if (j.is_string() && (key == "surface" || key == "materials") &&
      std::find(names.begin(), names.end(), j.get<std::string>()) == names.end())
    names.push_back(j.get<std::string>());
  if (j.is_array())
    for (const auto& e : j) surfaces_used(e, key, names);
  if (j.is_object())
    for (auto it = j.begin(); it != j.end(); ++it) surfaces_used(it.value(), key == "materials" ? key : it.key(), names);
}

std::string friction_text(const Ordered& s) {
  std::string t;
  for (const char* k : {"mu_long_peak", "mu_long_slide", "mu_lat_peak", "mu_lat_slide", "slip_peak"})
    if (s.contains(k)) t += (t.empty() ? "" : ", ") + std::string(k) + " " + cell(s[k]);
  return t;
}

struct PresetFiles {
  const CaseOptions& opt;
  Walk& walk;
  std::vector<PresetSource>& used;

  void add(const char* folder, const char* kind, const std::string& name, const std::string& prefix) {
    const std::string rel = std::string(folder) + "/" + name + ".json";
    const std::string path = opt.assets_dir + "/" + rel;
    if (name.empty() || !std::filesystem::is_regular_file(path)) return;
    Ordered p = read_ordered(path);
    walk.overlays.push_back({prefix, p});
    used.push_back({kind, name, rel, string_at(p, "description"), sources_of(p)});
  }

  // A vehicle's object and its brakes: "/vehicle" + "/brakes" at the top, or inside each "/vehicles/i".
  void vehicle(const Ordered& owner, const std::string& prefix) {
    if (!owner.contains("vehicle")) return;
    const std::string v = string_at(owner["vehicle"], "preset");
    add("vehicles", "vehicle", v, prefix + "/vehicle");
    const std::string b = string_at(owner.value("brakes", Ordered::object()), "preset");
    add("brakes", "brakes", b.empty() ? v : b, prefix + "/brakes");
  }
};

}  // namespace

std::string unit_of_key(const std::string& key) {
  // Longest suffixes first: "_N_per_m" before "_m". ASCII, as the editor's font has it.
  static const std::pair<const char*, const char*> kUnits[] = {
      {"_mm3_per_MPa_m", "mm^3/(MPa m)"}, {"_per_load_per_rad", "1/rad"}, {"_bar_per_cm3", "bar/cm^3"},
      {"_mm3_per_MPa", "mm^3/MPa"}, {"_Nm_per_rad", "N m/rad"}, {"_bar_per_s", "bar/s"}, {"_Ns_per_m2", "N s/m^2"},
      {"_Ns_per_m", "N s/m"},
      {"_N_per_m", "N/m"}, {"_kg_m3", "kg/m^3"}, {"_mm2_s", "mm^2/s"}, {"_cm3_s", "cm^3/s"}, {"_kgm2", "kg m^2"},
      {"_mps2", "m/s^2"}, {"_degps", "deg/s"}, {"_radps", "rad/s"}, {"_mps", "m/s"}, {"_kmh", "km/h"},
      {"_deg", "deg"}, {"_rad", "rad"}, {"_pct", "%"}, {"_mm2", "mm^2"}, {"_cm3", "cm^3"}, {"_m2", "m^2"},
      {"_m3", "m^3"}, {"_MPa", "MPa"}, {"_GPa", "GPa"}, {"_Pa", "Pa"}, {"_bar", "bar"}, {"_kN", "kN"},
      {"_Nm", "N m"}, {"_kg", "kg"}, {"_mm", "mm"}, {"_ms", "ms"}, {"_hz", "Hz"}, {"_m", "m"}, {"_s", "s"},
      {"_N", "N"}, {"_g", "g"}, {"_rpm", "rpm"}, {"_l", "l"}};
  for (const auto& [suffix, unit] : kUnits) {
    const std::string s = suffix;
    if (key.size() > s.size() && key.compare(key.size() - s.size(), s.size(), s) == 0) return unit;
  }
  return "";
}

CaseInputs case_inputs(const std::string& path, const CaseOptions& options) {
  const Model model = load_case(path, options);  // the same checks as every command: a bad case is bad input
  const Ordered j = read_ordered(path);
  CaseInputs r;
  r.name = model.name;
  r.description = model.description;
  Walk walk;
  PresetFiles presets{options, walk, r.presets};
  presets.vehicle(j, "");
  if (j.contains("vehicles") && j["vehicles"].is_array())
    for (size_t i = 0; i < j["vehicles"].size(); ++i) presets.vehicle(j["vehicles"][i], "/vehicles/" + std::to_string(i));

  const Ordered lib = read_ordered(options.assets_dir + "/surfaces.json");
  const Ordered& table = lib["surfaces"];
  walk.overlays.push_back({"/surfaces", table});
  std::vector<std::string> names;
  if (!(j.contains("road") && j["road"].contains("surface"))) names.push_back("dry_asphalt");  // the road's default
  surfaces_used(j, "", names);
  const auto lib_sources = sources_of(lib);
  for (const std::string& n : names) {
    const bool own = j.contains("surfaces") && j["surfaces"].contains(n);
    if (!table.contains(n)) {
      if (own) r.presets.push_back({"surface", n, "", "defined in the case: " + friction_text(j["surfaces"][n]), {}});
      continue;
    }
    const std::string cites = string_at(table[n], "source");
    PresetSource s{"surface", n, "surfaces.json", friction_text(table[n]) + (own ? " (the case changes some)" : ""), {}};
    for (const auto& [key, text] : lib_sources)
      if (cites.find(key) != std::string::npos) s.sources.emplace_back(key, text);
    r.presets.push_back(s);
  }
  walk.node("", "", j);
  r.values = walk.out;
  return r;
}

}  // namespace crashsim
