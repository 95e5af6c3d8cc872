// Monte Carlo: distributions, the Latin hypercube design, statistics, and the `uncertainty` command checked
// against analytic answers.
#include <doctest/doctest.h>

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numeric>
#include <sstream>
#include <thread>

#include "crashsim/case.h"
#include "crashsim/sim.h"
#include "crashsim/uncertain.h"
#include "support.h"

using namespace crashsim;

namespace {

Distribution uniform(double lo, double hi) {
  Distribution d;
  d.kind = DistKind::uniform, d.min = lo, d.max = hi;
  return d;
}
Distribution normal(double mean, double sd) {
  Distribution d;
  d.kind = DistKind::normal, d.mean = mean, d.sd = sd;
  return d;
}

UncertainSpec spec_of(std::vector<Distribution> ds) {
  UncertainSpec s;
  for (std::size_t i = 0; i < ds.size(); ++i) s.inputs.push_back({"/x" + std::to_string(i), ds[i]});
  s.quantiles = {0.05, 0.5, 0.95};
  return s;
}

std::vector<double> column(const std::vector<double>& rows, std::size_t d, std::size_t k) {
  std::vector<double> c;
  for (std::size_t i = k; i < rows.size(); i += d) c.push_back(rows[i]);
  return c;
}

}  // namespace

TEST_CASE("normal_quantile inverts the normal CDF and hits tabulated values") {
  CHECK(normal_quantile(0.975) == doctest::Approx(1.959963984540054).epsilon(1e-14));
  CHECK(normal_quantile(0.5) == doctest::Approx(0.0));
  CHECK(normal_quantile(1e-10) == doctest::Approx(-6.361340902404056).epsilon(1e-12));
  for (double p : {1e-12, 1e-6, 0.01, 0.02425, 0.2, 0.7, 0.99, 1 - 1e-9})
    CHECK(normal_cdf(normal_quantile(p)) == doctest::Approx(p).epsilon(1e-12));
}

TEST_CASE("inverse_cdf of each distribution against its closed form") {
  CHECK(inverse_cdf(uniform(0.6, 0.8), 0.25) == doctest::Approx(0.65));
  CHECK(inverse_cdf(normal(10, 2), 0.975) == doctest::Approx(10 + 2 * 1.959963984540054));
  Distribution t;  // triangular on [0, 3] with mode 1: F(1) = 1/3
  t.kind = DistKind::triangular, t.min = 0, t.mode = 1, t.max = 3;
  CHECK(inverse_cdf(t, 1.0 / 3) == doctest::Approx(1.0));
  CHECK(inverse_cdf(t, 1.0 / 12) == doctest::Approx(0.5));  // F(x) = x^2 / 3 below the mode
  CHECK(inverse_cdf(t, 1 - 1.0 / 6) == doctest::Approx(2.0));  // 1 - F(x) = (3 - x)^2 / 6 above it
  Distribution ln;  // lognormal with value mean 1 and sd 0.5: median exp(m), m = -s^2/2, s^2 = ln 1.25
  ln.kind = DistKind::lognormal, ln.mean = 1, ln.sd = 0.5, ln.min = 0;
  CHECK(inverse_cdf(ln, 0.5) == doctest::Approx(std::exp(-std::log(1.25) / 2)));
  Distribution tn = normal(0, 1);  // truncated to [0, inf): the half-normal, median Phi^-1(0.75)
  tn.min = 0;
  CHECK(inverse_cdf(tn, 0.5) == doctest::Approx(normal_quantile(0.75)));
  Distribution c;
  c.kind = DistKind::choice, c.values = {1, 2, 3}, c.weights = {1, 2, 1};
  CHECK(inverse_cdf(c, 0.2) == 1);
  CHECK(inverse_cdf(c, 0.3) == 2);
  CHECK(inverse_cdf(c, 0.74) == 2);
  CHECK(inverse_cdf(c, 0.76) == 3);
}

TEST_CASE("Latin hypercube: one point per stratum in every column, a pure function of (seed, n)") {
  const UncertainSpec s = spec_of({uniform(0, 1), uniform(0, 1), uniform(0, 1)});
  const std::size_t n = 500;
  const auto u = latin_hypercube(s, 7, n);
  for (std::size_t k = 0; k < 3; ++k) {
    std::vector<int> hits(n, 0);
    for (double x : column(u, 3, k)) {
      REQUIRE(x > 0);
      REQUIRE(x < 1);
      ++hits[static_cast<std::size_t>(x * n)];
    }
    CHECK(std::all_of(hits.begin(), hits.end(), [](int h) { return h == 1; }));
  }
  CHECK(latin_hypercube(s, 7, n) == u);
  CHECK(latin_hypercube(s, 8, n) != u);
  // Columns are independent permutations: their rank correlation is of order 1/sqrt(n).
  CHECK(std::abs(spearman(column(u, 3, 0), column(u, 3, 1))) < 0.15);
}

