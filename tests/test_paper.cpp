// The shipped case library: every case runs, and the facts the paper's figures show hold, with numbers.
#include <doctest/doctest.h>

#include <cmath>
#include <map>

#include <cstring>

#include "abs_cycles.h"
#include "cli/outputs.h"
#include "crashsim/sim.h"
#include "support.h"

using namespace crashsim;
using namespace crashsim::test;

namespace {

struct Run {
  Model model;
  Results results;
};

// Each case is simulated once per test binary, however many tests look at it.
const Run& run(const std::string& rel) {
  static std::map<std::string, Run> cache;
  auto it = cache.find(rel);
  if (it == cache.end()) {
    Model m = load_case(source_path("cases/" + rel), case_options());
    Results r = simulate(m);
    it = cache.emplace(rel, Run{std::move(m), std::move(r)}).first;
  }
  return it->second;
}

double stop_distance(const Run& r) {
  REQUIRE(r.results.vehicles[0].totals.stop_t_s >= 0);
  return r.results.vehicles[0].totals.stop_path_m - r.results.vehicles[0].totals.path_at_brake_m;
}

double heading_change_deg(const Run& r) {
  return (r.results.vehicles[0].samples.back().yaw_rad - r.results.vehicles[0].samples.front().yaw_rad) * 180.0 / kPi;
}

double min_fz_after(const Run& r, double x_from, double x_to, int wheel) {
  double m = 1e12;
  for (const Sample& s : r.results.vehicles[0].samples)
    if (s.w[wheel].x_m > x_from && s.w[wheel].x_m < x_to) m = std::min(m, s.w[wheel].fz_N);
  return m;
}

double max_fz(const Run& r, int wheel) {
  double m = 0;
  for (const Sample& s : r.results.vehicles[0].samples) m = std::max(m, s.w[wheel].fz_N);
  return m;
}

}  // namespace

TEST_CASE("every shipped case runs to a physical end") {
  for (const auto& e : std::filesystem::recursive_directory_iterator(source_path("cases"))) {
    if (e.path().extension() != ".json") continue;
    const std::string rel = std::filesystem::relative(e.path(), source_path("cases")).string();
    CAPTURE(rel);
    const Run& r = run(rel);
    CHECK(r.results.end_reason != EndReason::diverged);
    CHECK(!r.results.vehicles[0].samples.empty());
  }
}

TEST_CASE("Fig 9a/9b: all wheels stop shortest; front-only goes straight, rear-only yaws") {
  const Run& all = run("paper/fig09a_dry_all_wheels.json");
  const Run& front = run("paper/fig09b_front_only.json");
  const Run& rear = run("paper/fig09b_rear_only.json");
  const double v = 60 / 3.6;
  // Locked wheels on dry asphalt: between the sliding and the peak friction stopping distances,
  // plus the distance covered while the pressure builds (at most 0.3 s at 60 km/h).
  CHECK(stop_distance(all) > v * v / (2 * 1.17 * kGravity));  // dry asphalt's peak, assets/surfaces.json
  CHECK(stop_distance(all) < v * v / (2 * 0.75 * kGravity) + 0.3 * v);
  CHECK(stop_distance(all) < stop_distance(front));
  CHECK(stop_distance(all) < stop_distance(rear));
  CHECK(std::abs(heading_change_deg(front)) < 3.0);
  CHECK(std::abs(heading_change_deg(rear)) > 20.0);
}

TEST_CASE("Fig 9c: a slippery section under one side lengthens the stop and deflects the car") {
  const Run& dry = run("paper/fig09a_dry_all_wheels.json");
  const Run& slip = run("paper/fig09c_slippery_section.json");
  CHECK(stop_distance(slip) > stop_distance(dry) * 1.1);
  CHECK(std::abs(heading_change_deg(slip)) > 5.0);
}

