// Hostile input and output integrity (issue 16): every input a hostile or careless user can give is refused
// with one bounded line and exit 2, no work without a bound, and output directories whole or absent.
#include <doctest/doctest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "cli/output_dir.h"
#include "cli/outputs.h"
#include "support.h"

using namespace crashsim;
using namespace crashsim::test;
using nlohmann::ordered_json;
namespace fs = std::filesystem;

namespace {

ordered_json default_case() { return read_json(source_path("cases/default.json")); }

std::string error_of(const std::string& text, const std::string& name) { return case_error(text, "hostile-" + name); }
std::string error_of(const ordered_json& j, const std::string& name) { return error_of(j.dump(1), name); }

// One line, bounded, naming the file and (when given) the JSON pointer.
void check_one_line(const std::string& msg, const std::string& pointer, size_t max_len = 600) {
  CAPTURE(msg.substr(0, 300));
  CHECK(!msg.empty());
  CHECK(msg.find('\n') == std::string::npos);
  CHECK(msg.size() <= max_len);
  CHECK(msg.find("case.json: ") != std::string::npos);
  if (!pointer.empty()) CHECK(msg.find(": " + pointer + ": ") != std::string::npos);
}

std::string write_case(const ordered_json& j, const std::string& dir, const char* name = "case.json") {
  const std::string path = dir + "/" + name;
  write_text(path, j.dump(1));
  return path;
}

// A short run of the default case: the tests are about files, not the stop.
ordered_json short_case() {
  ordered_json c = default_case();
  c["simulation"]["duration_s"] = 0.5;
  return c;
}

bool has_staging(const std::string& parent) {
  for (const auto& e : fs::directory_iterator(parent))
    if (e.path().filename().string().find(".staging-") != std::string::npos) return true;
  return false;
}

}  // namespace

// ---- 1-4: the JSON reader ------------------------------------------------------------------------------------

TEST_CASE("nesting 100000 deep is refused at parse time, at top level and as a value") {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  check_one_line(error_of(deep, "deep-top"), "");
  CHECK(error_of(deep, "deep-top").find("nested at most 64 deep") != std::string::npos);
  std::string text = default_case().dump();
  text.insert(text.find("\"mass_kg\":") + 10, deep + ", \"x\":");
  const std::string msg = error_of(text, "deep-value");
  check_one_line(msg, "");
  CHECK(msg.find("case.json: /vehicle/mass_kg/0/0/0") == msg.find("case.json: "));
}

TEST_CASE("a value in an error is a bounded one-line excerpt, control characters escaped") {
  ordered_json j = default_case();
  j["name"] = std::string(10'000'000, 'a');
  j["vehicle"]["mass_kg"] = "12\n34";
  std::string msg = error_of(j, "newline-value");
  check_one_line(msg, "/vehicle/mass_kg");
  CHECK(msg.find("(got \"12\\n34\")") != std::string::npos);

  j = default_case();
  j["road"]["surface"] = std::string(10'000'000, 'x');  // echoed as at most 80 characters
  msg = error_of(j, "huge-string");
  check_one_line(msg, "/road/surface", 1000);
  CHECK(msg.find(std::string(81, 'x')) == std::string::npos);
  CHECK(msg.find(std::string(80, 'x') + "...") != std::string::npos);
}

TEST_CASE("unknown keys: a newline is escaped, a 10 MB key is cut, and did-you-mean does not compare it") {
  ordered_json j = default_case();
  j["initial"]["spe\ned"] = 1;
  std::string msg = error_of(j, "newline-key");
  check_one_line(msg, "/initial/spe\\ned");
  j = default_case();
  j["initial"][std::string(10'000'000, 'k')] = 1;
  const auto t0 = std::chrono::steady_clock::now();
  msg = error_of(j, "huge-key");
  check_one_line(msg, "");
  CHECK(msg.find("/initial/kkkk") != std::string::npos);
  CHECK(msg.find("unknown key") != std::string::npos);
  // Not a speed assertion: the quadratic comparison took 13 s, 10^14 steps would never end.
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60));
}

