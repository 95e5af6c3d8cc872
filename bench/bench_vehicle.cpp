// Vehicle-only benchmark on a built road mesh (what a case drives on): simulated seconds per CPU second at the
// default step (SimSettings), heap allocations per step (support/alloc_counter.h), and the
// largest stable step for each preset. `bench_vehicle PRESET DT_S` runs the manoeuvre once (for profilers).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "alloc_counter.h"
#include "presets.h"
#include "crashsim/model.h"
#include "crashsim/road.h"
#include "crashsim/vehicle.h"

using namespace crashsim;

namespace {

// 150 m x 12 m of dry asphalt, ISO 8608 class B roughness, 2.5 % crossfall, 1 % grade: every contact query
// goes through the mesh's cell index and interpolates a sloped, uneven surface. `flat`: level and smooth (the
// peer's ground, docs/performance.md).
const RoadMesh& bench_road(bool flat = false) {
  static const auto build = [](bool level) {
    RoadSpec spec;
    spec.sections = {RoadSection{RoadSection::Kind::straight, 150, 0, true, std::nullopt}};
    spec.width_m = 12;
    if (!level) spec.crossfall_pct = 2.5, spec.grade_pct = 1, spec.roughness = Roughness{'B', 7};
    return build_road(spec, SurfaceTable{{"dry_asphalt", {}}});
  };
  static const RoadMesh rough = build(false), level = build(true);
  return flat ? level : rough;
}

// How the manoeuvre is run: the road, and when in each step the (continuous) inputs are sampled. A step holds
// its inputs; their value at the step's start lags the input by dt / 2 (first order: 15 mm of stop at 2 ms from
// the brake ramp alone), their value at mid-step is the second-order hold.
struct Setup {
  bool flat = false, mid_step_inputs = true;
};

// 60 km/h, a lane-change steer, then hard braking to a stop. Returns false if the run failed. Positions are
// taken at the step ends nearest 2.5 s (the end of the steer) and 8 s; `path`, if given, gets every step end's.
struct Run {
  bool ok = true;
  long steps = 0, allocations = 0;
  double wall_s = 0, cpu_s = 0, stop_x = 0, stop_y = 0, x_2p5 = 0, y_2p5 = 0;
  long steps_2p5 = 0;
  char why[200] = "";
};

Run manoeuvre(const VehicleParams& p, double dt, double seconds, Setup setup = {},
              std::vector<std::array<double, 2>>* path = nullptr) {
  VehicleEnv env;
  env.terrain = &bench_road(setup.flat);
  const VehicleModel m = compile_vehicle(p);
  VehicleState s;
  VehicleScratch scratch;
  vehicle_init(m, env, VehicleStart{5, 0, 0, 60 / 3.6, 0}, s, scratch);
  VehicleInputs in;
  VehicleOutputs out;
  Run r;
  r.steps_2p5 = std::lround(2.5 / dt);
  const long n = std::lround(seconds / dt);
  const double sample = setup.mid_step_inputs ? 0.5 * dt : 0.0;
  const long a0 = test::allocations();
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  for (long i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * dt, ti = t + sample;
    in.steering_wheel_rad = (ti > 0.5 && ti < 2.5) ? 0.6 * std::sin(kPi * (ti - 0.5)) : 0.0;
    in.brake_torque_capacity_Nm.fill(ti > 2.5 ? std::min(2500.0, 5000.0 * (ti - 2.5)) : 0.0);
    if (vehicle_step(m, env, in, dt, t, s, scratch, out) != StepStatus::ok) {
      r.ok = false;
      std::snprintf(r.why, sizeof r.why, "%s", out.diagnostic.data());
      break;
    }
    ++r.steps;
    if (path) path->push_back({out.position.x(), out.position.y()});
    if (r.steps == r.steps_2p5) r.x_2p5 = out.position.x(), r.y_2p5 = out.position.y();
  }
  r.cpu_s = double(std::clock() - c0) / CLOCKS_PER_SEC;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.allocations = test::allocations() - a0;
  r.stop_x = out.position.x();
  r.stop_y = out.position.y();
  return r;
}

}  // namespace

