// Full-vehicle validations that need the whole car: ABS stops (issue 5, validation 7), a lost brake circuit
// (issue 5, validation 5) and the TB11 impact on the concrete parapet (issue 6, validation 5). Cases are built
// from tests/data/full_vehicle_stop.json with the varied keys set in code.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "crashsim/sim.h"
#include "crashsim/tyre.h"
#include "crashsim/units.h"
#include "abs_cycles.h"
#include "support.h"

using namespace crashsim;
using namespace crashsim::test;

namespace {

constexpr double kControlMinSpeed_mps = 10.0 / 3.6;  // "no wheel locks above 10 km/h"

struct StopSetup {
  std::string preset = "compact_car";
  std::string surface = "dry_asphalt";
  bool stop_at_rest = true;
  double after_rest_s = 0;  // with stop_at_rest false: run this long past the stop's expected time
  double speed_kmh = 100;
  bool abs = true;
  double steering_wheel_deg = 0;  // step input 0.5 s after brake-on
  std::string failed_circuit;     // "" none
  bool rear_select_low = true, yaw_moment_delay = true;
  bool split_mu = false;          // ice under the left wheels (y > 0), the surface under the right ones
  bool lumped_lines = false;
  double dt_s = 5e-4;
};

struct SurfacePeak { double peak, slide; };

// Sample index where the speed first falls below v (after brake-on), or -1.
int first_below(const VehicleResults& r, double v) {
  for (size_t i = 0; i < r.samples.size(); ++i)
    if (r.samples[i].t_s > r.totals.brake_on_t_s && r.samples[i].speed_mps < v) return static_cast<int>(i);
  return -1;
}

// Mean deceleration while the speed falls from hi to lo (m/s), from the crossing times.
double mean_decel(const VehicleResults& r, double hi, double lo) {
  const int a = first_below(r, hi), b = first_below(r, lo);
  REQUIRE(a >= 0);
  REQUIRE(b > a);
  return (r.samples[a].speed_mps - r.samples[b].speed_mps) / (r.samples[b].t_s - r.samples[a].t_s);
}

// Control cycles (AbsCycleCounter) per second of wheel w while the speed is in [lo, hi) m/s and the wheel is under
// control (from its first release on): the pressure build-up before it is no cycle. From 100 km/h it takes 0.19 s
// of the 1.3 s to 50 km/h on dry; counted from brake-on it diluted the front wheels' 5 cycles to 3.8 per second
// once the hydraulics followed the pedal within the step (session 12: before, the build-up lagged by dt / 2).
double cycles_per_s(const VehicleResults& r, int w, double hi, double lo) {
  AbsCycleCounter counter;
  double t = 0;
  bool controlled = false;
  for (size_t i = 1; i < r.samples.size(); ++i) {
    const Sample& s = r.samples[i];
    const int before = counter.cycles;
    counter.add(s.w[w].abs_mode);
    controlled = controlled || (s.t_s > r.totals.brake_on_t_s && s.w[w].abs_mode == kAbsRelease);
    if (!controlled || s.speed_mps < lo || s.speed_mps >= hi) counter.cycles = before;
    else t += s.t_s - r.samples[i - 1].t_s;
  }
  REQUIRE(t > 0);
  return counter.cycles / t;
}

SurfacePeak surface_mu(const std::string& name) {
  const auto s = read_json(source_path("assets/surfaces.json"))["surfaces"][name];
  return {s["mu_long_peak"].get<double>(), s["mu_long_slide"].get<double>()};
}

Results run_stop(const StopSetup& c, Model* model_out = nullptr) {
  auto j = read_json(source_path("tests/data/full_vehicle_stop.json"));
  j["vehicle"]["preset"] = c.preset;
  j["road"]["surface"] = c.surface;
  j["simulation"]["stop_at_rest"] = c.stop_at_rest;
  const double v = c.speed_kmh / 3.6;
  j["road"]["length_m"] = std::max(150.0, 1.5 * v * v / (2 * 0.07 * kGravity) + 30);
  j["initial"]["speed_kmh"] = c.speed_kmh;
  j["brakes"]["abs"] = c.abs;
  j["simulation"]["dt_s"] = c.dt_s;
  if (!c.stop_at_rest) j["simulation"]["duration_s"] = 0.5 + v / 5.0 + c.after_rest_s;
  j["simulation"]["output_hz"] = std::min(1000.0, 1.0 / c.dt_s);
  if (!c.failed_circuit.empty()) j["brakes"]["failed_circuit"] = c.failed_circuit;
  if (c.lumped_lines) j["brakes"]["lines"] = "lumped";
  j["brakes"]["abs_control"]["rear_select_low"] = c.rear_select_low;
  j["brakes"]["abs_control"]["yaw_moment_delay"] = c.yaw_moment_delay;
  if (c.split_mu) {
    const double length = j["road"]["length_m"].get<double>();
    nlohmann::ordered_json patch;
    patch["surface"] = "ice";
    patch["polygon_m"] = {{0, 0}, {length, 0}, {length, 20}, {0, 20}};
    j["road"]["patches"] = nlohmann::ordered_json::array({patch});
  }
  if (c.steering_wheel_deg != 0)
    j["driver"]["steer"] = {{{"t_s", 0.7}, {"steering_wheel_deg", 0}},
                            {{"t_s", 0.9}, {"steering_wheel_deg", c.steering_wheel_deg}}};
  const std::string dir = scratch_dir("full_vehicle");
  const std::string path = dir + "/case.json";
  write_text(path, j.dump(2));
  Model m = load_case(path, case_options());
  if (model_out) *model_out = m;
  return simulate(m);
}

// Stop at constant tyre friction mu plus the car's own resistances: a = (mu + f_rr) g + k v^2 with
// k = rho CdA / (2 m), integrated in closed form: s = ln(1 + k v0^2 / a0) / (2 k). (On ice drag and rolling
// resistance are a third of the friction, so v^2 / (2 mu g) alone would be 25 % long.)
double ideal_stop(const Model& m, double v0, double mu) {
  const double a0 = (mu + m.vehicles[0].params().rolling_resistance) * kGravity;
  const double k = 0.5 * 1.2 * m.vehicles[0].params().drag_area_m2 / m.vehicles[0].params().total_mass_kg();
  return std::log1p(k * v0 * v0 / a0) / (2 * k);
}

double stop_distance(const Results& r) {
  REQUIRE(r.vehicles[0].totals.stop_t_s > 0);
  return r.vehicles[0].totals.stop_path_m - r.vehicles[0].totals.path_at_brake_m;
}

struct AbsStats {
  double mean_slip = 0, cycles_per_s = 0, max_slip = 0;
  int samples = 0;
};

// Over the control phase (ABS engaged, faster than 10 km/h), per wheel.
AbsStats abs_stats(const Results& r, int w) {
  AbsStats st;
  double t0 = -1, t1 = -1, sum = 0;
  AbsCycleCounter counter;
  for (const Sample& s : r.vehicles[0].samples) {
    const int mode = s.w[w].abs_mode;
    if (t0 < 0 && mode != kAbsApply) t0 = s.t_s;
    if (t0 < 0 || s.speed_mps < kControlMinSpeed_mps) continue;
    t1 = s.t_s;
    sum += s.w[w].slip;
    st.max_slip = std::max(st.max_slip, s.w[w].slip);
    ++st.samples;
    counter.add(mode);
  }
  REQUIRE(st.samples > 0);
  st.mean_slip = sum / st.samples;
  st.cycles_per_s = counter.cycles / (t1 - t0);
  return st;
}

// The pressure builds up from brake-on to the first release (the lock level): deceleration rising about linearly
// over that time costs v0 t / 2 more (2-3 m, a larger share of the stop at higher friction).
double application_s(const Results& r) {
  for (const Sample& smp : r.vehicles[0].samples)
    for (int w = 0; w < kWheels; ++w)
      if (smp.w[w].abs_mode == static_cast<int>(kAbsRelease)) return smp.t_s - r.vehicles[0].totals.brake_on_t_s;
  FAIL("no ABS release");
  return 0;
}

double max_slip_above(const Results& r, double speed_mps) {
  double m = 0;
  for (const Sample& s : r.vehicles[0].samples)
    if (s.speed_mps > speed_mps)
      for (int w = 0; w < kWheels; ++w) m = std::max(m, s.w[w].slip);
  return m;
}

}  // namespace

