// The "brakes" section and the brake presets (assets/brakes/<name>.json): same keys, units in the keys,
// the preset first, then the case on top. Keys and units: docs/brakes.md, section 6.
#include <cmath>
#include <fstream>

#include "case/reader.h"
#include "crashsim/units.h"
#include "crashsim/brakes.h"

namespace crashsim {

namespace {

int wheel_index(ObjReader& r, const char* key, const char* fallback) {
  const std::string w = r.choice(key, {"fl", "fr", "rl", "rr"}, fallback);
  for (int i = 0; i < kWheels; ++i)
    if (w == kWheelNames[i]) return i;
  return kFL;
}

// One axle's line and caliper ("front" / "rear"); applies to both wheels of the axle.
void read_axle(ObjReader& r, BrakeParams& bp, int left, int right) {
  BrakeLine l = bp.lines[left];
  Caliper c = bp.calipers[left];
  l.tube_length_m = r.number("line_length_m", {0.05, 20.0}, l.tube_length_m);
  l.tube_bore_m = kMm * r.number("line_bore_mm", {1.0, 10.0}, l.tube_bore_m / kMm);
  l.tube_wall_m = kMm * r.number("line_wall_mm", {0.2, 3.0}, l.tube_wall_m / kMm);
  l.tube_modulus_Pa = 1e9 * r.number("line_modulus_GPa", {1.0, 400.0}, l.tube_modulus_Pa / 1e9);
  l.hose_length_m = r.number("hose_length_m", {0.0, 2.0}, l.hose_length_m);
  // mm^3 of expansion per MPa per metre of hose
  l.hose_compliance_m3_per_Pa_m =
      1e-15 * r.number("hose_compliance_mm3_per_MPa_m", {1.0, 1e5}, l.hose_compliance_m3_per_Pa_m / 1e-15);
  if (r.has("piston_diameter_mm")) {
    const double d = kMm * r.number("piston_diameter_mm", {10.0, 120.0});
    const int count = r.integer("pistons_per_side", 1, 4, 1);
    c.piston_area_m2 = count * kPi * d * d / 4.0;
  } else {
    c.piston_area_m2 = 1e-6 * r.number("piston_area_mm2", {50.0, 2e4}, c.piston_area_m2 / 1e-6);
    r.ignore("pistons_per_side");
  }
  c.pad_mu = r.number("pad_mu", {0.05, 1.0}, c.pad_mu);
  c.effective_radius_m = kMm * r.number("effective_radius_mm", {30.0, 300.0}, c.effective_radius_m / kMm);
  c.pad_clearance_m = kMm * r.number("pad_clearance_mm", {0.0, 2.0}, c.pad_clearance_m / kMm);
  c.seal_pressure_Pa = kBar * r.number("seal_pressure_bar", {0.01, 5.0}, c.seal_pressure_Pa / kBar);
  c.compliance_m3_per_Pa =
      1e-15 * r.number("caliper_compliance_mm3_per_MPa", {1.0, 1e5}, c.compliance_m3_per_Pa / 1e-15);
  c.fluid_volume_m3 = 1e-6 * r.number("caliper_fluid_volume_cm3", {0.5, 200.0}, c.fluid_volume_m3 / 1e-6);
  r.finish();
  bp.lines[left] = bp.lines[right] = l;
  bp.calipers[left] = bp.calipers[right] = c;
}

void read_abs_control(ObjReader& r, AbsParams& a) {
  a.control_period_s = r.number("control_period_s", {1e-4, 0.02}, a.control_period_s);
  a.slip_release = r.number("slip_release", {0.02, 0.6}, a.slip_release);
  a.slip_reapply = r.number("slip_reapply", {0.0, 0.5}, a.slip_reapply);
  a.decel_threshold_mps2 = r.number("decel_threshold_mps2", {1.0, 200.0}, a.decel_threshold_mps2);
  a.release_min_dv_mps = r.number("release_min_dv_mps", {0.0, 5.0}, a.release_min_dv_mps);
  a.accel_threshold_mps2 = r.number("accel_threshold_mps2", {0.5, 200.0}, a.accel_threshold_mps2);
  a.ref_decel_max_mps2 = r.number("reference_decel_max_mps2", {1.0, 30.0}, a.ref_decel_max_mps2);
  a.ref_accel_max_mps2 = r.number("reference_accel_max_mps2", {0.1, 30.0}, a.ref_accel_max_mps2);
  a.min_speed_mps = r.number("min_speed_kmh", {0.0, 30.0}, a.min_speed_mps * 3.6) / 3.6;
  a.pulse_apply_s = r.number("pulse_apply_s", {1e-4, 0.1}, a.pulse_apply_s);
  a.pulse_hold_s = r.number("pulse_hold_s", {0.0, 0.2}, a.pulse_hold_s);
  a.inlet_area_m2 = 1e-6 * r.number("inlet_area_mm2", {0.01, 10.0}, a.inlet_area_m2 / 1e-6);
  a.outlet_area_m2 = 1e-6 * r.number("outlet_area_mm2", {0.01, 10.0}, a.outlet_area_m2 / 1e-6);
  a.discharge_coeff = r.number("discharge_coeff", {0.3, 1.0}, a.discharge_coeff);
  a.accumulator_preload_Pa = kBar * r.number("accumulator_preload_bar", {0.0, 20.0}, a.accumulator_preload_Pa / kBar);
  a.accumulator_stiffness_Pa_per_m3 =
      kBar * 1e6 * r.number("accumulator_stiffness_bar_per_cm3", {0.01, 1e4}, a.accumulator_stiffness_Pa_per_m3 / (kBar * 1e6));
  a.accumulator_capacity_m3 = 1e-6 * r.number("accumulator_capacity_cm3", {0.1, 50.0}, a.accumulator_capacity_m3 / 1e-6);
  a.pump_flow_m3_s = 1e-6 * r.number("pump_flow_cm3_s", {0.0, 50.0}, a.pump_flow_m3_s / 1e-6);
  a.rear_select_low = r.boolean("rear_select_low", a.rear_select_low);
  a.yaw_moment_delay = r.boolean("yaw_moment_delay", a.yaw_moment_delay);
  a.yaw_moment_rate_Pa_per_s =
      kBar * r.number("yaw_moment_rate_bar_per_s", {1.0, 1e4}, a.yaw_moment_rate_Pa_per_s / kBar);
  r.finish();
  if (a.slip_reapply >= a.slip_release)
    fail(r.file(), r.pointer("slip_reapply"), "expected slip_reapply below slip_release (got " +
                                                  std::to_string(a.slip_reapply) + ")");
}

// Keys common to a preset file and the case section.
void read_section(ObjReader& r, BrakeParams& bp) {
  bp.pedal_ratio = r.number("pedal_ratio", {1.0, 10.0}, bp.pedal_ratio);
  bp.booster_gain = r.number("booster_gain", {1.0, 20.0}, bp.booster_gain);
  bp.booster_saturation_N = r.number("booster_saturation_N", {100.0, 5e4}, bp.booster_saturation_N);
  bp.booster_failed = r.boolean("booster_failed", bp.booster_failed);
  bp.master_bore_m = kMm * r.number("master_bore_mm", {10.0, 50.0}, bp.master_bore_m / kMm);
  bp.piston_mass_kg = r.number("master_piston_mass_kg", {0.01, 2.0}, bp.piston_mass_kg);
  bp.primary_spring_N_per_m = r.number("primary_spring_N_per_m", {0.0, 1e5}, bp.primary_spring_N_per_m);
  bp.primary_preload_N = r.number("primary_preload_N", {0.0, 500.0}, bp.primary_preload_N);
  bp.secondary_spring_N_per_m = r.number("secondary_spring_N_per_m", {0.0, 1e5}, bp.secondary_spring_N_per_m);
  bp.secondary_preload_N = r.number("secondary_preload_N", {0.0, 500.0}, bp.secondary_preload_N);
  bp.friction_N = r.number("master_friction_N", {0.0, 500.0}, bp.friction_N);
  bp.static_friction_N = r.number("master_static_friction_N", {0.0, 500.0}, bp.static_friction_N);
  bp.primary_stroke_m = kMm * r.number("primary_stroke_mm", {2.0, 60.0}, bp.primary_stroke_m / kMm);
  bp.secondary_stroke_m = kMm * r.number("secondary_stroke_mm", {2.0, 60.0}, bp.secondary_stroke_m / kMm);
  bp.primary_dead_volume_m3 = 1e-6 * r.number("primary_dead_volume_cm3", {0.1, 100.0}, bp.primary_dead_volume_m3 / 1e-6);
  bp.secondary_dead_volume_m3 =
      1e-6 * r.number("secondary_dead_volume_cm3", {0.1, 100.0}, bp.secondary_dead_volume_m3 / 1e-6);
  if (auto f = r.optional_object("fluid")) {
    bp.fluid.density_kg_m3 = f->number("density_kg_m3", {500.0, 2000.0}, bp.fluid.density_kg_m3);
    bp.fluid.bulk_modulus_Pa = kMPa * f->number("bulk_modulus_MPa", {100.0, 5000.0}, bp.fluid.bulk_modulus_Pa / kMPa);
    bp.fluid.viscosity_m2_s = 1e-6 * f->number("viscosity_mm2_s", {0.5, 5000.0}, bp.fluid.viscosity_m2_s / 1e-6);
    f->finish();
  }
  if (auto a = r.optional_object("front")) read_axle(*a, bp, kFL, kFR);
  if (auto a = r.optional_object("rear")) read_axle(*a, bp, kRL, kRR);
  if (auto a = r.optional_object("abs_control")) read_abs_control(*a, bp.abs);
  bp.cell_length_m = r.number("cell_length_m", {0.02, 2.0}, bp.cell_length_m);
}

}  // namespace

std::shared_ptr<const BrakeParams> parse_brakes(ObjReader* r, const CaseContext& ctx, const VehicleParams& vehicle) {
  auto bp = std::make_shared<BrakeParams>();
  const bool named = r && r->has("preset");
  const std::string preset = named ? r->string("preset") : vehicle.name;
  // A vehicle without a brake preset of its own name gets the built-in defaults; a named preset must exist.
  const bool exists = named || preset_exists(ctx, "brakes", preset);
  if (exists) {
    const std::string path = named ? preset_path(ctx, "brakes", preset, r->file(), r->pointer("preset"))
                                   : ctx.assets_dir + "/brakes/" + preset + ".json";
    const auto pj = ctx.asset_json(path);
    ObjReader pr(*pj, path, "");
    pr.ignore("schema");
    pr.ignore("description");
    pr.ignore("sources");
    read_section(pr, *bp);
    pr.finish();
  }
  if (!r) return bp;
  r->ignore("preset");
  read_section(*r, *bp);
  r->ignore("description");
  bp->abs.enabled = r->boolean("abs", true);
  bp->abs.true_reference = r->choice("reference", {"estimated", "true"}, "estimated") == "true";
  bp->diagonal_split = r->choice("split", {"front_rear", "diagonal"}, "front_rear") == "diagonal";
  bp->distributed_lines = r->choice("lines", {"distributed", "lumped"}, "distributed") == "distributed";
  const std::string braked = r->choice("braked_wheels", {"all", "front", "rear"}, "all");
  bp->isolated = {braked == "rear", braked == "rear", braked == "front", braked == "front"};
  bp->fluid.air_fraction = r->number("air_fraction", {0.0, 0.2}, 0.0);
  if (const auto fc = r->nullable_string("failed_circuit")) {
    const std::string ptr = r->pointer("failed_circuit");
    if (*fc == "primary") bp->failed_circuit = 0;
    else if (*fc == "secondary") bp->failed_circuit = 1;
    else if ((*fc == "front" || *fc == "rear") && !bp->diagonal_split) bp->failed_circuit = *fc == "front" ? 0 : 1;
    else if (*fc == "front" || *fc == "rear")
      fail(r->file(), ptr, "expected \"primary\" or \"secondary\" with a diagonal split (got " + quoted(*fc) + ")");
    else
      fail(r->file(), ptr, "expected null, \"primary\", \"secondary\", \"front\" or \"rear\" (got " + quoted(*fc) + ")");
  }
  bp->failure_time_s = r->number("failure_time_s", {0.0, 3600.0}, 0.0);
  bp->leak_area_m2 = 1e-6 * r->number("leak_area_mm2", {0.01, 50.0}, bp->leak_area_m2 / 1e-6);
  if (auto p = r->optional_object("pinched_line")) {
    bp->pinched_wheel = wheel_index(*p, "wheel", nullptr);
    bp->pinch_area_factor = p->number("area_factor", {0.0, 1.0});
    p->finish();
  }
  if (auto p = r->optional_object("stuck_valve")) {
    const int w = wheel_index(*p, "wheel", nullptr);
    const std::string m = p->choice("mode", {"apply", "hold", "release"}, nullptr);
    bp->abs.stuck_valve[w] = m == "apply" ? kAbsApply : m == "hold" ? kAbsHold : kAbsRelease;
    p->finish();
  }
  if (auto p = r->optional_object("prescribed_pressure")) {
    if (!bp->distributed_lines)
      fail(r->file(), r->pointer("prescribed_pressure"), "expected \"lines\": \"distributed\" for a prescribed pressure point");
    bp->prescribed_wheel = wheel_index(*p, "wheel", nullptr);
    bp->prescribed_position = p->number("position", {0.0, 1.0}, 0.5);
    bp->prescribed_pressure_Pa = kBar * p->number("pressure_bar", {-1.0, 400.0});
    bp->prescribed_from_s = p->number("from_s", {0.0, 3600.0}, 0.0);
    p->finish();
  }
  if (auto p = r->optional_object("probe")) {
    bp->probe_wheel = wheel_index(*p, "wheel", "fl");
    bp->probe_position = p->number("position", {0.0, 1.0}, 0.0);
    p->finish();
  }
  r->finish();
  return bp;
}

}  // namespace crashsim
