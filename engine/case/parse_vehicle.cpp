// The case's "vehicle" object and the preset files in assets/vehicles/: same keys in both; the preset
// is read first, then every key in the case overrides it. Units are in the key names.
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>

#include "case/reader.h"
#include "crashsim/units.h"
#include "crashsim/geometry.h"

namespace crashsim {

namespace {

// An axle pair: front_KEY into v[0], rear_KEY into v[1].
void read_pair(ObjReader& r, const std::string& key, Range range, std::array<double, 2>& v) {
  v[0] = r.number(("front_" + key).c_str(), range, v[0]);
  v[1] = r.number(("rear_" + key).c_str(), range, v[1]);
}

// Reads every vehicle key present in r over the current values of p. Returns mass_kg if given.
std::optional<double> read_fields(ObjReader& r, VehicleParams& p) {
  r.ignore("description");
  r.ignore("sources");
  r.ignore("comment");
  p.name = r.string("name", p.name);
  std::optional<double> mass;
  const double m = r.number("mass_kg", Range{100, 60000}, -1.0);
  if (m > 0) mass = m;
  p.body_mass_kg = r.number("body_mass_kg", Range{50, 60000}, p.body_mass_kg);
  p.body_inertia_kgm2.x() = r.number("roll_inertia_kgm2", Range{1, 1e6}, p.body_inertia_kgm2.x());
  p.body_inertia_kgm2.y() = r.number("pitch_inertia_kgm2", Range{1, 1e6}, p.body_inertia_kgm2.y());
  p.body_inertia_kgm2.z() = r.number("yaw_inertia_kgm2", Range{1, 1e6}, p.body_inertia_kgm2.z());
  read_pair(r, "axle_mass_kg", Range{1, 5000}, p.axle_mass_kg);
  read_pair(r, "axle_roll_inertia_kgm2", Range{0.1, 5000}, p.axle_roll_inertia_kgm2);
  p.wheel_mass_kg = r.number("wheel_mass_kg", Range{0.5, 500}, p.wheel_mass_kg);
  p.wheel_radius_m = r.number("wheel_radius_m", Range{0.15, 1.0}, p.wheel_radius_m);
  p.wheel_spin_inertia_kgm2 = r.number("wheel_spin_inertia_kgm2", Range{0.05, 100}, p.wheel_spin_inertia_kgm2);
  p.cg_to_front_axle_m = r.number("cg_to_front_axle_m", Range{0.2, 5}, p.cg_to_front_axle_m);
  p.cg_to_rear_axle_m = r.number("cg_to_rear_axle_m", Range{0.2, 5}, p.cg_to_rear_axle_m);
  p.cg_height_m = r.number("cg_height_m", Range{0.2, 2.5}, p.cg_height_m);
  read_pair(r, "track_m", Range{0.8, 3}, p.track_m);
  read_pair(r, "spring_N_per_m", Range{1e3, 1e6}, p.spring_N_per_m);
  read_pair(r, "damper_Ns_per_m", Range{0, 1e5}, p.damper_Ns_per_m);
  read_pair(r, "antiroll_Nm_per_rad", Range{0, 1e6}, p.antiroll_Nm_per_rad);
  read_pair(r, "jounce_travel_m", Range{0.01, 0.5}, p.jounce_travel_m);
  read_pair(r, "rebound_travel_m", Range{0.01, 0.5}, p.rebound_travel_m);
  p.bump_stop_stiffness_N_per_m = r.number("bump_stop_stiffness_N_per_m", Range{1e3, 1e7}, p.bump_stop_stiffness_N_per_m);
  p.rebound_stop_stiffness_N_per_m =
      r.number("rebound_stop_stiffness_N_per_m", Range{1e3, 1e7}, p.rebound_stop_stiffness_N_per_m);
  p.tyre_stiffness_N_per_m = r.number("tyre_stiffness_N_per_m", Range{2e4, 5e6}, p.tyre_stiffness_N_per_m);
  p.tyre_damping_Ns_per_m = r.number("tyre_damping_Ns_per_m", Range{0, 1e4}, p.tyre_damping_Ns_per_m);
  p.rim_contact_deflection_m = r.number("rim_contact_deflection_m", Range{0.005, 0.3}, p.rim_contact_deflection_m);
  p.rim_stiffness_N_per_m = r.number("rim_stiffness_N_per_m", Range{1e5, 1e8}, p.rim_stiffness_N_per_m);
  p.cornering_stiffness_per_load =
      r.number("cornering_stiffness_per_load_per_rad", Range{1, 40}, p.cornering_stiffness_per_load);
  p.load_sensitivity = r.number("load_sensitivity", Range{0, 0.8}, p.load_sensitivity);
  p.relaxation_length_m = r.number("relaxation_length_m", Range{0.05, 2}, p.relaxation_length_m);
  p.relaxation_length_long_m =
      r.number("longitudinal_relaxation_length_m", Range{0.01, 2}, p.relaxation_length_long_m);
  p.drag_area_m2 = r.number("drag_area_m2", Range{0, 20}, p.drag_area_m2);
  p.rolling_resistance = r.number("rolling_resistance", Range{0, 0.1}, p.rolling_resistance);
  p.steering_ratio = r.number("steering_ratio", Range{1, 60}, p.steering_ratio);
  p.max_road_wheel_angle_rad =
      r.number("max_road_wheel_angle_deg", Range{1, 60}, p.max_road_wheel_angle_rad / kDeg) * kDeg;
  p.bumper_height_m = r.number("bumper_height_m", Range{0.1, 2}, p.bumper_height_m);
  if (auto pt = r.optional_object("powertrain")) parse_powertrain(*pt, p.powertrain);
  if (r.has("contour_m"))
    p.contour_m = r.points2("contour_m", 3, 32, Range{-20, 20});  // the guardrail contact takes up to 32 corners
  else
    r.ignore("contour_m");  // still a known name for did-you-mean
  r.finish();
  return mass;
}

// mass_kg is the total: the body (sprung) mass takes up the difference, inertias scale with it.
void apply_total_mass(const ObjReader& r, double mass, VehicleParams& p) {
  const double unsprung = p.total_mass_kg() - p.body_mass_kg, body = mass - unsprung;
  if (body < 50.0)
    fail(r.file(), r.pointer("mass_kg"),
         "expected a number in [" + std::to_string(unsprung + 50.0) + ", 60000] (more than the unsprung mass) (got " +
             std::to_string(mass) + ")");
  p.body_inertia_kgm2 *= body / p.body_mass_kg;
  p.body_mass_kg = body;
}

// The contour is what guardrails strike: a simple polygon around the CG, stored counter-clockwise
// (the contact normals point out of it); a clockwise one is reversed.
void check_geometry(const ObjReader& r, VehicleParams& p) {
  if (p.cg_height_m <= p.wheel_radius_m)
    fail(r.file(), r.pointer("cg_height_m"), "expected a CG height above the wheel radius (got " +
                                                 std::to_string(p.cg_height_m) + " m)");
  std::vector<Vec2>& c = p.contour_m;
  const std::string where = r.pointer("contour_m");
  if (c.size() < 3) fail(r.file(), where, "expected a body contour of at least 3 points");
  const size_t n = c.size();
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 2; j < n; ++j)
      if ((j + 1) % n != i && segments_cross(c[i], c[(i + 1) % n], c[j], c[(j + 1) % n]))
        fail(r.file(), where, "expected a simple polygon (got edges " + std::to_string(i) + " and " +
                                  std::to_string(j) + " crossing)");
  double area2 = 0;
  for (size_t i = 0; i < n; ++i) area2 += c[i].x() * c[(i + 1) % n].y() - c[(i + 1) % n].x() * c[i].y();
  if (std::abs(area2) < 2 * 0.5)
    fail(r.file(), where, "expected a body outline of at least 0.5 m^2 (got " + std::to_string(std::abs(area2) / 2) +
                              " m^2)");
  if (area2 < 0) std::reverse(c.begin(), c.end());
  if (!inside_polygon(c, 0.0, 0.0)) fail(r.file(), where, "expected the CG (0, 0) inside the body outline");
}

}  // namespace

void parse_vehicle(ObjReader& r, const CaseContext& ctx, VehicleParams& out) {
  if (r.has("preset")) {
    const std::string name = r.string("preset");
    const std::string path = preset_path(ctx, "vehicles", name, r.file(), r.pointer("preset"));
    const auto preset = ctx.asset_json(path);
    ObjReader pr(*preset, path, "");
    pr.ignore("schema");
    out.name = name;
    const auto preset_mass = read_fields(pr, out);
    if (preset_mass) apply_total_mass(pr, *preset_mass, out);
  }
  const auto mass = read_fields(r, out);
  if (mass) apply_total_mass(r, *mass, out);
  check_geometry(r, out);
}

}  // namespace crashsim
