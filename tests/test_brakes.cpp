// Brake hydraulics against independent numbers (issue 5, validation 1-6). ABS: test_abs.cpp.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "brake_rig.h"
#include "case/reader.h"  // the parser test calls parse_brakes itself, with no section and no preset
#include "crashsim/case.h"
#include "crashsim/units.h"

using namespace crashsim;
using crashsim::test::preset;
using crashsim::test::run;

namespace {

// Korteweg wave speed, computed here from the textbook formula, not from the engine.
double korteweg_speed(double K, double rho, double D, double E, double e) {
  return std::sqrt(K / rho / (1.0 + K * D / (E * e)));
}

double master_area(const BrakeParams& bp) { return kPi * bp.master_bore_m * bp.master_bore_m / 4.0; }

// Four equal 4 m rigid tubes without hoses: a clean wave-propagation rig.
BrakeParams tube_rig(const std::string& extra) {
  return preset("mid_sedan", R"({"abs": false,
      "front": {"line_length_m": 4.0, "hose_length_m": 0.0},
      "rear": {"line_length_m": 4.0, "hose_length_m": 0.0})" + extra + "}");
}

}  // namespace

TEST_CASE("fluid strain and its inverse agree, with and without air") {
  BrakeFluid f;
  for (double air : {0.0, 0.01, 0.05}) {
    f.air_fraction = air;
    for (double p : {-5e4, 0.0, 1e5, 3e6, 2e7}) {
      const double e = fluid_strain(f, 2e-11, p);
      CHECK(fluid_pressure(f, 2e-11, e) == doctest::Approx(p).epsilon(1e-9).scale(1e5));
    }
  }
  // Boyle's law by hand: 2 % air at 10 bar gauge keeps 2 % * 1.01325/11.01325 of its volume.
  f.air_fraction = 0.02;
  const double p = 1e6, pa = f.atmosphere_Pa;
  CHECK(fluid_strain(f, 0.0, p) == doctest::Approx(0.98 * p / f.bulk_modulus_Pa + 0.02 * (1.0 - pa / (pa + p))));
}

TEST_CASE("validation 1: static pressure balance of pedal, booster, tandem master cylinder") {
  const BrakeParams bp = preset("mid_sedan", R"({"abs": false, "master_friction_N": 0, "master_static_friction_N": 0})");
  BrakeState s;
  const BrakeModel bp_m = compile_brakes(bp);
  brakes_init(bp_m, s);
  const double pedal = 150.0;
  BrakeOutputs last;
  run(bp_m, s, [&](double t) { return pedal * std::min(1.0, t / 0.05); }, 1.5, 5e-4,
      [&](double, const BrakeOutputs& o) { last = o; });
  const double S = master_area(bp);
  const double push = pedal * 4.0 * 6.0;  // preset: ratio 4, booster gain 6, below run-out
  const double g = s.x1 - s.x2;
  const double p1 = (push - bp.primary_preload_N - bp.primary_spring_N_per_m * g) / S;
  const double p2 = p1 + (bp.primary_preload_N + bp.primary_spring_N_per_m * g - bp.secondary_preload_N -
                          bp.secondary_spring_N_per_m * s.x2) / S;
  CHECK(p1 == doctest::Approx(3600.0 / master_area(bp)).epsilon(0.03));  // springs take a few percent
  CHECK(last.p_wheel_Pa[kFL] == doctest::Approx(p1).epsilon(0.01));
  CHECK(last.p_wheel_Pa[kFR] == doctest::Approx(p1).epsilon(0.01));
  CHECK(last.p_wheel_Pa[kRL] == doctest::Approx(p2).epsilon(0.01));
  CHECK(last.p_wheel_Pa[kRR] == doctest::Approx(p2).epsilon(0.01));
  // Torque formula T = 2 mu p A r with the preset's caliper (57 mm piston, mu 0.40, r 120 mm).
  const double A = kPi * 0.057 * 0.057 / 4.0;
  CHECK(last.torque_capacity_Nm[kFL] == doctest::Approx(2 * 0.40 * last.p_wheel_Pa[kFL] * A * 0.120).epsilon(1e-9));
}

TEST_CASE("booster run-out and failed booster") {
  BrakeParams bp = preset("mid_sedan");
  CHECK(booster_output_N(bp, 500.0) == doctest::Approx(3000.0));
  CHECK(booster_output_N(bp, 2000.0) == doctest::Approx(6500.0 + 2000.0 - 6500.0 / 6.0));
  bp.booster_failed = true;
  CHECK(booster_output_N(bp, 2000.0) == doctest::Approx(2000.0));
}

