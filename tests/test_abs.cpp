// ABS on the braking rig (issue 5, validation 7-8; circuit-loss stopping distance of validation 5).
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <cstdio>

#include "crashsim/abs.h"
#include "abs_rig.h"
#include "brake_rig.h"
#include "crashsim/case.h"
#include "support.h"

using namespace crashsim;
using namespace crashsim::test;

namespace {

// v^2 / (2 mu_peak g) plus the pedal ramp: braking force rising linearly over the ramp costs v0 * ramp / 2.
double ideal_distance(const Rig& rig, const TyreRoad& sf) {
  return rig.v0_mps * rig.v0_mps / (2 * sf.mu_peak * kGravity) + 0.5 * rig.v0_mps * rig.pedal_ramp_s;
}

void report(const std::string& what, const RigResult& r, double ideal) {
  MESSAGE(what << ": distance " << r.distance_m << " m (ideal " << ideal << "), max slip >10 km/h "
               << r.max_slip_above_10kmh << ", mean slip " << r.mean_slip_control << ", cycles/s " << r.cycles_per_s
               << ", dips " << r.speed_dips << ", control " << r.control_time_s << " s");
}

}  // namespace

TEST_CASE("Burckhardt fit passes through the surface's peak and sliding values") {
  for (const char* name : {"dry_asphalt", "wet_asphalt", "ice"}) {
    const TyreRoad sf = surface(name);
    const Burckhardt mu = Burckhardt::fit(sf.slip_peak, sf.mu_peak, sf.mu_slide);
    CHECK(mu(sf.slip_peak) == doctest::Approx(sf.mu_peak).epsilon(1e-6));
    CHECK(mu(1.0) == doctest::Approx(sf.mu_slide).epsilon(1e-6));
    CHECK(mu(sf.slip_peak * 0.9) < mu(sf.slip_peak));
    CHECK(mu(sf.slip_peak * 1.1) < mu(sf.slip_peak));
  }
}

TEST_CASE("reference speed follows the fastest wheel with a bounded slope") {
  AbsParams a;
  const auto after = [&a](double v_candidate, double decel_mps2, bool cycled = true) {
    AbsReference r{20.0, decel_mps2, cycled};
    abs_reference_update(a, r, v_candidate, 0.01);
    return r.v_mps;
  };
  CHECK(after(10.0, 100.0) == doctest::Approx(20.0 - a.ref_decel_max_mps2 * 0.01));
  CHECK(after(10.0, 2.0) == doctest::Approx(20.0 - a.ref_decel_factor * 2.0 * 0.01));  // the learned slope
  CHECK(after(10.0, 2.0, false) == doctest::Approx(20.0 - a.ref_decel_max_mps2 * 0.01));  // before the first cycle
  CHECK(after(19.99, 2.0) == doctest::Approx(19.99));
  CHECK(after(30.0, 2.0) == doctest::Approx(20.0 + a.ref_accel_max_mps2 * 0.01));
}

TEST_CASE("the reference speed learns the deceleration it follows: four wheels slipping together on ice") {
  AbsParams a;
  const double P = a.control_period_s, decel = 1.0;  // the car on ice
  AbsReference r{20.0, a.ref_decel_max_mps2 / a.ref_decel_factor, true};
  double v = 20.0;
  for (int k = 0; k < 2500; ++k) abs_reference_update(a, r, v -= decel * P, P);  // 5 s following the wheels
  CHECK(r.decel_mps2 == doctest::Approx(decel).epsilon(1e-6));
  // Then every wheel slips (all at 0.7 of the car's speed) for T = 0.2 s, a release's length on ice: the estimate
  // falls at m d with m the factor and d its learned deceleration, which creeps up as d' = (m - 1) d / tau, so it
  // falls by m d0 tau / (m - 1) (e^((m - 1) T / tau) - 1) = 0.356 m/s (the car: 0.2) and still shows the wheels'
  // slip; at ref_decel_max it would fall by 2.2 m/s.
  const double v0 = r.v_mps, m = a.ref_decel_factor, tau = a.ref_decel_memory_s, T = 0.2;
  for (int k = 0; k < 100; ++k) abs_reference_update(a, r, 0.7 * (v -= decel * P), P);
  CHECK(v0 - r.v_mps == doctest::Approx(m * decel * tau / (m - 1) * std::expm1((m - 1) * T / tau)).epsilon(0.02));
  CHECK(1 - 0.7 * v / r.v_mps > 0.29);
}