TEST_CASE("ABS from 100 km/h, dry, wet and ice: no locks, slip and cycling bounded, near the ideal stop") {
  for (const std::string surface : {"dry_asphalt", "wet_asphalt", "ice"}) {
    CAPTURE(surface);
    const SurfacePeak mu = surface_mu(surface);
    StopSetup c;
    c.surface = surface;
    Model model;
    const Results r = run_stop(c, &model);
    REQUIRE(r.end_reason == EndReason::rest);
    CHECK(max_slip_above(r, kControlMinSpeed_mps) < 0.9);
    for (int w = 0; w < kWheels; ++w) {
      CAPTURE(w);
      const AbsStats st = abs_stats(r, w);
      MESSAGE(surface << " wheel " << w << ": mean slip " << st.mean_slip << ", cycles/s " << st.cycles_per_s);
      CHECK(st.mean_slip >= 0.05);
      CHECK(st.mean_slip <= 0.3);
      CHECK(st.cycles_per_s >= 4);
      CHECK(st.cycles_per_s <= 15);
    }
    const double ideal = ideal_stop(model, 100 / 3.6, mu.peak);
    const double t_apply = application_s(r);
    const double ideal_applied = ideal + 0.5 * (100 / 3.6) * t_apply;
    const double d = stop_distance(r);
    MESSAGE(surface << ": application " << t_apply << " s, ideal with it " << ideal_applied << " m");
    CHECK(d >= ideal);  // nothing brakes above the peak
    CHECK(d <= 1.10 * ideal_applied);
    // Both rear wheels see the same mu, so select-low and the yaw-moment delay should hardly matter here.
    StopSetup per_wheel = c;
    per_wheel.rear_select_low = per_wheel.yaw_moment_delay = false;
    const double d_per_wheel = stop_distance(run_stop(per_wheel));
    MESSAGE(surface << ": stop with select-low and delay " << d << " m, wheels individually " << d_per_wheel << " m");
    CHECK(d <= 1.03 * d_per_wheel);
    c.abs = false;
    const Results locked = run_stop(c);
    MESSAGE(surface << ": ABS stop " << d << " m, ideal " << ideal << " m, locked " << stop_distance(locked) << " m");
    CHECK(d < stop_distance(locked));
  }
}

