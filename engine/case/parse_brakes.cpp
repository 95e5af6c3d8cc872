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

// The keys of a preset file and of the case section, each in its unit (docs/brakes.md, section 6).
const Key<BrakeLine> kLineKeys[] = {
    {"line_length_m", {0.05, 20.0}, 1.0, &BrakeLine::tube_length_m},
    {"line_bore_mm", {1.0, 10.0}, kMm, &BrakeLine::tube_bore_m},
    {"line_wall_mm", {0.2, 3.0}, kMm, &BrakeLine::tube_wall_m},
    {"line_modulus_GPa", {1.0, 400.0}, kGPa, &BrakeLine::tube_modulus_Pa},
    {"hose_length_m", {0.0, 2.0}, 1.0, &BrakeLine::hose_length_m},
    // mm^3 of expansion per MPa per metre of hose
    {"hose_compliance_mm3_per_MPa_m", {1.0, 1e5}, kMm3PerMPa, &BrakeLine::hose_compliance_m3_per_Pa_m},
};
const Key<Caliper> kCaliperKeys[] = {
    {"pad_mu", {0.05, 1.0}, 1.0, &Caliper::pad_mu},
    {"effective_radius_mm", {30.0, 300.0}, kMm, &Caliper::effective_radius_m},
    {"pad_clearance_mm", {0.0, 2.0}, kMm, &Caliper::pad_clearance_m},
    {"seal_pressure_bar", {0.01, 5.0}, kBar, &Caliper::seal_pressure_Pa},
    {"caliper_compliance_mm3_per_MPa", {1.0, 1e5}, kMm3PerMPa, &Caliper::compliance_m3_per_Pa},
    {"caliper_fluid_volume_cm3", {0.5, 200.0}, kCm3, &Caliper::fluid_volume_m3},
};
// The ABS keys before and after min_speed_kmh (read between them: divided by 3.6, the bits it has always had).
const Key<AbsParams> kAbsDetectionKeys[] = {
    {"control_period_s", {1e-4, 0.02}, 1.0, &AbsParams::control_period_s},
    {"slip_release", {0.02, 0.6}, 1.0, &AbsParams::slip_release},
    {"slip_reapply", {0.0, 0.5}, 1.0, &AbsParams::slip_reapply},
    {"decel_threshold_mps2", {1.0, 200.0}, 1.0, &AbsParams::decel_threshold_mps2},
    {"release_min_dv_mps", {0.0, 5.0}, 1.0, &AbsParams::release_min_dv_mps},
    {"accel_threshold_mps2", {0.5, 200.0}, 1.0, &AbsParams::accel_threshold_mps2},
    {"release_end_accel_mps2", {-200.0, 200.0}, 1.0, &AbsParams::release_end_accel_mps2},
    {"accel_high_threshold_mps2", {0.0, 500.0}, 1.0, &AbsParams::accel_high_threshold_mps2},
    {"accel_high_slip_max", {0.0, 0.5}, 1.0, &AbsParams::accel_high_slip_max},
    {"reference_decel_max_mps2", {1.0, 30.0}, 1.0, &AbsParams::ref_decel_max_mps2},
    {"reference_decel_factor", {1.0, 10.0}, 1.0, &AbsParams::ref_decel_factor},
    {"reference_decel_memory_s", {0.01, 5.0}, 1.0, &AbsParams::ref_decel_memory_s},
    {"reference_accel_max_mps2", {0.1, 30.0}, 1.0, &AbsParams::ref_accel_max_mps2},
};
const Key<AbsParams> kAbsModulatorKeys[] = {
    {"pulse_apply_s", {1e-4, 0.1}, 1.0, &AbsParams::pulse_apply_s},
    {"pulse_hold_s", {0.0, 0.2}, 1.0, &AbsParams::pulse_hold_s},
    {"inlet_area_mm2", {0.01, 10.0}, kMm2, &AbsParams::inlet_area_m2},
    {"outlet_area_mm2", {0.01, 10.0}, kMm2, &AbsParams::outlet_area_m2},
    {"discharge_coeff", {0.3, 1.0}, 1.0, &AbsParams::discharge_coeff},
    {"accumulator_preload_bar", {0.0, 20.0}, kBar, &AbsParams::accumulator_preload_Pa},
    {"accumulator_stiffness_bar_per_cm3", {0.01, 1e4}, kBarPerCm3, &AbsParams::accumulator_stiffness_Pa_per_m3},
    {"accumulator_capacity_cm3", {0.1, 50.0}, kCm3, &AbsParams::accumulator_capacity_m3},
    {"pump_flow_cm3_s", {0.0, 50.0}, kCm3, &AbsParams::pump_flow_m3_s},
    {"rear_select_low", &AbsParams::rear_select_low},
    {"yaw_moment_delay", &AbsParams::yaw_moment_delay},
    {"yaw_moment_rate_bar_per_s", {1.0, 1e4}, kBar, &AbsParams::yaw_moment_rate_Pa_per_s},
};
const Key<BrakeParams> kMasterKeys[] = {
    {"pedal_ratio", {1.0, 10.0}, 1.0, &BrakeParams::pedal_ratio},
    {"booster_gain", {1.0, 20.0}, 1.0, &BrakeParams::booster_gain},
    {"booster_saturation_N", {100.0, 5e4}, 1.0, &BrakeParams::booster_saturation_N},
    {"booster_failed", &BrakeParams::booster_failed},
    {"master_bore_mm", {10.0, 50.0}, kMm, &BrakeParams::master_bore_m},
    {"master_piston_mass_kg", {0.01, 2.0}, 1.0, &BrakeParams::piston_mass_kg},
    {"primary_spring_N_per_m", {0.0, 1e5}, 1.0, &BrakeParams::primary_spring_N_per_m},
    {"primary_preload_N", {0.0, 500.0}, 1.0, &BrakeParams::primary_preload_N},
    {"secondary_spring_N_per_m", {0.0, 1e5}, 1.0, &BrakeParams::secondary_spring_N_per_m},
    {"secondary_preload_N", {0.0, 500.0}, 1.0, &BrakeParams::secondary_preload_N},
    {"master_friction_N", {0.0, 500.0}, 1.0, &BrakeParams::friction_N},
    {"master_static_friction_N", {0.0, 500.0}, 1.0, &BrakeParams::static_friction_N},
    {"primary_stroke_mm", {2.0, 60.0}, kMm, &BrakeParams::primary_stroke_m},
    {"secondary_stroke_mm", {2.0, 60.0}, kMm, &BrakeParams::secondary_stroke_m},
    {"primary_dead_volume_cm3", {0.1, 100.0}, kCm3, &BrakeParams::primary_dead_volume_m3},
    {"secondary_dead_volume_cm3", {0.1, 100.0}, kCm3, &BrakeParams::secondary_dead_volume_m3},
};
const Key<BrakeFluid> kFluidKeys[] = {
    {"density_kg_m3", {500.0, 2000.0}, 1.0, &BrakeFluid::density_kg_m3},
    {"bulk_modulus_MPa", {100.0, 5000.0}, kMPa, &BrakeFluid::bulk_modulus_Pa},
    {"viscosity_mm2_s", {0.5, 5000.0}, kMm2, &BrakeFluid::viscosity_m2_s},
};