TEST_CASE("the reference's slope is learned within a brake application: coasting leaves the physical prior") {
  const BrakeParams bp = preset("mid_sedan");
  const BrakeModel m = compile_brakes(bp);
  BrakeState s;
  brakes_init(m, s);
  BrakeOutputs out;
  BrakeInputs in;
  const double dt = bp.abs.control_period_s, prior = bp.abs.ref_decel_max_mps2 / bp.abs.ref_decel_factor;
  double v = 25.0;
  for (int k = 0; k < 1000; ++k) {  // 2 s coasting at 0.3 m/s^2, no pedal
    in.t_s = k * dt;
    in.omega_radps.fill(v / in.wheel_radius_m);
    brakes_advance(m, s, in, dt, out);
    v -= 0.3 * dt;
  }
  CHECK(s.abs.ref.v_mps == doctest::Approx(v + 0.3 * dt).epsilon(1e-9));  // it followed the wheels
  CHECK(s.abs.ref.decel_mps2 == doctest::Approx(prior));                  // but learned nothing from coasting
  CHECK_FALSE(s.abs.ref.cycled);
  in.pedal_force_N = 300;  // braking with the wheels following the car at 7 m/s^2: learned from the first tick
  for (int k = 1000; k < 1150; ++k) {
    in.t_s = k * dt;
    in.omega_radps.fill(v / in.wheel_radius_m);
    brakes_advance(m, s, in, dt, out);
    v -= 7.0 * dt;
  }
  CHECK(s.abs.ref.decel_mps2 == doctest::Approx(7.0 + (prior - 7.0) * std::exp(-0.3 / bp.abs.ref_decel_memory_s)).epsilon(0.02));
}

TEST_CASE("a release needs both the slip threshold and the minimum speed difference") {
  AbsParams a;  // slip_release 0.15, release_min_dv 1 m/s
  const double R = 0.3;
  // Same slip 0.2 (wR = 0.8 v_ref), steady wheel (no acceleration): released at 10 m/s (dv 2 m/s), not at
  // 3 m/s (dv 0.6 m/s), where a slip of 0.2 is the tread's ringing rather than a locking wheel.
  for (double v_ref : {10.0, 3.0}) {
    CAPTURE(v_ref);
    AbsChannel ch;
    const double omega = 0.8 * v_ref / R;
    ch.omega_prev = omega;
    abs_tick(a, ch, v_ref, omega, R, a.control_period_s);
    CHECK(ch.mode == (v_ref == 10.0 ? kAbsRelease : kAbsApply));
  }
}

namespace {
// One controller tick of a channel in `phase` (after a first release) with the wheel at `slip` accelerating at
// `accel`; the phase it goes to.
int phase_after(const AbsParams& a, int phase, double accel, double slip) {
  const double R = 0.3, v_ref = 20.0, dt = a.control_period_s;
  AbsChannel ch;
  ch.phase = phase;
  ch.cycles = 1;
  const double omega = (1.0 - slip) * v_ref / R;
  ch.omega_prev = omega - accel * dt / R;
  abs_tick(a, ch, v_ref, omega, R, dt);
  return ch.phase;
}
}  // namespace