// Issue 15. The hydraulics run on their own clock (control period / k, whatever dt) and the controller ticks at
// t = k P, so the brakes' discretisation does not move with dt; what remains is the threshold decisions: from one
// step to the next a hold or a release flips by a tick, and the stop scatters by about +-0.3 % with no trend down
// to 0.0625 ms (session 11, compact_car dry: 36.47, 36.58, 36.67, 36.58, 36.64 m at 0.25, 0.2, 0.125, 0.1,
// 0.0625 ms). Below that the decisions settle (36.589 and 36.590 m at 0.03125 and 0.015625 ms), so the reference is
// the 0.03125 ms run; a single 0.125 ms run is one draw from the scatter (+0.2 % off the settled value).
TEST_CASE("ABS stop from 100 km/h converges in the step: 2, 1 and 0.5 ms within 0.5 % of the settled stop") {
  // The brakes advance first and hand the vehicle the torque capacity; taking it at the start or the end of the
  // step would shift every ABS cycle by dt, a first-order error (2.8 % at 2 ms, 1.1 % at 1 ms); the mean of
  // both is centred.
  StopSetup c;
  c.dt_s = 3.125e-5;
  const double reference = stop_distance(run_stop(c));
  c.dt_s = 1.5625e-5;
  CHECK(std::abs(stop_distance(run_stop(c)) - reference) < 0.001 * reference);
  for (double dt : {2e-3, 1e-3, 5e-4}) {
    CAPTURE(dt);
    c.dt_s = dt;
    const double d = stop_distance(run_stop(c));
    MESSAGE("ABS stop at dt " << dt << " s: " << d << " m, at 0.03125 ms " << reference << " m");
    CHECK(std::abs(d - reference) < 0.005 * reference);
  }
}

// Steps of several control periods (docs/brakes.md section 4): the ticks within a step first see each wheel carried
// on under held torques, then are taken again with the speeds from the step's two ends. Sweeps run lumped lines.
TEST_CASE("ABS stops at steps of several control periods: 4 to 10 ms within 1.5 % of the settled stop") {
  StopSetup c;
  c.lumped_lines = true;
  c.dt_s = 2.5e-4;
  const double reference = stop_distance(run_stop(c));
  for (double dt : {2e-3, 4e-3, 6e-3, 8e-3, 1e-2}) {
    CAPTURE(dt);
    c.dt_s = dt;
    const double d = stop_distance(run_stop(c));
    MESSAGE("ABS stop, lumped lines, at dt " << dt << " s: " << d << " m, at 0.25 ms " << reference << " m");
    CHECK(std::abs(d - reference) < 0.015 * reference);
  }
  // Locked wheels: the vehicle's and the path's discretisation alone (the path by the end speed of each step, the
  // rectangle rule, was 0.5 % short at 10 ms).
  c.abs = false;
  c.dt_s = 2.5e-4;
  const double locked = stop_distance(run_stop(c));
  c.dt_s = 1e-2;
  const double coarse = stop_distance(run_stop(c));
  MESSAGE("locked stop at 10 ms: " << coarse << " m, at 0.25 ms " << locked << " m");
  CHECK(std::abs(coarse - locked) < 0.001 * locked);
}

TEST_CASE("With ABS the car stays steerable while braking; with locked wheels it does not") {
  // 90 deg at the steering wheel (5.6 deg at the road wheels), 0.5 s after brake-on, from 80 km/h.
  for (const std::string surface : {"dry_asphalt", "wet_asphalt", "ice"}) {
    CAPTURE(surface);
    StopSetup c;
    c.surface = surface;
    c.speed_kmh = 80;
    c.steering_wheel_deg = 90;
    const Results abs_steered = run_stop(c);
    // On ice the steered car stays steerable for the whole 25 s stop and, held at 90 deg, turns off the 40 m
    // test road to the left before it stops (with select-low the rear keeps the reference speed up, so the ABS
    // no longer drops out into locked wheels in this turn): leaving it to the left is the steering's effect.
    const bool left_as_steered = surface == "ice" && abs_steered.end_reason == EndReason::left_road;
    REQUIRE((abs_steered.end_reason == EndReason::rest || left_as_steered));
    const double turn_abs = abs_steered.vehicles[0].samples.back().yaw_rad - abs_steered.vehicles[0].samples.front().yaw_rad;
    CAPTURE(turn_abs);
    CHECK(turn_abs > 5.0 * kPi / 180);  // turns left, as steered
    CHECK(abs_steered.vehicles[0].samples.back().y_m > 1.0);
    if (surface == "ice") continue;  // locked, the sliding car slowly swaps ends on ice (docs/vehicle.md)
    c.abs = false;
    const Results locked_steered = run_stop(c);
    const double turn_locked = locked_steered.vehicles[0].samples.back().yaw_rad - locked_steered.vehicles[0].samples.front().yaw_rad;
    CAPTURE(turn_locked);
    MESSAGE(surface << ": heading change ABS " << turn_abs << " rad, locked " << turn_locked << " rad");
    CHECK(std::abs(turn_locked) < 0.1 * turn_abs);
    CHECK(std::abs(locked_steered.vehicles[0].samples.back().y_m) < 0.1 * abs_steered.vehicles[0].samples.back().y_m);
  }
}

struct YawResponse {
  double heading_window = 0, drift_window = 0, heading_max = 0;  // rad, m, rad
};