TEST_CASE("Iman-Conover: the requested Spearman correlations, the marginals unchanged") {
  UncertainSpec s = spec_of({uniform(0, 1), normal(0, 1), uniform(5, 6)});
  s.correlations = {{0, 1, 0.8}, {1, 2, -0.4}};
  const std::size_t n = 2000;
  const auto plain = draw_inputs(spec_of({uniform(0, 1), normal(0, 1), uniform(5, 6)}), 3, n);
  const auto v = draw_inputs(s, 3, n);
  CHECK(spearman(column(v, 3, 0), column(v, 3, 1)) == doctest::Approx(0.8).epsilon(0.03));
  CHECK(spearman(column(v, 3, 1), column(v, 3, 2)) == doctest::Approx(-0.4).epsilon(0.08));
  CHECK(std::abs(spearman(column(v, 3, 0), column(v, 3, 2))) < 0.4 * 0.8 + 0.1);
  for (std::size_t k = 0; k < 3; ++k) {  // each column is a reordering of the uncorrelated design's
    auto a = column(v, 3, k), b = column(plain, 3, k);
    std::sort(a.begin(), a.end()), std::sort(b.begin(), b.end());
    CHECK(a == b);
  }
  UncertainSpec bad = spec_of({uniform(0, 1), uniform(0, 1), uniform(0, 1)});
  bad.correlations = {{0, 1, 0.95}, {1, 2, 0.95}, {0, 2, -0.95}};
  CHECK_THROWS_AS(check_correlations(bad), std::invalid_argument);
}

TEST_CASE("quantile_sorted is Hyndman-Fan definition 7") {
  const std::vector<double> v = {1, 2, 3, 4, 10};
  CHECK(quantile_sorted(v, 0.5) == 3);
  CHECK(quantile_sorted(v, 0.9) == doctest::Approx(4 + 0.6 * 6));  // h = 3.6
  CHECK(quantile_sorted(v, 0.0) == 1);
  CHECK(quantile_sorted(v, 1.0) == 10);
}

TEST_CASE("a normal input through a near-linear output: analytic mean and sd") {
  // y = 3 + 2 x + 0.01 x^2 with x ~ N(10, 1): E y = 3 + 20 + 0.01 (100 + 1) = 24.01,
  // Var y = (2 + 0.2)^2 * 1 + 2 * 0.01^2 * 1 = 4.8402 (Var of a x^2 + b x for normal x: b'^2 s^2 + 2 a^2 s^4).
  const UncertainSpec s = spec_of({normal(10, 1)});
  const auto x = draw_inputs(s, 11, 4000);
  std::vector<double> y;
  for (double xi : x) y.push_back(3 + 2 * xi + 0.01 * xi * xi);
  const OutputStats st = output_stats(y, s.quantiles, BootstrapOptions{200, 0.95, 1});
  // LHS stratifies x, so the sample mean's error is far below the plain Monte Carlo 2.2 / sqrt(4000) = 0.035.
  CHECK(st.mean == doctest::Approx(24.01).epsilon(1e-4));
  CHECK(st.sd == doctest::Approx(std::sqrt(4.8402)).epsilon(2e-3));
  CHECK(st.quantiles[1].value == doctest::Approx(3 + 20 + 1.0).epsilon(1e-3));  // median of y at x = 10
}

TEST_CASE("bootstrap intervals cover the quantile and shrink like 1 / sqrt(N)") {
  const UncertainSpec s = spec_of({uniform(0, 1)});
  auto width = [&](std::size_t n) {
    const auto x = draw_inputs(s, 5, n);
    const OutputStats st = output_stats(x, {0.05, 0.5, 0.95}, BootstrapOptions{1000, 0.95, 9});
    for (const auto& q : st.quantiles) {
      CHECK(q.ci_low <= q.value);
      CHECK(q.value <= q.ci_high);
      CHECK(q.ci_low <= q.p + 1e-9);  // the true quantile of U(0, 1) is p
      CHECK(q.p - 1e-9 <= q.ci_high);
    }
    return st.quantiles[1].ci_high - st.quantiles[1].ci_low;
  };
  const double w400 = width(400), w1600 = width(1600), w6400 = width(6400);
  // The median's 95 % interval of U(0, 1) is about 2 * 1.96 * 0.5 / sqrt(N); quadrupling N halves it.
  CHECK(w400 == doctest::Approx(1.96 / std::sqrt(400.0)).epsilon(0.2));
  CHECK(w400 / w1600 == doctest::Approx(2.0).epsilon(0.2));
  CHECK(w1600 / w6400 == doctest::Approx(2.0).epsilon(0.2));
  // Deterministic: the same values and seed give the same intervals.
  const auto x = draw_inputs(s, 5, 300);
  CHECK(output_stats(x, {0.5}, {500, 0.95, 4}).quantiles[0].ci_low ==
        output_stats(x, {0.5}, {500, 0.95, 4}).quantiles[0].ci_low);
}