TEST_CASE("the release ends once the wheel stops decelerating; +A reapplies a recovered wheel that still speeds up") {
  AbsParams a;  // release end -1 m/s^2, +a 10, +A 16 m/s^2, +A only below slip 0.01
  // Release at slip 0.2 (above slip_reapply): held once the wheel no longer decelerates.
  CHECK(phase_after(a, kAbsRelease, -5.0, 0.2) == kAbsRelease);
  CHECK(phase_after(a, kAbsRelease, 0.0, 0.2) == kAbsHold);
  // Holding: (acceleration, slip) -> phase.
  CHECK(phase_after(a, kAbsHold, 30.0, 0.005) == kAbsApply);  // under-braked: build up at once
  CHECK(phase_after(a, kAbsHold, 12.0, 0.005) == kAbsHold);   // between +a and +A: keep holding
  CHECK(phase_after(a, kAbsHold, 30.0, 0.05) == kAbsHold);    // still recovering: that is its spin-up
  CHECK(phase_after(a, kAbsHold, 5.0, 0.05) == kAbsApply);    // below +a: the ordinary reapply
  a.accel_high_threshold_mps2 = 0.0;  // off: the cycle without +A holds through the spin-up
  CHECK(phase_after(a, kAbsHold, 30.0, 0.005) == kAbsHold);
}

TEST_CASE("validation 7: ABS stops from 100 km/h near the ideal distance without locking") {
  const Rig rig;
  for (const char* name : {"dry_asphalt", "wet_asphalt", "ice"}) {
    const TyreRoad sf = surface(name);
    const Burckhardt mu = Burckhardt::fit(sf.slip_peak, sf.mu_peak, sf.mu_slide);
    const double ideal = ideal_distance(rig, sf);
    const RigResult locked = rig.run(preset("mid_sedan", R"({"abs": false})"), mu);
    for (const char* opts : {R"({})", R"({"reference": "true"})", R"({"lines": "lumped"})"}) {
      CAPTURE(name);
      CAPTURE(opts);
      const RigResult r = rig.run(preset("mid_sedan", opts), mu);
      report(std::string(name) + " " + opts, r, ideal);
      CHECK(r.max_slip_above_10kmh < 0.9);  // never locked while faster than 10 km/h
      CHECK(r.mean_slip_control >= 0.05);
      CHECK(r.mean_slip_control <= 0.3);
      CHECK(r.cycles_per_s >= 4.0);
      CHECK(r.cycles_per_s <= 15.0);
      CHECK(r.distance_m == doctest::Approx(ideal).epsilon(0.10));
      CHECK(r.distance_m < locked.distance_m);
      CHECK(r.volume_error < 0.005);  // accumulators and return pumps conserve fluid too
    }
    // Locked wheels slide at mu_slide: v^2 / (2 mu_slide g), less the short rolling phase.
    CHECK(locked.max_slip_above_10kmh > 0.99);
    CHECK(locked.distance_m == doctest::Approx(rig.v0_mps * rig.v0_mps / (2 * sf.mu_slide * kGravity)).epsilon(0.05));
  }
}

// Issue 15 item 3: on ice the rig cycled at the bottom of the published 5-12 per second (BMW ASC5 description:
// "approx. 5 to 12 control cycles per second depending on the road surface"), 3.96 with lumped lines; with the
// release ended once the wheel stops decelerating and +A (docs/brakes.md section 5) 4.75 control cycles per second
// (about 9 releases: the others are the steps of a stepped pressure reduction within a cycle).
TEST_CASE("validation 7 on ice with lumped lines: at least 4 control cycles per second") {
  const Rig rig;
  const TyreRoad sf = surface("ice");
  const RigResult r = rig.run(preset("mid_sedan", R"({"lines": "lumped"})"),
                              Burckhardt::fit(sf.slip_peak, sf.mu_peak, sf.mu_slide));
  CHECK(r.cycles_per_s >= 4.0);
}