// Largest |heading| and largest lateral offset of a wheel's contact point up to window_s after brake-on, and the
// largest |heading| of the run.
YawResponse yaw_response(const Results& r, double window_s) {
  YawResponse y;
  const Sample& s0 = r.vehicles[0].samples.front();
  for (const Sample& s : r.vehicles[0].samples) {
    const double psi = std::abs(s.yaw_rad - s0.yaw_rad);
    y.heading_max = std::max(y.heading_max, psi);
    if (s.t_s > r.vehicles[0].totals.brake_on_t_s + window_s) continue;
    y.heading_window = std::max(y.heading_window, psi);
    for (int w = 0; w < kWheels; ++w) y.drift_window = std::max(y.drift_window, std::abs(s.w[w].y_m - s0.w[w].y_m));
  }
  return y;
}

TEST_CASE("Split-mu ABS stop, steering held straight: select-low and yaw-moment delay keep the car straight") {
  // 80 km/h, ice under the left wheels, dry asphalt under the right ones. Yaw-moment estimate (compact car,
  // front wheel load Fz_f ~ 3.6 kN, rear ~ 1.9 kN under braking): wheels controlled one by one brake at their own
  // peaks, dFx = (0.9 - 0.1) Fz per axle, M = dFx_f t_f / 2 + dFx_r t_r / 2 ~ 2.1 + 1.1 kNm, more than the only
  // side force left at the rear (the ice wheel's 0.1 Fz_r b ~ 0.3 kNm; the dry rear wheel brakes at its peak):
  // the car spins. With select-low the dry rear wheel brakes at the ice level and keeps ~0.9 Fz_r of side force
  // (0.9 Fz_r b ~ 2.6 kNm), more than even the full front moment, and the delay lets that moment grow only at
  // the build-up rate: no spin, and within the driver's reaction time (1 s, about the 0.75-1.5 s that Green
  // 2000 reports for braking responses) the heading stays below 10 deg and the car inside its lane (a 3.5 m lane
  // leaves (3.5 - track) / 2 = 1.0 m on either side).
  // The yaw this builds up depends on the phase of the ABS cycles on the two sides: in the first second it
  // reads 9.7, 11.2, 7.9 and 8.2 deg at steps of 1, 0.5, 0.25 and 0.125 ms, so this runs at 0.25 ms.
  constexpr double kWindow_s = 1.0, kLaneRoom_m = 1.0;
  StopSetup c;
  c.speed_kmh = 80;
  c.split_mu = true;
  c.dt_s = 2.5e-4;
  Model m;
  const Results both = run_stop(c, &m);
  c.rear_select_low = c.yaw_moment_delay = false;
  const Results individual = run_stop(c);
  c.abs = false;
  const Results locked = run_stop(c);
  const YawResponse y = yaw_response(both, kWindow_s), y0 = yaw_response(individual, kWindow_s);
  const double deg = kDegPerRad;
  MESSAGE("split-mu, select-low + delay: heading " << y.heading_window * deg << " deg and drift " << y.drift_window
          << " m in the first " << kWindow_s << " s, max heading " << y.heading_max * deg << " deg, stop "
          << stop_distance(both) << " m");
  MESSAGE("split-mu, wheels individually: heading " << y0.heading_window * deg << " deg and drift " << y0.drift_window
          << " m, max heading " << y0.heading_max * deg << " deg, stop " << stop_distance(individual) << " m; locked "
          << stop_distance(locked) << " m, max heading " << yaw_response(locked, kWindow_s).heading_max * deg << " deg");
  REQUIRE(both.end_reason == EndReason::rest);
  CHECK(y.heading_window < 10 / deg);
  CHECK(y.drift_window < kLaneRoom_m);
  CHECK(y.heading_max < 90 / deg);  // no spin
  // Controlled wheel by wheel the same car yaws past the bound within the window and spins.
  CHECK(y0.heading_window > 20 / deg);
  CHECK(y0.drift_window > kLaneRoom_m);
  CHECK(y0.heading_max > 90 / deg);
  // Select-low gives both rear wheels the same pressure, hence the same brake torque and, on average, the same
  // braking force; wheel by wheel the dry one brakes about mu_hi / mu_lo = 9 times harder (equal loads).
  const auto rear_ratio = [&](const Results& r) {
    double fl = 0, fr = 0;
    for (const Sample& s : r.vehicles[0].samples)
      if (s.t_s > r.vehicles[0].totals.brake_on_t_s + 0.2 && s.t_s < r.vehicles[0].totals.brake_on_t_s + kWindow_s)
        fl += s.w[kRL].fx_N, fr += s.w[kRR].fx_N;
    return fr / fl;
  };
  MESSAGE("rear braking force dry / ice: select-low " << rear_ratio(both) << ", individual " << rear_ratio(individual));
  CHECK(rear_ratio(both) < 1.5);
  CHECK(rear_ratio(individual) > 4.0);
  // The price, while the wheels are still on their sides (the window): an upper bound on the deceleration,
  // the dry front wheel at mu_hi and the other three at mu_lo, loads with the pitch transfer m a h / L,
  //   m a = (mu_hi + mu_lo) m (g a_r + a h) / (2 L) + mu_lo m (g a_f - a h) / L
  //   =>  a = g ((mu_hi + mu_lo) a_r / 2 + mu_lo a_f) / (L - (mu_hi - mu_lo) h / 2),
  // plus rolling resistance and drag at the initial speed; wheel by wheel the car brakes harder than that.
  const SurfacePeak hi = surface_mu("dry_asphalt"), lo = surface_mu("ice");
  const VehicleParams& p = m.vehicles[0].params();
  const double L = p.cg_to_front_axle_m + p.cg_to_rear_axle_m;
  const double h = (p.body_mass_kg * p.cg_height_m + (p.axle_mass_kg[0] + p.axle_mass_kg[1]) * p.wheel_radius_m) /
                   p.total_mass_kg();
  const double v0 = 80 / 3.6;
  const double a_bound = kGravity * ((hi.peak + lo.peak) * p.cg_to_rear_axle_m / 2 + lo.peak * p.cg_to_front_axle_m) /
                             (L - (hi.peak - lo.peak) * h / 2) +
                         p.rolling_resistance * kGravity + 0.5 * 1.2 * p.drag_area_m2 * v0 * v0 / p.total_mass_kg();
  const auto mean_decel = [&](const Results& r) {
    const double t0 = r.vehicles[0].totals.brake_on_t_s + 0.3, t1 = r.vehicles[0].totals.brake_on_t_s + kWindow_s;
    double v_start = 0, v_end = 0;
    for (const Sample& s : r.vehicles[0].samples) {
      if (s.t_s <= t0) v_start = s.speed_mps;
      if (s.t_s <= t1) v_end = s.speed_mps;
    }
    return (v_start - v_end) / (t1 - t0);
  };
  MESSAGE("mean deceleration in the window: select-low " << mean_decel(both) << " m/s2 (bound " << a_bound
          << "), individual " << mean_decel(individual) << " m/s2");
  CHECK(mean_decel(both) <= a_bound);
  CHECK(mean_decel(individual) > a_bound);
  // Over the whole stop the locked car spins and slides farther.
  CHECK(stop_distance(both) < stop_distance(locked));
}