TEST_CASE("sensitivities: Spearman and first-order indices of an additive model") {
  // y = x0 + 2 x1 + 0 x2 with independent U(0, 1): Var = 1/12 + 4/12, so S0 = 0.2, S1 = 0.8, S2 = 0.
  const UncertainSpec s = spec_of({uniform(0, 1), uniform(0, 1), uniform(0, 1)});
  const std::size_t n = 2500;
  const auto v = draw_inputs(s, 21, n);
  const auto x0 = column(v, 3, 0), x1 = column(v, 3, 1), x2 = column(v, 3, 2);
  std::vector<double> y(n);
  for (std::size_t i = 0; i < n; ++i) y[i] = x0[i] + 2 * x1[i];
  // Bias of the binned estimator with 50 bins: -S/2500 from the bins' width, +(49/2500)(1 - S) from the other
  // input's spread: about +0.016 on S0, +0.004 on S1, +0.02 on S2.
  CHECK(first_order_index(x0, y) == doctest::Approx(0.2).epsilon(0.15));
  CHECK(first_order_index(x1, y) == doctest::Approx(0.8).epsilon(0.03));
  CHECK(first_order_index(x2, y) < 0.04);
  CHECK(spearman(x1, y) > spearman(x0, y));
  CHECK(std::abs(spearman(x2, y)) < 0.06);
  // A discrete input gets one bin per value: y = category exactly, S = 1.
  std::vector<double> c(n), yc(n);
  for (std::size_t i = 0; i < n; ++i) c[i] = yc[i] = static_cast<double>(i % 3);
  CHECK(first_order_index(c, yc) == doctest::Approx(1.0));
  CHECK(ranks({3, 1, 3, 2}) == std::vector<double>{3.5, 1, 3.5, 2});
}

// ---- the `uncertainty` command ----
namespace {

using crashsim::test::read_json;
using crashsim::test::run_crashsim;
using crashsim::test::scratch_dir;
using crashsim::test::source_path;
using crashsim::test::write_text;
using Json = nlohmann::ordered_json;

const std::string kSkid = "tests/data/uncertain_skid.json";

// The skid case with its `uncertain` section replaced, written into dir.
std::string skid_case(const std::string& dir, const Json& uncertain) {
  Json j = read_json(source_path(kSkid));
  j["uncertain"] = uncertain;
  const std::string path = dir + "/case.json";
  write_text(path, j.dump(2));
  return path;
}

std::string file_text(const std::string& path) { return read_file_bytes(path); }

Results run_skid(double mu_slide, double x_m) {
  const auto src = read_case(source_path(kSkid), crashsim::test::case_options());
  return simulate(load_case(*src, {{"/surfaces/skid/mu_long_slide", mu_slide}, {"/initial/x_m", x_m}}));
}

}  // namespace

TEST_CASE("forward, analytic: locked-skid stop-distance quantiles are v^2/(2 mu g) + build-up at the mu quantiles") {
  // The build-up (pedal ramp, hydraulic lag, lock-up) taken from one run at mu = 0.7: what the run travels beyond
  // the pure slide v^2 / (2 mu g). It barely depends on mu (the ramp's distance is v t, not deceleration-bound).
  const double v0 = 80 / 3.6, g = kGravity;
  const Results base = run_skid(0.7, 10);
  REQUIRE(base.end_reason == EndReason::rest);
  const double build_up = *stop_distance_m(base.vehicles[0].totals) - v0 * v0 / (2 * 0.7 * g);
  // Small: while the pressure builds, the tyres pass their 0.9 peak before locking, which makes up for most
  // of the ramp.
  CHECK(build_up > 0);
  CHECK(build_up < v0 * 0.2);  // less than the 0.2 s pedal ramp at full speed

  // N = 200, not the 2000, to keep the suite fast: with one input, a Latin hypercube puts exactly one
  // mu in each 1/N stratum, so each sample quantile of mu is within 1/N = 0.5 % of probability, i.e. 0.001 of
  // mu (0.15 % of the stop distance), of the true one; the stop distance is monotone in mu, so its quantiles
  // carry that error and no more. The 1 % is thus a test of the physics, not of the sample size.
  const std::string dir = scratch_dir("uncertainty_skid");
  const auto c = run_crashsim("uncertainty " + source_path(kSkid) + " -o " + dir + " -n 200 --threads 2 --no-images");
  REQUIRE_MESSAGE(c.exit_code == 0, c.out);
  const Json u = read_json(dir + "/uncertainty.json");
  CHECK(u["samples"] == 200);
  CHECK(u["failed"] == 0);
  const Json& d = u["outputs"]["stop_distance_m"];
  for (const auto& [key, q] : std::vector<std::pair<std::string, double>>{
           {"p05", 0.05}, {"p25", 0.25}, {"p50", 0.5}, {"p75", 0.75}, {"p95", 0.95}}) {
    const double mu = 0.6 + 0.2 * (1 - q);  // long stops come from low friction
    const double predicted = build_up + v0 * v0 / (2 * mu * g);
    CHECK_MESSAGE(d[key].get<double>() == doctest::Approx(predicted).epsilon(0.01), key);
    CHECK(d["ci95"][key][0].get<double>() <= d[key].get<double>());
    CHECK(d[key].get<double>() <= d["ci95"][key][1].get<double>());
  }
  const Json& s = u["sensitivities"]["stop_distance_m"][0];
  CHECK(s["pointer"] == "/surfaces/skid/mu_long_slide");
  CHECK(s["spearman"].get<double>() < -0.999);   // monotone: ranks exactly reversed
  CHECK(s["first_order"].get<double>() > 0.99);  // the only input: all of the variance (14 bins: 1 - 1/196)
}

