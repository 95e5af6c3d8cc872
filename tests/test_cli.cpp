// The `crashsim` command: outputs, exit codes, determinism, every shipped case valid.
#include <doctest/doctest.h>

#include <stb/stb_image.h>

#include <set>

#include "cli/outputs.h"
#include "support.h"

using namespace crashsim;
using namespace crashsim::test;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> shipped_cases() {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(source_path("cases")))
    if (e.path().extension() == ".json") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

// The header row: the first line, as the outputs contract says.
std::vector<std::string> csv_header(const std::string& path) {
  std::ifstream f(path);
  std::string line, cell;
  std::getline(f, line);
  std::vector<std::string> cols;
  std::stringstream s(line);
  while (std::getline(s, cell, ',')) cols.push_back(cell);
  return cols;
}

}  // namespace

TEST_CASE("--version and --help") {
  const auto v = run_crashsim("--version");
  CHECK(v.exit_code == 0);
  // The version, then whether this build spreads `uncertainty` over MPI ranks.
  const std::string head = std::string("crashsim ") + CRASHSIM_VERSION + " (";
  CHECK(v.out.compare(0, head.size(), head) == 0);
  CHECK((v.out.find("(MPI (") != std::string::npos || v.out.find("(no MPI (built without it))") != std::string::npos));
  const auto h = run_crashsim("--help");
  CHECK(h.exit_code == 0);
  CHECK(h.out.find("crashsim run CASE.json -o DIR") != std::string::npos);
  CHECK(run_crashsim("").exit_code == 2);
  CHECK(run_crashsim("fly").exit_code == 2);
  CHECK(run_crashsim("run " + source_path("cases/default.json") + " --bogus -o x").exit_code == 2);
}

TEST_CASE("every shipped case validates") {
  const auto cases = shipped_cases();
  REQUIRE(!cases.empty());
  std::string args;
  for (const auto& c : cases) args += " " + c;
  const auto r = run_crashsim("validate" + args);
  CAPTURE(r.out);
  CHECK(r.exit_code == 0);
}

TEST_CASE("bad input: one line, exit 2, nothing written") {
  const std::string dir = scratch_dir("cli-bad");
  const std::string bad = dir + "/bad.json";
  write_text(bad, "{\"schema\": \"crashsim-case/1\", \"name\": \"x\", \"vehicle\": {\"preset\": \"compact_car\"}}");
  const auto r = run_crashsim("run " + bad + " -o " + dir + "/out");
  CHECK(r.exit_code == 2);
  CHECK(r.out == "crashsim: error: " + bad + ": /road: required object is missing\n");
  CHECK(!fs::exists(dir + "/out"));
  const auto v = run_crashsim("validate " + bad);
  CHECK(v.exit_code == 2);
  CHECK(std::count(v.out.begin(), v.out.end(), '\n') == 1);
}