TEST_CASE("validation 8 (Fig 15): wheel speed and slip cycle while the car slows, dry and wet") {
  const Rig rig;
  for (const char* name : {"dry_asphalt", "wet_asphalt"}) {
    CAPTURE(name);
    const TyreRoad sf = surface(name);
    const Burckhardt mu = Burckhardt::fit(sf.slip_peak, sf.mu_peak, sf.mu_slide);
    double v_prev = rig.v0_mps;
    bool monotone = true;
    int slip_excursions = 0;
    bool above = false;
    double mu_max = 0.0;
    const BrakeParams bp = preset("mid_sedan");
    const RigResult r = rig.run(bp, mu, [&](double, double v, const PerWheel<double>& om, const BrakeOutputs& o, const BrakeState& s) {
      monotone = monotone && v <= v_prev + 1e-9;
      v_prev = v;
      const double slip = 1.0 - om[kFL] * rig.radius_m / v;
      mu_max = std::max(mu_max, mu(std::clamp(slip, 0.0, 1.0)));
      if (s.abs.ref.v_mps > bp.abs.min_speed_mps && s.abs.engaged) {
        if (!above && slip > sf.slip_peak) ++slip_excursions;
        above = slip > 0.5 * sf.slip_peak ? (above || slip > sf.slip_peak) : false;
      }
      (void)o;
    });
    CHECK(monotone);
    // Every control cycle (a release after a build-up) is answered by one wheel-speed dip and one slip excursion
    // past the peak.
    const double cycles = r.cycles_per_s * r.control_time_s;
    CHECK(r.speed_dips == doctest::Approx(cycles).epsilon(0.35));
    CHECK(slip_excursions == doctest::Approx(cycles).epsilon(0.35));
    CHECK(mu_max <= sf.mu_peak + 1e-9);
  }
}

TEST_CASE("validation 5: a lost circuit lengthens the ABS stop as the lost braking force says") {
  const Rig rig;
  const TyreRoad sf = surface("dry_asphalt");
  const Burckhardt mu = Burckhardt::fit(sf.slip_peak, sf.mu_peak, sf.mu_slide);
  const RigResult intact = rig.run(preset("mid_sedan"), mu);
  for (const char* opts : {R"({"failed_circuit": "rear"})", R"({"split": "diagonal", "failed_circuit": "secondary"})"}) {
    CAPTURE(opts);
    const RigResult lost = rig.run(preset("mid_sedan", opts), mu);
    // Two of four equally loaded wheels brake: half the deceleration, twice the distance.
    CHECK(lost.distance_m / intact.distance_m == doctest::Approx(2.0).epsilon(0.10));
  }
}

TEST_CASE("select-low: both rear channels control on the slower rear wheel and command alike") {
  AbsParams a;
  const PerWheel<double> omega{70.0, 71.0, 60.0, 72.0};
  CHECK(abs_control_speeds(a, omega) == PerWheel<double>{70.0, 71.0, 60.0, 60.0});
  a.rear_select_low = false;
  CHECK(abs_control_speeds(a, omega) == omega);
  // Rear-left on ice slipping (0.2), rear-right on dry rolling: per wheel only rl releases, select-low both.
  const double R = 0.3, v_ref = 20.0;
  for (bool select_low : {true, false}) {
    CAPTURE(select_low);
    a.rear_select_low = select_low;
    const PerWheel<double> om{v_ref / R, v_ref / R, 0.8 * v_ref / R, v_ref / R};
    const PerWheel<double> c = abs_control_speeds(a, om);
    PerWheel<AbsChannel> ch{};
    for (int w = 0; w < kWheels; ++w) {
      ch[w].omega_prev = c[w];
      abs_tick(a, ch[w], v_ref, c[w], R, a.control_period_s);
    }
    CHECK(ch[kRL].mode == kAbsRelease);
    CHECK(ch[kRR].mode == (select_low ? kAbsRelease : kAbsApply));
    CHECK(ch[kFL].mode == kAbsApply);
  }
}

