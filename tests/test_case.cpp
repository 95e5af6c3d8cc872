// Case files: every shipped case is valid; bad inputs are rejected with file, JSON pointer and expectation.
#include <doctest/doctest.h>

#include "support.h"

using namespace crashsim;
using namespace crashsim::test;
using nlohmann::ordered_json;

namespace {

ordered_json default_case() { return read_json(source_path("cases/default.json")); }

std::string error_of_text(const std::string& text, const std::string& name) { return case_error(text, "case-" + name); }

struct Bad {
  const char* name;
  const char* pointer;   // JSON pointer the message must name
  const char* expected;  // a fragment of what the message says was expected
  void (*mutate)(ordered_json&);
};

const Bad kBad[] = {
    {"unknown top key", "/vehcle", "did you mean \"vehicle\"", [](ordered_json& j) { j["vehcle"] = 1; }},
    {"unknown sim key", "/simulation/dt", "did you mean \"dt_s\"", [](ordered_json& j) { j["simulation"]["dt"] = 1; }},
    {"dt too large", "/simulation/dt_s", "[1e-05, 0.01]", [](ordered_json& j) { j["simulation"]["dt_s"] = 0.02; }},
    {"dt zero", "/simulation/dt_s", "[1e-05, 0.01]", [](ordered_json& j) { j["simulation"]["dt_s"] = 0; }},
    {"dt negative", "/simulation/dt_s", "(got -0.001)", [](ordered_json& j) { j["simulation"]["dt_s"] = -0.001; }},
    {"duration too long", "/simulation/duration_s", "3600", [](ordered_json& j) { j["simulation"]["duration_s"] = 4000; }},
    {"output above step rate", "/simulation/output_hz", "at most", [](ordered_json& j) { j["simulation"]["output_hz"] = 5000; }},
    {"negative mass", "/vehicle/mass_kg", "got -1300", [](ordered_json& j) { j["vehicle"]["mass_kg"] = -1300; }},
    {"NaN as text", "/vehicle/mass_kg", "expected a number", [](ordered_json& j) { j["vehicle"]["mass_kg"] = "NaN"; }},
    {"friction above 2", "/surfaces/my_wet/mu_long_peak", "(0, 2]", [](ordered_json& j) { j["surfaces"]["my_wet"]["mu_long_peak"] = 2.5; }},
    {"slide above peak", "/surfaces/my_wet", "not above peak", [](ordered_json& j) { j["surfaces"]["my_wet"]["mu_long_slide"] = 0.9; }},
    {"new surface incomplete", "/surfaces/slush/mu_long_slide", "missing", [](ordered_json& j) { j["surfaces"]["slush"] = {{"mu_long_peak", 0.3}}; }},
    {"polygon of two points", "/road/patches/0/polygon_m", "3", [](ordered_json& j) { j["road"]["patches"][0]["polygon_m"] = {{40, -3.5}, {60, -3.5}}; }},
    {"unknown surface", "/road/surface", "surface name", [](ordered_json& j) { j["road"]["surface"] = "lava"; }},
    {"zero node spacing", "/road/node_spacing_m", "expected a number", [](ordered_json& j) { j["road"]["node_spacing_m"] = 0; }},
    {"bump too high", "/road/bumps/0/height_m", "expected a number", [](ordered_json& j) { j["road"]["bumps"][0]["height_m"] = 1.0; }},
    {"coincident rail nodes", "/guardrails/0/nodes_m/1", "at least 1 mm", [](ordered_json& j) { j["guardrails"][0]["nodes_m"] = {{0, 4, 0}, {0, 4, 0}}; }},
    {"unknown preset", "/vehicle/preset", "compact_car", [](ordered_json& j) { j["vehicle"]["preset"] = "tractor"; }},
    {"wrong schema", "/schema", "crashsim-case/1", [](ordered_json& j) { j["schema"] = "crashsim-case/9"; }},
    {"missing name", "/name", "missing", [](ordered_json& j) { j.erase("name"); }},
    {"missing road", "/road", "missing", [](ordered_json& j) { j.erase("road"); }},
    {"negative speed", "/initial/speed_kmh", "[0, 300]", [](ordered_json& j) { j["initial"]["speed_kmh"] = -5; }},
    {"heading as text", "/initial/heading_deg", "expected a number", [](ordered_json& j) { j["initial"]["heading_deg"] = "north"; }},
    {"start off the road", "/initial", "on the road", [](ordered_json& j) { j["initial"]["y_m"] = 50; }},
    {"times not increasing", "/driver/brake/1/t_s", "strictly increasing", [](ordered_json& j) { j["driver"]["brake"][1]["t_s"] = 0.5; }},
    {"pedal force too high", "/driver/brake/1/pedal_force_N", "[0, 2000]", [](ordered_json& j) { j["driver"]["brake"][1]["pedal_force_N"] = 5000; }},
    {"braked wheels", "/brakes/braked_wheels", "\"front\"", [](ordered_json& j) { j["brakes"]["braked_wheels"] = "middle"; }},
    {"air fraction above 1", "/brakes/air_fraction", "expected a number", [](ordered_json& j) { j["brakes"]["air_fraction"] = 1.5; }},
    {"self-crossing contour", "/vehicle/contour_m", "simple polygon", [](ordered_json& j) { j["vehicle"]["contour_m"] = {{2, 0.8}, {-2, 0.8}, {2, -0.8}, {-2, -0.8}}; }},
    {"contour beside the CG", "/vehicle/contour_m", "CG (0, 0) inside", [](ordered_json& j) { j["vehicle"]["contour_m"] = {{3, 1}, {5, 1}, {5, 2}, {3, 2}}; }},
    {"top level not an object", "", "expected an object", [](ordered_json& j) { j = ordered_json::array(); }},
};

}  // namespace