TEST_CASE("stick-slip: pressure hysteresis of the seal friction is 2 F_static / S at most") {
  // Apply, then lower the pedal slightly: the piston stays stuck (pressure unchanged) while the force change is
  // smaller than the breakaway force; a larger drop makes it slide back.
  const BrakeParams bp = preset("mid_sedan", R"({"abs": false, "master_friction_N": 30, "master_static_friction_N": 40})");
  test::BrakeRig rig(bp, 5e-4);
  const BrakeState& s = rig.state;
  const BrakeOutputs& o = rig.out;
  rig.apply([](double t) { return 100.0 * std::min(1.0, t / 0.05); }, 1.0);
  const double p_applied = o.p_wheel_Pa[kFL], x_applied = s.x1;
  rig.apply([](double) { return 100.0 - 5.0 / 24.0; }, 0.5);
  CHECK(s.x1 == doctest::Approx(x_applied).epsilon(1e-9));  // 5 N at the pushrod < 40 N: stuck
  CHECK(o.p_wheel_Pa[kFL] == doctest::Approx(p_applied).epsilon(1e-4));
  rig.apply([](double) { return 100.0 - 200.0 / 24.0; }, 0.5);
  CHECK(s.x1 < x_applied);  // 200 N drop: slides back
  // Sliding back, friction now helps hold pressure: p = (push - spring + F_c) / S.
  const double S = master_area(bp), g = s.x1 - s.x2;
  const double expect = ((100.0 * 24.0 - 200.0) - bp.primary_preload_N - bp.primary_spring_N_per_m * g) / S;
  CHECK(std::abs(o.p_wheel_Pa[kFL] - expect) <= 40.0 / S * 1.01);
}

TEST_CASE("validation 2: a pressure step travels the line at the Korteweg speed") {
  // 50 bar held at the first cell of the 4 m front-left line; the inlet valve is held closed, so the far end
  // is a wall where the arriving front doubles: the incident half-amplitude arrives when the wall sees 50 bar.
  const BrakeParams bp = tube_rig(R"(, "stuck_valve": {"wheel": "fl", "mode": "hold"},
      "prescribed_pressure": {"wheel": "fl", "position": 0.0, "pressure_bar": 50})");
  BrakeState s;
  const BrakeModel bp_m = compile_brakes(bp);
  brakes_init(bp_m, s);
  const LineState& ls = s.lines[kFL];
  const LineGrid& g = bp_m.lines[kFL];
  const double a = korteweg_speed(1.7e9, 1050.0, 3.2e-3, 200e9, 0.7e-3);
  const double travel = 4.0 - g.dx[0];  // from the held cell's face to the wall
  double arrival = -1.0, prev_t = 0.0, prev_p = 0.0;
  BrakeInputs in;
  BrakeOutputs out;
  while (s.t < 3.0 * travel / a && arrival < 0.0) {
    in.t_s = s.t;
    brakes_advance(bp_m, s, in, bp_m.dt_sub, out);
    const double p = ls.valve_p;
    if (p >= 50 * kBar) arrival = prev_t + (s.t - prev_t) * (50 * kBar - prev_p) / (p - prev_p);
    prev_t = s.t;
    prev_p = p;
  }
  REQUIRE(arrival > 0.0);
  CHECK(arrival == doctest::Approx(travel / a).epsilon(0.03));
  CHECK(a == doctest::Approx(1245.0).epsilon(0.01));  // hand value: sqrt(1.7e9/1050/(1 + 1.7e9*3.2/(200e9*0.7)))
}