TEST_CASE("yaw-moment build-up delay: the high-mu front wheel waits until the margin has grown to the difference") {
  AbsParams a;
  a.rear_select_low = false;
  const double bar = 1e5, dp = 40 * bar, v_ref = 20.0;
  PerWheel<AbsChannel> ch{};
  PerWheel<int> valve{};
  AbsAxleState axle;
  PerWheel<double> p{10 * bar, 10 * bar + dp, 0, 0};  // fl on ice, fr on dry
  // Before the controller touches a front wheel both are free: fr applies although 40 bar above fl.
  abs_yaw_moment_delay(a, ch, p, v_ref, a.control_period_s, axle, valve);
  CHECK(valve[kFR] == kAbsApply);
  CHECK(axle.low_front == -1);
  // fl is held at 10 bar (its lock pressure); fr then holds until the margin, growing at the rate, reaches
  // the 40 bar difference: dp / rate (hand: 40 bar / 30 bar/s = 1.333 s), within one control period.
  ch[kFL].phase = ch[kFL].mode = kAbsHold;
  double t = 0;
  while (t < 5.0) {
    abs_yaw_moment_delay(a, ch, p, v_ref, a.control_period_s, axle, valve);
    CHECK(valve[kFL] == ch[kFL].mode);  // the low wheel's own command is never changed
    if (valve[kFR] == kAbsApply) break;
    CHECK(valve[kFR] == kAbsHold);
    t += a.control_period_s;
    // The low wheel's later cycles do not move the reference: a pressure peak on ice must not let fr up.
    ch[kFL].cycles = 1;
    ch[kFL].phase = ch[kFL].mode = kAbsApply;
    p[kFL] = (t < 0.3 ? 30 : 10) * bar;
  }
  CHECK(axle.low_front == kFL);
  CHECK(std::abs(t - dp / a.yaw_moment_rate_Pa_per_s) <= a.control_period_s);
  // A release the high wheel needs itself is never overridden.
  ch[kFR].mode = kAbsRelease;
  abs_yaw_moment_delay(a, ch, p, v_ref, a.control_period_s, axle, valve);
  CHECK(valve[kFR] == kAbsRelease);
  // Below the control speed the episode ends and the next one starts afresh.
  abs_yaw_moment_delay(a, ch, p, 0.5 * a.min_speed_mps, a.control_period_s, axle, valve);
  CHECK(axle.low_front == -1);
  // Both front wheels controlled in the same tick (a homogeneous surface): no delay.
  ch[kFL].phase = ch[kFR].phase = kAbsHold;
  ch[kFR].mode = kAbsApply;
  abs_yaw_moment_delay(a, ch, p, v_ref, a.control_period_s, axle, valve);
  CHECK(axle.low_front == -1);
  CHECK(valve[kFR] == kAbsApply);
  // Option off: independent front wheels.
  a.yaw_moment_delay = false;
  AbsAxleState fresh;
  ch[kFR].phase = kAbsApply;
  abs_yaw_moment_delay(a, ch, p, v_ref, a.control_period_s, fresh, valve);
  CHECK(valve[kFR] == kAbsApply);
}

