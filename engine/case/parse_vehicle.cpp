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

// The vehicle's keys after the masses and body inertias, each in its unit; pairs are front_NAME and rear_NAME.
const Key<VehicleParams> kVehicleKeys[] = {
    {"axle_mass_kg", {1, 5000}, 1.0, &VehicleParams::axle_mass_kg},
    {"axle_roll_inertia_kgm2", {0.1, 5000}, 1.0, &VehicleParams::axle_roll_inertia_kgm2},
    {"wheel_mass_kg", {0.5, 500}, 1.0, &VehicleParams::wheel_mass_kg},
    {"wheel_radius_m", {0.15, 1.0}, 1.0, &VehicleParams::wheel_radius_m},
    {"wheel_spin_inertia_kgm2", {0.05, 100}, 1.0, &VehicleParams::wheel_spin_inertia_kgm2},
    {"cg_to_front_axle_m", {0.2, 5}, 1.0, &VehicleParams::cg_to_front_axle_m},
    {"cg_to_rear_axle_m", {0.2, 5}, 1.0, &VehicleParams::cg_to_rear_axle_m},
    {"cg_height_m", {0.2, 2.5}, 1.0, &VehicleParams::cg_height_m},
    {"track_m", {0.8, 3}, 1.0, &VehicleParams::track_m},
    {"spring_N_per_m", {1e3, 1e6}, 1.0, &VehicleParams::spring_N_per_m},
    {"damper_Ns_per_m", {0, 1e5}, 1.0, &VehicleParams::damper_Ns_per_m},
    {"antiroll_Nm_per_rad", {0, 1e6}, 1.0, &VehicleParams::antiroll_Nm_per_rad},
    {"brake_support_angle_deg", {0, 30}, kDeg, &VehicleParams::brake_support_angle_rad},
    {"jounce_travel_m", {0.01, 0.5}, 1.0, &VehicleParams::jounce_travel_m},
    {"rebound_travel_m", {0.01, 0.5}, 1.0, &VehicleParams::rebound_travel_m},
    {"bump_stop_stiffness_N_per_m", {1e3, 1e7}, 1.0, &VehicleParams::bump_stop_stiffness_N_per_m},
    {"rebound_stop_stiffness_N_per_m", {1e3, 1e7}, 1.0, &VehicleParams::rebound_stop_stiffness_N_per_m},
    {"tyre_stiffness_N_per_m", {2e4, 5e6}, 1.0, &VehicleParams::tyre_stiffness_N_per_m},
    {"tyre_damping_Ns_per_m", {0, 1e4}, 1.0, &VehicleParams::tyre_damping_Ns_per_m},
    {"rim_contact_deflection_m", {0.005, 0.3}, 1.0, &VehicleParams::rim_contact_deflection_m},
    {"rim_stiffness_N_per_m", {1e5, 1e8}, 1.0, &VehicleParams::rim_stiffness_N_per_m},
    {"cornering_stiffness_per_load_per_rad", {1, 40}, 1.0, &VehicleParams::cornering_stiffness_per_load},
    {"load_sensitivity", {0, 0.8}, 1.0, &VehicleParams::load_sensitivity},
    {"relaxation_length_m", {0.05, 2}, 1.0, &VehicleParams::relaxation_length_m},
    {"longitudinal_relaxation_length_m", {0.01, 2}, 1.0, &VehicleParams::relaxation_length_long_m},
    {"drag_area_m2", {0, 20}, 1.0, &VehicleParams::drag_area_m2},
    {"rolling_resistance", {0, 0.1}, 1.0, &VehicleParams::rolling_resistance},
    {"steering_ratio", {1, 60}, 1.0, &VehicleParams::steering_ratio},
    {"max_road_wheel_angle_deg", {1, 60}, kDeg, &VehicleParams::max_road_wheel_angle_rad},
    {"bumper_height_m", {0.1, 2}, 1.0, &VehicleParams::bumper_height_m},
};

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
  const char* const inertia_keys[] = {"roll_inertia_kgm2", "pitch_inertia_kgm2", "yaw_inertia_kgm2"};
  for (int i = 0; i < 3; ++i) p.body_inertia_kgm2[i] = r.number(inertia_keys[i], Range{1, 1e6}, p.body_inertia_kgm2[i]);
  read_keys(r, kVehicleKeys, p);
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
    const auto preset = ctx.assets->json(path);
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
