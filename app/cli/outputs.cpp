#include "cli/outputs.h"
#include "crashsim/units.h"

#include <sys/utsname.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "crashsim/case.h"
#include "scene/event_text.h"

namespace crashsim {
namespace {

using Json = nlohmann::ordered_json;

// One CSV column: its name with unit, and the SI field with the factor from SI to that unit.
// set() returns false for a value its field cannot hold (a flag column holds small whole numbers).
struct Column {
  std::string name;
  std::function<double(const Sample&)> get;
  std::function<bool(Sample&, double)> set;
};

template <class T>
bool assign(T& field, double v) {
  if constexpr (std::is_integral_v<T>) {
    if (!(v == std::floor(v) && std::abs(v) <= 1e6)) return false;  // also keeps the cast defined
  }
  field = static_cast<T>(v);
  return true;
}

template <class T>
Column top(const char* name, T Sample::*field, double scale) {
  return {name, [=](const Sample& s) { return static_cast<double>(s.*field) * scale; },
          [=](Sample& s, double v) { return assign(s.*field, v / scale); }};
}

template <class T>
Column wheel(const std::string& stem, const std::string& unit, int i, T WheelSample::*field, double scale) {
  return {stem + "_" + kWheelNames[i] + unit,
          [=](const Sample& s) { return static_cast<double>(s.w[i].*field) * scale; },
          [=](Sample& s, double v) { return assign(s.w[i].*field, v / scale); }};
}

const std::vector<Column>& columns() {
  static const std::vector<Column> cols = [] {
    std::vector<Column> c = {
        top("t_s", &Sample::t_s, 1.0),
        top("x_m", &Sample::x_m, 1.0),
        top("y_m", &Sample::y_m, 1.0),
        top("z_m", &Sample::z_m, 1.0),
        top("roll_deg", &Sample::roll_rad, kDegPerRad),
        top("pitch_deg", &Sample::pitch_rad, kDegPerRad),
        top("yaw_deg", &Sample::yaw_rad, kDegPerRad),
        top("vx_mps", &Sample::vx_mps, 1.0),
        top("vy_mps", &Sample::vy_mps, 1.0),
        top("speed_kmh", &Sample::speed_mps, kKmhPerMps),
        top("ax_mps2", &Sample::ax_mps2, 1.0),
        top("ay_mps2", &Sample::ay_mps2, 1.0),
        top("az_mps2", &Sample::az_mps2, 1.0),
        top("yaw_rate_degps", &Sample::yaw_rate_radps, kDegPerRad),
        top("steer_deg", &Sample::steer_rad, kDegPerRad),
        top("pedal_force_N", &Sample::pedal_force_N, 1.0),
        top("p_master_bar", &Sample::p_master_Pa, kBarPerPa),
        top("p_probe_bar", &Sample::probe_p_Pa, kBarPerPa),
        top("v_probe_mps", &Sample::probe_v_mps, 1.0),
        top("rail_force_kN", &Sample::rail_force_N, 1.0 / kKN),
    };
    for (int i = 0; i < kWheels; ++i) {
      c.push_back(wheel("omega", "_radps", i, &WheelSample::omega_radps, 1.0));
      c.push_back(wheel("slip", "", i, &WheelSample::slip, 1.0));
      c.push_back(wheel("alpha", "_deg", i, &WheelSample::slip_angle_rad, kDegPerRad));
      c.push_back(wheel("mu", "", i, &WheelSample::mu, 1.0));
      c.push_back(wheel("fz", "_N", i, &WheelSample::fz_N, 1.0));
      c.push_back(wheel("fx", "_N", i, &WheelSample::fx_N, 1.0));
      c.push_back(wheel("fy", "_N", i, &WheelSample::fy_N, 1.0));
      c.push_back(wheel("zc", "_m", i, &WheelSample::zc_m, 1.0));
      c.push_back(wheel("xc", "_m", i, &WheelSample::x_m, 1.0));
      c.push_back(wheel("yc", "_m", i, &WheelSample::y_m, 1.0));
      c.push_back(wheel("p", "_bar", i, &WheelSample::p_Pa, kBarPerPa));
      c.push_back(wheel("brake_torque", "_Nm", i, &WheelSample::brake_torque_Nm, 1.0));
      c.push_back(wheel("abs", "", i, &WheelSample::abs_mode, 1.0));
      c.push_back(wheel("contact", "", i, &WheelSample::in_contact, 1.0));
    }
    return c;
  }();
  return cols;
}

// null for "never happened" markers (negative times).
Json time_or_null(double t) { return t < 0 ? Json(nullptr) : Json(t); }

void provenance(Json& j, const char* schema, const Model& m) {
  j["schema"] = schema;
  j["tool"] = {{"name", "crashsim"}, {"version", CRASHSIM_VERSION}};
  j["case"] = {{"name", m.name},
               {"file", std::filesystem::path(m.case_path).filename().string()},
               {"sha256", m.case_sha256}};
}

Json optional_json(const std::optional<double>& v, double scale = 1.0) {
  return v ? Json(*v * scale) : Json(nullptr);
}

}  // namespace

namespace {

// The residual in its unit (m, or km/h for speed) with the simulated counterpart the item was measured to.
Json evidence_json(const Evidence& e, const EvidenceResidual& r, size_t index) {
  const bool speed = e.kind == EvidenceKind::speed;
  Json j;
  j["index"] = index;
  j["kind"] = to_string(e.kind);
  if (!e.label.empty()) j["label"] = e.label;
  if (!e.vehicle.empty()) j["vehicle"] = e.vehicle;
  j["residual"] = speed ? r.residual * kKmhPerMps : r.residual;
  j["residual_unit"] = speed ? "km/h" : "m";
  j["normalised_residual"] = r.normalised;
  j["found"] = r.found;
  if (e.kind == EvidenceKind::rest && e.has_heading) j["heading_residual_deg"] = r.heading_residual_rad * kDegPerRad;
  if (speed) j["simulated_speed_kmh"] = r.simulated_speed_mps * kKmhPerMps;
  if (e.kind == EvidenceKind::rest) j["simulated_heading_deg"] = r.simulated_heading_rad * kDegPerRad;
  Json pts = Json::array();
  for (const Vec2& p : r.simulated_m) pts.push_back({p.x(), p.y()});
  j["simulated_points_m"] = pts;
  return j;
}

}  // namespace

std::string reconstruction_json(const Model& m, const StudySpec& spec, const Reconstruction& rec) {
  Json j;
  provenance(j, "crashsim-reconstruction/1", m);
  Json unknowns = Json::array();
  for (const FittedUnknown& f : rec.unknowns) {
    Json profile = Json::array();
    for (const ProfilePoint& p : f.profile) profile.push_back({{"value", p.value}, {"objective", p.objective}});
    unknowns.push_back({{"pointer", f.unknown.pointer},
                        {"value", f.value},
                        {"interval", {f.low, f.high}},
                        {"determined", f.determined},
                        {"search_range", {f.unknown.min, f.unknown.max}},
                        {"profile", profile}});
  }
  j["unknowns"] = unknowns;
  Json evidence = Json::array();
  for (size_t i = 0; i < spec.evidence.size(); ++i) evidence.push_back(evidence_json(spec.evidence[i], rec.residuals[i], i));
  j["evidence"] = evidence;
  j["objective"] = rec.objective;
  j["evaluations"] = rec.evaluations;
  j["converged"] = rec.converged;
  j["warnings"] = rec.warnings;
  return j.dump(2) + "\n";
}

std::string step_check_json(const Model& m, const StepCheck& c) {
  Json j;
  provenance(j, "crashsim-step-check/3", m);
  j["tolerance_pct"] = 100 * c.tolerance;
  Json runs = Json::array();
  std::vector<const StepRun*> ran{&c.coarse, &c.fine};
  if (c.finest) ran.push_back(&*c.finest);
  for (const StepRun* r : ran) {
    Json vehicles = Json::array();
    for (size_t k = 0; k < r->vehicles.size(); ++k) {
      const StepVehicle& v = r->vehicles[k];
      vehicles.push_back({{"name", m.vehicles[k].name},
                          {"path_length_m", v.path_m},
                          {"final", {{"x_m", v.final_x_m}, {"y_m", v.final_y_m}, {"heading_deg", v.final_heading_rad * kDegPerRad}}},
                          {"stop_distance_m", optional_json(v.stop_distance_m)}});
    }
    runs.push_back({{"dt_s", r->dt_s}, {"end_reason", to_string(r->end)}, {"t_end_s", r->t_end_s}, {"vehicles", vehicles}});
  }
  j["runs"] = runs;
  const auto changes_json = [&m](const std::vector<StepChange>& changes) {
    Json out = Json::array();
    for (size_t k = 0; k < changes.size(); ++k)
      out.push_back({{"name", m.vehicles[k].name},
                     {"final_position_pct_of_path", 100 * changes[k].position_change},
                     {"stop_distance_pct", optional_json(changes[k].stop_change, 100.0)},
                     {"heading_deg", changes[k].heading_change_rad * kDegPerRad},
                     {"converged", changes[k].converged}});
    return out;
  };
  j["changes"] = changes_json(c.vehicles);
  j["finer_changes"] = c.finest ? changes_json(c.finer_vehicles) : Json(nullptr);
  j["converged"] = c.converged;
  j["verdict"] = to_string(c.verdict);
  return j.dump(2) + "\n";
}

std::string timeseries_file(size_t vehicle) {
  return vehicle == 0 ? "timeseries.csv" : "timeseries_" + std::to_string(vehicle) + ".csv";
}

namespace {

// One vehicle's block of summary.json: its name, timeseries file, totals, wheels, left_road, events, impacts.
Json vehicle_json(const WorldVehicle& w, const VehicleResults& r, size_t index) {
  const Sample& last = r.samples.back();
  const RunTotals& tot = r.totals;
  const std::optional<double> stop = stop_distance_m(tot);
  Json out;
  out["name"] = w.name;
  out["timeseries"] = timeseries_file(index);
  Json veh;
  veh["name"] = w.params().name;
  veh["mass_kg"] = w.params().total_mass_kg();
  veh["initial_speed_kmh"] = tot.initial_speed_mps * kKmhPerMps;
  veh["final"] = {{"x_m", last.x_m}, {"y_m", last.y_m}, {"heading_deg", last.yaw_rad * kDegPerRad},
                  {"speed_kmh", last.speed_mps * kKmhPerMps}};
  veh["brake_on_time_s"] = time_or_null(tot.brake_on_t_s);
  veh["stop_time_s"] = stop ? Json(tot.stop_t_s - tot.brake_on_t_s) : Json(nullptr);
  veh["stop_distance_m"] = stop ? Json(*stop) : Json(nullptr);
  veh["path_length_m"] = tot.path_length_m;
  veh["max_decel_mps2"] = tot.max_decel_mps2;
  out["vehicle"] = veh;
  Json wheels;
  for (int i = 0; i < kWheels; ++i)
    wheels[kWheelNames[i]] = {{"max_pressure_bar", tot.max_pressure_Pa[i] * kBarPerPa},
                              {"locked_time_s", tot.locked_time_s[i]}};
  out["wheels"] = wheels;
  out["left_road"] = r.left_road_at_m ? Json{{"t_s", r.left_road_t_s},
                                            {"x_m", r.left_road_at_m->x()},
                                            {"y_m", r.left_road_at_m->y()}}
                                      : Json(nullptr);
  Json events = Json::array();
  for (const Event& e : r.events)
    events.push_back({{"t_s", e.t_s}, {"kind", event_kind_name(e.kind)}, {"label", event_label(e)}, {"x_m", e.x_m}, {"y_m", e.y_m},
                      {"heading_deg", e.yaw_rad * kDegPerRad}});
  out["events"] = events;
  Json impacts = Json::array();
  for (const Impact& k : r.impacts)
    impacts.push_back({{"t_start_s", k.t_start_s},
                       {"t_end_s", k.t_end_s},
                       {"rail", k.rail},
                       {"speed_kmh", k.speed_mps * kKmhPerMps},
                       {"angle_deg", k.angle_rad * kDegPerRad},
                       {"exit_speed_kmh", k.exit_speed_mps * kKmhPerMps},
                       {"exit_angle_deg", k.exit_angle_rad * kDegPerRad},
                       {"max_force_kN", k.max_force_N / kKN},
                       {"max_penetration_m", k.max_penetration_m},
                       {"asi", k.asi},
                       {"thiv_kmh", k.thiv_mps * kKmhPerMps},
                       {"phd_g", k.phd_mps2 / kGravity},
                       {"severity_class", k.severity_class},
                       {"in_exit_box", k.in_exit_box}});
  out["impacts"] = impacts;
  return out;
}

const char* model_name(CollisionModel m) { return m == CollisionModel::soft ? "soft" : "impulse"; }

const char* zone_name(CrushZoneId z) {
  return z == CrushZoneId::front ? "front" : z == CrushZoneId::side ? "side" : "rear";
}

// One vehicle's crush profile (soft contact): stations across the crushed width, body frame.
Json crush_json(const CrushProfile& p) {
  Json stations = Json::array();
  for (int k = 0; k < kCrushStations; ++k)
    stations.push_back({{"x_m", p.point_body_m[k].x()}, {"y_m", p.point_body_m[k].y()},
                        {"depth_m", p.depth_m[k]}, {"residual_m", p.residual_m[k]}});
  return {{"zone", zone_name(p.zone)}, {"width_m", p.width_m}, {"max_depth_m", p.max_depth_m}, {"stations", stations}};
}

Json collision_json(const Collision& c) {
  const auto pair = [](const std::array<double, 2>& a, double scale) { return Json::array({a[0] * scale, a[1] * scale}); };
  return {{"t_s", c.t_s},
          {"vehicles", {c.vehicles[0], c.vehicles[1]}},
          {"model", model_name(c.model)},
          {"x_m", c.point_m.x()},
          {"y_m", c.point_m.y()},
          {"closing_speed_kmh", c.closing_speed_mps * kKmhPerMps},
          {"delta_v_kmh", pair(c.delta_v_mps, kKmhPerMps)},
          {"pdof_deg", pair(c.pdof_rad, kDegPerRad)},
          {"ees_kmh", pair(c.ees_mps, kKmhPerMps)},
          {"energy_dissipated_kJ", c.energy_dissipated_J * 1e-3},
          {"restitution", c.restitution},
          {"crush", c.model == CollisionModel::soft ? Json::array({crush_json(c.crush[0]), crush_json(c.crush[1])})
                                                    : Json(nullptr)}};
}

}  // namespace

std::string summary_json(const Model& m, const Results& run) {
  Json j;
  provenance(j, "crashsim-summary/2", m);
  j["sim"] = {{"duration_s", run.t_end_s},
              {"steps", run.steps},
              {"dt_s", m.sim.dt_s},
              {"output_hz", m.sim.output_hz},
              {"end_reason", to_string(run.end_reason)},
              {"complete", run.end_reason != EndReason::diverged},
              {"diagnostic", run.diagnostic.empty() ? Json(nullptr) : Json(run.diagnostic)}};
  Json vehicles = Json::array();
  for (size_t k = 0; k < run.vehicles.size(); ++k) vehicles.push_back(vehicle_json(m.vehicles[k], run.vehicles[k], k));
  j["vehicles"] = vehicles;
  Json collisions = Json::array();
  for (const Collision& c : run.collisions) collisions.push_back(collision_json(c));
  j["collisions"] = collisions;
  return j.dump(2) + "\n";
}

std::string timeseries_csv(const VehicleResults& r) {
  const auto& cols = columns();
  std::string out;
  for (size_t c = 0; c < cols.size(); ++c) out += (c ? "," : "") + cols[c].name;
  out += "\n";
  char buf[32];
  for (const Sample& s : r.samples) {
    for (size_t c = 0; c < cols.size(); ++c) {
      double v = cols[c].get(s);
      if (v == 0.0) v = 0.0;  // no "-0" in the file
      std::snprintf(buf, sizeof buf, c ? ",%.9g" : "%.9g", v);
      out += buf;
    }
    out += "\n";
  }
  return out;
}

std::string run_info_json(const RunInfo& info) {
  char host[256] = "unknown";
  ::gethostname(host, sizeof host - 1);
  Json j;
  j["schema"] = "crashsim-run-info/1";
  j["tool_version"] = CRASHSIM_VERSION;
  j["case_sha256"] = info.case_sha256;
  j["case_path"] = info.case_path;
  j["wall_s"] = info.wall_s;
  j["sim_wall_s"] = info.sim_wall_s;
  struct utsname os {};
  const std::string system = ::uname(&os) == 0 ? std::string(os.sysname) + " " + os.release + " " + os.machine : "";
  j["command"] = info.command;
  j["machine"] = {{"host", host}, {"cores", static_cast<int>(::sysconf(_SC_NPROCESSORS_ONLN))}, {"system", system}};
#ifdef NDEBUG
  j["build_type"] = "Release";
#else
  j["build_type"] = "Debug";
#endif
  j["compiler"] = __VERSION__;
  return j.dump(2) + "\n";
}

namespace {

using Plain = nlohmann::json;

// Checked access to summary.json and run-info.json: a wrong type, a missing key or a non-finite number is an
// InputError naming the file and the JSON pointer, never a library exception or a silent 0.
struct Summary {
  const std::string& path;
  Plain j;
  const char* file = "summary.json";  // which of crashsim's files this is meant to be, for the errors