TEST_CASE("two vehicles: summary.json's vehicles and collisions keys in order, one timeseries file per vehicle") {
  const std::string a = scratch_dir("cli-run-two");
  const auto r = run_crashsim("run " + source_path("cases/collision/rear_end_braking.json") + " -o " + a + " --no-images");
  CAPTURE(r.out);
  REQUIRE(r.exit_code == 0);
  const auto s = read_json(a + "/summary.json");
  const auto keys = [](const nlohmann::ordered_json& o) {
    std::vector<std::string> k;
    for (auto it = o.begin(); it != o.end(); ++it) k.push_back(it.key());
    return k;
  };
  const auto o = nlohmann::ordered_json::parse(read_file_bytes(a + "/summary.json"));
  CHECK(keys(o) == std::vector<std::string>{"schema", "tool", "case", "sim", "vehicles", "collisions"});
  REQUIRE(o["vehicles"].size() == 2);
  for (int k = 0; k < 2; ++k) {
    CHECK(keys(o["vehicles"][k]) ==
          std::vector<std::string>{"name", "timeseries", "vehicle", "wheels", "left_road", "events", "impacts"});
    CHECK(csv_header(a + "/" + o["vehicles"][k]["timeseries"].get<std::string>()) == csv_header(a + "/timeseries.csv"));
  }
  CHECK(o["vehicles"][0]["name"] == "lead");
  CHECK(o["vehicles"][1]["timeseries"] == "timeseries_1.csv");
  REQUIRE(!o["collisions"].empty());
  const auto& c = o["collisions"][0];
  CHECK(keys(c) == std::vector<std::string>{"t_s", "vehicles", "model", "x_m", "y_m", "closing_speed_kmh",
                                             "delta_v_kmh", "pdof_deg", "ees_kmh", "energy_dissipated_kJ",
                                             "restitution", "crush"});
  CHECK(c["model"] == "soft");
  for (const char* k : {"delta_v_kmh", "pdof_deg", "ees_kmh"}) CHECK(c[k].size() == 2);
  // The soft model's crush profile of each vehicle: the follower's front, the lead's rear.
  REQUIRE(c["crush"].size() == 2);
  CHECK(c["crush"][0]["zone"] == "rear");
  CHECK(c["crush"][1]["zone"] == "front");
  for (const auto& p : c["crush"]) {
    CHECK(keys(p) == std::vector<std::string>{"zone", "width_m", "max_depth_m", "stations"});
    CHECK(p["stations"].size() == 9);
    CHECK(keys(p["stations"][0]) == std::vector<std::string>{"x_m", "y_m", "depth_m", "residual_m"});
    CHECK(p["max_depth_m"].get<double>() > 0);
  }
  // The momentum the two exchanged: delta-V in inverse ratio of the masses.
  const double m0 = s["vehicles"][0]["vehicle"]["mass_kg"], m1 = s["vehicles"][1]["vehicle"]["mass_kg"];
  CHECK(c["delta_v_kmh"][0].get<double>() / c["delta_v_kmh"][1].get<double>() == doctest::Approx(m1 / m0).epsilon(1e-6));
}

TEST_CASE("run writes summary.json and timeseries.csv with every documented field, identically twice") {
  const std::string a = scratch_dir("cli-run-a"), b = scratch_dir("cli-run-b");
  const std::string c = source_path("cases/default.json");
  const auto ra = run_crashsim("run " + c + " -o " + a + " --no-images");
  CAPTURE(ra.out);
  REQUIRE(ra.exit_code == 0);
  REQUIRE(run_crashsim("run " + c + " -o " + b + " --no-images").exit_code == 0);
  for (const char* f : {"summary.json", "timeseries.csv"}) {
    CAPTURE(f);
    CHECK(read_file_bytes(a + "/" + f) == read_file_bytes(b + "/" + f));
  }
  const auto s = read_json(a + "/summary.json");
  CHECK(s["schema"] == "crashsim-summary/2");
  CHECK(s["tool"]["version"] == CRASHSIM_VERSION);
  CHECK(s["case"]["name"] == "Straight braking, dry asphalt, 60 km/h");
  CHECK(s["case"]["sha256"] == sha256_hex(read_file_bytes(c)));
  for (const char* k : {"duration_s", "steps", "dt_s", "end_reason"}) CHECK(s["sim"].contains(k));
  CHECK(s["sim"]["end_reason"] == "rest");
  for (const char* k : {"initial_speed_kmh", "final", "stop_time_s", "stop_distance_m", "path_length_m",
                        "max_decel_mps2"})
    CHECK(s["vehicles"][0]["vehicle"].contains(k));
  for (const char* k : {"x_m", "y_m", "heading_deg", "speed_kmh"}) CHECK(s["vehicles"][0]["vehicle"]["final"].contains(k));
  CHECK(s["vehicles"][0]["vehicle"]["initial_speed_kmh"].get<double>() == doctest::Approx(60.0).epsilon(1e-3));
  CHECK(s["vehicles"][0]["impacts"].is_array());
  for (const char* w : {"fl", "fr", "rl", "rr"}) {
    CHECK(s["vehicles"][0]["wheels"][w].contains("max_pressure_bar"));
    CHECK(s["vehicles"][0]["wheels"][w].contains("locked_time_s"));
  }
  const auto info = read_json(a + "/run-info.json");
  CHECK(info.contains("wall_s"));
  CHECK(info.contains("sim_wall_s"));

  const auto cols = csv_header(a + "/timeseries.csv");
  const std::set<std::string> have(cols.begin(), cols.end());
  std::vector<std::string> want = {"t_s", "x_m", "y_m", "z_m", "roll_deg", "pitch_deg", "yaw_deg", "vx_mps",
                                   "vy_mps", "speed_kmh", "ax_mps2", "ay_mps2", "az_mps2", "yaw_rate_degps",
                                   "pedal_force_N", "p_master_bar"};
  for (const char* w : {"fl", "fr", "rl", "rr"})
    for (const char* stem : {"omega_%s_radps", "slip_%s", "mu_%s", "fz_%s_N", "zc_%s_m", "p_%s_bar",
                             "brake_torque_%s_Nm", "abs_%s"}) {
      char buf[64];
      std::snprintf(buf, sizeof buf, stem, w);
      want.push_back(buf);
    }
  for (const auto& w : want) {
    CAPTURE(w);
    CHECK(have.count(w) == 1);
  }
  // No temporary files are left behind.
  for (const auto& e : fs::directory_iterator(a)) CHECK(e.path().string().find(".tmp") == std::string::npos);
}