TEST_CASE("A lost circuit: the stop grows as the remaining axle's share of the load says") {
  const SurfacePeak mu = surface_mu("dry_asphalt");
  const double v = 100 / 3.6;
  // Front/rear split, one circuit lost: the other axle alone brakes at its friction limit, its load changed by
  // the pitch transfer m a h / L (h the whole car's CG height, a_f / a_r the CG to front / rear axle):
  //   rear only:  a = mu (m g a_f - m a h) / (m L)  =>  a = mu g a_f / (L + mu h)
  //   front only: a = mu (m g a_r + m a h) / (m L)  =>  a = mu g a_r / (L - mu h)
  for (const std::string lost : {"front", "rear"}) {
    CAPTURE(lost);
    StopSetup c;
    c.failed_circuit = lost;
    Model m;
    const Results r = run_stop(c, &m);
    REQUIRE(r.end_reason == EndReason::rest);
    const VehicleParams& p = m.vehicles[0].params();
    const double L = p.cg_to_front_axle_m + p.cg_to_rear_axle_m;
    const double h = (p.body_mass_kg * p.cg_height_m +
                      (p.axle_mass_kg[0] + p.axle_mass_kg[1]) * p.wheel_radius_m) / p.total_mass_kg();
    const double a = lost == "front" ? mu.peak * kGravity * p.cg_to_front_axle_m / (L + mu.peak * h)
                                     : mu.peak * kGravity * p.cg_to_rear_axle_m / (L - mu.peak * h);
    // Plus the pressure build-up from brake-on to the first release, as in the full car's ABS stop above.
    const double applied = v * v / (2 * a) + 0.5 * v * application_s(r);
    MESSAGE(lost << " circuit lost: stop " << stop_distance(r) << " m, expected " << applied << " m");
    CHECK(stop_distance(r) >= applied * 0.97);  // resistances help a little (~3 %)
    CHECK(stop_distance(r) <= applied * 1.10);  // the full car's bound above
    CHECK(stop_distance(r) > 1.4 * ideal_stop(m, v, mu.peak));
  }
}

TEST_CASE("TB11 into the concrete parapet: ASI and THIV in the range published for rigid concrete barriers") {
  // Published TB11 (900 kg, 100 km/h, 20 deg) on rigid concrete: ASI about 1.3-2.0 (issue 6), class B
  // (ASI <= 1.4) for a slipform STEP barrier and a precast New Jersey barrier (sources in assets/guardrails.json);
  // THIV within the standard's 33 km/h for classes A-C.
  const Model m = load_case(source_path("cases/standards/tb11_concrete_parapet.json"), case_options());
  REQUIRE(m.vehicles[0].params().total_mass_kg() == doctest::Approx(900));
  const Results r = simulate(m);
  REQUIRE(!r.vehicles[0].impacts.empty());
  const Impact& i = r.vehicles[0].impacts.front();
  MESSAGE("TB11: ASI " << i.asi << ", THIV " << i.thiv_mps * 3.6 << " km/h, crush " << i.max_penetration_m << " m");
  CHECK(i.speed_mps == doctest::Approx(100 / 3.6).epsilon(0.02));
  CHECK(i.angle_rad == doctest::Approx(20 * kPi / 180).epsilon(0.02));
  CHECK(i.asi >= 1.3);
  CHECK(i.asi <= 2.0);
  CHECK(i.thiv_mps * 3.6 <= 33.0);
  CHECK(i.in_exit_box);
}