TEST_CASE("1e309 is refused with file, line, column and pointer") {
  std::string text = default_case().dump(2);
  const size_t at = text.find("\"speed_kmh\": 60");
  REQUIRE(at != std::string::npos);
  text.replace(at, 15, "\"speed_kmh\": 1e309");
  const std::string msg = error_of(text, "overflow");
  check_one_line(msg, "/initial/speed_kmh");
  CHECK(msg.find("expected a number within double range (got 1e309 at line ") != std::string::npos);
  // In a list, the pointer names the item.
  text = default_case().dump();
  text.replace(text.find("[[0,4.0,0]"), 10, "[[0,-1e400,0]");
  check_one_line(error_of(text, "overflow-item"), "/guardrails/0/nodes_m/0/1");
}

TEST_CASE("duplicate keys are refused, not last-one-wins") {
  std::string text = default_case().dump();
  text.replace(text.find("\"speed_kmh\":60"), 14, "\"speed_kmh\":60,\"speed_kmh\":70");
  std::string msg = error_of(text, "dup");
  check_one_line(msg, "/initial/speed_kmh");
  CHECK(msg.find("duplicate key") != std::string::npos);
  text = "{\"schema\":\"crashsim-case/1\",\"schema\":\"crashsim-case/1\"}";
  check_one_line(error_of(text, "dup-top"), "/schema");
}

TEST_CASE("presets are names: a path or a 10 MB name is refused as a name") {
  for (const std::string& name : {std::string("../surfaces"), std::string("/etc/passwd"), std::string(10'000'000, 'p'),
                                  std::string()}) {
    ordered_json j = default_case();
    j["vehicle"]["preset"] = name;
    const std::string msg = error_of(j, "preset");
    check_one_line(msg, "/vehicle/preset");
    CHECK(msg.find("expected a preset name of 1 to 64 letters") != std::string::npos);
  }
}

TEST_CASE("JSON pointers escape ~ and / in keys (RFC 6901); an empty name is refused") {
  ordered_json j = default_case();
  j["initial"]["a/b~c"] = 1;
  check_one_line(error_of(j, "escape"), "/initial/a~1b~0c");
  j = default_case();
  j["surfaces"]["we/t"] = {{"mu_long_peak", 0.5}};
  check_one_line(error_of(j, "escape-surface"), "/surfaces/we~1t/mu_long_slide");
  j = default_case();
  j["name"] = "";
  check_one_line(error_of(j, "empty-name"), "/name");
}

// ---- 5: the work is bounded before it starts ----------------------------------------------------------------

TEST_CASE("steps and output rows are bounded up front, each limit named") {
  const struct {
    double dt, duration, hz;
    const char *pointer, *says;
  } bad[] = {
      {1e-9, 10, 100, "/simulation/dt_s", "[1e-05, 0.01]"},
      {1e-320, 10, 100, "/simulation/dt_s", "[1e-05, 0.01]"},
      {1e-5, 3600, 100, "/simulation/dt_s", "at most 40000000 steps"},
      {1e-4, 3600, 10000, "/simulation/output_hz", "at most 200000 output rows"},
  };
  for (const auto& b : bad) {
    ordered_json j = default_case();
    j["simulation"]["dt_s"] = b.dt, j["simulation"]["duration_s"] = b.duration, j["simulation"]["output_hz"] = b.hz;
    const std::string msg = error_of(j, "work");
    check_one_line(msg, b.pointer);
    CHECK(msg.find(b.says) != std::string::npos);
  }
  const std::string dir = scratch_dir("hostile-work-cli");
  ordered_json j = default_case();
  j["simulation"]["dt_s"] = 1e-9;
  const auto v = run_crashsim("validate " + write_case(j, dir));
  CHECK(v.exit_code == 2);
}

// ---- 6: pathological geometry --------------------------------------------------------------------------------