namespace {

// Every file in dir names the tool version and the case's SHA-256 in its own bytes (case.json is the case: its
// hash must be the recorded one); `want` lists files that must be there, so a missing output fails too.
void check_provenance(const std::string& dir, const std::string& hex, const std::vector<std::string>& want) {
  const std::string tool = std::string("crashsim ") + CRASHSIM_VERSION;
  std::set<std::string> seen;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), dir).string(), bytes = read_file_bytes(e.path().string());
    CAPTURE(rel);
    seen.insert(rel);
    if (rel == "case.json") {
      CHECK(sha256_hex(bytes) == hex);
    } else if (e.path().extension() == ".json") {
      const auto j = nlohmann::json::parse(bytes);
      CHECK((rel == "summary.json" ? j["tool"]["version"] : j["tool_version"]) == CRASHSIM_VERSION);
      CHECK((rel == "summary.json" ? j["case"]["sha256"] : j["case_sha256"]) == hex);
    } else if (rel == "timeseries.csv") {
      // A plain table, header first, so any CSV reader loads it; its provenance is in the JSON files beside it.
      CHECK(bytes.rfind("t_s,", 0) == 0);
    } else {
      CHECK(bytes.find(tool) != std::string::npos);
      CHECK(bytes.find(hex) != std::string::npos);
    }
    // Where each format keeps it: SVG metadata, a GIF comment extension.
    const std::string line = tool + "; case sha256 " + hex;
    if (e.path().extension() == ".svg") CHECK(bytes.find("<metadata>" + line + "</metadata>") != std::string::npos);
    if (rel == "animation.gif")
      CHECK(bytes.find(std::string("\x21\xFE") + static_cast<char>(line.size()) + line + '\0') != std::string::npos);
  }
  for (const auto& w : want) {
    CAPTURE(w);
    CHECK(seen.count(w) == 1);
  }
}

}  // namespace

TEST_CASE("every output of run and render names the tool version and the case's SHA-256") {
  auto c = read_json(source_path("cases/default.json"));
  c["simulation"]["duration_s"] = 1.0;  // short: the test is about the files, not the stop
  const std::string dir = scratch_dir("cli-provenance");
  write_text(dir + "/short.json", c.dump(2));
  const std::string hex = sha256_hex(read_file_bytes(dir + "/short.json"));
  const std::string out = dir + "/out", opts = " --video --chase-still 0.5 --size 320x180";
  const auto r = run_crashsim("run " + dir + "/short.json -o " + out + opts);
  CAPTURE(r.out);
  REQUIRE(r.exit_code == 0);
  std::vector<std::string> pictures = {"trajectory.png", "chase.png", "animation.mp4", "animation.gif"};
  for (const char* f : {"fig10_wheel_travel", "fig11_normal_reactions", "fig13_probe_pressure_velocity",
                        "fig14_braking_force", "fig15_braking_dynamics", "wheel_pressures", "accelerations"})
    for (const char* ext : {".png", ".svg"}) pictures.push_back(std::string("charts/") + f + ext);
  std::vector<std::string> all = {"summary.json", "timeseries.csv", "case.json", "run-info.json", "manifest.json"};
  all.insert(all.end(), pictures.begin(), pictures.end());
  check_provenance(out, hex, all);

  // The redraw reads the results back and writes the same provenance.
  for (const auto& p : pictures) fs::remove(out + "/" + p);
  const auto again = run_crashsim("render " + out + opts);
  CAPTURE(again.out);
  REQUIRE(again.exit_code == 0);
  check_provenance(out, hex, all);
}