TEST_CASE("Published stopping distances: ABS from 100 km/h on dry asphalt in 33-40 m for every preset, locked "
          "slides at the locked-wheel friction") {
  // ADAC brake tests (assets/surfaces.json): 36.4 m on average over about 500 current cars, good cars 31-35 m,
  // vans 40-48 m. The locked slide is the reconstruction number: v^2 / (2 mu_slide g) with the car's own drag.
  const SurfacePeak mu = surface_mu("dry_asphalt");
  for (const std::string preset : {"compact_car", "mid_sedan", "suv"}) {
    CAPTURE(preset);
    StopSetup c;
    c.preset = preset;
    Model model;
    const double abs_stop = stop_distance(run_stop(c, &model));
    c.abs = false;
    const VehicleResults locked = run_stop(c).vehicles[0];
    // From the first lock on, the car slides: its speed there and the distance left.
    const int i = first_below(locked, 1e9);
    int lock = -1;
    for (size_t k = i; k < locked.samples.size() && lock < 0; ++k)
      if (locked.samples[k].w[kFL].slip > 0.95 && locked.samples[k].w[kRL].slip > 0.95) lock = static_cast<int>(k);
    REQUIRE(lock > 0);
    const Sample& s = locked.samples[lock];
    const double path_at_lock = s.x_m - locked.samples.front().x_m;
    const double slide = locked.samples.back().x_m - locked.samples.front().x_m - path_at_lock;
    const double ideal_slide = ideal_stop(model, s.speed_mps, mu.slide);
    MESSAGE(preset << ": ABS stop " << abs_stop << " m; locked slide " << slide << " m from " << s.speed_mps * 3.6
                   << " km/h, v^2/(2 mu_slide g) with drag " << ideal_slide << " m");
    CHECK(abs_stop >= 33.0);
    CHECK(abs_stop <= 40.0);
    CHECK(std::abs(slide - ideal_slide) < 0.02 * ideal_slide);
  }
}

// Deceleration 30->10 over 80->50 km/h and control cycles per second of each wheel in 100-50, 50-30 and 30-10 km/h, of
// a mid_sedan ABS stop from 100 km/h on `surface`.
struct LowSpeedAbs {
  double ratio = 0;
  std::array<PerWheel<double>, 3> rate{};  // per band
};
LowSpeedAbs low_speed_abs(const std::string& surface) {
  StopSetup c;
  c.preset = "mid_sedan";
  c.surface = surface;
  const VehicleResults r = run_stop(c).vehicles[0];
  LowSpeedAbs l;
  const double high = mean_decel(r, 80 / 3.6, 50 / 3.6), low = mean_decel(r, 30 / 3.6, 10 / 3.6);
  l.ratio = low / high;
  MESSAGE(surface << ": deceleration 80->50 km/h " << high << " m/s^2, 30->10 km/h " << low << " m/s^2 (" << l.ratio
                  << ")");
  const std::array<std::pair<double, double>, 3> bands{{{100.0, 50.0}, {50.0, 30.0}, {30.0, 10.0}}};
  for (int b = 0; b < 3; ++b)
    for (int w = 0; w < kWheels; ++w) {
      l.rate[b][w] = cycles_per_s(r, w, bands[b].first / 3.6, bands[b].second / 3.6);
      MESSAGE(surface << " " << bands[b].first << "-" << bands[b].second << " km/h wheel " << w << ": "
                      << l.rate[b][w] << " cycles/s");
    }
  return l;
}

TEST_CASE("Low-speed ABS: dry, wet and packed snow keep their deceleration to 10 km/h at 4-12 control cycles per "
          "second in every band") {
  // Issue 15 item 3: with the relaxation model's damping V / (2 sigma omega) alone the wheel/tread mode rang at
  // low speed (17-25 releases/s below 30 km/h, 0.84 of the high-speed deceleration); real ABS regulates to a few
  // km/h at 5-12 control cycles per second. Until session 10 wet and snow missed the ratio (0.926, 0.881) and the rear
  // wheels cycled 3.2 and 2.8 times per second above 50 km/h; the release ended once the wheel stops decelerating
  // and the second acceleration threshold +A fixed both (docs/brakes.md section 5).
  for (const std::string surface : {"dry_asphalt", "wet_asphalt", "packed_snow"}) {
    CAPTURE(surface);
    const LowSpeedAbs l = low_speed_abs(surface);
    CHECK(l.ratio >= 0.93);
    for (int b = 0; b < 3; ++b)
      for (int w = 0; w < kWheels; ++w) {
        CAPTURE(b);
        CAPTURE(w);
        CHECK(l.rate[b][w] >= 4);
        CHECK(l.rate[b][w] <= 12);
      }
  }
}

namespace {
// The 100 km/h ABS stop of a preset, run 2 s past its expected end, and the sample of its first standstill.
struct RestRun {
  Results run;
  int rest = -1;
};
RestRun run_to_rest(const std::string& preset, double after_rest_s = 2.0, Model* model = nullptr) {
  StopSetup c;
  c.preset = preset;
  c.stop_at_rest = false;
  c.after_rest_s = after_rest_s;
  RestRun r{run_stop(c, model), -1};
  // The first standstill: below 0.02 m/s, or the velocity turning round while slower than 0.5 m/s (samples every
  // 0.5 ms; the speed can fall through the 0.02 band between two of them; the heading hardly turns in 0.5 ms).
  const auto& smp = r.run.vehicles[0].samples;
  for (size_t i = 1; i < smp.size() && r.rest < 0; ++i)
    if (smp[i].t_s > r.run.vehicles[0].totals.brake_on_t_s &&
        (smp[i].speed_mps < 0.02 || (smp[i].vx_mps * smp[i - 1].vx_mps + smp[i].vy_mps * smp[i - 1].vy_mps < 0 && smp[i].speed_mps < 0.5)))
      r.rest = static_cast<int>(i);
  REQUIRE(r.rest > 0);
  return r;
}

// How far the contacts roll back after the first standstill, the most of the four wheels.
double roll_back_m(const RestRun& rr) {
  const VehicleResults& r = rr.run.vehicles[0];
  double back = 0;
  for (size_t i = rr.rest; i < r.samples.size(); ++i)
    for (int w = 0; w < kWheels; ++w) back = std::max(back, r.samples[rr.rest].w[w].x_m - r.samples[i].w[w].x_m);
  return back;
}
}  // namespace

