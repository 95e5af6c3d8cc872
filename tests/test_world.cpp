// The world of vehicles: every shipped case's outputs unchanged by restructuring (hashes recorded before), the
// several-vehicle case format, outputs and the step's allocations.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "alloc_counter.h"
#include "crashsim/parallel.h"
#include "crashsim/sim.h"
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
  for (const char* c : {"cases/collision/offset_head_on_guardrail.json", "cases/collision/rear_end_braking.json",
                        "cases/default.json"}) {
    CAPTURE(c);
    const Model m = load_case(test::source_path(c), test::case_options());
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
  const Model m = load_case(test::source_path("cases/collision/rear_end_braking.json"), test::case_options());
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