  [[noreturn]] void bad(const std::string& ptr, const std::string& what) const {
    throw InputError(path + ": " + ptr + ": " + what + " (not a " + file + " written by crashsim)");
  }
  const Plain& at(const Plain& obj, const std::string& ptr, const char* key) const {
    if (!obj.is_object()) bad(ptr, "expected an object");
    const auto it = obj.find(key);
    if (it == obj.end()) bad(ptr + "/" + key, "required key is missing");
    return *it;
  }
  double number(const Plain& obj, const std::string& ptr, const char* key) const {
    const Plain& v = at(obj, ptr, key);
    if (!v.is_number() || !std::isfinite(v.get<double>())) bad(ptr + "/" + key, "expected a finite number");
    return v.get<double>();
  }
  long count(const Plain& obj, const std::string& ptr, const char* key) const {
    const double v = number(obj, ptr, key);
    if (!(v >= 0 && v < 9e15) || v != std::floor(v)) bad(ptr + "/" + key, "expected a count");
    return static_cast<long>(v);
  }
  double time_or_never(const Plain& obj, const std::string& ptr, const char* key) const {
    return at(obj, ptr, key).is_null() ? -1.0 : number(obj, ptr, key);
  }
  std::string string(const Plain& obj, const std::string& ptr, const char* key) const {
    const Plain& v = at(obj, ptr, key);
    if (!v.is_string()) bad(ptr + "/" + key, "expected a string");
    return v.get<std::string>();
  }
  std::string string_or_null(const Plain& obj, const std::string& ptr, const char* key) const {
    return at(obj, ptr, key).is_null() ? std::string() : string(obj, ptr, key);
  }
  bool boolean(const Plain& obj, const std::string& ptr, const char* key) const {
    const Plain& v = at(obj, ptr, key);
    if (!v.is_boolean()) bad(ptr + "/" + key, "expected true or false");
    return v.get<bool>();
  }
  const Plain& array(const Plain& obj, const std::string& ptr, const char* key) const {
    const Plain& v = at(obj, ptr, key);
    if (!v.is_array()) bad(ptr + "/" + key, "expected a list");
    return v;
  }
};

Summary parse_checked(const std::string& path, const std::string& text, const char* file, const char* schema) {
  Summary s{path, Plain::parse(text, nullptr, false), file};
  if (s.j.is_discarded() || !s.j.is_object())
    throw InputError(path + ": not a crashsim " + file + " (malformed JSON)");
  if (s.string(s.j, "", "schema") != schema) s.bad("/schema", std::string("expected \"") + schema + "\"");
  return s;
}

Summary parse_summary(const std::string& path, const std::string& text) {
  return parse_checked(path, text, "summary.json", "crashsim-summary/2");
}

// An event's index (wheel or impact) read back is below this.
constexpr int kMaxEventIndex = 10000;

void read_events(const Summary& s, const Plain& v, const std::string& vp, VehicleResults& r) {
  const Plain& events = s.array(v, vp, "events");
  for (size_t i = 0; i < events.size(); ++i) {
    const std::string p = vp + "/events/" + std::to_string(i);
    const Plain& e = events[i];
    const std::optional<EventKind> kind = event_kind_named(s.string(e, p, "kind"));
    if (!kind) s.bad(p + "/kind", "expected an event kind (docs/outputs.md)");
    // The wheel or impact the label names: the label is written from the kind and it (event_text.h).
    const std::string label = s.string(e, p, "label");
    int index = -1;
    while (index < kMaxEventIndex && event_label(*kind, index) != label) ++index;
    if (index == kMaxEventIndex) s.bad(p + "/label", "expected the label crashsim writes for a " + std::string(event_kind_name(*kind)) + " event");
    r.events.push_back({s.number(e, p, "t_s"), *kind, index, s.number(e, p, "x_m"), s.number(e, p, "y_m"),
                        s.number(e, p, "heading_deg") / kDegPerRad});
  }
  const Plain& impacts = s.array(v, vp, "impacts");
  for (size_t i = 0; i < impacts.size(); ++i) {
    const std::string p = vp + "/impacts/" + std::to_string(i);
    const Plain& k = impacts[i];
    Impact m;
    m.t_start_s = s.number(k, p, "t_start_s"), m.t_end_s = s.number(k, p, "t_end_s");
    m.speed_mps = s.number(k, p, "speed_kmh") / kKmhPerMps, m.angle_rad = s.number(k, p, "angle_deg") / kDegPerRad;
    m.exit_speed_mps = s.number(k, p, "exit_speed_kmh") / kKmhPerMps;
    m.exit_angle_rad = s.number(k, p, "exit_angle_deg") / kDegPerRad;
    m.max_force_N = s.number(k, p, "max_force_kN") * kKN, m.asi = s.number(k, p, "asi");
    m.thiv_mps = s.number(k, p, "thiv_kmh") / kKmhPerMps, m.severity_class = s.string(k, p, "severity_class");
    m.max_penetration_m = s.number(k, p, "max_penetration_m"), m.phd_mps2 = s.number(k, p, "phd_g") * kGravity;
    m.in_exit_box = s.boolean(k, p, "in_exit_box");
    const long rail = s.count(k, p, "rail");
    if (rail > 1000000) s.bad(p + "/rail", "expected a guardrail index");
    m.rail = static_cast<int>(rail);
    r.impacts.push_back(m);
  }
}

// The vehicle's totals as summary.json records them. The file keeps the stop's time and distance from brake-on,
// not the two path marks: they are read back as marks from path 0 at brake-on, so stop_distance_m() of the read
// totals is the recorded distance.
void read_totals(const Summary& s, const Plain& block, const std::string& vp, VehicleResults& r) {
  const std::string vptr = vp + "/vehicle";
  const Plain& v = s.at(block, vp, "vehicle");
  RunTotals& t = r.totals;
  t.initial_speed_mps = s.number(v, vptr, "initial_speed_kmh") / kKmhPerMps;
  t.path_length_m = s.number(v, vptr, "path_length_m");
  t.max_decel_mps2 = s.number(v, vptr, "max_decel_mps2");
  t.brake_on_t_s = s.time_or_never(v, vptr, "brake_on_time_s");
  const double stop_time_s = s.time_or_never(v, vptr, "stop_time_s");
  if (t.brake_on_t_s >= 0 && !s.at(v, vptr, "stop_time_s").is_null()) {
    t.stop_t_s = t.brake_on_t_s + stop_time_s;
    t.stop_path_m = s.number(v, vptr, "stop_distance_m");
  }
  const Plain& wheels = s.at(block, vp, "wheels");
  for (int i = 0; i < kWheels; ++i) {
    const Plain& w = s.at(wheels, vp + "/wheels", kWheelNames[i]);
    const std::string p = vp + "/wheels/" + kWheelNames[i];
    t.max_pressure_Pa[i] = s.number(w, p, "max_pressure_bar") / kBarPerPa;
    t.locked_time_s[i] = s.number(w, p, "locked_time_s");
  }
  const Plain& left = s.at(block, vp, "left_road");
  if (!left.is_null()) {
    r.left_road_t_s = s.number(left, vp + "/left_road", "t_s");
    r.left_road_at_m = Vec2(s.number(left, vp + "/left_road", "x_m"), s.number(left, vp + "/left_road", "y_m"));
  }
}

void read_collisions(const Summary& s, Results& r) {
  const Plain& list = s.array(s.j, "", "collisions");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = "/collisions/" + std::to_string(i);
    const Plain& c = list[i];
    const auto pair = [&](const char* key, double scale) {
      const Plain& a = s.array(c, p, key);
      if (a.size() != 2) s.bad(p + "/" + key, "expected a list of two numbers");
      std::array<double, 2> out{};
      for (int k = 0; k < 2; ++k) {
        if (!a[k].is_number() || !std::isfinite(a[k].get<double>())) s.bad(p + "/" + key, "expected finite numbers");
        out[k] = a[k].get<double>() / scale;
      }
      return out;
    };
    Collision x;
    x.t_s = s.number(c, p, "t_s");
    const std::array<double, 2> who = pair("vehicles", 1.0);
    for (int k = 0; k < 2; ++k) {
      if (!(who[k] >= 0 && who[k] < static_cast<double>(r.vehicles.size()) && who[k] == std::floor(who[k])))
        s.bad(p + "/vehicles", "expected indices of vehicles in /vehicles");
      x.vehicles[k] = static_cast<int>(who[k]);
    }
    const std::string model = s.string(c, p, "model");
    if (model != "impulse" && model != "soft") s.bad(p + "/model", "expected impulse or soft");
    x.model = model == "soft" ? CollisionModel::soft : CollisionModel::impulse;
    x.point_m = Vec2(s.number(c, p, "x_m"), s.number(c, p, "y_m"));
    x.closing_speed_mps = s.number(c, p, "closing_speed_kmh") / kKmhPerMps;
    x.delta_v_mps = pair("delta_v_kmh", kKmhPerMps);
    x.pdof_rad = pair("pdof_deg", kDegPerRad);
    x.ees_mps = pair("ees_kmh", kKmhPerMps);
    x.energy_dissipated_J = s.number(c, p, "energy_dissipated_kJ") * 1e3;
    x.restitution = s.number(c, p, "restitution");
    r.collisions.push_back(x);
  }
}

// One timeseries.csv row: exactly one number per header column, each cell a whole finite number.
void read_row(const std::string& path, size_t line_no, const std::string& line, const std::vector<const Column*>& order,
              Sample& out) {
  const auto bad = [&](const std::string& what) {
    throw InputError(path + ": line " + std::to_string(line_no) + ": " + what);
  };
  size_t c = 0, start = 0;
  for (;; ++c) {
    const size_t end = std::min(line.find(',', start), line.size());
    if (c >= order.size()) bad("expected " + std::to_string(order.size()) + " cells (got more)");
    const std::string cell = line.substr(start, end - start);
    char* stop = nullptr;
    const double v = std::strtod(cell.c_str(), &stop);
    if (cell.empty() || stop != cell.c_str() + cell.size() || !std::isfinite(v))
      bad("column " + std::to_string(c + 1) + ": expected a finite number (got \"" + cell.substr(0, 40) + "\")");
    if (order[c] && !order[c]->set(out, v))
      bad("column " + std::to_string(c + 1) + ": expected a whole number of at most 1e6 (got \"" + cell.substr(0, 40) + "\")");
    if (end == line.size()) break;
    start = end + 1;
  }
  if (c + 1 != order.size())
    bad("expected " + std::to_string(order.size()) + " cells (got " + std::to_string(c + 1) + ")");
}

std::vector<Sample> parse_timeseries(const std::string& path, const std::string& text) {
  if (text.empty() || text.back() != '\n') throw InputError(path + ": truncated (the last row has no line end)");
  std::vector<const Column*> order;
  size_t pos = text.find('\n');
  {
    const std::string header = text.substr(0, pos);
    size_t start = 0;
    std::vector<std::string> names;
    for (;;) {
      const size_t end = std::min(header.find(',', start), header.size());
      names.push_back(header.substr(start, end - start));
      if (end == header.size()) break;
      start = end + 1;
    }
    for (const auto& c : columns()) {
      const auto n = std::count(names.begin(), names.end(), c.name);
      if (n != 1)
        throw InputError(path + ": line 1: expected the header row with column \"" + c.name + "\" once (got it " +
                         std::to_string(n) + " times)");
    }
    for (const auto& name : names) {
      const Column* found = nullptr;
      for (const auto& c : columns())
        if (c.name == name) found = &c;
      order.push_back(found);  // unknown columns (from newer versions) are skipped
    }
  }
  std::vector<Sample> samples;
  for (size_t line_no = 2; pos + 1 < text.size(); ++line_no) {
    const size_t end = text.find('\n', pos + 1);
    Sample s;
    read_row(path, line_no, text.substr(pos + 1, end - pos - 1), order, s);
    if (!samples.empty() && !(s.t_s > samples.back().t_s))
      throw InputError(path + ": line " + std::to_string(line_no) + ": expected t_s after the previous row's");
    samples.push_back(s);
    pos = end;
  }
  if (samples.empty()) throw InputError(path + ": no samples");
  return samples;
}

}  // namespace