TEST_CASE("Coming to rest with the brakes held: no roll-back beyond 1 cm, stop at the first standstill") {
  for (const std::string preset : {"compact_car", "mid_sedan", "suv"}) {
    CAPTURE(preset);
    const RestRun rr = run_to_rest(preset);
    const Results& run = rr.run;
    const VehicleResults& r = run.vehicles[0];
    REQUIRE(r.totals.stop_t_s > 0);
    const int rest = rr.rest;
    // The stop distance is the path to the first standstill, not what the car rocks afterwards.
    double path = 0;
    for (int i = 1; i <= rest; ++i)
      path += 0.5 * (r.samples[i].speed_mps + r.samples[i - 1].speed_mps) * (r.samples[i].t_s - r.samples[i - 1].t_s);
    const double from_brake = stop_distance(run);
    CHECK(r.totals.stop_t_s == doctest::Approx(r.samples[rest].t_s).epsilon(0.002));
    CHECK(std::abs(r.totals.stop_path_m - path) < 0.01);
    const double back = roll_back_m(rr);
    MESSAGE(preset << ": stop " << from_brake << " m, roll-back of the contacts " << back * 1000 << " mm");
    CHECK(back < 0.01);
  }
}

// What the held tyres keep after rest (issue 15 item 4). The body pitches back from the stop's dive theta_0 (0.038,
// 0.040, 0.049 rad: compact_car, mid_sedan, suv; 0.051, 0.050, 0.063 before session 14's anti-dive) with every
// wheel held. The contact points keep the design wheelbase and track whatever the body's pitch and roll
// (engine/vehicle `contact_arm`: the in-plane offsets turn
// with the yaw alone), so the pitch-back moves the four contacts alike, and the rocking relaxes the tyres through
// that common displacement. Until session 11 the contacts were body points at ground level: their wheelbase grew by
// L (1 - cos theta_0) (3.0, 3.4, 6.3 mm) in the pitch-back, and each held tyre kept a self-equilibrated wind-up of
// 15-55 % of its load (front pushing back, rear forward), different left and right as the brakes' releases were
// taken one wheel after the other (engine/brakes `release_circuit`).
TEST_CASE("Coming to rest: wheelbase and track unchanged through the pitch-back, the held tyres end unloaded, left "
          "and right alike") {
  for (const std::string preset : {"compact_car", "mid_sedan", "suv"}) {
    CAPTURE(preset);
    Model model;
    const RestRun rr = run_to_rest(preset, 2.0, &model);
    const VehicleResults& r = rr.run.vehicles[0];
    const Sample &s0 = r.samples[rr.rest], &s = r.samples.back();  // rest and about 5 s later
    const VehicleParams& p = model.vehicles[0].params();
    const double L = p.cg_to_front_axle_m + p.cg_to_rear_axle_m;
    const auto wheelbase = [](const Sample& x) {
      return 0.5 * ((x.w[kFL].x_m - x.w[kRL].x_m) + (x.w[kFR].x_m - x.w[kRR].x_m));
    };
    const auto track = [](const Sample& x) { return 0.5 * ((x.w[kFL].y_m - x.w[kFR].y_m) + (x.w[kRL].y_m - x.w[kRR].y_m)); };
    REQUIRE(s0.pitch_rad > 0.03);           // the stop's dive ...
    REQUIRE(std::abs(s.pitch_rad) < 1e-3);  // ... has settled
    const double grown = wheelbase(s) - wheelbase(s0), body_points = L * (1 - std::cos(s0.pitch_rad));
    MESSAGE(preset << ": pitch at rest " << s0.pitch_rad << " rad, wheelbase grown " << grown * 1e3
                   << " mm (body points at ground level: " << body_points * 1e3 << " mm)");
    CHECK(std::abs(grown) < 0.01 * body_points);
    CHECK(std::abs(track(s) - track(s0)) < 1e-5);
    for (int w = 0; w < kWheels; ++w) {
      CAPTURE(w);
      MESSAGE(preset << " " << std::string(kWheelNames[w]) << ": fx " << s.w[w].fx_N << " N, fy " << s.w[w].fy_N << " N, load "
                     << s.w[w].fz_N << " N");
      CHECK(std::hypot(s.w[w].fx_N, s.w[w].fy_N) < 0.001 * s.w[w].fz_N);
    }
    for (int k = 0; k < 2; ++k) {  // a mirror-symmetric stop stays so
      CHECK(s.w[2 * k].fx_N == doctest::Approx(s.w[2 * k + 1].fx_N).epsilon(1e-6));
      CHECK(std::abs(s.w[2 * k].x_m - s.w[2 * k + 1].x_m) < 1e-6);
    }
  }
}