// The peer comparison (docs/performance.md): speed at the working steps (rough road, inputs at mid-step) and the
// position error against a dt-converged run at the same instants, at the end of the steer (the step end nearest
// 2.5 s) and after the stop (nearest 8 s): on the rough road with inputs at mid-step and at the step's start, and
// on the flat road (the peer's) with inputs at mid-step.
int compare(const char* name) {
  const VehicleParams p = test::vehicle_preset(name);
  constexpr double kRef = 6.25e-5;
  const Setup setups[3] = {{false, true}, {false, false}, {true, true}};
  std::vector<std::array<double, 2>> ref[3];
  for (int k = 0; k < 3; ++k) manoeuvre(p, kRef, 8.1, setups[k], &ref[k]);
  std::printf("%s: x real time (CPU, best of 15, rough road); position error vs dt 0.0625 ms at ~2.5 s / ~8 s:\n"
              "  rough road, inputs at mid-step | at step start | flat road, mid-step\n", name);
  for (double h : {1.2e-2, 1e-2, 8e-3, 5e-3, 2e-3, 1e-3}) {
    Run best = manoeuvre(p, h, 8.0);
    for (int i = 0; i < 14; ++i) {
      const Run r = manoeuvre(p, h, 8.0);
      if (r.cpu_s < best.cpu_s) best = r;
    }
    std::printf("dt %.4f s: %6.0f x %s", h, 8.0 / best.cpu_s, best.ok ? "" : best.why);
    for (int k = 0; k < 3; ++k) {
      const Run r = manoeuvre(p, h, 8.0, setups[k]);
      const auto& a = ref[k][std::lround(r.steps_2p5 * h / kRef) - 1];
      const auto& b = ref[k][std::lround(r.steps * h / kRef) - 1];
      std::printf(" | %.4f m / %.4f m%s", std::hypot(r.x_2p5 - a[0], r.y_2p5 - a[1]),
                  std::hypot(r.stop_x - b[0], r.stop_y - b[1]), r.ok ? "" : " FAILED");
    }
    std::printf("\n");
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "compare") return compare(argv[2]);
  if (argc == 3) {  // one run, for profilers: bench_vehicle PRESET DT_S
    const Run r = manoeuvre(test::vehicle_preset(argv[1]), std::atof(argv[2]), 8.0);
    std::printf("%s dt %s s: %ld steps, %.0f x real time (CPU), stop_x %.6f m %s\n", argv[1], argv[2], r.steps,
                8.0 / r.cpu_s, r.stop_x, r.why);
    return r.ok ? 0 : 1;
  }
  // x_realtime_cpu uses this process's CPU time, so a busy machine does not hide the model's cost; the best of
  // fifteen runs, since a shared virtual machine only ever adds time (a busy sibling hyperthread can halve the
  // speed for a second or more, and CPU time does not see it).
  const auto best_of = [](const VehicleParams& p, double h) {
    Run best = manoeuvre(p, h, 8.0);
    for (int i = 0; i < 14; ++i) {
      const Run r = manoeuvre(p, h, 8.0);
      if (r.cpu_s < best.cpu_s) best = r;
    }
    return best;
  };
  const double dt = SimSettings{}.dt_s;
  std::printf("default step %.4f s\n", dt);
  std::printf("%-12s %10s %12s %16s %14s %12s\n", "preset", "steps", "x_realtime", "x_realtime_cpu", "allocs/step",
              "stop_x_m");
  for (const char* name : {"compact_car", "mid_sedan", "suv"}) {
    const Run r = best_of(test::vehicle_preset(name), dt);
    std::printf("%-12s %10ld %12.0f %16.0f %14.3g %12.3f %s\n", name, r.steps, 8.0 / r.wall_s, 8.0 / r.cpu_s,
                double(r.allocations) / double(r.steps), r.stop_x, r.ok ? "" : r.why);
  }
  std::printf("\ncompact_car at larger steps:\n");
  for (double h : {5e-4, 1e-3, 2e-3, 5e-3}) {
    const Run r = best_of(test::vehicle_preset("compact_car"), h);
    std::printf("  dt %.4f s: %8.0f x real time (CPU), %.3g allocs/step, stop_x %.3f m\n", h, 8.0 / r.cpu_s,
                double(r.allocations) / double(r.steps), r.stop_x);
  }
  std::printf("\nlargest stable dt (run completes and final position within 1 %% of dt = 0.25 ms):\n");
  for (const char* name : {"compact_car", "mid_sedan", "suv"}) {
    const VehicleParams p = test::vehicle_preset(name);
    const double ref = manoeuvre(p, 2.5e-4, 8.0).stop_x;
    double best = 0;
    for (double h : {5e-4, 1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3, 8e-3, 1e-2}) {
      const Run r = manoeuvre(p, h, 8.0);
      const bool good = r.ok && std::abs(r.stop_x - ref) < 0.01 * std::abs(ref);
      std::printf("  %-12s dt %.4f s: %s (x %.3f m vs %.3f) %s\n", name, h, good ? "ok" : "FAIL", r.stop_x, ref, r.why);
      if (!good) break;
      best = h;
    }
    std::printf("  %-12s largest stable dt: %.4f s\n", name, best);
  }
  return 0;
}
