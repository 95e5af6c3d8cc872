// The case's "driver" object: open-loop brake, steering and throttle schedules, speed holding, path following and
// an emergency reaction. Units are in the key names.
#include <cmath>

#include "case/reader.h"
#include "crashsim/units.h"
#include "crashsim/road.h"

namespace crashsim {
namespace {

constexpr double kPathSpacing_m = 1.0;  // lanes of generated roads are sampled this finely

Schedule read_schedule(ObjReader& r, const char* key, const char* value_key, Range range, double scale) {
  Schedule s;
  const Json* list = r.array(key, 1, 10000);
  if (!list) return s;
  const std::string ptr = r.pointer(key);
  for (size_t i = 0; i < list->size(); ++i) {
    ObjReader p((*list)[i], r.file(), ptr + "/" + std::to_string(i));
    const double t = p.number("t_s", Range{0.0, 3600.0});
    const double v = p.number(value_key, range);
    p.finish();
    if (!s.points.empty() && t <= s.points.back().first)
      fail(r.file(), ptr + "/" + std::to_string(i) + "/t_s", "expected times strictly increasing (got " +
                                                                 describe(Json(t)) + " after " +
                                                                 describe(Json(s.points.back().first)) + ")");
    s.points.emplace_back(t, v * scale);
  }
  return s;
}

Schedule read_brake(ObjReader& r) { return read_schedule(r, "brake", "pedal_force_N", Range{0.0, 2000.0}, 1.0); }
Schedule read_steer(ObjReader& r) {
  return read_schedule(r, "steer", "steering_wheel_deg", Range{-1080.0, 1080.0}, kDeg);
}

// A line at lateral offset t from a generated road's reference line, sampled along its whole length.
std::vector<Vec2> road_line(const RoadSpec& road, double t) {
  const double length = road_length(road.sections) + kLeadIn_m;
  const int n = static_cast<int>(std::ceil(length / kPathSpacing_m));
  std::vector<Vec2> pts;
  for (int i = 0; i <= n; ++i) pts.push_back(road_to_plan(road.sections, -kLeadIn_m + length * i / n, t));
  return pts;
}

std::vector<Vec2> path_points(ObjReader& r, const Model& m) {
  const int given = int(r.has("lane")) + int(r.has("offset_m")) + int(r.has("points_m"));
  if (given != 1) fail(r.file(), r.pointer("lane"), "expected exactly one of lane, offset_m, points_m");
  if (r.has("points_m")) return r.points2("points_m", 2, 10000, Range{-1e5, 1e5});
  r.ignore("points_m");
  if (m.road_spec.imported || m.road_spec.sections.empty())
    fail(r.file(), r.pointer(r.has("lane") ? "lane" : "offset_m"),
         "expected points_m on an imported road (lane and offset_m need a generated one)");
  const double hw = 0.5 * m.road_spec.width_m, half_lane = hw / m.road_spec.lanes;
  const bool by_lane = r.has("lane");
  const bool right = r.choice("lane", {"right", "left"}, "right") == "right";
  const double offset = r.number("offset_m", Range{-hw, hw}, 0.0);
  const double t = !by_lane ? offset : right ? -hw + half_lane : hw - half_lane;
  return road_line(m.road_spec, t);
}

PathFollowing read_path(ObjReader& r, const Model& m) {
  PathFollowing f;
  f.path = make_path(path_points(r, m));
  if (f.path.points_m.size() < 2) fail(r.file(), r.pointer("points_m"), "expected at least 2 distinct points");
  f.preview_time_s = r.number("preview_time_s", Range{0.1, 5.0}, f.preview_time_s);
  f.max_steering_rate_radps =
      r.number("max_steering_rate_degps", Range{10, 3000}, f.max_steering_rate_radps / kDeg) * kDeg;
  f.integral_time_s = r.number("integral_time_s", Range{0.1, 1000}, f.integral_time_s);
  r.finish();
  return f;
}

ReactionTrigger read_trigger(ObjReader& r) {
  ObjReader t = r.object("trigger");
  ReactionTrigger tr;
  if (int(t.has("t_s")) + int(t.has("x_m")) + int(t.has("vehicle")) != 1)
    fail(r.file(), r.pointer("trigger"), "expected exactly one of t_s, x_m, vehicle");
  tr.kind = t.has("t_s") ? ReactionTrigger::Kind::time
            : t.has("x_m") ? ReactionTrigger::Kind::position
                           : ReactionTrigger::Kind::proximity;
  tr.t_s = t.number("t_s", Range{0, 3600}, 0.0);
  tr.x_m = t.number("x_m", Range{-1e5, 1e5}, 0.0);
  if (tr.kind == ReactionTrigger::Kind::proximity) {
    tr.vehicle_name = t.string("vehicle");
    tr.within_m = t.number("within_m", Range{0.1, 1e4});
  } else if (t.has("within_m")) {
    fail(t.file(), t.pointer("within_m"), "expected within_m only with vehicle");
  }
  t.finish();
  return tr;
}

Reaction read_reaction(ObjReader& r) {
  Reaction re;
  re.trigger = read_trigger(r);
  re.reaction_time_s = r.number("reaction_time_s", Range{0, 5}, re.reaction_time_s);
  re.pedal_force_N = read_brake(r);
  re.steering_wheel_rad = read_steer(r);
  r.finish();
  if (re.pedal_force_N.points.empty() && re.steering_wheel_rad.points.empty())
    fail(r.file(), r.pointer("brake"), "expected a brake or steer schedule for the action");
  return re;
}

// Two ways of commanding the same control are refused rather than silently ranked.
void refuse_both(const ObjReader& r, const char* a, const char* b) {
  if (r.has(a) && r.has(b)) fail(r.file(), r.pointer(b), std::string("expected either ") + a + " or " + b + ", not both");
}

}  // namespace

void parse_driver(ObjReader& r, const Model& m, const VehicleParams& vehicle, Driver& d) {
  refuse_both(r, "throttle", "speed_kmh");
  refuse_both(r, "brake", "speed_kmh");
  refuse_both(r, "steer", "path");
  d.pedal_force_N = read_brake(r);
  d.steering_wheel_rad = read_steer(r);
  d.throttle = read_schedule(r, "throttle", "throttle", Range{0.0, 1.0}, 1.0);
  const Schedule speed = read_schedule(r, "speed_kmh", "speed_kmh", Range{0.0, 300.0}, kKmh);
  if (!speed.points.empty()) d.speed = SpeedHolding{speed};
  if (auto p = r.optional_object("path")) d.path = read_path(*p, m);
  if (auto re = r.optional_object("reaction")) d.reaction = read_reaction(*re);
  r.finish();
  if (d.drives() && !vehicle.powertrain.present())
    fail(r.file(), r.pointer(r.has("throttle") ? "throttle" : "speed_kmh"),
         "expected a vehicle with a powertrain (vehicle/powertrain) to drive");
}

void resolve_driver_triggers(Model& m, bool list_form) {
  for (size_t k = 0; k < m.vehicles.size(); ++k) {
    Driver& d = m.vehicles[k].driver;
    if (!d.reaction || d.reaction->trigger.kind != ReactionTrigger::Kind::proximity) continue;
    ReactionTrigger& tr = d.reaction->trigger;
    const std::string ptr = (list_form ? "/vehicles/" + std::to_string(k) : std::string()) + "/driver/reaction/trigger/vehicle";
    for (size_t o = 0; o < m.vehicles.size(); ++o)
      if (o != k && m.vehicles[o].name == tr.vehicle_name) tr.vehicle = static_cast<int>(o);
    if (tr.vehicle < 0)
      fail(m.case_path, ptr, "expected the name of another vehicle of the case (got " + crashsim::quoted(tr.vehicle_name) + ")");
  }
}

}  // namespace crashsim