TEST_CASE("a diverging run stops with exit 3, a diagnostic, and results marked incomplete") {
  const std::string dir = scratch_dir("cli-diverge");
  const auto r = run_crashsim("run " + source_path("tests/data/diverging.json") + " -o " + dir + " --no-images");
  CAPTURE(r.out);
  CHECK(r.exit_code == 3);
  CHECK(r.out.find("crashsim: error: simulation diverged: diverged at t=") != std::string::npos);
  const auto s = read_json(dir + "/summary.json");
  CHECK(s["sim"]["end_reason"] == "diverged");
  CHECK(s["sim"]["complete"] == false);
  CHECK(s["sim"]["diagnostic"].get<std::string>().find("wheel") != std::string::npos);
  CHECK(s["sim"]["duration_s"].get<double>() < 1.0);
  // The rows written are the finite ones before the failure.
  std::ifstream f(dir + "/timeseries.csv");
  std::string line;
  while (std::getline(f, line)) CHECK(line.find("nan") == std::string::npos);
}

TEST_CASE("check-step: converged exits 0, a scattering case exits 4 with a third run; step-check.json holds the runs") {
  // Locked-wheel stop: halving 2 ms changes stop and final position by under 0.1 %.
  const std::string dir = scratch_dir("cli-check-step");
  const std::string locked = source_path("cases/paper/fig09a_dry_all_wheels.json");
  const auto ok = run_crashsim("check-step " + locked + " -o " + dir + "/ok");
  CAPTURE(ok.out);
  CHECK(ok.exit_code == 0);
  CHECK(ok.out.find("converged at dt_s = 0.002 s") != std::string::npos);
  const auto j = read_json(dir + "/ok/step-check.json");
  CHECK(j["tool"]["version"] == CRASHSIM_VERSION);
  CHECK(j["case"]["sha256"] == sha256_hex(read_file_bytes(locked)));
  CHECK(j["schema"] == "crashsim-step-check/3");
  CHECK(j["runs"].size() == 2);  // converged: no third run
  CHECK(j["runs"][0]["dt_s"] == 0.002);
  CHECK(j["runs"][1]["dt_s"] == 0.001);
  CHECK(j["converged"] == true);
  CHECK(j["verdict"] == "converged");
  CHECK(j["finer_changes"].is_null());
  // The changes are what the two runs say.
  const auto& r0 = j["runs"][0]["vehicles"][0];
  const auto& r1 = j["runs"][1]["vehicles"][0];
  const auto& ch = j["changes"][0];
  const double dx = r0["final"]["x_m"].get<double>() - r1["final"]["x_m"].get<double>();
  const double dy = r0["final"]["y_m"].get<double>() - r1["final"]["y_m"].get<double>();
  CHECK(ch["final_position_pct_of_path"].get<double>() ==
        doctest::Approx(100 * std::hypot(dx, dy) / r1["path_length_m"].get<double>()).epsilon(1e-12));
  const double s0 = r0["stop_distance_m"].get<double>(), s1 = r1["stop_distance_m"].get<double>();
  CHECK(ch["stop_distance_pct"].get<double>() == doctest::Approx(100 * std::abs(s0 - s1) / s1));
  CHECK(ch["stop_distance_pct"].get<double>() < 0.5);
  CHECK(ch["converged"] == true);
  // The default case (ABS) at 8 ms, four control periods: not converged there (stop 0.64 % from 8 to 4 ms), converged
  // at 4 ms (0.25 % from 4 to 2 ms). The scattering verdict is test_world's.
  auto c = read_json(source_path("cases/default.json"));
  c["simulation"]["dt_s"] = 0.008;
  write_text(dir + "/coarse.json", c.dump(2));
  const auto coarse = run_crashsim("check-step " + dir + "/coarse.json -o " + dir + "/coarse");
  CAPTURE(coarse.out);
  CHECK(coarse.exit_code == 4);
  CHECK(coarse.out.find("NOT converged at dt_s = 0.008 s, converged at 0.004 s") != std::string::npos);
  CHECK(coarse.out.find("dt / 4") != std::string::npos);
  const auto sc = read_json(dir + "/coarse/step-check.json");
  CHECK(sc["verdict"] == "converged_at_half_step");
  CHECK(sc["converged"] == false);
  REQUIRE(sc["runs"].size() == 3);
  CHECK(sc["runs"][2]["dt_s"] == 0.002);
  REQUIRE(sc["finer_changes"].size() == 1);
  // The finer changes are dt / 2 against dt / 4.
  const auto &f1 = sc["runs"][1]["vehicles"][0], &f2 = sc["runs"][2]["vehicles"][0];
  const double s12 = f1["stop_distance_m"].get<double>(), s22 = f2["stop_distance_m"].get<double>();
  CHECK(sc["finer_changes"][0]["stop_distance_pct"].get<double>() == doctest::Approx(100 * std::abs(s12 - s22) / s22));
  CHECK(run_crashsim("check-step").exit_code == 2);
}