Results parse_results(const std::string& summary_path, const std::string& summary_text, const std::string& csv_path,
                      const std::string& csv_text, const std::function<std::string(const std::string&)>& read_other) {
  const Summary s = parse_summary(summary_path, summary_text);
  Results r;
  const Plain& vehicles = s.array(s.j, "", "vehicles");
  if (vehicles.empty() || vehicles.size() > static_cast<size_t>(kMaxVehicles))
    s.bad("/vehicles", "expected 1 to " + std::to_string(kMaxVehicles) + " vehicles");
  r.vehicles.resize(vehicles.size());
  for (size_t k = 0; k < vehicles.size(); ++k) {
    const std::string vp = "/vehicles/" + std::to_string(k);
    VehicleResults& v = r.vehicles[k];
    v.name = s.string(vehicles[k], vp, "name");
    const std::string file = s.string(vehicles[k], vp, "timeseries");
    if (file != timeseries_file(k)) s.bad(vp + "/timeseries", "expected \"" + timeseries_file(k) + "\"");
    if (k > 0 && !read_other) s.bad(vp + "/timeseries", "expected one vehicle here (its other timeseries files are not at hand)");
    v.samples = k == 0 ? parse_timeseries(csv_path, csv_text) : parse_timeseries(file, read_other(file));
    read_events(s, vehicles[k], vp, v);
    read_totals(s, vehicles[k], vp, v);
  }
  read_collisions(s, r);
  const Plain& sim = s.at(s.j, "", "sim");
  const std::string reason = s.string(sim, "/sim", "end_reason");
  bool known = false;
  for (EndReason e : {EndReason::rest, EndReason::duration, EndReason::left_road, EndReason::diverged})
    if (reason == to_string(e)) r.end_reason = e, known = true;
  if (!known) s.bad("/sim/end_reason", "expected rest, duration, left_road or diverged");
  r.steps = s.count(sim, "/sim", "steps");
  r.diagnostic = s.string_or_null(sim, "/sim", "diagnostic");
  r.t_end_s = r.vehicles[0].samples.back().t_s;
  return r;
}