TEST_CASE("validation 3: sudden valve closure gives the Joukowsky surge rho a dv") {
  // 20 bar at the line start drives a steady flow into a caliper with a long soft stroke; then the inlet valve
  // shuts in one sub-step.
  // tube_rig's lines, the front one with a long soft stroke (the reader refuses a second "front" key).
  const BrakeParams open = preset("mid_sedan", R"({"abs": false,
      "front": {"line_length_m": 4.0, "hose_length_m": 0.0, "pad_clearance_mm": 2.0, "seal_pressure_bar": 0.05},
      "rear": {"line_length_m": 4.0, "hose_length_m": 0.0},
      "prescribed_pressure": {"wheel": "fl", "position": 0.0, "pressure_bar": 20}})");
  BrakeParams shut = open;
  shut.abs.stuck_valve[kFL] = kAbsHold;
  BrakeState s;
  const BrakeModel open_m = compile_brakes(open);
  brakes_init(open_m, s);
  BrakeInputs in;
  BrakeOutputs out;
  const BrakeModel shut_m = compile_brakes(shut);
  while (s.t < 0.15) in.t_s = s.t, brakes_advance(open_m, s, in, open_m.dt_sub, out);
  const LineState& ls = s.lines[kFL];
  const double v0 = ls.valve_flow / open_m.lines[kFL].area, p0 = ls.valve_p;
  CHECK(v0 > 1.0);
  const double a = korteweg_speed(1.7e9, 1050.0, 3.2e-3, 200e9, 0.7e-3);
  const double t_close = s.t;
  double p_max = p0;
  while (s.t < t_close + 0.25 * 4.0 / a) {  // before line packing (friction) adds its slower rise
    in.t_s = s.t;
    brakes_advance(shut_m, s, in, shut_m.dt_sub, out);
    p_max = std::max(p_max, ls.valve_p);
  }
  CHECK(ls.valve_flow == 0.0);
  CHECK(p_max - p0 == doctest::Approx(1050.0 * a * v0).epsilon(0.05));
}

TEST_CASE("validation 4: volume balance, master displacement = wheel uptake + compression") {
  for (const char* lines : {"distributed", "lumped"}) {
    CAPTURE(lines);
    const BrakeParams bp = preset("mid_sedan", std::string(R"({"abs": false, "lines": ")") + lines + "\"}");
    BrakeState s;
    const BrakeModel bp_m = compile_brakes(bp);
    brakes_init(bp_m, s);
    run(bp_m, s, [](double t) { return 300.0 * std::min(1.0, t / 0.1); }, 0.6, 5e-4);
    // Compression recomputed here from the pressures with the textbook compliances (liquid, Korteweg, hose).
    const double K = 1.7e9, c_tube = 3.2e-3 / (200e9 * 0.7e-3), A = kPi * 3.2e-3 * 3.2e-3 / 4.0;
    double compression = 0.0, uptake = 0.0;
    for (int w = 0; w < kWheels; ++w) {
      uptake += s.uptake_m3[w];
      const LineState& ls = s.lines[w];
      const LineGrid& g = bp_m.lines[w];
      const double c_hose = 150e-15 / A;
      if (bp.distributed_lines) {
        for (int i = 0; i < g.n; ++i)
          compression += A * g.dx[i] * ls.p[i] * (1.0 / K + (i < g.n_tube ? c_tube : c_hose));
      } else {
        const double p = s.cav_p[bp_m.circuit_of[w]];
        compression += A * p * (bp.lines[w].tube_length_m * (1 / K + c_tube) + bp.lines[w].hose_length_m * (1 / K + c_hose));
      }
    }
    const double S = master_area(bp);
    compression += (bp.primary_dead_volume_m3 + S * (bp.primary_stroke_m - (s.x1 - s.x2))) * s.cav_p[0] / K;
    compression += (bp.secondary_dead_volume_m3 + S * (bp.secondary_stroke_m - s.x2)) * s.cav_p[1] / K;
    const double displaced = S * s.x1;
    CHECK(compression > 0.02 * displaced);  // the check must see the compression term
    CHECK(uptake + compression == doctest::Approx(displaced).epsilon(0.005));
    CHECK(fluid_volume_stored(bp_m, s) == doctest::Approx(displaced).epsilon(1e-6));
  }
}