TEST_CASE("Figs 10/11: over the bump the wheels lose contact above a speed, with a landing peak") {
  const Run& slow = run("paper/fig10_11_bump_10kmh.json");
  const Run& fast = run("paper/fig10_11_bump_60kmh.json");
  const double static_fl = slow.results.vehicles[0].samples.front().w[kFL].fz_N;
  REQUIRE(static_fl > 1000);
  // At 10 km/h every wheel stays on the road over and after the bump.
  for (int w = 0; w < kWheels; ++w) CHECK(min_fz_after(slow, 27.0, 35.0, w) > 0.0);
  // At 40 and 60 km/h the front-left wheel leaves the road after the crest (zero reaction) and lands with a
  // peak; the peak grows with speed.
  double previous = max_fz(slow, kFL);
  for (const char* rel : {"paper/fig10_11_bump_20kmh.json", "paper/fig10_11_bump_40kmh.json",
                          "paper/fig10_11_bump_60kmh.json"}) {
    CAPTURE(rel);
    const Run& r = run(rel);
    CHECK(max_fz(r, kFL) > previous);
    previous = max_fz(r, kFL);
  }
  for (const Run* r : {&run("paper/fig10_11_bump_40kmh.json"), &fast}) {
    CHECK(min_fz_after(*r, 30.0, 36.0, kFL) == 0.0);
    CHECK(max_fz(*r, kFL) > 2.0 * static_fl);
  }
}

TEST_CASE("Fig 12: the parapet redirects the car; wet asphalt changes the exit path") {
  const Run& dry = run("paper/fig12a_guardrail_dry.json");
  const Run& wet = run("paper/fig12b_guardrail_wet.json");
  for (const Run* r : {&dry, &wet}) {
    REQUIRE(!r->results.vehicles[0].impacts.empty());
    const Impact& k = r->results.vehicles[0].impacts.front();
    CHECK(k.speed_mps == doctest::Approx(60 / 3.6).epsilon(0.05));
    CHECK(k.angle_rad == doctest::Approx(10 * kPi / 180).epsilon(0.15));
    CHECK(k.exit_angle_rad < k.angle_rad);  // turned towards the rail's direction
    // The car never passes through the rail at y = 5 m.
    for (const Sample& s : r->results.vehicles[0].samples) CHECK(s.y_m < 5.0);
  }
  const Sample& a = dry.results.vehicles[0].samples.back();
  const Sample& b = wet.results.vehicles[0].samples.back();
  CHECK(std::hypot(a.x_m - b.x_m, a.y_m - b.y_m) > 1.0);
}

TEST_CASE("Fig 15: ABS cycles, slip stays bounded, dry stops shorter than wet") {
  const Run& dry = run("paper/fig15a_abs_dry.json");
  const Run& wet = run("paper/fig15b_abs_wet.json");
  for (const Run* r : {&dry, &wet}) {
    AbsCycleCounter fl;
    for (const Sample& s : r->results.vehicles[0].samples) fl.add(s.w[kFL].abs_mode);
    CHECK(fl.cycles >= 3);
    for (int w = 0; w < kWheels; ++w) CHECK(r->results.vehicles[0].totals.locked_time_s[w] < 0.2);
  }
  CHECK(stop_distance(dry) < stop_distance(wet));
  const double v = 60 / 3.6;
  CHECK(stop_distance(dry) < v * v / (2 * 0.75 * kGravity) + 0.3 * v);  // better than locked wheels
}

TEST_CASE("UN R13-H style stop from 100 km/h within 0.1 v + 0.0060 v^2") {
  const Run& r = run("standards/r13h_100kmh_stop.json");
  CHECK(stop_distance(r) < 0.1 * 100 + 0.0060 * 100 * 100);
}

TEST_CASE("same case, same binary: bit-identical results") {
  const Model m = load_case(source_path("cases/paper/fig15a_abs_dry.json"), case_options());
  const Results a = simulate(m), b = simulate(m);
  CHECK(a.steps == b.steps);
  CHECK(timeseries_csv(a.vehicles[0]) == timeseries_csv(b.vehicles[0]));  // 9 significant digits of every column
  const Sample& x = a.vehicles[0].samples.back();
  const Sample& y = b.vehicles[0].samples.back();
  CHECK(std::memcmp(&x.x_m, &y.x_m, sizeof(double)) == 0);  // and the final state to the last bit
  CHECK(std::memcmp(&x.y_m, &y.y_m, sizeof(double)) == 0);
  CHECK(std::memcmp(&x.yaw_rad, &y.yaw_rad, sizeof(double)) == 0);
}