TEST_CASE("abs_control split-mu, release-end and +A keys: units converted, defaults on, ranges checked") {
  auto j = read_json(source_path("tests/data/full_vehicle_stop.json"));
  const std::string path = scratch_dir("abs_keys") + "/case.json";
  const auto load = [&](const nlohmann::ordered_json& abs_control) {
    j["brakes"]["abs_control"] = abs_control;
    write_text(path, j.dump());
    return load_case(path, case_options()).vehicles[0].brakes->abs;
  };
  const AbsParams d = load(nlohmann::ordered_json::object());
  CHECK(d.rear_select_low);
  CHECK(d.yaw_moment_delay);
  CHECK(d.yaw_moment_rate_Pa_per_s == doctest::Approx(30e5));
  const AbsParams a = load({{"rear_select_low", false}, {"yaw_moment_delay", false}, {"yaw_moment_rate_bar_per_s", 45}});
  CHECK(!a.rear_select_low);
  CHECK(!a.yaw_moment_delay);
  CHECK(a.yaw_moment_rate_Pa_per_s == doctest::Approx(45e5));
  CHECK_THROWS_WITH_AS(load({{"yaw_moment_rate_bar_per_s", 0.5}}),
                       doctest::Contains("/brakes/abs_control/yaw_moment_rate_bar_per_s: expected a number in [1, 10000]"),
                       InputError);
  CHECK_THROWS_WITH_AS(load({{"rear_selectlow", true}}), doctest::Contains("did you mean \"rear_select_low\""),
                       InputError);
  // The release end and the second acceleration threshold (+A): on by default, +A 0 turns it off.
  CHECK(d.release_end_accel_mps2 == doctest::Approx(-1.0));
  CHECK(d.accel_high_threshold_mps2 == doctest::Approx(16.0));
  CHECK(d.accel_high_slip_max == doctest::Approx(0.01));
  const AbsParams off =
      load({{"release_end_accel_mps2", 10}, {"accel_high_threshold_mps2", 0}, {"accel_high_slip_max", 0.05}});
  CHECK(off.release_end_accel_mps2 == doctest::Approx(10.0));
  CHECK(off.accel_high_threshold_mps2 == 0.0);
  CHECK(off.accel_high_slip_max == doctest::Approx(0.05));
  CHECK_THROWS_WITH_AS(load({{"accel_high_slip_max", 0.6}}),
                       doctest::Contains("/brakes/abs_control/accel_high_slip_max: expected a number in [0, 0.5]"),
                       InputError);
}

// Ticks within a step (a vehicle step of several control periods, docs/brakes.md section 4).
namespace {

constexpr double kR = 0.3;  // wheel radius, m

// Wheels on a car slowing from 20 m/s at 6 m/s^2, their slip swinging about the release threshold at 6 Hz (each
// wheel in its own phase): the controller releases, holds and reapplies.
PerWheel<double> swinging_wheels(double t) {
  const double v = 20.0 - 6.0 * t;
  PerWheel<double> omega{};
  for (int w = 0; w < kWheels; ++w) omega[w] = v / kR * (1.0 - (0.14 + 0.1 * std::sin(2 * kPi * 6.0 * t + w)));
  return omega;
}

// The pedal held at 400 N from the start, the wheels at `omega` at the step's start t.
BrakeInputs inputs_at(double t, const PerWheel<double>& omega) {
  BrakeInputs in;
  in.t_s = t;
  in.pedal_force_N = 400.0;
  in.omega_radps = omega;
  in.wheel_radius_m = kR;
  return in;
}

}  // namespace