TEST_CASE("patch polygons and patch counts are bounded, the limits named") {
  // Written as text: building a million points as a JSON value in the test would take longer than refusing them.
  std::string poly = "[";
  for (int i = 0; i < 1'000'000; ++i) {
    const double a = 2 * kPi * i / 1e6;
    poly += (i ? ",[" : "[") + std::to_string(50 + 10 * std::cos(a)) + "," + std::to_string(2 * std::sin(a)) + "]";
  }
  poly += "]";
  std::string text = default_case().dump();
  const std::string ice = "[[40,-3.5],[60,-3.5],[60,0],[40,0]]";
  REQUIRE(text.find(ice) != std::string::npos);
  std::string msg = error_of(std::string(text).replace(text.find(ice), ice.size(), poly), "big-patch");
  check_one_line(msg, "/road/patches/0/polygon_m");
  CHECK(msg.find("list of 3 to 256 items") != std::string::npos);
  const std::string patch = "{\"surface\":\"ice\",\"polygon_m\":" + ice + "}";
  std::string many;
  for (int i = 0; i < 10000; ++i) many += "," + patch;
  msg = error_of(std::string(text).insert(text.find(patch) + patch.size(), many), "many-patches");
  check_one_line(msg, "/road/patches");
  CHECK(msg.find("0 to 256 items") != std::string::npos);
}

TEST_CASE("imported slivers, a lying PLY header and a FIFO as mesh are refused before the work") {
  const std::string dir = scratch_dir("hostile-mesh");
  ordered_json j = read_json(source_path("cases/studies/surveyed_street_pothole.json"));
  j["road"]["import"].erase("materials");
  j["initial"] = {{"x_m", 0}, {"y_m", 0}, {"speed_kmh", 10}};
  // A fan of 20000 slivers around the start: every element reaches from the centre to the rim.
  {
    std::ofstream f(dir + "/fan.obj");
    const int n = 20000;
    f << "v 0 0 0\n";
    for (int i = 0; i < n; ++i) f << "v " << 50 * std::cos(2 * kPi * i / n) << " " << 50 * std::sin(2 * kPi * i / n) << " 0\n";
    for (int i = 0; i < n; ++i) f << "f 1 " << i + 2 << " " << (i + 1) % n + 2 << "\n";
  }
  j["road"]["import"]["file"] = "fan.obj";
  write_text(dir + "/case.json", j.dump());
  const auto fan = run_crashsim("validate " + dir + "/case.json");
  CAPTURE(fan.out);
  CHECK(fan.exit_code == 2);
  CHECK(fan.out.find("too long and thin for point location") != std::string::npos);
  // 300 bytes claiming a billion vertices.
  const std::string ply = source_path("tests/data/hostile/billion_vertices.ply");
  REQUIRE(fs::file_size(ply) < 400);
  j["road"]["import"]["file"] = ply;
  write_text(dir + "/case.json", j.dump());
  const auto lying = run_crashsim("validate " + dir + "/case.json");
  CAPTURE(lying.out);
  CHECK(lying.exit_code == 2);
  CHECK(lying.out.find("/road/import/file: ") != std::string::npos);
  CHECK(lying.out.find("claims more elements than the file's") != std::string::npos);
  REQUIRE(::mkfifo((dir + "/pipe.obj").c_str(), 0644) == 0);
  j["road"]["import"]["file"] = "pipe.obj";
  write_text(dir + "/case.json", j.dump());
  const auto pipe = run_crashsim("validate " + dir + "/case.json");
  CHECK(pipe.exit_code == 2);
  CHECK(pipe.out.find("expected a regular file") != std::string::npos);
}

TEST_CASE("a road arc that comes back over itself is refused") {
  ordered_json j = default_case();
  j.erase("guardrails");
  j["road"]["generator"] = "sections";
  j["road"].erase("length_m");
  j["road"].erase("bumps");
  j["road"].erase("patches");
  j["road"]["sections"] = {{{"type", "straight"}, {"length_m", 20}},
                           {{"type", "arc"}, {"length_m", 2 * kPi * 30 + 20}, {"radius_m", 30}, {"direction", "left"}}};
  const std::string msg = error_of(j, "loop");
  check_one_line(msg, "/road");
  CHECK(msg.find("overlap themselves in plan") != std::string::npos);
  j["road"]["sections"][1]["length_m"] = kPi * 30;  // a half turn stays clear of itself
  CHECK(error_of(j, "half-turn") == "");
}