TEST_CASE("validation 5: with one circuit lost the other keeps its full pressure") {
  const double pedal = 150.0, push = pedal * 24.0;
  auto settle = [&](const std::string& failed, BrakeState& s, BrakeOutputs& o) {
    const BrakeParams bp = preset("mid_sedan", R"({"abs": false, "master_friction_N": 0, "master_static_friction_N": 0,
        "failed_circuit": )" + failed + R"(, "failure_time_s": 0.2})");
    const BrakeModel bp_m = compile_brakes(bp);
    brakes_init(bp_m, s);
    run(bp_m, s, [&](double t) { return pedal * std::min(1.0, t / 0.05); }, 2.0, 5e-4,
        [&](double, const BrakeOutputs& x) { o = x; });
    return bp;
  };
  BrakeState s0, s1, s2;
  BrakeOutputs o0, o1, o2;
  const BrakeParams bp = settle("null", s0, o0);
  settle("\"rear\"", s1, o1);
  settle("\"primary\"", s2, o2);
  const double S = master_area(bp);
  // Rear (secondary) lost: the floating piston bottoms out; primary pressure from the primary piston balance.
  const double g1 = s1.x1 - s1.x2;
  CHECK(s1.x2 == doctest::Approx(bp.secondary_stroke_m).epsilon(0.01));
  CHECK(o1.p_wheel_Pa[kFL] == doctest::Approx((push - bp.primary_preload_N - bp.primary_spring_N_per_m * g1) / S).epsilon(0.01));
  CHECK(o1.p_wheel_Pa[kFL] == doctest::Approx(o0.p_wheel_Pa[kFL]).epsilon(0.02));
  CHECK(std::abs(o1.p_wheel_Pa[kRL]) < 0.5 * kBar);
  CHECK(o1.pedal_travel_m > o0.pedal_travel_m + 0.9 * (bp.secondary_stroke_m - s0.x2) * bp.pedal_ratio);
  // Primary lost: the primary piston drives the floating one directly.
  CHECK(o2.p_wheel_Pa[kRL] == doctest::Approx((push - bp.secondary_preload_N - bp.secondary_spring_N_per_m * s2.x2) / S).epsilon(0.01));
  CHECK(std::abs(o2.p_wheel_Pa[kFL]) < 0.5 * kBar);
}

TEST_CASE("braked_wheels is realised by isolating lines") {
  test::BrakeRig rig(preset("mid_sedan", R"({"abs": false, "braked_wheels": "front"})"), 5e-4);
  const BrakeOutputs& o = rig.apply([](double) { return 200.0; }, 0.5);
  CHECK(o.p_wheel_Pa[kFL] > 50 * kBar);
  CHECK(o.torque_capacity_Nm[kRL] == 0.0);
  CHECK(o.p_secondary_Pa > 50 * kBar);  // the rear circuit is pressurised up to its closed outlets
}

TEST_CASE("validation 6: air lengthens pedal travel and pressure rise time monotonically") {
  double prev_travel = -1.0, prev_rise = -1.0;
  for (double air : {0.0, 0.005, 0.01, 0.02}) {
    CAPTURE(air);
    const BrakeParams bp = preset("mid_sedan", R"({"abs": false, "air_fraction": )" + std::to_string(air) + "}");
    BrakeState s;
    const BrakeModel bp_m = compile_brakes(bp);
    brakes_init(bp_m, s);
    std::vector<std::pair<double, double>> trace;
    BrakeOutputs o;
    run(bp_m, s, [](double t) { return 150.0 * std::min(1.0, t / 0.02); }, 0.8, 5e-4, [&](double t, const BrakeOutputs& x) {
      trace.emplace_back(t, x.p_wheel_Pa[kFL]);
      o = x;
    });
    double rise = 0.0;
    for (const auto& [t, p] : trace)
      if (p >= 0.9 * o.p_wheel_Pa[kFL]) { rise = t; break; }
    REQUIRE(s.x1 - s.x2 < 0.9 * bp.primary_stroke_m);  // not bottomed out: the pressure is the force balance's
    CHECK(o.pedal_travel_m > prev_travel);
    CHECK(rise > prev_rise);
    if (air > 0.0) {
      // Hand number: Boyle's law on the air in every cavity and line, at the final pressures.
      const double S = master_area(bp), pa = 101325.0;
      double v_air = 0.0;
      for (int w = 0; w < kWheels; ++w) {
        const double A = kPi * 3.2e-3 * 3.2e-3 / 4.0;
        const double p = s.cav_p[bp_m.circuit_of[w]];
        v_air += air * A * (bp.lines[w].tube_length_m + bp.lines[w].hose_length_m) * p / (pa + p);
        v_air += air * bp.calipers[w].fluid_volume_m3 * s.p_wheel[w] / (pa + s.p_wheel[w]);
      }
      for (int c = 0; c < 2; ++c) {
        const double vol = c == 0 ? bp.primary_dead_volume_m3 + S * (bp.primary_stroke_m - (s.x1 - s.x2))
                                  : bp.secondary_dead_volume_m3 + S * (bp.secondary_stroke_m - s.x2);
        v_air += air * vol * s.cav_p[c] / (pa + s.cav_p[c]);
      }
      BrakeParams dry = bp;
      dry.fluid.air_fraction = 0.0;
      BrakeState s0;
      const BrakeModel dry_m = compile_brakes(dry);
      brakes_init(dry_m, s0);
      run(dry_m, s0, [](double t) { return 150.0 * std::min(1.0, t / 0.02); }, 0.8, 5e-4);
      CHECK(S * (s.x1 - s0.x1) == doctest::Approx(v_air).epsilon(0.05));
    }
    prev_travel = o.pedal_travel_m;
    prev_rise = rise;
  }
}