TEST_CASE("ticks within a step: five periods in one step with the speeds at the ticks given are five steps of one") {
  for (const char* lines : {"lumped", "distributed"}) {
    CAPTURE(lines);
    const BrakeModel m = compile_brakes(preset("mid_sedan", std::string(R"({"lines": ")") + lines + "\"}"));
    const double P = m.params.abs.control_period_s, H = 5 * P;
    BrakeState one, five, fine;  // one period a step, five a step, one hydraulic sub-step a step
    brakes_init(m, one), brakes_init(m, five), brakes_init(m, fine);
    BrakeOutputs o1, o5, of;
    const long subs = std::lround(P / m.dt_sub);
    int releases = 0;
    for (int step = 0; step < 150; ++step) {  // 1.5 s
      const double t = step * H;
      StepTicks ticks;
      ticks.known = 4;
      for (int k = 0; k < 4; ++k) ticks.omega_radps[k] = swinging_wheels(t + (k + 1) * P);
      REQUIRE(brakes_ticks_within(m, five, t, H) == 4);
      brakes_advance(m, five, inputs_at(t, swinging_wheels(t)), H, o5, &ticks);
      REQUIRE(ticks.count == 4);
      // The capacity's impulse against the trapezoids of the capacity at every hydraulic sub-step boundary.
      PerWheel<double> impulse{};
      for (int k = 0; k < 5; ++k) {
        for (long j = 0; j < subs; ++j) {
          const double ts = t + k * P + j * m.dt_sub;
          const PerWheel<double> before = of.torque_capacity_Nm;
          // The tick at the period's start sees the period's speeds.
          brakes_advance(m, fine, inputs_at(ts, swinging_wheels(t + k * P)), m.dt_sub, of);
          for (int w = 0; w < kWheels; ++w)
            impulse[w] += 0.5 * (before[w] + of.torque_capacity_Nm[w]) * m.dt_sub;
        }
        brakes_advance(m, one, inputs_at(t + k * P, swinging_wheels(t + k * P)), P, o1);
        if (k > 0) CHECK(ticks.valve[k - 1] == one.abs.valve);
      }
      for (int w = 0; w < kWheels; ++w) {
        CHECK(five.p_wheel[w] == one.p_wheel[w]);  // the same bits
        CHECK(o5.p_wheel_Pa[w] == o1.p_wheel_Pa[w]);
        CHECK(ticks.step_impulse_Nms[w] == doctest::Approx(impulse[w]).epsilon(1e-12).scale(1e-9));
        releases += five.abs.channel[w].phase == kAbsRelease;
      }
      CHECK(five.abs.valve == one.abs.valve);
      CHECK(five.abs.ref.v_mps == one.abs.ref.v_mps);
    }
    CHECK(five.abs.engaged);
    CHECK(releases > 20);  // the controller did cycle
  }
}

TEST_CASE("ticks within a step: unknown speeds are each wheel carried on under its held torque and Coulomb brake") {
  const BrakeModel m = compile_brakes(preset("mid_sedan", R"({"lines": "lumped", "abs_control": {"rear_select_low": false}})"));
  // Below the control's cut-off speed the valves stay open (the pressures stay as they are) while the channels still
  // read every tick's speed.
  const double P = m.params.abs.control_period_s, H = 5 * P, I = 1.2, v = 0.5 * m.params.abs.min_speed_mps;
  BrakeState s;
  brakes_init(m, s);
  BrakeOutputs out;
  const PerWheel<double> rolling{v / kR, v / kR, v / kR, v / kR};
  for (int step = 0; step < 5000; ++step) {  // 10 s at a held pedal: the pressures settle
    BrakeInputs in = inputs_at(step * P, rolling);
    in.pedal_force_N = 60.0;
    brakes_advance(m, s, in, P, out);
  }
  const PerWheel<double> C = out.torque_capacity_Nm;
  REQUIRE(C[kFL] > 100.0);
  // fl rolls against 0.9 of its brake's capacity, fr with twice it; rl is held and stays so under half, rr is held
  // and breaks free under twice.
  BrakeInputs in = inputs_at(5000 * P, {v / kR, v / kR, 0.0, 0.0});
  in.pedal_force_N = 60.0;
  in.spin_inertia_kgm2 = {I, I, I, I};
  in.wheel_torque_Nm = {0.9 * C[kFL], 2.0 * C[kFR], 0.5 * C[kRL], 2.0 * C[kRR]};
  StepTicks ticks;  // none known
  brakes_advance(m, s, in, H, out, &ticks);
  REQUIRE(ticks.count == 4);
  for (int w = 0; w < kWheels; ++w) {
    CAPTURE(w);
    CHECK(out.torque_capacity_Nm[w] == doctest::Approx(C[w]).epsilon(1e-6));  // the capacity held still
    const double rate = (in.wheel_torque_Nm[w] - C[w]) / I;                   // spin acceleration, rad/s^2
    const double last = w == kRL ? 0.0 : in.omega_radps[w] + rate * 4 * P;    // at the last tick
    CHECK(s.abs.channel[w].omega_prev == doctest::Approx(last).epsilon(1e-9));
    if (w != kRL) CHECK(last != doctest::Approx(in.omega_radps[w]).epsilon(1e-3));  // the speeds did move
    CHECK(s.abs.channel[w].accel_mps2 == doctest::Approx(w == kRL ? 0.0 : rate * kR).epsilon(1e-6));
  }
}

