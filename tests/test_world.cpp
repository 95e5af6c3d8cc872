// The world of vehicles: every shipped case's outputs unchanged by restructuring (hashes recorded before), the
// several-vehicle case format, outputs and the step's allocations.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "alloc_counter.h"
#include "crashsim/case.h"
#include "crashsim/parallel.h"
#include "crashsim/sim.h"
#include "presets.h"
#include "sim/recorder.h"
#include "support.h"

namespace fs = std::filesystem;
using namespace crashsim;

namespace {

// Every shipped case, relative to the source tree, sorted: each is a plain run (reconstruction and study cases
// run their base case under `crashsim run`, which ignores their study keys).
std::vector<std::string> shipped_cases() {
  std::vector<std::string> cases;
  for (const auto& e : fs::recursive_directory_iterator(test::source_path("cases")))
    if (e.is_regular_file() && e.path().extension() == ".json")
      cases.push_back(fs::relative(e.path(), test::source_path("")).generic_string());
  std::sort(cases.begin(), cases.end());
  return cases;
}

// summary.json's tool version is neutralised: a release bump is not a change of behaviour.
std::string neutral_summary(std::string text) {
  const std::string key = "\"version\": \"" CRASHSIM_VERSION "\"";
  const size_t at = text.find(key);
  if (at != std::string::npos) text.replace(at, key.size(), "\"version\": \"-\"");
  return text;
}

// The hashes of `crashsim run CASE --no-images`' summary.json and each timeseries*.csv it writes, one line
// "FILE SHA256" per output file.
std::string output_hashes(const std::string& rel_case, const std::string& dir) {
  const test::CommandResult r =
      test::run_crashsim("run " + test::source_path(rel_case) + " -o " + dir + " --no-images --force");
  if (r.exit_code != 0) return "exit " + std::to_string(r.exit_code) + ": " + r.out;
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n == "summary.json" || (n.rfind("timeseries", 0) == 0 && e.path().extension() == ".csv")) files.push_back(n);
  }
  std::sort(files.begin(), files.end());
  std::string out;
  for (const auto& n : files) {
    std::string bytes = read_file_bytes(dir + "/" + n, kMaxInputBytes);
    if (n == "summary.json") bytes = neutral_summary(bytes);
    out += n + " " + sha256_hex(bytes) + "\n";
  }
  return out;
}

}  // namespace

// Behaviour does not change while the engine is restructured (issue 14). CRASHSIM_UPDATE_HASHES=1 re-records;
// do so only for an intended output change, after checking the physics numbers (docs/outputs.md).
TEST_CASE("every shipped case's summary.json and timeseries.csv match their recorded hashes") {
  const std::vector<std::string> cases = shipped_cases();
  REQUIRE(cases.size() >= 30);
  std::vector<std::string> got(cases.size());
  const std::string root = test::scratch_dir("world_hashes");
  parallel_for(cases.size(), 2, [&](size_t i) { got[i] = output_hashes(cases[i], root + "/" + std::to_string(i)); });
  std::string all;
  for (size_t i = 0; i < cases.size(); ++i) {
    std::istringstream lines(got[i]);
    for (std::string line; std::getline(lines, line);) all += cases[i] + " " + line + "\n";
  }
  const std::string golden = test::source_path("tests/golden/case_hashes.txt");
  if (std::getenv("CRASHSIM_UPDATE_HASHES")) {
    test::write_text(golden, all);
    MESSAGE("recorded " << golden);
  }
  std::map<std::string, std::string> want;
  {
    std::ifstream f(golden);
    REQUIRE_MESSAGE(f.good(), "no recorded hashes: run with CRASHSIM_UPDATE_HASHES=1 once");
    for (std::string c, file, h; f >> c >> file >> h;) want[c + " " + file] = h;
  }
  std::map<std::string, std::string> have;
  {
    std::istringstream f(all);
    for (std::string c, file, h; f >> c >> file >> h;) have[c + " " + file] = h;
  }
  for (const auto& [k, h] : want) {
    CAPTURE(k);
    CHECK(have.count(k) == 1);
    if (have.count(k)) CHECK(have[k] == h);
  }
  for (const auto& [k, h] : have) {
    CAPTURE(k);
    CHECK_MESSAGE(want.count(k) == 1, "an output without a recorded hash (a new case? re-record)");
  }
  for (size_t i = 0; i < cases.size(); ++i) {
    CAPTURE(cases[i]);
    CHECK(got[i].rfind("exit ", 0) != 0);
  }
}