TEST_CASE("parser: the foundation issue's example section, and defaults without a section") {
  const BrakeParams bp = preset("compact_car", R"({"abs": true, "braked_wheels": "all", "failed_circuit": null, "air_fraction": 0.0})");
  CHECK(bp.abs.enabled);
  CHECK(bp.failed_circuit == -1);
  CHECK(bp.master_bore_m == doctest::Approx(20.64e-3));
  CHECK(bp.calipers[kFL].piston_area_m2 == doctest::Approx(kPi * 0.054 * 0.054 / 4));
  CaseContext ctx;
  ctx.assets_dir = std::string(CRASHSIM_SOURCE_DIR) + "/assets";
  VehicleParams v;
  v.name = "suv";
  CHECK(parse_brakes(nullptr, ctx, v)->master_bore_m == doctest::Approx(25.4e-3));
  v.name = "no_such_vehicle";  // no brake preset of that name: built-in defaults
  CHECK(parse_brakes(nullptr, ctx, v)->master_bore_m == doctest::Approx(BrakeParams{}.master_bore_m));
}

TEST_CASE("parser: presets load, bad keys and values are rejected with the pointer") {
  for (const char* name : {"compact_car", "mid_sedan", "suv"}) CHECK_NOTHROW(preset(name));
  CHECK(preset("suv").calipers[kFL].piston_area_m2 == doctest::Approx(2 * kPi * 0.045 * 0.045 / 4));
  CHECK(preset("mid_sedan", R"({"master_bore_mm": 25.4})").master_bore_m == doctest::Approx(0.0254));
  CHECK(preset("mid_sedan", R"({"split": "diagonal"})").diagonal_split);
  auto error = [](const std::string& j) {
    try {
      preset("mid_sedan", j);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(error(R"({"air_fracton": 0.1})").find("did you mean \"air_fraction\"") != std::string::npos);
  CHECK(error(R"({"air_fraction": 0.5})").find("/brakes/air_fraction: expected a number in [0, 0.2]") != std::string::npos);
  CHECK(error(R"({"failed_circuit": "left"})").find("/brakes/failed_circuit") != std::string::npos);
  CHECK(error(R"({"split": "diagonal", "failed_circuit": "front"})").find("diagonal") != std::string::npos);
  CHECK(error(R"({"preset": "tank"})").find("/brakes/preset: expected a preset of") != std::string::npos);
  CHECK(error(R"({"front": {"pad_mu": 3}})").find("/brakes/front/pad_mu") != std::string::npos);
  CHECK(error(R"({"abs_control": {"slip_release": 0.1, "slip_reapply": 0.2}})").find("slip_reapply") != std::string::npos);
  CHECK(error(R"({"lines": "lumped", "prescribed_pressure": {"wheel": "fl", "pressure_bar": 3}})").find("distributed") != std::string::npos);
}

TEST_CASE("failures: failed booster, pinched and blocked line, stuck valve") {
  auto settle = [](const std::string& j, std::vector<double>* fl_trace = nullptr) {
    const BrakeParams bp = preset("mid_sedan", R"({"abs": false, "master_friction_N": 0, "master_static_friction_N": 0)" + j + "}");
    BrakeState s;
    const BrakeModel bp_m = compile_brakes(bp);
    brakes_init(bp_m, s);
    BrakeOutputs o;
    run(bp_m, s, [](double t) { return 150.0 * std::min(1.0, t / 0.02); }, 1.5, 5e-4, [&](double, const BrakeOutputs& x) {
      o = x;
      if (fl_trace) fl_trace->push_back(x.p_wheel_Pa[kFL]);
    });
    return std::make_pair(o, s);
  };
  const BrakeParams bp = preset("mid_sedan");
  const double S = master_area(bp);
  // Failed booster: only pedal force x ratio reaches the pushrod.
  const auto [ob, sb] = settle(R"(, "booster_failed": true)");
  const double g = sb.x1 - sb.x2;
  CHECK(ob.p_wheel_Pa[kFL] == doctest::Approx((150.0 * 4.0 - bp.primary_preload_N - bp.primary_spring_N_per_m * g) / S).epsilon(0.01));
  // Pinched line: same final pressure (no flow at rest), slower rise. Blocked: nothing arrives.
  std::vector<double> free_trace, pinched_trace;
  const auto [o0, s0] = settle("", &free_trace);
  const auto [op, sp] = settle(R"(, "pinched_line": {"wheel": "fl", "area_factor": 0.02})", &pinched_trace);
  CHECK(op.p_wheel_Pa[kFL] == doctest::Approx(o0.p_wheel_Pa[kFL]).epsilon(0.01));
  auto t90 = [](const std::vector<double>& tr) {
    for (size_t i = 0; i < tr.size(); ++i)
      if (tr[i] >= 0.9 * tr.back()) return static_cast<double>(i);
    return -1.0;
  };
  CHECK(t90(pinched_trace) > 1.2 * t90(free_trace));
  const auto [ox, sx] = settle(R"(, "pinched_line": {"wheel": "fl", "area_factor": 0})");
  CHECK(std::abs(ox.p_wheel_Pa[kFL]) < 0.01 * kBar);
  CHECK(ox.p_wheel_Pa[kFR] == doctest::Approx(o0.p_wheel_Pa[kFR]).epsilon(0.02));
  // Valve stuck in release: the wheel drains to the low-pressure accumulator and stays near its pressure.
  const auto [orl, srl] = settle(R"(, "stuck_valve": {"wheel": "rl", "mode": "release"})");
  CHECK(orl.p_wheel_Pa[kRL] < 5 * kBar);
  CHECK(orl.torque_capacity_Nm[kRL] < 0.05 * o0.torque_capacity_Nm[kRL]);
  CHECK(orl.abs_mode[kRL] == kAbsRelease);
}

TEST_CASE("probe point: pressure and fluid velocity in the line (the paper's point (2, 1), Fig 13)") {
  const BrakeParams bp = preset("mid_sedan", R"({"abs": false, "probe": {"wheel": "rl", "position": 0.5}})");
  BrakeState s;
  const BrakeModel bp_m = compile_brakes(bp);
  brakes_init(bp_m, s);
  double v_max = 0.0, p_last = 0.0;
  run(bp_m, s, [](double t) { return 300.0 * std::min(1.0, t / 0.05); }, 0.5, 5e-4, [&](double, const BrakeOutputs& o) {
    v_max = std::max(v_max, o.probe_velocity_mps);
    p_last = o.probe_pressure_Pa;
  });
  // The fluid moves while the calipers fill, then stops; the probe ends at the rear wheel pressure
  // (to within the line's small friction drop at rest: none).
  CHECK(v_max > 0.5);
  CHECK(p_last == doctest::Approx(s.p_wheel[kRL]).epsilon(0.01));
}

TEST_CASE("diagonal split: a lost secondary circuit leaves fl and rr braking; lumped agrees with distributed") {
  BrakeOutputs o;
  const BrakeParams bp = preset("mid_sedan", R"({"abs": false, "split": "diagonal", "failed_circuit": "secondary"})");
  BrakeState s;
  const BrakeModel bp_m = compile_brakes(bp);
  brakes_init(bp_m, s);
  run(bp_m, s, [](double) { return 150.0; }, 1.0, 5e-4, [&](double, const BrakeOutputs& x) { o = x; });
  CHECK(o.p_wheel_Pa[kFL] > 50 * kBar);
  CHECK(o.p_wheel_Pa[kRR] == doctest::Approx(o.p_wheel_Pa[kFL]).epsilon(0.01));
  CHECK(std::abs(o.p_wheel_Pa[kFR]) < 0.5 * kBar);
  CHECK(std::abs(o.p_wheel_Pa[kRL]) < 0.5 * kBar);
  // At rest the line model does not matter: same pressures and travel from the same force balance.
  BrakeOutputs od, ol;
  for (const char* lines : {"distributed", "lumped"}) {
    const BrakeParams b2 = preset("mid_sedan", std::string(R"({"abs": false, "lines": ")") + lines + "\"}");
    BrakeState s2;
    const BrakeModel b2_m = compile_brakes(b2);
    brakes_init(b2_m, s2);
    run(b2_m, s2, [](double) { return 150.0; }, 1.0, 5e-4, [&](double, const BrakeOutputs& x) { (lines[0] == 'd' ? od : ol) = x; });
  }
  for (int w = 0; w < kWheels; ++w) CHECK(ol.p_wheel_Pa[w] == doctest::Approx(od.p_wheel_Pa[w]).epsilon(0.01));
  CHECK(ol.pedal_travel_m == doctest::Approx(od.pedal_travel_m).epsilon(0.01));
}

namespace {

// Open-loop ABS-like valve pattern on the front-left and rear-right wheels (the valves switch at vehicle steps,
// as the controller's do), pedal ramped to 500 N: traces of the compact car's lines, recorded every step.
struct Trace {
  std::vector<double> t, probe_p, probe_v, p_fl, p_rr;
};

int scripted_valve(double t, double phase) {
  const double c = std::fmod(t + phase, 0.06);
  return t < 0.3 ? kAbsApply : c < 0.015 ? kAbsHold : c < 0.035 ? kAbsRelease : kAbsApply;
}

Trace scripted_run(const std::string& grid, double dt) {
  const std::string probe = R"({"abs": false, "probe": {"wheel": "fl", "position": 0.9})" + grid;
  std::vector<BrakeModel> models;  // one per valve combination, all with the same grid
  for (int fl = 0; fl < 3; ++fl)
    for (int rr = 0; rr < 3; ++rr) {
      BrakeParams bp = preset("compact_car", probe + "}");
      bp.abs.stuck_valve[kFL] = fl, bp.abs.stuck_valve[kRR] = rr;
      models.push_back(compile_brakes(bp));
    }
  BrakeState s;
  brakes_init(models[0], s);
  BrakeInputs in;
  BrakeOutputs o;
  Trace tr;
  for (int k = 0; k < static_cast<int>(0.6 / dt + 0.5); ++k) {
    const double t = k * dt;
    in.t_s = t;
    in.pedal_force_N = 500.0 * std::clamp((t - 0.05) / 0.2, 0.0, 1.0);
    brakes_advance(models[3 * scripted_valve(t, 0.0) + scripted_valve(t, 0.02)], s, in, dt, o);
    tr.t.push_back(t + dt);
    tr.probe_p.push_back(o.probe_pressure_Pa);
    tr.probe_v.push_back(o.probe_velocity_mps);
    tr.p_fl.push_back(o.p_wheel_Pa[kFL]);
    tr.p_rr.push_back(o.p_wheel_Pa[kRR]);
  }
  return tr;
}

// Largest difference of two traces over the run, relative to the largest magnitude of the reference.
double max_error(const std::vector<double>& a, const std::vector<double>& ref) {
  double e = 0.0, m = 0.0;
  for (size_t i = 0; i < ref.size(); ++i) e = std::max(e, std::abs(a[i] - ref[i])), m = std::max(m, std::abs(ref[i]));
  return e / m;
}

// Root-mean-square difference relative to the reference's largest magnitude.
double rms_error(const std::vector<double>& a, const std::vector<double>& ref) {
  double e = 0.0, m = 0.0;
  for (size_t i = 0; i < ref.size(); ++i) e += (a[i] - ref[i]) * (a[i] - ref[i]), m = std::max(m, std::abs(ref[i]));
  return std::sqrt(e / static_cast<double>(ref.size())) / m;
}

// First time after t0 the probe pressure has risen by half of `rise` above its value at t0.
double arrival(const Trace& tr, double t0, double rise) {
  size_t i0 = 0;
  while (tr.t[i0] < t0) ++i0;
  for (size_t i = i0; i < tr.t.size(); ++i)
    if (tr.probe_p[i] - tr.probe_p[i0] >= 0.5 * rise) return tr.t[i];
  return -1.0;
}

}  // namespace

TEST_CASE("the default grid against a fine one: probe pressure and velocity, wheel pressures, surge arrival") {
  // The default grid at the default 2 ms vehicle step against 0.02 m cells (Courant >= 0.9, 25 times the
  // sub-steps); measured 0.6 %, 4.9 %, 3.4 % (docs/brakes.md section 4).
  const Trace ref = scripted_run(R"(, "cell_length_m": 0.02)", 2e-3);
  const Trace def = scripted_run("", 2e-3);
  CHECK(rms_error(def.probe_p, ref.probe_p) < 0.01);
  CHECK(rms_error(def.probe_v, ref.probe_v) < 0.07);
  CHECK(std::max(max_error(def.p_fl, ref.p_fl), max_error(def.p_rr, ref.p_rr)) < 0.05);
  // Each closure of the front-left valve after an apply phase sends a surge up the line: it reaches the probe
  // in the same vehicle step on both grids.
  for (double t_close : {0.36, 0.42}) {
    CAPTURE(t_close);
    const double t_ref = arrival(ref, t_close, 5e5);
    REQUIRE(t_ref > 0.0);
    CHECK(arrival(def, t_close, 5e5) == doctest::Approx(t_ref).epsilon(1e-9));
  }
}

TEST_CASE("the hydraulics run on a clock of their own: the same pressures at any vehicle step") {
  // A held pedal (600 N from t = 0), wheels at rest: the hydraulic sub-steps (control period / k) do not change
  // with the vehicle step, so the pressures at every 2 ms mark agree to round-off at 2, 0.5 and 0.3 ms (0.3 ms
  // does not divide the 0.4 ms sub-step: the outputs are interpolated between its boundaries); before, the grid
  // and sub-step followed dt. The same with the pedal ramped (0 -> 600 N over 10-50 ms, each step given its rate):
  // each sub-step sees the pedal at its midpoint. Holding each step's start value instead lagged the build-up by
  // dt / 2 (at 2 ms against 0.5 ms: 0.27 against 0.28 bar 20 ms into Fig 15a's application, 2.1 against 4.0 bar
  // at 26 ms), which moved the ABS's first decision and every later cycle with the step (issue 15, check-step).
  const BrakeParams bp = preset("compact_car", R"({"abs": false})");
  auto marks = [&](double dt, bool ramp) {
    const BrakeModel m = compile_brakes(bp);
    BrakeState s;
    brakes_init(m, s);
    std::vector<double> p;
    BrakeInputs in;
    BrakeOutputs out;
    auto pedal = [ramp](double t) { return ramp ? 600.0 * std::clamp((t - 0.01) / 0.04, 0.0, 1.0) : 600.0; };
    const int steps = static_cast<int>(0.1 / dt + 0.5);
    for (int k = 0; k < steps; ++k) {
      in.t_s = k * dt;
      in.pedal_force_N = pedal(in.t_s);
      in.pedal_rate_N_per_s = (pedal(in.t_s + dt) - in.pedal_force_N) / dt;
      brakes_advance(m, s, in, dt, out);
      const double t = (k + 1) * dt, mark = 2e-3 * std::round(t / 2e-3);
      if (std::abs(t - mark) < 1e-12) p.push_back(out.p_wheel_Pa[kFL]);
    }
    return p;
  };
  for (bool ramp : {false, true}) {
    CAPTURE(ramp);
    const std::vector<double> ref = marks(2e-3, ramp);
    REQUIRE(ref.size() == 50);
    CHECK(ref.back() > 50e5);
    CHECK(ref[12] > 1e5);  // 26 ms: the ramp's build-up is under way
    for (double dt : {5e-4, 2.5e-4}) {
      CAPTURE(dt);
      const std::vector<double> p = marks(dt, ramp);
      REQUIRE(p.size() == ref.size());
      for (size_t i = 0; i < p.size(); ++i) CHECK(p[i] == doctest::Approx(ref[i]).epsilon(1e-12));
    }
  }
  const std::vector<double> ref = marks(2e-3, false);
  // Between boundaries (dt 0.3 ms): the output lies on the line between the neighbouring 2 ms-run values.
  const BrakeModel m = compile_brakes(bp);
  BrakeState s;
  brakes_init(m, s);
  BrakeInputs in;
  BrakeOutputs out;
  in.pedal_force_N = 600.0;
  for (int k = 0; k < 20; ++k) in.t_s = k * 3e-4, brakes_advance(m, s, in, 3e-4, out);
  // t = 6 ms lies on a boundary (15 sub-steps of 0.4 ms): the 2 ms run's third mark.
  CHECK(out.p_wheel_Pa[kFL] == doctest::Approx(ref[2]).epsilon(1e-12));
  CHECK(m.dt_sub == doctest::Approx(4e-4));
}