TEST_CASE("ticks within a step again: the same valves keep the hydraulics and take the new controller state") {
  const BrakeModel m = compile_brakes(preset("mid_sedan", R"({"lines": "lumped"})"));
  const double P = m.params.abs.control_period_s, H = 5 * P;
  const auto known = [&](double t) {
    StepTicks ticks;
    ticks.known = 4;
    for (int k = 0; k < 4; ++k) ticks.omega_radps[k] = swinging_wheels(t + (k + 1) * P);
    return ticks;
  };
  BrakeState s;
  brakes_init(m, s);
  BrakeOutputs out;
  for (int step = 0; step < 50; ++step) {  // 0.5 s of the swinging wheels: the controller is cycling
    StepTicks ticks = known(step * H);
    brakes_advance(m, s, inputs_at(step * H, swinging_wheels(step * H)), H, out, &ticks);
  }
  const double t = 50 * H;
  const BrakeInputs in = inputs_at(t, swinging_wheels(t));
  StepTicks taken = known(t);
  const BrakeState start = s;
  brakes_advance(m, s, in, H, out, &taken);
  REQUIRE(start.abs.engaged);
  // Speeds a little off: the same valves; the controller state is then what a step with them from the start gives.
  StepTicks near = taken;
  for (int k = 0; k < 4; ++k)
    for (int w = 0; w < kWheels; ++w) near.omega_radps[k][w] += 1e-3 * (k + 1);
  BrakeState redone = start, kept = s;
  BrakeOutputs redone_out, kept_out = out;
  StepTicks redone_ticks = near;
  brakes_advance(m, redone, in, H, redone_out, &redone_ticks);
  REQUIRE(redone_ticks.valve == taken.valve);
  CHECK(brakes_retick(m, start, in, H, near, kept, kept_out));
  for (int w = 0; w < kWheels; ++w) {
    CHECK(kept.abs.channel[w].omega_prev == redone.abs.channel[w].omega_prev);
    CHECK(kept.abs.channel[w].accel_mps2 == redone.abs.channel[w].accel_mps2);
    CHECK(kept.abs.channel[w].phase_time == redone.abs.channel[w].phase_time);
    CHECK(kept.p_wheel[w] == s.p_wheel[w]);  // the hydraulics stand
    CHECK(kept_out.slip[w] == redone_out.slip[w]);
  }
  CHECK(kept.abs.ref.v_mps == redone.abs.ref.v_mps);
  CHECK(kept.abs.ref.decel_mps2 == redone.abs.ref.decel_mps2);
  CHECK(kept.abs.ticks == redone.abs.ticks);
  CHECK(kept_out.reference_speed_mps == redone_out.reference_speed_mps);
  // Wheels stopped at the ticks: slip 1, a release where the step applied or held; nothing changes.
  StepTicks locked = taken;
  for (int k = 0; k < 4; ++k) locked.omega_radps[k] = {0.0, 0.0, 0.0, 0.0};
  BrakeState unchanged = s;
  BrakeOutputs unchanged_out = out;
  CHECK_FALSE(brakes_retick(m, start, in, H, locked, unchanged, unchanged_out));
  CHECK(unchanged.abs.ref.v_mps == s.abs.ref.v_mps);
  CHECK(unchanged.abs.valve == s.abs.valve);
  CHECK(unchanged_out.reference_speed_mps == out.reference_speed_mps);
}