TEST_CASE("step allocates nothing: two vehicles through their impact and a guardrail, brakes, ABS and drivers") {
  // The default case also at 10 ms: ABS ticks within every step, taken again, and steps redone.
  const std::pair<const char*, double> runs[] = {{"cases/collision/offset_head_on_guardrail.json", 0.0},
                                                 {"cases/collision/rear_end_braking.json", 0.0},
                                                 {"cases/default.json", 0.0}, {"cases/default.json", 0.01}};
  for (const auto& [c, dt] : runs) {
    CAPTURE(c);
    CAPTURE(dt);
    Model m = load_case(test::source_path(c), test::case_options());
    if (dt > 0) m.sim.dt_s = dt;
    State s;
    Scratch scratch;
    init_state(m, s, scratch);
    const long steps = std::lround(3.0 / m.sim.dt_s);  // past every impact of these cases
    const long before = test::allocations();
    int collisions = 0;
    for (long k = 0; k < steps; ++k) {
      REQUIRE(step(m, s, scratch) != StepStatus::diverged);
      for (char e : s.pair_ended) collisions += e;
    }
    CHECK(test::allocations() == before);
    if (m.vehicles.size() > 1) CHECK(collisions > 0);  // the steps counted include a contact's whole episode
  }
  const long before = test::allocations();
  const std::vector<int> probe(3);  // the counter does see allocations
  CHECK(test::allocations() > before);
}

namespace {
// Everything of the world's state a later step reads, compared bit for bit.
bool same_bits(const State& a, const State& b) {
  if (a.steps != b.steps || a.vehicles.size() != b.vehicles.size()) return false;
  for (size_t k = 0; k < a.vehicles.size(); ++k) {
    const VehicleSimState &u = a.vehicles[k], &v = b.vehicles[k];
    if (!(u.vehicle.x == v.vehicle.x) || u.vehicle.locked != v.vehicle.locked ||
        u.vehicle.in_contact != v.vehicle.in_contact || u.brake_out.p_wheel_Pa != v.brake_out.p_wheel_Pa ||
        u.brake_out.torque_capacity_Nm != v.brake_out.torque_capacity_Nm || !(u.vehicle_out.position == v.vehicle_out.position))
      return false;
  }
  for (size_t p = 0; p < a.pairs.size(); ++p)
    if (a.pairs[p].active != b.pairs[p].active || a.pairs[p].max_force_N != b.pairs[p].max_force_N) return false;
  return true;
}
}  // namespace

TEST_CASE("a copy of State is a checkpoint: resumed with a fresh Scratch, two vehicles through their impact change no bit") {
  // The rear-end case brakes with ABS and its cars meet after the copy is taken: every cache (first RK stage,
  // tyre memos, ground hints) is in use on one side and empty on the other.
  // At 10 ms the ABS ticks within each step are taken twice, through Scratch's copies of the step's start.
  for (const double dt : {0.0, 0.01}) {
    CAPTURE(dt);
    Model m = load_case(test::source_path("cases/collision/rear_end_braking.json"), test::case_options());
    if (dt > 0) m.sim.dt_s = dt;
    REQUIRE(m.vehicles.size() == 2);
    State a;
    Scratch ka;
    init_state(m, a, ka);
    for (long k = 0; k < std::lround(0.5 / m.sim.dt_s); ++k) REQUIRE(step(m, a, ka) == StepStatus::ok);
    State b = a;
    Scratch kb(m);
    long differing = 0, contact_steps = 0;
    for (long k = 0; k < std::lround(3.0 / m.sim.dt_s); ++k) {
      REQUIRE(step(m, a, ka) == StepStatus::ok);
      REQUIRE(step(m, b, kb) == StepStatus::ok);
      differing += !same_bits(a, b);
      contact_steps += a.pairs[0].active;
    }
    CHECK(differing == 0);
    CHECK(contact_steps > 0);  // the resumed part includes the impact
  }
}