TEST_CASE("forward, analytic: a normal start position gives the rest position's normal mean and sd") {
  // The road is level and uniform, so the rest x is the start x plus a constant: mean 10 + (rest - start) of
  // the base run, sd the input's 0.5 m.
  const std::string dir = scratch_dir("uncertainty_normal");
  const std::string path =
      skid_case(dir, {{"inputs", {{{"pointer", "/initial/x_m"}, {"distribution", "normal"}, {"mean", 10}, {"sd", 0.5}}}}});
  const auto c = run_crashsim("uncertainty " + path + " -o " + dir + "/out -n 40 --no-images");
  REQUIRE_MESSAGE(c.exit_code == 0, c.out);
  const Json u = read_json(dir + "/out/uncertainty.json");
  const double travel = run_skid(0.7, 10).vehicles[0].samples.back().x_m - 10;
  CHECK(u["outputs"]["rest_x_m"]["mean"].get<double>() == doctest::Approx(10 + travel).epsilon(1e-3));
  // A 40-point Latin hypercube of N(0, 1) has a sample sd within 2 % of 1 (strata pin the spread).
  CHECK(u["outputs"]["rest_x_m"]["sd"].get<double>() == doctest::Approx(0.5).epsilon(0.02));
  CHECK(u["outputs"]["stop_distance_m"]["sd"].get<double>() < 1e-6);
}

TEST_CASE("threads 1 and 2 write byte-identical files; a truncated samples.csv resumes to the same bytes") {
  const std::string a = scratch_dir("uncertainty_t1"), b = scratch_dir("uncertainty_t2");
  const std::string args = " -n 12 --seed 5 --no-images";
  REQUIRE(run_crashsim("uncertainty " + source_path(kSkid) + " -o " + a + args + " --threads 1").exit_code == 0);
  REQUIRE(run_crashsim("uncertainty " + source_path(kSkid) + " -o " + b + args + " --threads 2").exit_code == 0);
  for (const char* f : {"samples.csv", "uncertainty.json", "study-key.json"})
    CHECK_MESSAGE(file_text(a + "/" + f) == file_text(b + "/" + f), f);

  // Interrupted mid-row: the work directory beside DIR keeps 60 % of the bytes (some whole rows and a cut one),
  // DIR itself was never written; run again.
  const std::string csv = file_text(a + "/samples.csv");
  const std::string work = std::filesystem::path(b).parent_path().string() + "/.uncertainty_t2.uncertainty-work";
  std::filesystem::remove_all(b);
  std::filesystem::create_directories(work);
  write_text(work + "/samples.csv", csv.substr(0, csv.size() * 6 / 10));
  write_text(work + "/study-key.json", file_text(a + "/study-key.json"));
  const auto c = run_crashsim("uncertainty " + source_path(kSkid) + " -o " + b + args + " --threads 2");
  REQUIRE(c.exit_code == 0);
  CHECK(c.out.find("(0 resumed)") == std::string::npos);
  for (const char* f : {"samples.csv", "uncertainty.json"})
    CHECK_MESSAGE(file_text(a + "/" + f) == file_text(b + "/" + f), f);
  CHECK(file_text(b + "/manifest.json").find("\"samples.csv\"") != std::string::npos);  // committed whole
  CHECK(!std::filesystem::exists(work));  // the finished study's work is gone
  // DIR holds a finished study: another is refused, and replaces it with --force. Another seed is another
  // study: nothing is reused.
  const auto refused = run_crashsim("uncertainty " + source_path(kSkid) + " -o " + b + " -n 12 --seed 6 --no-images");
  CHECK(refused.exit_code == 2);
  CHECK(refused.out.find("holds an earlier output; use --force to replace it") != std::string::npos);
  const auto d = run_crashsim("uncertainty " + source_path(kSkid) + " -o " + b + " -n 12 --seed 6 --no-images --force");
  CHECK(d.exit_code == 0);
  CHECK(d.out.find("(0 resumed)") != std::string::npos);
}