namespace {
// One second after the first standstill: every tyre's horizontal force under 2 % of its load, left as right.
void check_one_second_after_rest(const std::string& preset) {
  CAPTURE(preset);
  const RestRun rr = run_to_rest(preset);
  const VehicleResults& r = rr.run.vehicles[0];
  size_t i = rr.rest;
  while (i + 1 < r.samples.size() && r.samples[i].t_s < r.samples[rr.rest].t_s + 1.0) ++i;
  const Sample& s = r.samples[i];
  for (int w = 0; w < kWheels; ++w) {
    CAPTURE(w);
    CHECK(std::hypot(s.w[w].fx_N, s.w[w].fy_N) < 0.02 * s.w[w].fz_N);
  }
  for (int k = 0; k < 2; ++k) {  // left and right alike
    const WheelSample &l = s.w[2 * k], &rt = s.w[2 * k + 1];
    CHECK(std::abs(l.fx_N - rt.fx_N) < 0.02 * l.fz_N);
    CHECK(std::abs(l.x_m - rt.x_m) < 0.002);
  }
}
}  // namespace

// The suv failed this until session 14 (3.1 % of its loads front and rear): its body pitched 0.063 rad at the
// standstill and rocked at a damping ratio near 0.25. With the presets' anti-dive and anti-lift (brake support
// angles 5 and 10 degrees) and dampers sized for the body mode's stated ratio of 0.3 it pitches 0.049 rad and
// carries 1.5 %.
TEST_CASE("Coming to rest: one second after rest every tyre's horizontal force under 2 % of its load, left and right "
          "alike") {
  for (const char* preset : {"compact_car", "mid_sedan", "suv"}) check_one_second_after_rest(preset);
}

// A car that spun with its wheels locked and slid sideways to a stop (mid_sedan, 50 km/h, 150 deg/s). After the
// slide nothing feeds the car energy but what its treads hold: the work of the force along the rising branch of the
// curves up to where it is the sliding friction (the patch slid at mu_slide), so the mechanical energy (the treads'
// excluded) may rise by at most the sum of those at the loads of the moment the slide ends. Found in session 13: the lateral deflection was held at the peak friction's (the fore-aft
// one at the sliding friction's since session 10); the stopped car was pushed back 17 cm, rolled to 6 degrees with
// 366 J gained, and the split-mu stop without ABS never came to rest.
TEST_CASE("Sliding sideways to a stop: the treads give back no more than they hold at the sliding friction") {
  const std::string text = R"({"schema": "crashsim-case/1", "name": "spin to rest",
    "simulation": {"duration_s": 4, "dt_s": 0.0005, "output_hz": 100, "stop_at_rest": false},
    "road": {"generator": "straight", "length_m": 80, "width_m": 30, "node_spacing_m": 2, "surface": "dry_asphalt"},
    "vehicle": {"preset": "mid_sedan"},
    "initial": {"x_m": 10, "y_m": 0, "heading_deg": 0, "speed_kmh": 50, "yaw_rate_degps": 150},
    "driver": {"brake": [{"t_s": 0, "pedal_force_N": 0}, {"t_s": 0.1, "pedal_force_N": 800}]},
    "brakes": {"abs": false, "lines": "lumped"}})";
  const Model m = load_case_text(text, "spin.json", case_options());
  const VehicleParams& p = m.vehicles[0].params();
  const auto sj = read_json(source_path("assets/surfaces.json"))["surfaces"]["dry_asphalt"];
  SurfaceFriction f;
  f.mu_long_peak = sj["mu_long_peak"], f.mu_long_slide = sj["mu_long_slide"];
  f.mu_lat_peak = sj["mu_lat_peak"], f.mu_lat_slide = sj["mu_lat_slide"], f.slip_peak = sj["slip_peak"];
  const TyreCurves c = tyre_curves(f);
  const double fz_nominal = p.total_mass_kg() * kGravity / kWheels;
  // The integral of a curve (per unit load) over normalised slip from 0 to where it reaches mu_slide (midpoints).
  const auto work_to_hold = [](const FrictionCurve& curve, double mu_slide) {
    const double end = curve.rising_inverse(mu_slide);
    double sum = 0;
    for (int i = 0; i < 1000; ++i) sum += curve.value((i + 0.5) * end / 1000);
    return sum * end / 1000;
  };
  const double w_lat = work_to_hold(c.lat, f.mu_lat_slide);
  const double e_long = p.relaxation_length_long_m * f.slip_peak * work_to_hold(c.lon, f.mu_long_slide);
  // What the four treads can hold at the sliding friction, at the wheels' loads (deflection = relaxation length x
  // physical slip = relaxation length x peak slip x normalised slip).
  const auto held_energy = [&](const VehicleOutputs& o) {
    double e = 0;
    for (const WheelOutputs& w : o.wheels) {
      const double ca = cornering_stiffness_per_load(p.cornering_stiffness_per_load, p.load_sensitivity, w.fz_N, fz_nominal);
      e += w.fz_N * (p.relaxation_length_m * lateral_peak_slip(c, ca) * w_lat + e_long);
    }
    return e;
  };
  State s;
  Scratch k;
  init_state(m, s, k);
  double e0 = -1, e_max = 0, bound = 0, t0 = -1;
  bool ok = true;
  while (s.steps < std::lround(m.sim.duration_s / m.sim.dt_s) && ok) {
    ok = step(m, s, k) == StepStatus::ok;
    const VehicleOutputs& o = s.vehicles[0].vehicle_out;
    if (e0 < 0 && s.t_s > 1.0 && o.speed_mps < 0.1) e0 = o.energy_J, t0 = s.t_s, bound = held_energy(o);
    if (e0 >= 0) e_max = std::max(e_max, o.energy_J);
  }
  REQUIRE(ok);
  REQUIRE(e0 > 0);
  MESSAGE("slid to a stop at ", t0, " s; energy gained after it ", e_max - e0, " J, the treads hold at most ", bound, " J");
  CHECK(e_max - e0 < bound);
}