TEST_CASE("check-step compares every vehicle of a collision between the two step sizes") {
  const std::string dir = scratch_dir("cli-check-step-two");
  auto c = read_json(source_path("cases/collision/junction_right_angle.json"));
  c["simulation"]["duration_s"] = 2.5;  // through the impact at 1.5 s and part of the run-out
  c["road"]["import"]["file"] = source_path("cases/collision/junction_crossing.obj");  // the copy lives elsewhere
  write_text(dir + "/two.json", c.dump(2));
  const auto r = run_crashsim("check-step " + dir + "/two.json -o " + dir + "/out");
  CAPTURE(r.out);
  REQUIRE((r.exit_code == 0 || r.exit_code == 4));
  const auto j = read_json(dir + "/out/step-check.json");
  REQUIRE(j["changes"].size() == 2);
  bool all = true;
  for (size_t k = 0; k < 2; ++k) {
    const auto &a = j["runs"][0]["vehicles"][k], &b = j["runs"][1]["vehicles"][k];
    CHECK(a["name"] == c["vehicles"][k]["name"]);
    const double moved = std::hypot(a["final"]["x_m"].get<double>() - b["final"]["x_m"].get<double>(),
                                    a["final"]["y_m"].get<double>() - b["final"]["y_m"].get<double>());
    CHECK(j["changes"][k]["final_position_pct_of_path"].get<double>() ==
          doctest::Approx(100 * moved / b["path_length_m"].get<double>()).epsilon(1e-12));
    all = all && j["changes"][k]["converged"].get<bool>();
  }
  CHECK(j["converged"].get<bool>() == (all && j["runs"][0]["end_reason"] == j["runs"][1]["end_reason"]));
  CHECK((r.exit_code == 0) == j["converged"].get<bool>());
  CHECK(r.out.find("vehicle compact") != std::string::npos);
}