// One axle's line and caliper ("front" / "rear"); applies to both wheels of the axle.
void read_axle(ObjReader& r, BrakeParams& bp, int left, int right) {
  BrakeLine l = bp.lines[left];
  Caliper c = bp.calipers[left];
  read_keys(r, kLineKeys, l);
  if (r.has("piston_diameter_mm")) {
    const double d = kMm * r.number("piston_diameter_mm", {10.0, 120.0});
    const int count = r.integer("pistons_per_side", 1, 4, 1);
    c.piston_area_m2 = count * kPi * d * d / 4.0;
  } else {
    c.piston_area_m2 = number_in_unit(r, "piston_area_mm2", {50.0, 2e4}, kMm2, c.piston_area_m2);
    r.ignore("pistons_per_side");
  }
  read_keys(r, kCaliperKeys, c);
  r.finish();
  bp.lines[left] = bp.lines[right] = l;
  bp.calipers[left] = bp.calipers[right] = c;
}

void read_abs_control(ObjReader& r, AbsParams& a) {
  read_keys(r, kAbsDetectionKeys, a);
  a.min_speed_mps = r.number("min_speed_kmh", {0.0, 30.0}, a.min_speed_mps * kKmhPerMps) / kKmhPerMps;
  read_keys(r, kAbsModulatorKeys, a);
  r.finish();
  if (a.slip_reapply >= a.slip_release)
    fail(r.file(), r.pointer("slip_reapply"), "expected slip_reapply below slip_release (got " +
                                                  std::to_string(a.slip_reapply) + ")");
}

// Keys common to a preset file and the case section.
void read_section(ObjReader& r, BrakeParams& bp) {
  read_keys(r, kMasterKeys, bp);
  if (auto f = r.optional_object("fluid")) {
    read_keys(*f, kFluidKeys, bp.fluid);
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
    const auto pj = ctx.assets->json(path);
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
  bp->leak_area_m2 = number_in_unit(*r, "leak_area_mm2", {0.01, 50.0}, kMm2, bp->leak_area_m2);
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