TEST_CASE("a vehicle that starts inside a guardrail is refused; one beside it is not") {
  ordered_json j = default_case();
  j["guardrails"][0]["nodes_m"] = {{-10, -1.5, 0}, {150, -1.5, 0}};  // through the car at y = -1.75
  std::string msg = error_of(j, "rail-through");
  check_one_line(msg, "/initial");
  CHECK(msg.find("clear of guardrail 0") != std::string::npos);
  j["guardrails"][0]["nodes_m"] = {{-10, -1.5, 0}, {-5, -1.5, 0}, {-5, -10, 0}};  // ends 5 m behind it
  CHECK(error_of(j, "rail-behind") == "");
}

TEST_CASE("bumps stacked on one spot are refused") {
  ordered_json j = default_case();
  for (int i = 1; i < 1000; ++i) j["road"]["bumps"].push_back(j["road"]["bumps"][0]);
  const std::string msg = error_of(j, "stacked");
  check_one_line(msg, "/road/bumps/1/x_m");
  CHECK(msg.find("clear of bump 0") != std::string::npos);
  j = default_case();
  j["road"]["bumps"].push_back({{"x_m", 80}, {"length_m", 0.9}, {"height_m", 0.075}});
  CHECK(error_of(j, "two-bumps") == "");
}

// ---- 7: files ------------------------------------------------------------------------------------------------

TEST_CASE("case files: regular files only, of bounded size") {
  const std::string dir = scratch_dir("hostile-files");
  REQUIRE(::mkfifo((dir + "/pipe.json").c_str(), 0644) == 0);
  for (const std::string& f : {std::string("/dev/zero"), std::string("/dev/urandom"), dir + "/pipe.json", dir}) {
    const auto r = run_crashsim("validate " + f);
    CAPTURE(r.out);
    CHECK(r.exit_code == 2);
    CHECK(r.out == "crashsim: error: " + f + ": expected a regular file (got " +
                       (f == dir ? "a directory" : f == dir + "/pipe.json" ? "a named pipe" : "a device") + ")\n");
  }
  {
    std::ofstream big(dir + "/big.json");
    big << "[\"" << std::string(kMaxInputBytes, ' ') << "\"]";
  }
  const auto r = run_crashsim("validate " + dir + "/big.json");
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("expected a file of at most 64 MiB") != std::string::npos);
  fs::remove(dir + "/big.json");
}

// ---- 8: exit 2 with the one-line format, before any work ------------------------------------------------------

TEST_CASE("a body contour of 33 points is refused by the parser with its pointer") {
  ordered_json j = default_case();
  ordered_json c = ordered_json::array();
  for (int i = 0; i < 33; ++i) c.push_back({2 * std::cos(2 * kPi * i / 33), 0.8 * std::sin(2 * kPi * i / 33)});
  j["vehicle"]["contour_m"] = c;
  const std::string msg = error_of(j, "contour");
  check_one_line(msg, "/vehicle/contour_m");
  CHECK(msg.find("3 to 32 items") != std::string::npos);
}