TEST_CASE("run draws the pictures; render redraws them from the results alone") {
  const std::string dir = scratch_dir("cli-render");
  const auto r = run_crashsim("run " + source_path("cases/paper/fig09a_dry_all_wheels.json") + " -o " + dir +
                              " --size 640x360");
  CAPTURE(r.out);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("picture: " + dir + "/trajectory.png") != std::string::npos);
  const std::string first = read_file_bytes(dir + "/trajectory.png");
  CHECK(first.substr(1, 3) == "PNG");
  // The picture names the program and the case it shows (PNG tEXt chunks).
  CHECK(first.find(std::string("tEXtSoftware") + '\0' + "crashsim " + CRASHSIM_VERSION) != std::string::npos);
  CHECK(first.find("case sha256 " + sha256_hex(read_file_bytes(source_path("cases/paper/fig09a_dry_all_wheels.json")))) !=
        std::string::npos);
  CHECK(fs::exists(dir + "/charts/fig15_braking_dynamics.png"));
  fs::remove(dir + "/trajectory.png");
  fs::remove_all(dir + "/charts");
  const auto again = run_crashsim("render " + dir + " --size 640x360");
  CAPTURE(again.out);
  REQUIRE(again.exit_code == 0);
  CHECK(fs::exists(dir + "/charts/fig15_braking_dynamics.png"));
  // Same results (the CSV's 9 digits), same picture: pixels may differ only by antialiasing noise.
  int w1 = 0, h1 = 0, w2 = 0, h2 = 0, n = 0;
  unsigned char* a = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(first.data()),
                                           static_cast<int>(first.size()), &w1, &h1, &n, 3);
  unsigned char* b = stbi_load((dir + "/trajectory.png").c_str(), &w2, &h2, &n, 3);
  REQUIRE(a != nullptr);
  REQUIRE(b != nullptr);
  REQUIRE(w1 == w2);
  REQUIRE(h1 == h2);
  long differing = 0;
  for (long i = 0; i < 3L * w1 * h1; i += 3)
    differing += std::abs(a[i] - b[i]) > 40 || std::abs(a[i + 1] - b[i + 1]) > 40 || std::abs(a[i + 2] - b[i + 2]) > 40;
  stbi_image_free(a);
  stbi_image_free(b);
  CHECK(differing < w1 * h1 / 1000);
}

TEST_CASE("leaving the road mesh: the run ends there, or carries on over the off-road surface; both say where") {
  auto c = read_json(source_path("cases/default.json"));
  c.erase("guardrails");
  c["initial"]["heading_deg"] = 30;  // straight off the left edge (y = 5 m) after about 13 m
  c["driver"]["brake"] = {{{"t_s", 0.0}, {"pedal_force_N", 0}}};
  const std::string dir = scratch_dir("cli-left-road");
  write_text(dir + "/end.json", c.dump(2));
  c["road"]["off_road"] = {{"surface", "grass"}};
  write_text(dir + "/on.json", c.dump(2));
  REQUIRE(run_crashsim("run " + dir + "/end.json -o " + dir + "/end --no-images").exit_code == 0);
  REQUIRE(run_crashsim("run " + dir + "/on.json -o " + dir + "/on --no-images").exit_code == 0);
  const auto end = read_json(dir + "/end/summary.json"), on = read_json(dir + "/on/summary.json");
  CHECK(end["sim"]["end_reason"] == "left_road");
  CHECK(on["sim"]["end_reason"] != "left_road");
  for (const auto* s : {&end, &on}) {
    const auto& where = (*s)["vehicles"][0]["left_road"];
    REQUIRE(where.is_object());
    // The mesh ends 5 m left of the centre line (3.5 m carriageway + 1.5 m shoulder); a left wheel leaves first.
    CHECK(where["y_m"].get<double>() == doctest::Approx(5.0).epsilon(0.02));
    CHECK(where["t_s"].get<double>() > 0.5);
  }
  CHECK(end["vehicles"][0]["left_road"]["t_s"] == on["vehicles"][0]["left_road"]["t_s"]);
  CHECK(on["sim"]["duration_s"].get<double>() > end["sim"]["duration_s"].get<double>());
}

TEST_CASE("camera options: a 3-D chase still on request; unknown cameras are bad input") {
  const std::string dir = scratch_dir("cli-chase");
  const std::string c = source_path("cases/paper/fig09a_dry_all_wheels.json");
  const auto r = run_crashsim("run " + c + " -o " + dir + " --no-images --chase-still 1.0 --size 320x180");
  CAPTURE(r.out);
  REQUIRE(r.exit_code == 0);
  CHECK(fs::exists(dir + "/chase.png"));
  CHECK(!fs::exists(dir + "/trajectory.png"));
  const auto bad = run_crashsim("run " + c + " -o " + dir + "/bad --camera tilt");
  CHECK(bad.exit_code == 2);
  CHECK(bad.out == "crashsim: error: --camera: expected fixed, follow or chase (got \"tilt\")\n");
  CHECK(!fs::exists(dir + "/bad"));
}