RecordedInfo read_run_info(const std::string& path) {
  const Summary s = parse_checked(path, read_file_bytes(path), "run-info.json", "crashsim-run-info/1");
  RecordedInfo info;
  info.case_path = s.string(s.j, "", "case_path");
  info.command = s.string(s.j, "", "command");
  info.wall_s = s.number(s.j, "", "wall_s");
  info.sim_wall_s = s.number(s.j, "", "sim_wall_s");
  info.build_type = s.string(s.j, "", "build_type");
  info.compiler = s.string(s.j, "", "compiler");
  const Plain& m = s.at(s.j, "", "machine");
  info.host = s.string(m, "/machine", "host");
  info.system = s.string(m, "/machine", "system");
  const long cores = s.count(m, "/machine", "cores");
  if (cores > 1000000) s.bad("/machine/cores", "expected a number of cores");
  info.cores = static_cast<int>(cores);
  return info;
}

RecordedRun read_run(const std::string& dir) {
  const std::string summary_path = dir + "/summary.json", csv_path = dir + "/timeseries.csv";
  const std::string summary_text = read_file_bytes(summary_path);
  RecordedRun run;
  run.results = parse_results(summary_path, summary_text, csv_path, read_file_bytes(csv_path, kMaxTimeseriesBytes),
                              [&](const std::string& file) { return read_file_bytes(dir + "/" + file, kMaxTimeseriesBytes); });
  const Summary s = parse_summary(summary_path, summary_text);
  const Plain& c = s.at(s.j, "", "case");
  run.case_name = s.string(c, "/case", "file");
  const std::string sha = s.string(c, "/case", "sha256");
  // The copy of the case beside the results must be the one they came from: another road under this run's
  // tracks would be a wrong picture that looks right.
  const std::string copy = dir + "/case.json";
  const std::string bytes = read_file_bytes(copy);
  if (sha256_hex(bytes) != sha)
    throw InputError(copy + ": its SHA-256 is not the " + summary_path + " /case/sha256 of the case these results came from");
  // Relative paths inside the case (imported scans) resolve from the original file while it is unchanged.
  run.case_path = copy;
  run.tool_version = s.string(s.at(s.j, "", "tool"), "/tool", "version");
  run.info = read_run_info(dir + "/run-info.json");
  const std::string& original = run.info.case_path;
  if (!original.empty() && std::filesystem::is_regular_file(original)) {
    try {
      if (read_file_bytes(original) == bytes) run.case_path = original;
    } catch (const InputError&) {  // unreadable now: the copy serves
    }
  }
  run.case_text = bytes;
  return run;
}

}  // namespace crashsim