TEST_CASE("a step too coarse for the vehicle's stiffest mode is bad input, before any output directory; within the "
          "stated limit the same vehicle runs") {
  const std::string dir = scratch_dir("hostile-stiff");
  ordered_json j = default_case();
  j["vehicle"]["front_damper_Ns_per_m"] = 1e5;  // c / I of the rear axle's roll: 2 800 s^-1
  j["vehicle"]["rear_damper_Ns_per_m"] = 1e5;
  const auto r = run_crashsim("run " + write_case(j, dir) + " -o " + dir + "/out --no-images");
  CAPTURE(r.out);
  CHECK(r.exit_code == 2);
  CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);
  CHECK(r.out.find("/simulation/dt_s: expected at most ") != std::string::npos);
  CHECK(r.out.find("vehicle A's rear axle roll") != std::string::npos);
  CHECK(!fs::exists(dir + "/out"));
  const double limit = std::stod(r.out.substr(r.out.find("at most ") + 8));
  CHECK(limit == doctest::Approx(2.5 * 18.0 / (2 * 1e5 * 0.715 * 0.715)).epsilon(0.05));  // 2.5 I / (c h^2), overdamped
  j["simulation"]["dt_s"] = 0.95 * limit;
  const auto ok = run_crashsim("run " + write_case(j, dir) + " -o " + dir + "/ok --no-images");
  CAPTURE(ok.out);
  REQUIRE(ok.exit_code == 0);
  const ordered_json s = ordered_json::parse(read_file_bytes(dir + "/ok/summary.json"));
  CHECK(s["sim"]["end_reason"] == "rest");
}

TEST_CASE("with ABS a step longer than the control period is a whole number of periods; without ABS any step runs") {
  const std::string dir = scratch_dir("hostile-abs-step");
  ordered_json j = default_case();
  j["simulation"]["dt_s"] = 0.005;  // 2.5 periods: a tick would fall at no fixed offset of the step
  const std::string msg = error_of(j, "abs-step");
  check_one_line(msg, "/simulation/dt_s");
  CHECK(msg.find("expected at most the ABS control period of vehicle A (0.002 s) or a whole number of them (got 0.005 s: 2.5 periods)") != std::string::npos);
  j["simulation"]["dt_s"] = 0.004;
  CHECK(run_crashsim("validate " + write_case(j, dir, "four.json")).exit_code == 0);
  j["brakes"]["abs_control"] = {{"control_period_s", 0.001}};
  j["simulation"]["dt_s"] = 0.01;  // ten periods: more ticks within a step than the brakes take
  const std::string many = error_of(j, "abs-step-many");
  CHECK(many.find("expected at most 0.009 s (got 0.01 s), 9 control periods of vehicle A's ABS") != std::string::npos);
  j["simulation"]["dt_s"] = 0.005;
  j["brakes"]["abs"] = false;
  const auto ok = run_crashsim("run " + write_case(j, dir) + " -o " + dir + "/ok --no-images");
  CAPTURE(ok.out);
  CHECK(ok.exit_code == 0);
}

TEST_CASE("-o naming a file, a path under a file, /proc, /dev/null or a 5000-character path: exit 2 up front") {
  const std::string dir = scratch_dir("hostile-out");
  const std::string c = write_case(short_case(), dir);
  write_text(dir + "/file", "x");
  const std::string long_path = dir + "/" + std::string(5000, 'd');
  for (const std::string& o : {dir + "/file", dir + "/file/sub", std::string("/proc/crashsim"), std::string("/dev/null"),
                               long_path}) {
    CAPTURE(o.substr(0, 100));
    const auto r = run_crashsim("run " + c + " -o " + o + " --no-images");
    CAPTURE(r.out.substr(0, 300));
    CHECK(r.exit_code == 2);
    CHECK(r.out.rfind("crashsim: error: -o ", 0) == 0);
    CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);
    CHECK(r.out.size() < 300);
    CHECK(r.out.find("simulating") == std::string::npos);  // refused before the run
    // check-step refuses it before its two runs as well.
    const auto s = run_crashsim("check-step " + c + " -o " + o);
    CHECK(s.exit_code == 2);
    CHECK(s.out.find("step check") == std::string::npos);
  }
  CHECK(!has_staging(dir));
}