TEST_CASE("interrupted (SIGINT): DIR is not there, the work directory is; the same command resumes it") {
  const std::string a = scratch_dir("uncertainty_whole"), parent = scratch_dir("uncertainty_cut");
  const std::string b = parent + "/out", work = parent + "/.out.uncertainty-work";
  const std::string args = " -n 60 --seed 9 --no-images --threads 1";
  REQUIRE(run_crashsim("uncertainty " + source_path(kSkid) + " -o " + a + args).exit_code == 0);
  const std::string cmd = crashsim::test::crashsim_binary() + " uncertainty " + source_path(kSkid) + " -o " + b + args +
                          " > " + parent + "/log 2>&1 & echo $!";
  FILE* p = popen(cmd.c_str(), "r");
  long pid = 0;
  REQUIRE(std::fscanf(p, "%ld", &pid) == 1);
  pclose(p);
  // Wait for a few whole rows in the work's samples.csv, then interrupt.
  const auto rows = [&] {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(work + "/samples.csv", ec)) return 0L;
    const std::string t = file_text(work + "/samples.csv");
    return static_cast<long>(std::count(t.begin(), t.end(), '\n')) - 1;
  };
  for (int i = 0; i < 6000 && rows() < 3; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  REQUIRE(::kill(static_cast<pid_t>(pid), SIGINT) == 0);
  for (int i = 0; i < 2000 && ::kill(static_cast<pid_t>(pid), 0) == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const long kept = rows();
  CAPTURE(kept);
  REQUIRE(kept >= 3);
  REQUIRE(kept < 60);  // interrupted before the end
  CHECK(!std::filesystem::exists(b));
  std::vector<std::string> left;
  for (const auto& e : std::filesystem::directory_iterator(parent)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  CHECK(left == std::vector<std::string>{".out.lock", ".out.uncertainty-work", "log"});  // no staging directory
  const auto c = run_crashsim("uncertainty " + source_path(kSkid) + " -o " + b + args);
  REQUIRE_MESSAGE(c.exit_code == 0, c.out);
  CHECK(c.out.find("(" + std::to_string(kept) + " resumed)") != std::string::npos);
  for (const char* f : {"samples.csv", "uncertainty.json", "study-key.json"})
    CHECK_MESSAGE(file_text(a + "/" + f) == file_text(b + "/" + f), f);
  CHECK(file_text(b + "/manifest.json").find("\"samples.csv\"") != std::string::npos);  // committed whole
  CHECK(!std::filesystem::exists(work));
}

TEST_CASE("MPI: mpirun -n 2 writes the same bytes as the threaded run") {
  if (run_crashsim("--version").out.find("(MPI") == std::string::npos ||
      std::system("command -v mpirun > /dev/null 2>&1") != 0) {
    MESSAGE("SKIPPED: this crashsim was built without MPI, or mpirun is missing (install libopenmpi-dev openmpi-bin)");
    return;
  }
  const std::string a = scratch_dir("uncertainty_mpi_t"), b = scratch_dir("uncertainty_mpi_r");
  const std::string args = " -n 16 --seed 3 --no-images";
  REQUIRE(run_crashsim("uncertainty " + source_path(kSkid) + " -o " + a + args + " --threads 2").exit_code == 0);
  const std::string cmd = "mpirun --oversubscribe --allow-run-as-root -n 2 " + crashsim::test::crashsim_binary() +
                          " uncertainty " + source_path(kSkid) + " -o " + b + args + " > " + b + ".log 2>&1";
  REQUIRE_MESSAGE(std::system(cmd.c_str()) == 0, file_text(b + ".log"));
  for (const char* f : {"samples.csv", "uncertainty.json", "study-key.json"})
    CHECK_MESSAGE(file_text(a + "/" + f) == file_text(b + "/" + f), f);
}

TEST_CASE("samples.csv and uncertainty.json: the documented columns and keys") {
  const std::string dir = scratch_dir("uncertainty_contract");
  const std::string path = skid_case(
      dir, {{"inputs", {{{"pointer", "/surfaces/skid/mu_long_slide"}, {"distribution", "triangular"}, {"min", 0.6},
                         {"mode", 0.7}, {"max", 0.8}},
                        {{"pointer", "/initial/speed_kmh"}, {"distribution", "choice"}, {"values", {70, 80}}}}},
            {"correlations", {{{"between", {"/surfaces/skid/mu_long_slide", "/initial/speed_kmh"}}, {"spearman", 0.5}}}}});
  const auto c = run_crashsim("uncertainty " + path + " -o " + dir + "/out -n 8");
  REQUIRE_MESSAGE(c.exit_code == 0, c.out);
  const std::string csv = file_text(dir + "/out/samples.csv");
  CHECK(csv.substr(0, csv.find('\n')) ==
        "index,/surfaces/skid/mu_long_slide,/initial/speed_kmh,stop_distance_m,impact_speed_kmh,asi,thiv_kmh,rest_x_m,"
        "rest_y_m,rest_heading_deg,max_decel_mps2,path_length_m,t_end_s,end_reason");
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 9);
  const Json u = read_json(dir + "/out/uncertainty.json");
  std::vector<std::string> keys;
  for (const auto& [k, v] : u.items()) keys.push_back(k);
  CHECK(keys == std::vector<std::string>{"schema", "provenance", "mode", "samples", "failed", "end_reasons", "inputs",
                                         "outputs", "sensitivities"});
  CHECK(u["schema"] == "crashsim-uncertainty/1");
  CHECK(u["provenance"]["sampler"] == "latin_hypercube");
  CHECK(u["provenance"]["case"]["sha256"] == sha256_hex(file_text(path)));
  keys.clear();
  for (const auto& [k, v] : u["outputs"]["stop_distance_m"].items()) keys.push_back(k);
  CHECK(keys == std::vector<std::string>{"count", "mean", "sd", "min", "max", "p05", "p50", "p95", "ci95"});
  CHECK(u["outputs"]["impact_speed_kmh"] == Json{{"count", 0}});
  keys.clear();
  for (const auto& [k, v] : u["sensitivities"]["stop_distance_m"][1].items()) keys.push_back(k);
  CHECK(keys == std::vector<std::string>{"pointer", "spearman", "first_order"});
  for (const char* f : {"tornado.png", "scatter.png", "paths.png", "charts/distribution_stop_distance_m.png"})
    CHECK_MESSAGE(std::filesystem::file_size(dir + "/out/" + f) > 1000, f);
}

TEST_CASE("uncertain: bad input is one line naming the pointer, exit 2, nothing written") {
  const std::string dir = scratch_dir("uncertainty_bad");
  const auto bad = [&](const Json& uncertain, const std::string& expect) {
    const std::string path = skid_case(dir, uncertain);
    const auto c = run_crashsim("uncertainty " + path + " -o " + dir + "/out -n 4");
    CHECK(c.exit_code == 2);
    CHECK_MESSAGE(c.out.find(expect) != std::string::npos, c.out);
    CHECK(std::count(c.out.begin(), c.out.end(), '\n') == 1);
    CHECK(!std::filesystem::exists(dir + "/out"));
    CHECK(run_crashsim("validate " + path).exit_code == 2);  // a plain read checks the section too
  };
  const Json mu = {{"pointer", "/surfaces/skid/mu_long_slide"}, {"distribution", "uniform"}, {"min", 0.6}, {"max", 0.8}};
  bad({{"inputs", {{{"pointer", "/surfaces/skid/mu_long_slide"}, {"distribution", "uniform"}, {"min", 0.8}, {"max", 0.6}}}}},
      "/uncertain/inputs/0: expected min < max");
  bad({{"inputs", {{{"pointer", "/initial/sped_kmh"}, {"distribution", "normal"}, {"mean", 80}, {"sd", 2}}}}},
      "/initial/sped_kmh");
  bad({{"inputs", {{{"pointer", "/initial/speed_kmh"}, {"distribution", "choice"}, {"values", {70, 80}}, {"weights", {1}}}}}},
      "/uncertain/inputs/0/weights: expected as many weights as values");
  bad({{"inputs", {mu}}, {"correlations", {{{"between", {"/surfaces/skid/mu_long_slide", "/x"}}, {"spearman", 0.5}}}}},
      "/uncertain/correlations/0/between/1");
  bad({{"inputs", {mu}}, {"quantiles", {1.5}}}, "/uncertain/quantiles/0");
  bad({{"inputs", {{{"pointer", "/initial/speed_kmh"}, {"distribution", "gamma"}}}}}, "/uncertain/inputs/0/distribution");
  bad({{"inputs", {mu}}, {"sampels", 3}}, "/uncertain/sampels: unknown key");
  bad({{"inputs", {mu}}, {"brake_lines", "fast"}}, "/uncertain/brake_lines");
}

TEST_CASE("samples that vary only friction reuse the road's geometry and get the mesh a fresh build gives") {
  const auto src = read_case(source_path(kSkid), crashsim::test::case_options());
  const std::vector<CaseValue> mu = {{"/surfaces/skid/mu_long_slide", 0.65}};
  const Model reused = load_case(*src, mu);
  const std::string dir = scratch_dir("uncertainty_friction");
  write_text(dir + "/case.json", case_text(*src, mu));
  const Model fresh = load_case(dir + "/case.json", crashsim::test::case_options());
  const auto& a = reused.road->nodes();
  const auto& b = fresh.road->nodes();
  REQUIRE(a.size() == b.size());
  bool same = true;
  for (std::size_t i = 0; i < a.size(); ++i)
    same = same && a[i].x == b[i].x && a[i].y == b[i].y && a[i].z == b[i].z && a[i].surface == b[i].surface &&
           a[i].mu_long_peak == b[i].mu_long_peak && a[i].mu_long_slide == b[i].mu_long_slide &&
           a[i].mu_lat_peak == b[i].mu_lat_peak && a[i].mu_lat_slide == b[i].mu_lat_slide &&
           a[i].slip_peak == b[i].slip_peak;
  CHECK(same);
  CHECK(a.front().mu_long_slide == 0.65f);
  CHECK(*stop_distance_m(simulate(reused).vehicles[0].totals) == *stop_distance_m(simulate(fresh).vehicles[0].totals));
  CHECK(load_case(*src).road->nodes().front().mu_long_slide == 0.7f);  // the unmodified case keeps its own
  // Friction-only samples share the geometry (one triangle array), each with nodes of its own.
  const Model other = load_case(*src, {{"/surfaces/skid/mu_long_slide", 0.6}});
  CHECK(&other.road->triangles() == &reused.road->triangles());
  CHECK(&other.road->nodes() != &reused.road->nodes());
  CHECK(other.road->nodes().front().mu_long_slide == 0.6f);
}

TEST_CASE("a study's samples read each asset file once per source and settle their vehicle once, in the run") {
  const std::string dir = scratch_dir("uncertainty_assets");
  std::filesystem::copy(source_path("assets"), dir + "/assets", std::filesystem::copy_options::recursive);
  const auto src = read_case(source_path(kSkid), CaseOptions{dir + "/assets"});
  const std::vector<CaseValue> mu = {{"/surfaces/skid/mu_long_slide", 0.65}};
  const Model first = load_case(*src, mu);
  // The presets and the surface library change on disk: the source's compiles keep what they read first.
  write_text(dir + "/assets/vehicles/compact_car.json", "{");
  write_text(dir + "/assets/surfaces.json", "{");
  const Model again = load_case_unsettled(*src, mu, BrakeLines::as_case);
  CHECK(again.vehicles[0].params().total_mass_kg() == first.vehicles[0].params().total_mass_kg());
  // A new source reads them afresh.
  CHECK_THROWS_AS(load_case(*read_case(source_path(kSkid), CaseOptions{dir + "/assets"})), InputError);
  // Unsettled, the run settles the vehicle itself: the same run to the bit.
  const Results a = simulate(first), b = simulate(again);
  CHECK(*stop_distance_m(a.vehicles[0].totals) == *stop_distance_m(b.vehicles[0].totals));
  CHECK(a.vehicles[0].samples.back().x_m == b.vehicles[0].samples.back().x_m);
  CHECK(a.vehicles[0].samples.front().z_m == b.vehicles[0].samples.front().z_m);
}

TEST_CASE("sweeps run lumped brake lines unless the study asks for distributed ones, which give the single run's") {
  // The skid case with distributed lines: a plain run uses them; a study by default replaces them by lumped
  // lines on every vehicle, and with "brake_lines": "distributed" runs exactly the plain run.
  const std::string dir = scratch_dir("uncertainty_lines");
  Json j = read_json(source_path(kSkid));
  j["brakes"]["lines"] = "distributed";
  j["uncertain"] = {{"inputs", {{{"pointer", "/surfaces/skid/mu_long_slide"}, {"distribution", "choice"},
                                 {"values", {0.7}}}}}};  // the case's own value: every sample is the plain case
  write_text(dir + "/case.json", j.dump(2));
  const auto src = read_case(dir + "/case.json", crashsim::test::case_options());
  CHECK(!read_uncertain(*src).distributed_lines);  // the default
  const Model plain = load_case(*src), lumped = load_case(*src, {}, BrakeLines::lumped);
  REQUIRE(plain.vehicles[0].brakes->distributed_lines);
  CHECK(!lumped.vehicles[0].brakes->distributed_lines);
  CHECK(load_case(*src, {}, BrakeLines::distributed).vehicles[0].brakes->distributed_lines);
  const double d_plain = *stop_distance_m(simulate(plain).vehicles[0].totals);
  const double d_lumped = *stop_distance_m(simulate(lumped).vehicles[0].totals);
  CHECK(d_lumped != d_plain);
  CHECK(d_lumped == doctest::Approx(d_plain).epsilon(0.015));  // docs/brakes.md: within about 1 %

  // Through the command: the stop distance samples.csv holds, read back to the same double.
  const auto study_stop = [&](const char* lines) {
    Json k = j;
    if (lines) k["uncertain"]["brake_lines"] = lines;
    const std::string sub = dir + "/" + (lines ? lines : "default");
    std::filesystem::create_directories(sub);
    write_text(sub + "/case.json", k.dump(2));
    const auto c = run_crashsim("uncertainty " + sub + "/case.json -o " + sub + "/out -n 2 --no-images");
    REQUIRE_MESSAGE(c.exit_code == 0, c.out);
    std::istringstream csv(file_text(sub + "/out/samples.csv"));
    std::string header, row, cell;
    std::getline(csv, header), std::getline(csv, row);
    std::istringstream h(header), r(row);
    while (std::getline(h, cell, ',')) {
      std::string value;
      std::getline(r, value, ',');
      if (cell == "stop_distance_m") return std::stod(value);
    }
    FAIL("no stop_distance_m column");
    return 0.0;
  };
  CHECK(study_stop(nullptr) == d_lumped);
  CHECK(study_stop("lumped") == d_lumped);
  CHECK(study_stop("distributed") == d_plain);
}

TEST_CASE("inverse, analytic: a 30 m skid to rest with mu uniform on [0.6, 0.8] gives the band of sqrt(2 mu g d)") {
  // Brakes applied at t = 0 and the rest position 30 m further on: each sample's mu is fixed and the initial
  // speed reconstructed from the rest position. The build-up (what the run travels beyond v^2 / (2 mu g)) is
  // taken from one forward run; then v(mu) = sqrt(2 mu g (30 m - build-up)).
  const double g = kGravity, d = 30;
  Json j = read_json(source_path(kSkid));
  j["driver"]["brake"] = Json::array({{{"t_s", 0.0}, {"pedal_force_N", 800}}});
  const std::string dir = scratch_dir("uncertainty_inverse");
  write_text(dir + "/forward.json", j.dump(2));
  const double v07 = std::sqrt(2 * 0.7 * g * d);
  const auto src = read_case(dir + "/forward.json", crashsim::test::case_options());
  const Results fwd = simulate(load_case(*src, {{"/initial/speed_kmh", v07 * 3.6}}));
  const double build_up = *stop_distance_m(fwd.vehicles[0].totals) - v07 * v07 / (2 * 0.7 * g);
  CHECK(std::abs(build_up) < 1.0);

  j["evidence"] = Json::array({{{"kind", "rest"}, {"x_m", 10 + d}, {"y_m", -1.75}, {"heading_deg", 0},
                                {"tolerance_m", 0.1}, {"tolerance_deg", 2}}});
  j["unknowns"] = Json::array({{{"pointer", "/initial/speed_kmh"}, {"min", 40}, {"max", 120}}});
  write_text(dir + "/case.json", j.dump(2));
  const auto c = run_crashsim("uncertainty " + dir + "/case.json -o " + dir + "/out -n 12 --no-images");
  REQUIRE_MESSAGE(c.exit_code == 0, c.out);
  const Json u = read_json(dir + "/out/uncertainty.json");
  CHECK(u["mode"] == "inverse");
  CHECK(u["failed"] == 0);
  // Every sample: the fitted speed is sqrt(2 mu g (d - build-up)) within 1 %.
  std::istringstream csv(file_text(dir + "/out/samples.csv"));
  std::string line;
  std::getline(csv, line);
  CHECK(line == "index,/surfaces/skid/mu_long_slide,/initial/speed_kmh,objective,end_reason");
  std::vector<double> mus;
  while (std::getline(csv, line)) {
    std::istringstream row(line);
    std::string index, mu, v;
    std::getline(row, index, ','), std::getline(row, mu, ','), std::getline(row, v, ',');
    const double predicted = std::sqrt(2 * std::stod(mu) * g * (d - build_up)) * 3.6;
    CHECK_MESSAGE(std::stod(v) == doctest::Approx(predicted).epsilon(0.01), line);
    mus.push_back(std::stod(mu));
  }
  REQUIRE(mus.size() == 12);
  // The band: the fitted speed's p05 and p95 are the speeds at mu's p05 and p95.
  std::sort(mus.begin(), mus.end());
  const Json& v = u["outputs"]["/initial/speed_kmh"];
  for (const auto& [key, q] : std::vector<std::pair<std::string, double>>{{"p05", 0.05}, {"p95", 0.95}})
    CHECK(v[key].get<double>() ==
          doctest::Approx(std::sqrt(2 * quantile_sorted(mus, q) * g * (d - build_up)) * 3.6).epsilon(0.01));
}

TEST_CASE("the shipped example study runs: every draw is a valid case, and the band is where the physics puts it") {
  const std::string dir = scratch_dir("uncertainty_example");
  const auto c = run_crashsim("uncertainty " + source_path("cases/studies/uncertain_wet_reaction_stop.json") + " -o " +
                              dir + "/out -n 24 --no-images");
  REQUIRE_MESSAGE(c.exit_code == 0, c.out);
  const Json u = read_json(dir + "/out/uncertainty.json");
  CHECK(u["failed"] == 0);
  CHECK(u["end_reasons"] == Json{{"rest", 24}});  // every sample stops on the road within the case's duration
  // ABS stop from 80-100 km/h at a wet peak friction of 0.5-0.7: v^2 / (2 mu g) lies in [36, 79] m.
  const Json& stop = u["outputs"]["stop_distance_m"];
  CHECK(stop["p05"].get<double>() > 36);
  CHECK(stop["p95"].get<double>() < 79);
  // Friction drives the stopping distance, the reaction time where the car ends up.
  const auto spearman = [&](const char* out, const char* in) {
    for (const auto& s : u["sensitivities"][out])
      if (s["pointer"] == in) return s["spearman"].get<double>();
    return 0.0;
  };
  CHECK(spearman("stop_distance_m", "/surfaces/wet_road/mu_long_peak") < -0.5);
  CHECK(std::abs(spearman("stop_distance_m", "/driver/reaction/reaction_time_s")) < 0.5);
  CHECK(spearman("rest_x_m", "/driver/reaction/reaction_time_s") > 0.5);
}