TEST_CASE("the default case is valid and means what it says") {
  const Model m = load_case(source_path("cases/default.json"), case_options());
  CHECK(m.name == "Straight braking, dry asphalt, 60 km/h");
  CHECK(m.sim.dt_s == SimSettings{}.dt_s);  // the default step
  CHECK(m.vehicles[0].params().total_mass_kg() == doctest::Approx(1300).epsilon(1e-9));
  CHECK(m.vehicles[0].initial.speed_mps == doctest::Approx(60 / 3.6));
  CHECK(m.vehicles[0].initial.y_m == doctest::Approx(-1.75));
  CHECK(m.vehicles[0].driver.pedal_force_N.at(0.6) == doctest::Approx(250));
  CHECK(m.vehicles[0].driver.pedal_force_N.at(5.0) == doctest::Approx(500));
  CHECK(m.vehicles[0].driver.pedal_force_N.first_time_above(0.0) == doctest::Approx(0.5));
  CHECK(m.guardrails.size() == 1);
  CHECK(m.vehicles[0].contact != nullptr);
  CHECK(m.case_sha256.size() == 64);
  // The ice patch is in the lane at x 40..60: the road under it reports ice friction.
  TerrainSample s;
  REQUIRE(m.road->sample(50.0, -1.75, s));
  CHECK(s.friction.mu_long_slide == doctest::Approx(0.07));
  REQUIRE(m.road->sample(20.0, -1.75, s));
  CHECK(s.friction.mu_long_slide == doctest::Approx(0.75));
}

TEST_CASE("a clockwise body contour is stored counter-clockwise, as the contact normals need") {
  const std::string path = scratch_dir("case-clockwise") + "/case.json";
  ordered_json j = default_case();
  j["vehicle"]["contour_m"] = {{2, 0.8}, {2, -0.8}, {-2, -0.8}, {-2, 0.8}};
  write_text(path, j.dump());
  const Model m = load_case(path, case_options());
  const auto& c = m.vehicles[0].params().contour_m;
  double area2 = 0;
  for (size_t i = 0; i < c.size(); ++i) area2 += c[i].x() * c[(i + 1) % c.size()].y() - c[(i + 1) % c.size()].x() * c[i].y();
  CHECK(area2 / 2 == doctest::Approx(4 * 1.6));
}

TEST_CASE("sha256 matches the FIPS 180-4 examples") {
  CHECK(sha256_hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(sha256_hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST_CASE("malformed JSON names line and column") {
  const std::string msg = error_of_text("{\n  \"schema\": \"crashsim-case/1\",\n  \"name\" \"x\"\n}\n", "malformed");
  CHECK(msg.find("line 3, column") != std::string::npos);
  CHECK(msg.find("malformed JSON") != std::string::npos);
}

TEST_CASE("an empty file is malformed JSON") {
  CHECK(error_of_text("", "empty").find("malformed JSON") != std::string::npos);
}

TEST_CASE("bad inputs are rejected with file, pointer and what was expected") {
  for (const Bad& b : kBad) {
    const std::string what = b.name;
    CAPTURE(what);
    ordered_json j = default_case();
    b.mutate(j);
    const std::string name = std::string("bad-") + std::to_string(&b - kBad);
    const std::string msg = error_of_text(j.dump(2), name);
    const std::string path = std::string(CRASHSIM_BINARY_DIR) + "/test-scratch/case-" + name + "/case.json";
    CAPTURE(msg);
    CHECK(msg.rfind(path + ": " + (b.pointer[0] ? b.pointer : "/") + ": ", 0) == 0);
    CHECK(msg.find(b.expected) != std::string::npos);
    CHECK(msg.find('\n') == std::string::npos);
  }
  CHECK(sizeof kBad / sizeof kBad[0] >= 20);
}