TEST_CASE("a full disk: exit 5, one line, nothing left behind") {
  const std::string dir = scratch_dir("hostile-full");
  const std::string c = write_case(default_case(), dir);  // about 400 kB of timeseries.csv
  // A file size limit stands in for a full disk: writes past it fail (EFBIG) once SIGXFSZ is ignored.
  const std::string cmd = "bash -c \"trap '' XFSZ; ulimit -f 64; " + crashsim_binary() + " run " + c + " -o " + dir +
                          "/out --no-images\" 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  for (size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int status = pclose(p);
  CAPTURE(out);
  CHECK(WEXITSTATUS(status) == 5);
  CHECK(out.find("crashsim: error: cannot write ") != std::string::npos);
  CHECK(!fs::exists(dir + "/out"));
  CHECK(!has_staging(dir));
}

// ---- 9: what render reads ------------------------------------------------------------------------------------

TEST_CASE("render's readers refuse wrong types, truncated or corrupt rows, NaN, disorder and missing columns") {
  const std::string dir = scratch_dir("hostile-render-parse");
  REQUIRE(run_crashsim("run " + write_case(short_case(), dir) + " -o " + dir + "/out --no-images").exit_code == 0);
  const std::string summary = read_file_bytes(dir + "/out/summary.json");
  const std::string csv = read_file_bytes(dir + "/out/timeseries.csv");
  const auto error = [&](const std::string& s, const std::string& c) -> std::string {
    try {
      parse_results("summary.json", s, "timeseries.csv", c);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  REQUIRE(error(summary, csv) == "");
  const size_t row2 = csv.find('\n', csv.find('\n') + 1) + 1;  // start of the second sample
  const size_t comma = csv.find(',', row2);
  const std::string cases[][3] = {
      {"cut mid-row", summary, csv.substr(0, csv.size() - 20)},
      {"0.01xyz", summary, csv.substr(0, comma) + "xyz" + csv.substr(comma)},
      {"NaN", summary, csv.substr(0, row2) + "nan" + csv.substr(comma)},
      {"times out of order", summary, csv.substr(0, row2) + "-1" + csv.substr(comma)},
      {"one column", summary, "t_s\n0\n0.01\n"},
      {"empty cell", summary, csv.substr(0, comma + 1) + csv.substr(csv.find(',', comma + 1))},
      {"steps as text", [&] { auto j = nlohmann::json::parse(summary); j["sim"]["steps"] = "many"; return j.dump(); }(), csv},
      {"events not a list", [&] { auto j = nlohmann::json::parse(summary); j["vehicles"][0]["events"] = 3; return j.dump(); }(), csv},
      {"event time null", [&] { auto j = nlohmann::json::parse(summary); j["vehicles"][0]["events"][0]["t_s"] = nullptr; return j.dump(); }(), csv},
      {"unknown end", [&] { auto j = nlohmann::json::parse(summary); j["sim"]["end_reason"] = "bored"; return j.dump(); }(), csv},
      {"not JSON", "{", csv},
  };
  for (const auto& c : cases) {
    CAPTURE(c[0]);
    const std::string msg = error(c[1], c[2]);
    CAPTURE(msg);
    CHECK(!msg.empty());
    CHECK(msg.find('\n') == std::string::npos);
    CHECK((msg.rfind("summary.json: ", 0) == 0 || msg.rfind("timeseries.csv: ", 0) == 0));
  }
}

TEST_CASE("render refuses a directory whose files changed since the run, or whose case.json is another case") {
  const std::string dir = scratch_dir("hostile-render");
  REQUIRE(run_crashsim("run " + write_case(short_case(), dir) + " -o " + dir + "/out --no-images").exit_code == 0);
  const std::string csv = read_file_bytes(dir + "/out/timeseries.csv");
  write_text(dir + "/out/timeseries.csv", csv.substr(0, csv.size() / 2));
  auto r = run_crashsim("render " + dir + "/out");
  CHECK(r.exit_code == 2);
  CHECK(r.out == "crashsim: error: " + dir + "/out/timeseries.csv: changed since it was written (its SHA-256 differs "
                                             "from manifest.json)\n");
  write_text(dir + "/out/timeseries.csv", csv);
  ordered_json other = short_case();
  other["road"]["length_m"] = 100;
  write_text(dir + "/out/case.json", other.dump(1));
  r = run_crashsim("render " + dir + "/out");
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("/out/case.json: changed since it was written") != std::string::npos);
  CHECK(!fs::exists(dir + "/out/trajectory.png"));
  CHECK(!has_staging(dir));
}

// ---- 10: output directories ----------------------------------------------------------------------------------

TEST_CASE("an output directory is exclusive: an earlier output is replaced only with --force, and then wholly") {
  const std::string dir = scratch_dir("hostile-force");
  const std::string c = write_case(short_case(), dir);
  REQUIRE(run_crashsim("run " + c + " -o " + dir + "/out --size 320x180").exit_code == 0);
  REQUIRE(fs::exists(dir + "/out/trajectory.png"));
  auto r = run_crashsim("run " + c + " -o " + dir + "/out --no-images");
  CHECK(r.exit_code == 2);
  CHECK(r.out == "crashsim: error: -o " + dir + "/out: holds an earlier output; use --force to replace it\n");
  r = run_crashsim("run " + c + " -o " + dir + "/out --no-images --force");
  CHECK(r.exit_code == 0);
  CHECK(!fs::exists(dir + "/out/trajectory.png"));  // nothing of the older output stays beside the new one
  const auto m = read_json(dir + "/out/manifest.json");
  CHECK(m["complete"] == true);
  std::vector<std::string> files;
  for (const auto& f : m["files"]) files.push_back(f["path"]);
  CHECK(files == std::vector<std::string>{"case.json", "run-info.json", "summary.json", "timeseries.csv"});
  CHECK(!has_staging(dir));
  // Not ours: never replaced.
  fs::create_directories(dir + "/mine");
  write_text(dir + "/mine/notes.txt", "x");
  r = run_crashsim("run " + c + " -o " + dir + "/mine --force --no-images");
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("holds no crashsim output") != std::string::npos);
  CHECK(fs::exists(dir + "/mine/notes.txt"));
}