namespace {

// One vehicle's recorder fed with ground velocities v(t) (world x, y; m/s) at dt (2 ms unless given), the position
// integrated from them and the heading turning at `yaw_rate`; returns the first standstill's time (stop_t_s, -1
// for none).
double first_standstill(const std::function<Vec3(double)>& v, double yaw_rate, double duration, double dt = 0.002) {
  const Model m = test::preset_case("compact_car");
  State s;
  Scratch k;
  init_state(m, s, k);
  s.vehicles[0].vehicle_out.velocity_world = v(0);
  VehicleResults out;
  VehicleRecorder rec(m, 0, s.vehicles[0], out);
  VehicleSimState st = s.vehicles[0];
  double t = 0;
  for (long i = 1; i <= std::lround(duration / dt); ++i) {
    t = i * dt;
    VehicleOutputs& o = st.vehicle_out;
    o.velocity_world = v(t);
    o.position += o.velocity_world * dt;
    o.yaw_rad = yaw_rate * t;
    o.speed_mps = o.velocity_world.head<2>().norm();
    o.vx_mps = std::cos(o.yaw_rad) * o.velocity_world.x() + std::sin(o.yaw_rad) * o.velocity_world.y();
    o.vy_mps = -std::sin(o.yaw_rad) * o.velocity_world.x() + std::cos(o.yaw_rad) * o.velocity_world.y();
    rec.observe(st, t - dt, t, false);
    rec.observe_rest(st, t);
  }
  rec.finish_samples(st, t, EndReason::rest);
  return out.totals.stop_t_s;
}

}  // namespace

// Found in session 13 (collision/junction_right_angle.json): after the impact the compact car slid sideways at
// 0.26 m/s while its heading turned past its path; its motion along the heading turned round, which was taken for
// a standstill, and a later swing at 0.53 m/s (at 1 ms, 0.37 m/s at 2 ms) for moving off: its stop moved 2 %.
TEST_CASE("the first standstill: the ground velocity turning round, not the heading's part of it; moving off is distance") {
  SUBCASE("a braked car whose speed passes through zero between two steps stood still there") {
    // 0.025 m/s at t = 1.000 s, -0.025 m/s one step later: no step lands below 0.02 m/s.
    const double t0 = first_standstill([](double t) { return Vec3(t < 1.001 ? 0.025 : -0.025 * std::exp(-(t - 1.002) / 0.05), 0, 0); }, 0, 2.0);
    CHECK(t0 == doctest::Approx(1.002));
  }
  SUBCASE("a car sliding sideways while its heading turns past its path has not") {
    // 0.3 m/s along y, decaying to rest from 1.5 s; the heading turns at 3 rad/s, so the velocity's part along it
    // changes sign every pi / 3 s (first at 1.05 s).
    const double t0 = first_standstill([](double t) { return Vec3(0, t < 1.5 ? 0.3 : 0.3 * std::exp(-(t - 1.5) / 0.1), 0); },
                                       -3.0, 3.0);
    CHECK(t0 > 1.5 + 0.1 * std::log(0.3 / 0.02) - 0.003);
    CHECK(t0 < 1.5 + 0.1 * std::log(0.3 / 0.02) + 0.003);
  }
  SUBCASE("a velocity that sweeps past zero at 0.021 m/s has not stood still, whatever the step") {
    // Found in session 14 (collision/offset_head_on_guardrail.json, the suv yawing slowly after the impact): the
    // test was the velocity's sign turning round within a step, which a velocity sweeping past zero passes when it
    // turns by more than 90 degrees in one step: here at 2 ms (0.025 to -0.05 m/s across 0.021 m/s), not at 1 or
    // 0.5 ms. It then moves off and decays to rest, below 0.02 m/s at 1.5 + 0.1 ln(0.3 / 0.02) s.
    auto sweep = [](double t) {
      return t < 1.5 ? Vec3(0.021, 0.05 * std::clamp(-(t - 1.0003) / 0.0006, -1.0, 1.0), 0)
                     : Vec3(0.3 * std::exp(-(t - 1.5) / 0.1), 0, 0);
    };
    const double settled = 1.5 + 0.1 * std::log(0.3 / 0.02);
    for (double dt : {0.002, 0.001, 0.0005}) {
      CAPTURE(dt);
      const double t0 = first_standstill(sweep, 0, 3.0, dt);
      CHECK(t0 > settled - 0.003);
      CHECK(t0 < settled + 0.003);
    }
  }
  SUBCASE("rocking at up to 0.6 m/s within 4 cm after it is not moving off; 0.3 m away is") {
    // Stopped at 1 s (speed falls through 0.02 m/s), then rocks: 0.6 m/s peak, amplitude 0.6 / (2 pi 2.4) = 4 cm.
    auto rock = [](double t) { return Vec3(t < 1.0 ? 1.0 - t : 0.6 * std::sin(2 * M_PI * 2.4 * (t - 1.0)) * std::exp(-(t - 1.0)), 0, 0); };
    CHECK(first_standstill(rock, 0, 6.0) == doctest::Approx(0.981).epsilon(0.0015));
    // The same stop, then pushed 0.5 m at 0.4 m/s from 1.5 s, stopping again at 2.75 s.
    auto pushed = [](double t) { return Vec3(t < 1.0 ? 1.0 - t : (t > 1.5 && t < 2.75 ? 0.4 : 0.0), 0, 0); };
    CHECK(first_standstill(pushed, 0, 4.0) == doctest::Approx(2.751).epsilon(0.0005));
  }
}

