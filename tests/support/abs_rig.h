// A braking rig for ABS tests and the benchmark: one body mass on four wheels, each wheel carrying a quarter
// of the weight (four quarter-cars sharing one speed), Burckhardt tyre curves. Wheels: spin inertia J,
// radius R; brake torque is Coulomb friction up to the brake system's capacity (held over a vehicle step).
#pragma once
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "abs_cycles.h"
#include "crashsim/brakes.h"

namespace crashsim::test {

// mu(s) = c1 (1 - exp(-c2 s)) - c3 s through (s_peak, mu_peak) with zero slope there, and (1, mu_slide).
struct Burckhardt {
  double c1 = 0, c2 = 0, c3 = 0;
  double operator()(double s) const {  // odd in s: a wheel turning faster than the road is pulled back
    const double a = std::min(std::abs(s), 1.0);
    const double m = c1 * (1.0 - std::exp(-c2 * a)) - c3 * a;
    return s < 0.0 ? -m : m;
  }
  static Burckhardt fit(double s_peak, double mu_peak, double mu_slide) {
    auto make = [&](double c2) {
      const double e = std::exp(-c2 * s_peak);
      Burckhardt b;
      b.c2 = c2;
      b.c1 = mu_peak / (1.0 - e - c2 * s_peak * e);
      b.c3 = b.c1 * c2 * e;
      return b;
    };
    double lo = 1.0, hi = 500.0;  // mu(1) rises with c2 (a sharper peak keeps more friction at lock)
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (make(mid)(1.0) > mu_slide ? hi : lo) = mid;
    }
    return make(0.5 * (lo + hi));
  }
};

struct TyreRoad {
  double mu_peak, mu_slide, slip_peak;
};

inline TyreRoad surface(const std::string& name) {
  std::ifstream f(std::string(CRASHSIM_SOURCE_DIR) + "/assets/surfaces.json");
  const nlohmann::json j = nlohmann::json::parse(f)["surfaces"][name];
  return {j["mu_long_peak"].get<double>(), j["mu_long_slide"].get<double>(), j["slip_peak"].get<double>()};
}

struct RigResult {
  double distance_m = 0, time_s = 0;
  double max_slip_above_10kmh = 0;   // true slip, worst wheel
  double mean_slip_control = 0;      // time and wheel average while the ABS is cycling
  double cycles_per_s = 0;           // control cycles (AbsCycleCounter) per wheel per second of control
  double control_time_s = 0;
  double volume_error = 0;           // |S x1 - stored| / (S x1) at the end
  int speed_dips = 0;                // local minima of the front-left wheel speed during control
};

struct Rig {
  double mass_kg = 1550.0, radius_m = 0.3, spin_inertia_kgm2 = 1.0;
  double v0_mps = 100.0 / 3.6, pedal_N = 500.0, pedal_ramp_s = 0.15;
  double dt_s = 5e-4;
  int wheel_substeps = 20;
  double stop_speed_mps = 0.3;
  double max_time_s = 60.0;

  template <class Probe>
  RigResult run(const BrakeParams& bp, const Burckhardt& mu, Probe&& probe) const {
    BrakeState s;
    const BrakeModel model = compile_brakes(bp);
    brakes_init(model, s);
    BrakeInputs in;
    BrakeOutputs out;
    in.wheel_radius_m = radius_m;
    const double fz = mass_kg * kGravity / kWheels;
    double v = v0_mps, x = 0.0, t = 0.0;
    PerWheel<double> omega;
    omega.fill(v0_mps / radius_m);
    RigResult r;
    PerWheel<AbsCycleCounter> counters{};
    double slip_sum = 0.0, slip_n = 0.0, prev_w = omega[0], prev_dw = 0.0;
    while (v > stop_speed_mps && t < max_time_s) {
      in.t_s = t;
      in.pedal_force_N = pedal_N * std::min(1.0, t / pedal_ramp_s);
      in.omega_radps = omega;
      in.true_speed_mps = v;
      brakes_advance(model, s, in, dt_s, out);
      for (int w = 0; w < kWheels; ++w) counters[w].add(out.abs_mode[w]);
      const double h = dt_s / wheel_substeps;
      for (int k = 0; k < wheel_substeps; ++k) {
        double fx_total = 0.0;
        for (int w = 0; w < kWheels; ++w) {
          const double fx = mu(1.0 - omega[w] * radius_m / v) * fz;
          fx_total += fx;
          // Coulomb brake: it can stop the wheel but never turn it backwards.
          omega[w] = std::max(0.0, omega[w] + h * (fx * radius_m - out.torque_capacity_Nm[w]) / spin_inertia_kgm2);
        }
        x += h * v;
        v -= h * fx_total / mass_kg;
      }
      t += dt_s;
      bool cycling = s.abs.engaged && s.abs.ref.v_mps > bp.abs.min_speed_mps;
      for (int w = 0; w < kWheels; ++w) {
        const double slip = std::clamp(1.0 - omega[w] * radius_m / v, 0.0, 1.0);
        if (v > 10.0 / 3.6 && t > pedal_ramp_s) r.max_slip_above_10kmh = std::max(r.max_slip_above_10kmh, slip);
        if (cycling) slip_sum += slip, slip_n += 1.0;
      }
      if (cycling) {
        r.control_time_s += dt_s;
        const double dw = omega[0] - prev_w;
        if (prev_dw < 0.0 && dw >= 0.0) ++r.speed_dips;
        prev_dw = dw;
      }
      prev_w = omega[0];
      probe(t, v, omega, out, s);
    }
    r.distance_m = x;
    r.time_s = t;
    r.mean_slip_control = slip_n > 0 ? slip_sum / slip_n : 0.0;
    int cycles = 0;
    for (const AbsCycleCounter& c : counters) cycles += c.cycles;
    r.cycles_per_s = r.control_time_s > 0 ? cycles / (kWheels * r.control_time_s) : 0.0;
    const double S = kPi * bp.master_bore_m * bp.master_bore_m / 4.0;
    r.volume_error = std::abs(S * s.x1 - fluid_volume_stored(model, s)) / (S * s.x1);
    return r;
  }
  RigResult run(const BrakeParams& bp, const Burckhardt& mu) const {
    return run(bp, mu, [](double, double, const PerWheel<double>&, const BrakeOutputs&, const BrakeState&) {});
  }
};

}  // namespace crashsim::test