TEST_CASE("a second writer is refused while the first holds the directory") {
  const std::string dir = scratch_dir("hostile-lock");
  const int fd = ::open((dir + "/.out.lock").c_str(), O_RDWR | O_CREAT, 0644);
  REQUIRE(fd >= 0);
  REQUIRE(::flock(fd, LOCK_EX) == 0);  // as a running crashsim holds it
  const auto r = run_crashsim("run " + write_case(short_case(), dir) + " -o " + dir + "/out --no-images");
  ::close(fd);
  CHECK(r.exit_code == 2);
  CHECK(r.out == "crashsim: error: -o " + dir + "/out: another crashsim is writing it\n");
  CHECK(!fs::exists(dir + "/out"));
}

TEST_CASE("Ctrl-C during a run leaves neither the directory nor its staging copy") {
  const std::string dir = scratch_dir("hostile-sigint");
  ordered_json c = default_case();
  c["simulation"]["duration_s"] = 30.0;
  c["simulation"]["stop_at_rest"] = false;
  const std::string path = write_case(c, dir), out = dir + "/out";
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1), ::dup2(null, 2);
    ::execl(crashsim_binary().c_str(), "crashsim", "run", path.c_str(), "-o", out.c_str(), "--no-images", nullptr);
    ::_exit(127);
  }
  bool staged = false;
  for (int i = 0; i < 4000 && !staged; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    staged = has_staging(dir);
  }
  CHECK(staged);
  ::kill(pid, SIGINT);
  int status = 0;
  ::waitpid(pid, &status, 0);
  CHECK(WIFSIGNALED(status));
  CHECK(!fs::exists(out));
  CHECK(!has_staging(dir));
}

TEST_CASE("the staging directory of a killed run is cleared by the next run") {
  const std::string dir = scratch_dir("hostile-stale");
  fs::create_directories(dir + "/.out.staging-999999999/charts");  // no such process
  write_text(dir + "/.out.staging-999999999/summary.json", "{}");
  REQUIRE(run_crashsim("run " + write_case(short_case(), dir) + " -o " + dir + "/out --no-images").exit_code == 0);
  CHECK(!has_staging(dir));
  CHECK(fs::exists(dir + "/out/manifest.json"));
}