// An impulse impact within the step: the world steps both vehicles again to the instant of first touch and on from
// there (sim.cpp impact_within_step), so their wheels' spin and treads leave the impact when the bodies do. Moving
// only the poses back and forth by the time since first touch (engine/collision, the fallback) gave the wheels the
// impact up to a step late: in the right-angle junction the compact car's front wheels, spinning 30 % faster than
// the road after the impulse and pulled back within about 5 ms, had a slip of -0.068 / -0.023 at 1 / 0.5 ms 6 ms
// after the impact, and its ABS decided on that.
TEST_CASE("an impact within the step: every state of both vehicles leaves it at the same time, whatever the step") {
  auto j = test::read_json(test::source_path("cases/collision/junction_right_angle.json"));
  j["simulation"]["duration_s"] = 1.6;
  j["simulation"]["output_hz"] = 1000;
  j["road"]["import"]["file"] = test::source_path("cases/collision/junction_crossing.obj");
  std::vector<double> slip;
  for (double dt : {1e-3, 5e-4, 2.5e-4}) {
    j["simulation"]["dt_s"] = dt;
    const Results r = simulate(load_case_text(j.dump(), "junction.json", test::case_options()));
    REQUIRE(r.collisions.size() == 1);
    REQUIRE(r.collisions[0].t_s == doctest::Approx(1.5305).epsilon(2e-4));
    for (const Sample& x : r.vehicles[1].samples)
      if (std::abs(x.t_s - 1.536) < 1e-9) slip.push_back(x.w[kFL].slip);
  }
  REQUIRE(slip.size() == 3);
  MESSAGE("compact's front-left slip 6 ms after the impact at 1, 0.5, 0.25 ms: " << slip[0] << ", " << slip[1] << ", " << slip[2]);
  CHECK(std::abs(slip[0] - slip[1]) < 0.01);
  CHECK(std::abs(slip[1] - slip[2]) < 0.6 * std::abs(slip[0] - slip[1]));
}

// An ABS stop's valve decisions fall a control tick apart from one step to the next where its signals lie near the
// thresholds, so its stop moves by about 0.1-0.3 % with no trend as the step halves (test_full_vehicle "ABS stop
// from 100 km/h converges in the step"): at a 0.05 % tolerance Fig 15a is not converged at its 2 ms, and its stop,
// which moves 0.03 % from 2 to 1 ms, moves 0.11 % from 1 to 0.5 ms: it scatters.
TEST_CASE("check-step's verdict: threshold decisions scatter with the step") {
  const Model m = load_case(test::source_path("cases/paper/fig15a_abs_dry.json"), test::case_options());
  const StepCheck c = check_step(m, 0.0005);
  REQUIRE(c.finest);
  MESSAGE("stop changes " << c.vehicles[0].stop_change.value_or(-1) << ", then " << c.finer_vehicles[0].stop_change.value_or(-1));
  CHECK(c.verdict == StepVerdict::scatters);
}

// The verdict's third run (dt / 4): the paper's 40 km/h bump at a 4 ms step moves its final position by 0.42 % when
// halved and by 0.012 % when halved again, a discretisation error; at a 0.1 % tolerance it is converged at the
// half step, at 0.01 % converging (the second change under 0.6 of the first).
TEST_CASE("check-step's verdict: a discretisation error shrinks with the step, the third run says how") {
  auto j = test::read_json(test::source_path("cases/paper/fig10_11_bump_40kmh.json"));
  j["simulation"]["dt_s"] = 0.004;
  j["simulation"]["output_hz"] = 100;
  const Model m = load_case_text(j.dump(), "bump.json", test::case_options());
  const StepCheck loose = check_step(m, 0.001);
  CHECK_FALSE(loose.converged);
  REQUIRE(loose.finest);
  CHECK(loose.finest->dt_s == 0.001);
  CHECK(loose.vehicles[0].position_change > 0.003);
  CHECK(loose.finer_vehicles[0].position_change < 0.001);
  CHECK(loose.verdict == StepVerdict::converged_at_half_step);
  const StepCheck tight = check_step(m, 0.0001);
  CHECK(tight.verdict == StepVerdict::converging);
  CHECK(tight.finer_vehicles[0].position_change < 0.6 * tight.vehicles[0].position_change);
  CHECK(check_step(m, 0.01).verdict == StepVerdict::converged);
  CHECK_FALSE(check_step(m, 0.01).finest);
}
