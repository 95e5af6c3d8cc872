// The pieces studies of many runs share: case values at JSON pointers, one parsed source compiled from many
// threads, the evidence/unknowns reader and parallel_for.
#include <doctest/doctest.h>

#include <atomic>
#include <stdexcept>

#include "crashsim/parallel.h"
#include "crashsim/study.h"
#include "support.h"

using namespace crashsim;
using namespace crashsim::test;
using nlohmann::ordered_json;

namespace {

std::string write_case(const ordered_json& j, const std::string& name) {
  const std::string path = scratch_dir("study-" + name) + "/case.json";
  write_text(path, j.dump(2));
  return path;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

ordered_json default_case() { return read_json(source_path("cases/default.json")); }

}  // namespace

TEST_CASE("case values replace numbers, add members and name the pointer when they cannot be set") {
  const std::string path = write_case(default_case(), "values");
  const auto src = read_case(path, case_options());
  CHECK(case_path(*src) == path);
  CHECK(case_sha256(*src) == sha256_hex(read_file_bytes(path)));
  const Model plain = load_case(*src);
  CHECK(plain.vehicles[0].initial.speed_mps == doctest::Approx(60 / 3.6));
  const Model fast = load_case(*src, {{"/initial/speed_kmh", 90}, {"/driver/brake/1/pedal_force_N", 700}});
  CHECK(fast.vehicles[0].initial.speed_mps == doctest::Approx(90 / 3.6));
  CHECK(fast.vehicles[0].driver.pedal_force_N.points[1].second == 700);
  // A preset's value is overridden by a new member of the case's section.
  CHECK(load_case(*src, {{"/vehicle/wheel_radius_m", 0.33}}).vehicles[0].params().wheel_radius_m == doctest::Approx(0.33));
  // A library surface gains an entry of the case's own map; only that key changes.
  const Model slick = load_case(*src, {{"/surfaces/dry_asphalt/mu_long_slide", 0.5}});
  for (const Surface& s : slick.surfaces)
    if (s.name == "dry_asphalt") CHECK(s.friction.mu_long_slide == 0.5);
  CHECK(case_text(*src, {{"/surfaces/gravel/mu_long_peak", 0.6}}).find("\"gravel\"") != std::string::npos);

  CHECK(error_of([&] { load_case(*src, {{"/brakes/abs", 1}}); }).find("/brakes/abs: expected a number to replace") !=
        std::string::npos);
  CHECK(error_of([&] { load_case(*src, {{"/nosuch/key", 1}}); }).find("/nosuch: expected this to exist") !=
        std::string::npos);
  CHECK(error_of([&] { load_case(*src, {{"/driver/brake/7", 1}}); }).find("an index of the list") !=
        std::string::npos);
  CHECK(error_of([&] { load_case(*src, {{"/initial/speed_kmhh", 1}}); }).find("/initial/speed_kmhh: unknown key") !=
        std::string::npos);
  CHECK(error_of([&] { load_case(*src, {{"/initial/speed_kmh", 400}}); }).find("/initial/speed_kmh: expected") !=
        std::string::npos);
  CHECK(error_of([&] { load_case(*src, {{"/surfaces/nosuch/mu_long_peak", 1}}); }).find("/surfaces/nosuch/") !=
        std::string::npos);
}

TEST_CASE("many threads compile one source; the road is shared unless a value touches it") {
  const auto src = read_case(write_case(default_case(), "threads"), case_options());
  std::vector<Model> models(8);
  parallel_for(models.size(), 4, [&](std::size_t i) {
    models[i] = load_case(*src, {{"/initial/speed_kmh", 40.0 + double(i)}});
  });
  for (std::size_t i = 0; i < models.size(); ++i) {
    CHECK(models[i].vehicles[0].initial.speed_mps == doctest::Approx((40.0 + double(i)) / 3.6));
    CHECK(models[i].road == models[0].road);
  }
  const Model other = load_case(*src, {{"/surfaces/dry_asphalt/mu_long_peak", 1.0}});
  CHECK(other.road != models[0].road);
  CHECK(load_case(*src, {{"/road/length_m", 120}}).road != models[0].road);
}

TEST_CASE("evidence and unknowns are read in SI; a plain load checks them") {
  const std::string path = source_path("tests/data/all_keys.json");
  const auto src = read_case(path, case_options());
  const StudySpec s = read_study(*src);
  REQUIRE(s.evidence.size() == 5);
  CHECK(s.evidence[0].kind == EvidenceKind::rest);
  CHECK(s.evidence[0].has_heading);
  CHECK(s.evidence[0].heading_rad == doctest::Approx(5 * kPi / 180));
  CHECK(s.evidence[0].tolerance_rad == doctest::Approx(3 * kPi / 180));
  CHECK(s.evidence[0].source == "police sketch");
  CHECK(s.evidence[1].kind == EvidenceKind::mark);
  CHECK(s.evidence[1].points_m.size() == 2);
  CHECK(s.evidence[2].event == "brake_on");
  CHECK(s.evidence[3].speed_mps == doctest::Approx(100 / 3.6));
  CHECK(s.evidence[3].tolerance_mps == doctest::Approx(2 / 3.6));
  CHECK(s.evidence[3].t_s == -1.0);
  CHECK(s.evidence[4].guardrail == 0);
  REQUIRE(s.unknowns.size() == 1);
  CHECK(s.unknowns[0].pointer == "/initial/speed_kmh");
  // Values reach the evidence too (uncertain measurements).
  CHECK(read_study(*src, {{"/evidence/0/x_m", 31}}).evidence[0].point_m.x() == 31);
  CHECK(read_study(*read_case(source_path("cases/default.json"), case_options())).evidence.empty());

  auto bad = [&](const char* name, const std::function<void(ordered_json&)>& mutate) {
    ordered_json j = read_json(path);
    mutate(j);
    return error_of([&] { load_case(write_case(j, name), case_options()); });
  };
  CHECK(bad("kind", [](ordered_json& j) { j["evidence"][0]["kind"] = "skid"; }).find("/evidence/0/kind") !=
        std::string::npos);
  CHECK(bad("missing", [](ordered_json& j) { j["evidence"][1].erase("tolerance_m"); })
            .find("/evidence/1/tolerance_m: required number is missing for a mark") != std::string::npos);
  CHECK(bad("zero tol", [](ordered_json& j) { j["evidence"][2]["tolerance_m"] = 0; }).find("/evidence/2/tolerance_m") !=
        std::string::npos);
  CHECK(bad("typo", [](ordered_json& j) { j["evidence"][3]["speed_kph"] = 1; }).find("/evidence/3/speed_kph") !=
        std::string::npos);
  CHECK(bad("vehicle", [](ordered_json& j) { j["evidence"][0]["vehicle"] = "car 2"; }).find("one vehicle") !=
        std::string::npos);
  CHECK(bad("range", [](ordered_json& j) { j["unknowns"][0]["max"] = 10; }).find("/unknowns/0/max: expected max above") !=
        std::string::npos);
  CHECK(bad("twice", [](ordered_json& j) { j["unknowns"].push_back(j["unknowns"][0]); })
            .find("/unknowns/1/pointer: expected each pointer once") != std::string::npos);
}

TEST_CASE("parallel_for covers every index once and rethrows the lowest failure") {
  for (unsigned threads : {1u, 2u, 3u, 0u}) {
    std::vector<int> hits(100, 0);
    parallel_for(hits.size(), threads, [&](std::size_t i) { hits[i] += 1; });
    CHECK(std::count(hits.begin(), hits.end(), 1) == 100);
    std::string what;
    try {
      parallel_for(50, threads, [&](std::size_t i) {
        if (i == 17 || i == 30) throw std::runtime_error("failed " + std::to_string(i));
      });
    } catch (const std::runtime_error& e) {
      what = e.what();
    }
    CHECK(what == "failed 17");
  }
  CHECK(thread_count(0) >= 1);
  CHECK(thread_count(3) == 3);
  parallel_for(0, 2, [](std::size_t) { FAIL("no index"); });
}