// ---- 11: the command line -------------------------------------------------------------------------------------

TEST_CASE("command-line strictness: each refused with exit 2 and one line, nothing written") {
  const std::string dir = scratch_dir("hostile-args");
  const std::string c = write_case(short_case(), dir), o = " -o " + dir + "/out";
  const struct {
    std::string args, says;
  } bad[] = {
      {"run " + c + o + " -o " + dir + "/other", "-o: given twice"},
      {"run " + c + o + " --video --no-images", "--video: draws pictures, which --no-images turns off"},
      {"run " + c + o + " --size 640x360junk", "--size: expected WxH"},
      {"run " + c + o + " --size x360", "--size: expected WxH"},
      {"run " + c + o + " --dpi 150abc", "--dpi: expected an integer"},
      {"run " + c + o + " --chase-still 100", "--chase-still: expected a time within the run, at most 0.5"},
      {"run " + c + " -o ''", "-o: expected a directory name"},
  };
  for (const auto& b : bad) {
    CAPTURE(b.args);
    const auto r = run_crashsim(b.args);
    CAPTURE(r.out);
    CHECK(r.exit_code == 2);
    CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);
    CHECK(r.out.find(b.says) != std::string::npos);
  }
  CHECK(!fs::exists(dir + "/out"));
  CHECK(!fs::exists(dir + "/other"));
}

TEST_CASE("--chase-still past the end of the run (it stopped early) is refused; render checks it too") {
  const std::string dir = scratch_dir("hostile-chase");
  ordered_json c = default_case();  // comes to rest after about 4 s of its 8
  const auto r = run_crashsim("run " + write_case(c, dir) + " -o " + dir + "/out --no-images --chase-still 7.5");
  CAPTURE(r.out);
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("(the run ended there)") != std::string::npos);
  CHECK(!fs::exists(dir + "/out"));
  REQUIRE(run_crashsim("run " + dir + "/case.json -o " + dir + "/out --no-images").exit_code == 0);
  const auto again = run_crashsim("render " + dir + "/out --chase-still 7.5");
  CHECK(again.exit_code == 2);
  CHECK(!fs::exists(dir + "/out/chase.png"));
}

// ---- 12: timeseries.csv starts with its header ---------------------------------------------------------------

TEST_CASE("timeseries.csv starts with its header row, no comment line") {
  const std::string dir = scratch_dir("hostile-csv");
  REQUIRE(run_crashsim("run " + write_case(short_case(), dir) + " -o " + dir + "/out --no-images").exit_code == 0);
  const std::string csv = read_file_bytes(dir + "/out/timeseries.csv");
  CHECK(csv.rfind("t_s,x_m,y_m,", 0) == 0);
  CHECK(csv.find('#') == std::string::npos);
}

// ---- what the fuzzers found ------------------------------------------------------------------------------------

TEST_CASE("inputs the fuzzers found (tests/data/fuzz/regressions) come back as InputError or are accepted") {
  int n = 0;
  for (const auto& e : fs::directory_iterator(source_path("tests/data/fuzz/regressions"))) {
    const std::string name = e.path().filename().string(), bytes = read_file_bytes(e.path().string());
    CAPTURE(name);
    ++n;
    try {
      if (name.rfind("render-", 0) == 0) {  // as fuzz/fuzz_render.cpp splits it: summary.json, NUL, timeseries.csv
        const size_t nul = bytes.find('\0');
        parse_results("summary.json", bytes.substr(0, nul), "timeseries.csv",
                      nul == std::string::npos ? "" : bytes.substr(nul + 1));
      } else {
        load_case_text(bytes, source_path("tests/data/fuzz-input.json"), case_options());
      }
    } catch (const InputError& err) {
      CHECK(std::string(err.what()).find('\n') == std::string::npos);
    }
  }
  CHECK(n >= 1);
}
