// The full model (issue 21): a case (default: cases/default.json, distributed lines, ABS, road mesh, guardrail)
// simulated with distributed and with lumped lines at its step, and with lumped lines at 10 ms (the sweeps' step:
// several ABS control periods a step, docs/brakes.md section 4), interleaved, in CPU time of one thread: best and
// median of the repetitions, as simulated seconds per CPU second. Then independent runs through parallel_for on 1 and 2
// threads, interleaved, in wall time. The machine's load average is printed with each block (a shared machine:
// compare A and B from the same run). Usage: bench_full [CASE.json] [REPEATS]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include "crashsim/case.h"
#include "crashsim/parallel.h"
#include "crashsim/sim.h"

using namespace crashsim;

namespace {

double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double load_average() {
  double l[1] = {0};
  return getloadavg(l, 1) == 1 ? l[0] : -1.0;
}

Model with_lines(const Model& base, bool distributed, double dt_s) {
  Model m = base;
  m.sim.dt_s = dt_s;
  for (WorldVehicle& w : m.vehicles) {
    BrakeParams bp = *w.brakes;
    bp.distributed_lines = distributed;
    w.brakes = std::make_shared<const BrakeParams>(bp);
    w.brake_model = std::make_shared<const BrakeModel>(compile_brakes(bp));
  }
  return m;
}

struct Stats {
  double best = 0, median = 0;
};

Stats stats(std::vector<double> x) {  // of speeds: larger is better
  std::sort(x.begin(), x.end());
  return {x.back(), x[x.size() / 2]};
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : std::string(CRASHSIM_SOURCE_DIR) + "/cases/default.json";
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 15;
  const Model base = load_case(path, CaseOptions{std::string(CRASHSIM_SOURCE_DIR) + "/assets"});
  constexpr double kSweepStep_s = 0.01;
  const Model models[3] = {with_lines(base, true, base.sim.dt_s), with_lines(base, false, base.sim.dt_s),
                           with_lines(base, false, kSweepStep_s)};
  const char* names[3] = {"distributed", "lumped", "lumped"};
  std::vector<double> speed[3];
  double sim_s[3] = {0, 0, 0};
  const double load0 = load_average();
  for (int r = 0; r < repeats; ++r)
    for (int k = 0; k < 3; ++k) {
      const double c0 = cpu_seconds();
      const Results res = simulate(models[k]);
      speed[k].push_back(res.t_end_s / (cpu_seconds() - c0));
      sim_s[k] = res.t_end_s;
    }
  std::printf("%s, dt %.4f s, %d interleaved repetitions, load average %.1f -> %.1f\n", path.c_str(),
              base.sim.dt_s, repeats, load0, load_average());
  for (int k = 0; k < 3; ++k) {
    const Stats s = stats(speed[k]);
    std::printf("  %-11s lines, dt %.3g s: %.2f s simulated; x real time (CPU, one thread): best %.0f, median %.0f; "
                "sub-step %.3g s\n", names[k], models[k].sim.dt_s, sim_s[k], s.best, s.median,
                models[k].vehicles.front().brake_model->dt_sub);
  }
  // Independent runs of a study: 8 runs on 1 thread against the same 8 on 2 threads, interleaved. Wall time
  // needs two idle cores; the CPU time of each run (its own thread's) shows contention between the threads
  // (false sharing, allocator locks) whatever the load: equal per-run CPU time on 1 and 2 threads means none.
  const std::size_t runs = 8;
  std::vector<double> speedup, cpu_ratio;
  const double load1 = load_average();
  for (int r = 0; r < std::max(3, repeats / 3); ++r) {
    double wall[2], cpu[2];
    for (unsigned threads : {1u, 2u}) {
      std::vector<double> run_cpu(runs);
      const double w0 = wall_seconds();
      parallel_for(runs, threads, [&](std::size_t i) {
        const double c0 = cpu_seconds();
        simulate(models[0]);
        run_cpu[i] = cpu_seconds() - c0;
      });
      wall[threads - 1] = wall_seconds() - w0;
      cpu[threads - 1] = std::accumulate(run_cpu.begin(), run_cpu.end(), 0.0);
    }
    speedup.push_back(wall[0] / wall[1]);
    cpu_ratio.push_back(cpu[0] / cpu[1]);
  }
  const Stats s = stats(speedup), c = stats(cpu_ratio);
  std::printf("parallel_for, %zu independent runs, 2 threads against 1: wall-time speed-up best %.2f, median %.2f;"
              " CPU time per run 1-thread/2-thread best %.2f, median %.2f (load average %.1f -> %.1f)\n",
              runs, s.best, s.median, c.best, c.median, load1, load_average());
  return 0;
}