TEST_CASE("read_run gives back what summary.json and run-info.json record: the one reader of render and report") {
  const auto check_read = [](const std::string& case_path, const std::string& dir) {
    CAPTURE(case_path);
    const auto r = run_crashsim("run " + case_path + " -o " + dir + " --no-images");
    REQUIRE_MESSAGE(r.exit_code == 0, r.out);
    const auto s = read_json(dir + "/summary.json");
    const auto info = read_json(dir + "/run-info.json");
    const RecordedRun run = read_run(dir);
    const Results& res = run.results;
    CHECK(run.tool_version == s["tool"]["version"].get<std::string>());
    CHECK(run.case_name == s["case"]["file"].get<std::string>());
    CHECK(to_string(res.end_reason) == s["sim"]["end_reason"].get<std::string>());
    CHECK(res.steps == s["sim"]["steps"].get<long>());
    const auto& v = s["vehicles"][0]["vehicle"];
    const auto time_or_never = [](const nlohmann::json& j) { return j.is_null() ? -1.0 : j.get<double>(); };
    CHECK(res.vehicles[0].totals.initial_speed_mps * 3.6 == doctest::Approx(v["initial_speed_kmh"].get<double>()).epsilon(1e-15));
    CHECK(res.vehicles[0].totals.path_length_m == v["path_length_m"].get<double>());
    CHECK(res.vehicles[0].totals.max_decel_mps2 == v["max_decel_mps2"].get<double>());
    CHECK(res.vehicles[0].totals.brake_on_t_s == time_or_never(v["brake_on_time_s"]));
    const std::optional<double> stop = stop_distance_m(res.vehicles[0].totals);
    CHECK(stop.has_value() == !v["stop_distance_m"].is_null());
    if (stop) {
      CHECK(*stop == v["stop_distance_m"].get<double>());
      CHECK(res.vehicles[0].totals.stop_t_s - res.vehicles[0].totals.brake_on_t_s == doctest::Approx(v["stop_time_s"].get<double>()).epsilon(1e-12));
    }
    for (int i = 0; i < kWheels; ++i) {
      const auto& w = s["vehicles"][0]["wheels"][kWheelNames[i]];
      CHECK(res.vehicles[0].totals.max_pressure_Pa[i] * 1e-5 == doctest::Approx(w["max_pressure_bar"].get<double>()).epsilon(1e-15));
      CHECK(res.vehicles[0].totals.locked_time_s[i] == w["locked_time_s"].get<double>());
    }
    REQUIRE(res.vehicles[0].impacts.size() == s["vehicles"][0]["impacts"].size());
    for (size_t k = 0; k < res.vehicles[0].impacts.size(); ++k) {
      const Impact& m = res.vehicles[0].impacts[k];
      const auto& j = s["vehicles"][0]["impacts"][k];
      CHECK(m.rail == j["rail"].get<int>());
      CHECK(m.t_end_s == j["t_end_s"].get<double>());
      CHECK(m.max_penetration_m == j["max_penetration_m"].get<double>());
      CHECK(m.phd_mps2 / kGravity == doctest::Approx(j["phd_g"].get<double>()).epsilon(1e-15));
      CHECK(m.speed_mps * 3.6 == doctest::Approx(j["speed_kmh"].get<double>()).epsilon(1e-15));
      CHECK(m.asi == j["asi"].get<double>());
      CHECK(m.in_exit_box == j["in_exit_box"].get<bool>());
      CHECK(m.severity_class == j["severity_class"].get<std::string>());
    }
    CHECK(res.vehicles[0].left_road_at_m.has_value() == !s["vehicles"][0]["left_road"].is_null());
    CHECK(run.info.command == info["command"].get<std::string>());
    CHECK(run.info.host == info["machine"]["host"].get<std::string>());
    CHECK(run.info.cores == info["machine"]["cores"].get<int>());
    CHECK(run.info.system == info["machine"]["system"].get<std::string>());
    CHECK(run.info.compiler == info["compiler"].get<std::string>());
    CHECK(run.info.wall_s == info["wall_s"].get<double>());
    return res;
  };
  CHECK(stop_distance_m(check_read(source_path("cases/default.json"), scratch_dir("cli-read-run-stop")).vehicles[0].totals));
  CHECK(check_read(source_path("cases/paper/fig12a_guardrail_dry.json"), scratch_dir("cli-read-run-rail"))
            .vehicles[0].impacts.size() == 1);
}

