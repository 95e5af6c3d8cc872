// The issue 20 benchmark: N forward runs (default 10 000) of a 5 s single-vehicle case with lumped brake lines
// through `crashsim uncertainty` on T threads (default 2). Prints runs per second per core (wall: the issue's
// target) and runs per CPU second, plus the CPU time of one sample split into compiling the Model from the case
// with the drawn values (load_case_unsettled, as the study does) and simulating it, on this thread, 50 samples: on a shared machine CPU
// time is the figure that means something. CRASHSIM: the binary to run (default: the crashsim beside this one),
// so another build's binary can be measured against this one's, interleaved.
// Usage: bench_uncertainty [N [T [CRASHSIM]]]
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include "crashsim/case.h"
#include "crashsim/parallel.h"
#include "crashsim/sim.h"
#include "crashsim/uncertain.h"

extern char** environ;

namespace {

double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

double children_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// One thread, `probe` samples of the study's design, each compiled and run as `crashsim uncertainty` does.
void sample_split(const std::string& case_path, const crashsim::CaseOptions& options, std::size_t probe) {
  const auto source = crashsim::read_case(case_path, options);
  const crashsim::UncertainSpec spec = crashsim::read_uncertain(*source);
  const auto lines = spec.distributed_lines ? crashsim::BrakeLines::distributed : crashsim::BrakeLines::lumped;
  const std::size_t d = spec.inputs.size();
  const std::vector<double> draws = crashsim::draw_inputs(spec, 1, probe);
  std::vector<double> load, sim, total;
  for (std::size_t i = 0; i < probe; ++i) {
    std::vector<crashsim::CaseValue> v;
    for (std::size_t k = 0; k < d; ++k) v.push_back({spec.inputs[k].pointer, draws[i * d + k]});
    const double t0 = thread_cpu_s();
    const crashsim::Model m = crashsim::load_case_unsettled(*source, v, lines);
    const double t1 = thread_cpu_s();
    const crashsim::Results r = crashsim::simulate(m);
    const double t2 = thread_cpu_s();
    load.push_back(t1 - t0), sim.push_back(t2 - t1), total.push_back(t2 - t0);
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  double sum = 0;
  for (double t : total) sum += t;
  std::printf("per sample, one thread, CPU time (%zu samples): load_case median %.2f ms, simulate median %.2f ms; "
              "total best %.2f ms, median %.2f ms; %.1f runs per CPU second\n",
              probe, 1e3 * median(load), 1e3 * median(sim), 1e3 * *std::min_element(total.begin(), total.end()),
              1e3 * median(total), probe / sum);
}

int run(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return 127;
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

}  // namespace

int main(int argc, char** argv) {
  using Clock = std::chrono::steady_clock;
  const std::size_t n = argc > 1 ? std::stoul(argv[1]) : 10000;
  const unsigned threads = crashsim::thread_count(argc > 2 ? std::stoul(argv[2]) : 2);
  const std::string crashsim_bin =
      argc > 3 ? argv[3] : (std::filesystem::path(argv[0]).parent_path() / "crashsim").string();
  const std::string case_path = std::string(CRASHSIM_SOURCE_DIR) + "/bench/data/uncertainty_5s.json";
  sample_split(case_path, crashsim::CaseOptions{std::string(CRASHSIM_SOURCE_DIR) + "/assets"}, 50);

  const std::string dir = std::filesystem::temp_directory_path().string() + "/crashsim_bench_uncertainty";
  std::filesystem::remove_all(dir);
  const double cpu0 = children_cpu_s();
  const auto t0 = Clock::now();
  const int rc = run({crashsim_bin, "uncertainty", case_path, "-o", dir, "-n", std::to_string(n), "--threads",
                      std::to_string(threads), "--no-images"});
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count(), cpu = children_cpu_s() - cpu0;
  std::printf("%s uncertainty: %zu runs on %u threads in %.1f s wall, %.1f s CPU: %.1f runs/s/core (target: 10000 "
              "runs in 60 s on 2 cores = 83 runs/s/core), %.1f runs per CPU second\n",
              crashsim_bin.c_str(), n, threads, wall, cpu, n / wall / threads, n / cpu);
  std::filesystem::remove_all(dir);
  return rc;
}