TEST_CASE("one option parser for every command: each refusal is one bounded line, exit 2, nothing written") {
  const std::string dir = scratch_dir("cli-options");
  const std::string study = source_path("tests/data/uncertain_skid.json");
  const std::string unc = "uncertainty " + study + " -o " + dir + "/out ";
  const std::string run = "run " + source_path("cases/default.json") + " -o " + dir + "/out ";
  const std::string long_value(5000, 'x');
  const struct {
    std::string args, error;
  } refusals[] = {
      {unc + "-o " + dir + "/other", "-o: given twice"},
      {run + "--output " + dir + "/other", "-o: given twice"},
      {"uncertainty " + study + " -o ''", "-o: expected a directory name"},
      {"run " + source_path("cases/default.json") + " -o ''", "-o: expected a directory name"},
      {unc + "-n 1", "-n: expected an integer in [2, 100000000] (got \"1\")"},
      {unc + "--samples 1e3", "-n: expected an integer in [2, 100000000] (got \"1e3\")"},
      {unc + "-n -5", "-n: expected an integer in [2, 100000000] (got \"-5\")"},
      {unc + "-n ' 5'", "-n: expected an integer in [2, 100000000] (got \" 5\")"},
      {unc + "-n", "-n: expected a value"},
      {unc + "--seed -1", "--seed: expected an integer in [0, 18446744073709551615] (got \"-1\")"},
      {unc + "--seed 18446744073709551616", "--seed: expected an integer in [0, 18446744073709551615]"},
      {unc + "--threads 5000", "--threads: expected an integer in [0, 1024] (got \"5000\")"},
      // A bad value is echoed bounded to 80 characters and on one line (control characters as '?').
      {unc + "-n '12\t" + long_value + "'", "-n: expected an integer in [2, 100000000] (got \"12?" +
                                                 std::string(77, 'x') + "...\")"},
      {unc + "'--" + long_value + "'", "\"--" + std::string(78, 'x') + "...\": unknown option"},
      {unc + "--bogus", "\"--bogus\": unknown option (see crashsim --help)"},
      // Flags of other commands.
      {unc + "--video", "--video: not an option of uncertainty"},
      {unc + "--chase-still 1", "--chase-still: not an option of uncertainty"},
      {"validate " + study + " -o " + dir + "/out", "-o: not an option of validate"},
      {"check-step " + study + " --video", "--video: not an option of check-step"},
      {"render " + dir + " --no-images", "--no-images: not an option of render"},
      {"report " + dir + " -o " + dir + "/out", "-o: not an option of report"},
      {run + "-n 10", "-n: not an option of run"},
      {run + "--seed 3", "--seed: not an option of run"},
      {run + "--threads 2", "--threads: not an option of run"},
      {run + "--dpi 150abc", "--dpi: expected an integer in [50, 1200] (got \"150abc\")"},
      {run + "--size 640x360junk", "--size: expected WxH with each side in [64, 8192] (got \"640x360junk\")"},
      {run + "--video --no-images", "--video: draws pictures, which --no-images turns off"},
  };
  for (const auto& [args, error] : refusals) {
    CAPTURE(args.substr(0, 200));
    const auto r = run_crashsim(args);
    CHECK(r.exit_code == 2);
    CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);
    CHECK(r.out.size() < 300);
    CHECK_MESSAGE(r.out.find("crashsim: error: " + error) == 0, r.out);
    CHECK(!fs::exists(dir + "/out"));
    CHECK(!fs::exists(dir + "/other"));
  }
}
