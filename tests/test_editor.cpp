// The case editor (issue 9): document round trips, undo/redo, validation, background runs, scripted edits,
// top-view geometry, and the UI drawn off-screen against a golden image. The engine is a fake here (the editor's
// logic must not depend on it); the tests at the end use the real one once the engine rooms are in the tree.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>

#include "editor/catalogue.h"
#include "editor/document.h"
#include "editor/offscreen.h"
#include "editor/scene.h"
#include "editor/scene_imgui.h"
#include "editor/script.h"
#include "editor/session.h"
#include "editor/ui.h"
#include "support.h"

namespace fs = std::filesystem;
using namespace crashsim;
using namespace crashsim::editor;

namespace {

// A straight stop at constant deceleration a from v0, brakes on at t_b: the analytic path, for the overlay.
Results straight_stop(double v0, double a, double t_b, double y0) {
  Results r;
  r.vehicles.resize(1);
  const double t_stop = t_b + v0 / a;
  for (double t = 0; t <= t_stop + 0.5; t += 0.05) {
    const double tb = std::clamp(t - t_b, 0.0, v0 / a);
    Sample s;
    s.t_s = t;
    s.x_m = v0 * std::min(t, t_b) + v0 * tb - 0.5 * a * tb * tb;
    s.y_m = y0;
    s.speed_mps = s.vx_mps = t < t_b ? v0 : std::max(0.0, v0 - a * (t - t_b));
    s.pedal_force_N = t < t_b ? 0 : 500;
    s.p_master_Pa = t < t_b ? 0 : 80e5;
    for (int w = 0; w < kWheels; ++w) {
      s.w[w].x_m = s.x_m + (w < 2 ? 1.0 : -1.5);
      s.w[w].y_m = y0 + (w % 2 == 0 ? 0.72 : -0.72);
      s.w[w].p_Pa = s.p_master_Pa * (w < 2 ? 1.0 : 0.6);
      s.w[w].slip = t > t_b + 0.3 && w < 2 ? 1.0 : 0.05;  // front wheels locked: marks
    }
    r.vehicles[0].samples.push_back(s);
  }
  r.end_reason = EndReason::rest;
  r.t_end_s = r.vehicles[0].samples.back().t_s;
  r.vehicles[0].events.push_back(Event{t_b, "brake_on", "brake on", v0 * t_b, y0, 0});
  r.vehicles[0].events.push_back(Event{t_stop, "rest", "rest", r.vehicles[0].samples.back().x_m, y0, 0});
  return r;
}

// Stands in for load_case + simulate: records what it was given, answers what it is told.
class FakeEngine : public EngineLink {
 public:
  std::string check_answer;   // "" or an error line in which "{FILE}" is replaced by the path checked
  Json last_run_case;
  int checks = 0;
  bool block = false;         // run() waits until release()

  std::string check(const std::string& path) override {
    ++checks;
    std::string a = check_answer;
    if (const size_t at = a.find("{FILE}"); at != std::string::npos) a.replace(at, 6, path);
    return a;
  }
  RunOutput run(const std::string& path, const std::function<void(double)>& progress) override {
    last_run_case = load_json_file(path);
    {
      std::unique_lock<std::mutex> lock(m_);
      started_ = true;
      cv_.notify_all();
      cv_.wait(lock, [&] { return !block; });
    }
    progress(1.0);
    RunOutput out;
    out.ok = true;
    out.results = straight_stop(last_run_case["initial"]["speed_kmh"].get<double>() / 3.6, 7.0, 0.6,
                                last_run_case["initial"]["y_m"].get<double>());
    out.wheelbase_m = 2.5, out.track_m = 1.45;
    return out;
  }
  void wait_started() {
    std::unique_lock<std::mutex> lock(m_);
    cv_.wait(lock, [&] { return started_; });
  }
  void release() {
    std::lock_guard<std::mutex> lock(m_);
    block = false;
    cv_.notify_all();
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  bool started_ = false;
};

std::vector<std::string> shipped_cases() {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(test::source_path("cases")))
    if (e.is_regular_file() && e.path().extension() == ".json") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::string bytes_of(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

std::string copy_case(const std::string& from, const std::string& dir) {
  const std::string to = dir + "/" + fs::path(from).filename().string();
  fs::copy_file(from, to, fs::copy_options::overwrite_existing);
  return to;
}

}  // namespace

TEST_CASE("every shipped case survives load and save unchanged") {
  const auto cases = shipped_cases();
  REQUIRE(!cases.empty());
  const std::string dir = test::scratch_dir("editor_roundtrip");
  FakeEngine engine;
  for (const auto& path : cases) {
    CAPTURE(path);
    Session s(engine, Catalogue{});
    s.open(path);
    const std::string out = dir + "/" + fs::path(path).filename().string();
    REQUIRE(s.save_as(out));
    const Json original = load_json_file(path), saved = load_json_file(out);
    CHECK(saved == original);
    CHECK(saved.dump() == original.dump());  // key order too
    // Saving what was saved changes no byte.
    Session again(engine, Catalogue{});
    again.open(out);
    REQUIRE(again.save_as(out + ".2"));
    CHECK(test::read_json(out + ".2").dump() == saved.dump());
    CHECK(bytes_of(out + ".2") == bytes_of(out));
  }
}

TEST_CASE("saved layout: indented objects, points and small objects on one line") {
  const Json j = Json::parse(R"({"a": 1, "sim": {"dt_s": 0.0005, "on": true},
    "pts": [[40, -3.5], [60, 0]], "list": [{"t_s": 0.5, "pedal_force_N": 0}], "empty": [], "n": null})");
  CHECK(format_case(j) == "{\n"
                          "  \"a\": 1,\n"
                          "  \"sim\": {\"dt_s\": 0.0005, \"on\": true},\n"
                          "  \"pts\": [[40,-3.5],[60,0]],\n"
                          "  \"list\": [\n"
                          "    {\"t_s\": 0.5, \"pedal_force_N\": 0}\n"
                          "  ],\n"
                          "  \"empty\": [],\n"
                          "  \"n\": null\n"
                          "}\n");
}

TEST_CASE("an edit saves only what was edited") {
  const std::string dir = test::scratch_dir("editor_edit");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  FakeEngine engine;
  Session s(engine, Catalogue{});
  s.open(path);
  s.doc().set("/vehicle/mass_kg", 1450);
  REQUIRE(s.save());
  Json expected = load_json_file(test::source_path("cases/default.json"));
  expected["vehicle"]["mass_kg"] = 1450;
  CHECK(load_json_file(path) == expected);
  CHECK_FALSE(s.doc().modified());
}

TEST_CASE("undo and redo") {
  Document d(Json::parse(R"({"initial": {"speed_kmh": 60, "y_m": -1.75}, "driver": {"brake": [{"t_s": 0.5}]}})"));
  d.set("/initial/speed_kmh", 70);
  d.set("/initial/y_m", -1.5);
  CHECK(d.tree()["initial"]["y_m"] == -1.5);
  d.undo();
  CHECK(d.tree()["initial"]["y_m"] == -1.75);
  CHECK(d.tree()["initial"]["speed_kmh"] == 70);
  d.undo();
  CHECK(d.tree()["initial"]["speed_kmh"] == 60);
  CHECK_FALSE(d.can_undo());
  d.redo();
  d.redo();
  CHECK(d.tree()["initial"]["speed_kmh"] == 70);
  CHECK(d.tree()["initial"]["y_m"] == -1.5);
  CHECK_FALSE(d.can_redo());

  SUBCASE("a new edit drops the redo branch") {
    d.undo();
    d.set("/initial/speed_kmh", 90);
    CHECK_FALSE(d.can_redo());
  }
  SUBCASE("typing into one field, or one drag, is one step") {
    for (int v : {1, 12, 123}) d.set("/initial/speed_kmh", v, "/initial/speed_kmh");
    d.end_group();
    d.set("/initial/speed_kmh", 5, "/initial/speed_kmh");  // a new activation of the same field
    d.undo();
    CHECK(d.tree()["initial"]["speed_kmh"] == 123);
    d.undo();
    CHECK(d.tree()["initial"]["speed_kmh"] == 70);
  }
  SUBCASE("insert and erase of list items") {
    d.insert("/driver/brake", 1, Json::parse(R"({"t_s": 0.7})"));
    CHECK(d.tree()["driver"]["brake"].size() == 2);
    d.erase("/driver/brake/0");
    CHECK(d.tree()["driver"]["brake"][0]["t_s"] == 0.7);
    d.undo();
    d.undo();
    CHECK(d.tree()["driver"]["brake"] == Json::parse(R"([{"t_s": 0.5}])"));
  }
  SUBCASE("setting an unchanged value is no step") {
    d.set("/initial/y_m", -1.5);
    d.undo();
    CHECK(d.tree()["initial"]["y_m"] == -1.75);
  }
}

TEST_CASE("an out-of-range value is marked and never saved") {
  const std::string dir = test::scratch_dir("editor_invalid");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  const std::string before = bytes_of(path);
  FakeEngine engine;
  Session s(engine, Catalogue{});
  s.open(path);
  s.doc().set("/initial/speed_kmh", -5);
  s.validate();
  CHECK(s.error_at("/initial/speed_kmh") == "expected a number in [0, 300] km/h (got -5)");
  CHECK(s.error_at("/initial/y_m").empty());
  std::string why;
  CHECK_FALSE(s.save(&why));
  CHECK(why.find("/initial/speed_kmh") != std::string::npos);
  CHECK(bytes_of(path) == before);
  s.doc().undo();
  s.validate();
  CHECK(s.validation().ok());
  CHECK(s.save());
}

TEST_CASE("the reader's error is shown with the case's own path, marks its field, and blocks saving") {
  const std::string dir = test::scratch_dir("editor_reader_error");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  const std::string before = bytes_of(path);
  FakeEngine engine;
  engine.check_answer = "{FILE}: /simulation/output_hz: expected at most 1/dt_s = 100 Hz (got 200)";
  Session s(engine, Catalogue{});
  s.open(path);
  s.doc().set("/simulation/output_hz", 200);  // in its own range, but not with this dt_s: only the reader knows
  const Validation& v = s.validate();
  CHECK(v.field_errors.empty());
  CHECK(v.engine_error == path + ": /simulation/output_hz: expected at most 1/dt_s = 100 Hz (got 200)");
  CHECK(v.engine_pointer == "/simulation/output_hz");
  CHECK(s.error_at("/simulation/output_hz") == "expected at most 1/dt_s = 100 Hz (got 200)");
  CHECK_FALSE(s.save());
  CHECK(bytes_of(path) == before);
  // No scratch file is left beside the case.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  CHECK(files == 1);
  // The reader runs once per revision, not once per frame.
  const int n = engine.checks;
  s.validate();
  CHECK(engine.checks == n);
  // While a field is being typed into, ranges are checked at every keystroke and the reader waits.
  engine.check_answer.clear();
  for (double v : {-1.0, 5.0, 50.0}) {
    s.doc().set("/simulation/output_hz", v, "/simulation/output_hz");
    s.validate();
    CHECK(s.error_at("/simulation/output_hz").empty() == (v >= 1));
  }
  CHECK(engine.checks == n);
  CHECK(s.validation().engine_pending);
  s.doc().end_group();
  s.validate();
  CHECK(engine.checks == n + 1);
  CHECK_FALSE(s.validation().engine_pending);
  // Saving in the middle of typing still goes through the reader.
  s.doc().set("/simulation/output_hz", 60, "/simulation/output_hz");
  s.validate();
  REQUIRE(s.save());
  CHECK(engine.checks == n + 2);
  CHECK(load_json_file(path)["simulation"]["output_hz"] == 60);
}

TEST_CASE("catalogue: units from key names, patterns, ranges, schema merge") {
  CHECK(unit_of_key("speed_kmh") == "km/h");
  CHECK(unit_of_key("stiffness_N_per_m") == "N/m");
  CHECK(unit_of_key("damping_Ns_per_m") == "N s/m");
  CHECK(unit_of_key("crush_damping_Ns_per_m2") == "N s/m^2");  // not "m^2"
  CHECK(unit_of_key("x_m") == "m");
  CHECK(unit_of_key("dt_s") == "s");
  CHECK(unit_of_key("drag_area_m2") == "m^2");
  CHECK(unit_of_key("rolling_resistance") == "");
  CHECK(pattern_of("/road/patches/3/polygon_m/0/1") == "/road/patches/*/polygon_m/*/*");
  CHECK(pattern_of("") == "");

  Catalogue c;
  CHECK(c.lookup("/guardrails/2/nodes_m/1/0").unit == "m");
  CHECK(c.lookup("/surfaces/my_wet/mu_long_peak").hi == 2.0);  // named maps match their "*" entry
  CHECK(c.check("/simulation/dt_s", Json(0.0)).find("(0, 0.01]") != std::string::npos);  // open lower end
  CHECK(c.check("/simulation/dt_s", Json(0.01)).empty());
  CHECK(c.check("/schema", Json("crashsim-case/2")) == "expected one of crashsim-case/1 (got \"crashsim-case/2\")");

  const Json schema = Json::parse(R"({
    "$defs": {"point": {"type": "array", "items": {"type": "number", "minimum": -1000, "maximum": 1000}}},
    "properties": {
      "vehicle": {"properties": {"tyre_stiffness_N_per_m": {"exclusiveMinimum": 0, "maximum": 1e7,
                                                            "description": "radial"}}},
      "road": {"properties": {"patches": {"items": {"properties": {"polygon_m": {"items": {"$ref": "#/$defs/point"}}}}}}},
      "brakes": {"properties": {"failed_circuit": {"enum": ["front", "rear", null]}}},
      "surfaces": {"type": "object", "additionalProperties": {"type": "object", "additionalProperties": false,
                   "properties": {"slip_peak": {"exclusiveMinimum": 0, "maximum": 0.5}}}},
      "schema": {"const": "crashsim-case/1"}}})");
  c.merge_schema(schema);
  const FieldInfo t = c.lookup("/vehicle/tyre_stiffness_N_per_m");
  CHECK(t.unit == "N/m");
  CHECK(t.description == "radial");
  CHECK(c.check("/vehicle/tyre_stiffness_N_per_m", Json(0)) != "");
  CHECK(c.check("/vehicle/tyre_stiffness_N_per_m", Json(2e5)) == "");
  CHECK(c.check("/road/patches/0/polygon_m/2/1", Json(2000)) != "");
  CHECK(c.lookup("/brakes/failed_circuit").choices == std::vector<std::string>{"front", "rear"});
  CHECK(c.lookup("/brakes/failed_circuit").nullable);
  CHECK(c.lookup("/surfaces/my_wet/slip_peak").hi == 0.5);  // a map of named objects (the generated schema's form)
  CHECK(c.lookup("/schema").choices == std::vector<std::string>{"crashsim-case/1"});

  const size_t n = c.size();
  CHECK_FALSE(c.merge_schema_file(test::source_path("no/such/schema.json")));
  CHECK(c.size() == n);
  const std::string shipped = test::source_path("assets/schema/case.schema.json");
  if (fs::exists(shipped)) CHECK(Catalogue{}.merge_schema_file(shipped));
}

TEST_CASE("top view: transforms, zoom about the cursor, handles and dragging") {
  View v;
  v.ox_px = 100, v.oy_px = 50, v.w_px = 800, v.h_px = 400, v.cx_m = 75, v.cy_m = 0, v.px_per_m = 5;
  const P2 s = v.to_screen({75, 0});
  CHECK(s.x == doctest::Approx(500));
  CHECK(s.y == doctest::Approx(250));
  CHECK(v.to_screen({76, 1}).y == doctest::Approx(245));  // y left is up on screen
  const P2 w = v.to_world(v.to_screen({12.5, -3.25}));
  CHECK(w.x == doctest::Approx(12.5));
  CHECK(w.y == doctest::Approx(-3.25));
  const P2 cursor{200, 100}, under = v.to_world(cursor);
  v.zoom_at(cursor, 2.0);
  CHECK(v.px_per_m == doctest::Approx(10));
  CHECK(v.to_world(cursor).x == doctest::Approx(under.x));
  CHECK(v.to_world(cursor).y == doctest::Approx(under.y));
  v.pan_px(50, 0);
  CHECK(v.to_world(cursor).x == doctest::Approx(under.x - 5));
  v.fit({0, -5}, {150, 5});
  CHECK(v.px_per_m == doctest::Approx(0.9 * 800 / 150));

  Document d(load_json_file(test::source_path("cases/default.json")));
  const auto hs = scene_handles(d.tree());
  // 4 patch vertices, 1 bump, 2 guardrail nodes, start and heading.
  REQUIRE(hs.size() == 9);
  CHECK(hs[4].kind == HandleKind::bump);
  CHECK(hs[4].pos.x == 30);
  CHECK(hs[6].pointer == "/guardrails/0/nodes_m/1");
  CHECK(hs[8].pos.x == doctest::Approx(kHeadingArm_m));  // heading 0: straight ahead of (0, -1.75)
  CHECK(hs[8].pos.y == doctest::Approx(-1.75));
  CHECK(hit_test(hs, v, v.to_screen({60.2, -3.4}), 7) == 1);
  CHECK(hit_test(hs, v, v.to_screen({100, 2}), 7) == -1);

  move_handle(d, hs[6], {150.004, 3.5}, "drag");
  move_handle(d, hs[6], {149.996, 3.0}, "drag");
  CHECK(d.tree()["guardrails"][0]["nodes_m"][1] == Json::parse("[150.0, 3.0, 0]"));  // z kept, cm grid
  move_handle(d, hs[4], {35, 2}, "drag2");
  CHECK(d.tree()["road"]["bumps"][0]["x_m"] == 35.0);
  CHECK(d.tree()["road"]["bumps"][0]["length_m"] == 0.9);
  move_handle(d, hs[7], {10, 4}, "drag3");
  CHECK(d.tree()["initial"]["x_m"] == 10.0);
  CHECK(d.tree()["initial"]["y_m"] == 4.0);
  move_handle(d, hs[8], {13, 7}, "drag4");  // 3 ahead, 3 left of the start: 45 degrees
  CHECK(d.tree()["initial"]["heading_deg"].get<double>() == doctest::Approx(45.0));
  d.undo(), d.undo();
  CHECK(d.tree()["road"]["bumps"][0]["x_m"] == 35.0);
  d.undo();
  CHECK(d.tree()["road"]["bumps"][0]["x_m"] == 30);
  d.undo();  // the whole first drag was one step
  CHECK(d.tree() == load_json_file(test::source_path("cases/default.json")));
}

TEST_CASE("top view of a curved road: patches and bumps in road coordinates, the rest in the plan") {
  // 40 m straight, then a left arc of radius 150 m: a quarter circle ends at (40 + 150, 150) heading +y.
  Document d(Json::parse(R"({"road": {"generator": "sections", "width_m": 7,
    "sections": [{"type": "straight", "length_m": 40},
                 {"type": "arc", "length_m": 300, "radius_m": 150, "direction": "left"}],
    "patches": [{"surface": "ice", "polygon_m": [[100, -3.5], [120, -3.5], [120, 0], [100, 0]]}],
    "bumps": [{"x_m": 40, "length_m": 0.9}]},
    "guardrails": [{"nodes_m": [[0, 4, 0], [40, 4, 0]]}], "initial": {"x_m": 0, "y_m": -1.75}})"));
  const auto road = road_sections(d.tree());
  REQUIRE(road.size() == 2);
  const double quarter = 150 * kPi / 2;
  const P2 end = plan_of(road, {40 + quarter, 0});
  CHECK(end.x == doctest::Approx(190));
  CHECK(end.y == doctest::Approx(150));
  const P2 outside = plan_of(road, {40 + quarter, -3.5});  // right of the line is outside the left turn: +x
  CHECK(outside.x == doctest::Approx(193.5));
  const P2 back = road_of(road, {193.5, 150});
  CHECK(back.x == doctest::Approx(40 + quarter).epsilon(1e-9));
  CHECK(back.y == doctest::Approx(-3.5).epsilon(1e-9));

  const auto hs = scene_handles(d.tree());
  // A patch vertex at s = 100, t = 0: 60 m into the arc, at angle 60/150 rad.
  CHECK(hs[3].pos.x == doctest::Approx(40 + 150 * std::sin(0.4)));
  CHECK(hs[3].pos.y == doctest::Approx(150 * (1 - std::cos(0.4))));
  CHECK(hs[5].pointer == "/guardrails/0/nodes_m/0");
  CHECK(hs[5].pos.y == 4.0);  // guardrails are plan coordinates: not mapped

  // Dragging the vertex to a plan point stores the road coordinates of that point.
  move_handle(d, hs[3], plan_of(road, {110, 2}), "drag");
  CHECK(d.tree()["road"]["patches"][0]["polygon_m"][3] == Json::parse("[110.0, 2.0]"));
  move_handle(d, hs[4], plan_of(road, {55.5, 1}), "drag2");  // a bump moves along s only
  CHECK(d.tree()["road"]["bumps"][0]["x_m"] == 55.5);

  const RoadOutline outline = road_outline(d.tree());
  CHECK(outline.carriageway.size() == 170);  // 340 m in pieces of 2 m
  CHECK(outline.shoulders.empty());
  CHECK(plan_polygon(road, {{100, -3.5}, {120, -3.5}, {120, 0}, {100, 0}}).size() == 22);  // 10 + 1 + 10 + 1
}

TEST_CASE("a run happens in the background and a second one can be kept for comparison") {
  const std::string dir = test::scratch_dir("editor_run");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  FakeEngine engine;
  engine.block = true;
  Session s(engine, Catalogue{});
  s.open(path);
  s.doc().set("/initial/speed_kmh", 50);
  REQUIRE(s.start_run());
  engine.wait_started();
  // The engine is busy and the caller (the UI thread) is not: it polls and edits meanwhile.
  CHECK(s.running());
  CHECK_FALSE(s.start_run());
  s.poll();
  CHECK(s.current() == nullptr);
  s.doc().set("/initial/speed_kmh", 70);  // edits during a run do not change what it simulates
  engine.release();
  s.wait();
  REQUIRE(s.current());
  CHECK(engine.last_run_case["initial"]["speed_kmh"] == 50);
  const double stop_x = s.current()->results.vehicles[0].samples.back().x_m;
  // v0 t_b + v0^2 / (2 a) with v0 = 50/3.6, a = 7, t_b = 0.6.
  CHECK(stop_x == doctest::Approx(50 / 3.6 * 0.6 + (50 / 3.6) * (50 / 3.6) / 14).epsilon(1e-9));
  s.keep_current();
  REQUIRE(s.start_run());
  s.wait();
  CHECK(s.kept()->results.vehicles[0].samples.back().x_m == doctest::Approx(stop_x));
  CHECK(s.current()->results.vehicles[0].samples.back().x_m > stop_x);
  s.clear_kept();
  CHECK(s.kept() == nullptr);
}

TEST_CASE("scripted interaction: set a value, run, save") {
  const std::string dir = test::scratch_dir("editor_script");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  FakeEngine engine;
  Session s(engine, Catalogue{});
  s.open(path);
  const auto log = run_script(s, "# a witness says 80 km/h\n"
                                 "set /initial/speed_kmh 80\n"
                                 "set /driver/brake/1/pedal_force_N 700\n"
                                 "run\n"
                                 "save " + dir + "/edited.json\n");
  CHECK(log.size() == 4);
  CHECK(engine.last_run_case["initial"]["speed_kmh"] == 80);
  Json expected = load_json_file(test::source_path("cases/default.json"));
  expected["initial"]["speed_kmh"] = 80;
  expected["driver"]["brake"][1]["pedal_force_N"] = 700;
  CHECK(load_json_file(dir + "/edited.json") == expected);
  CHECK(load_json_file(path) == load_json_file(test::source_path("cases/default.json")));

  CHECK_THROWS_WITH(run_script(s, "set /simulation/dt_s 0.5\nexpect-invalid /simulation/dt_s\nsave\n"),
                    doctest::Contains("script line 3: save refused"));
  CHECK_THROWS_WITH(run_script(s, "frobnicate\n"), doctest::Contains("script line 1: unknown command"));
  CHECK_NOTHROW(run_script(s, "undo\nsave\n"));  // "save" writes where the last save went, like Save As
  CHECK(load_json_file(dir + "/edited.json") == expected);
  CHECK(load_json_file(path) == load_json_file(test::source_path("cases/default.json")));
}

TEST_CASE("the editor drawn off-screen matches its golden image") {
  const std::string dir = test::scratch_dir("editor_snapshot");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  FakeEngine engine;
  Catalogue catalogue;  // as `crashsim edit` sets it up
  catalogue.add_asset_names(test::source_path("assets"));
  Session s(engine, std::move(catalogue));
  s.open(path);
  REQUIRE(s.start_run());
  s.wait();
  s.keep_current();
  s.doc().set("/initial/speed_kmh", 70);
  s.doc().set("/road/patches/0/polygon_m/2", Json::parse("[66, 0]"));
  REQUIRE(s.start_run());
  s.wait();
  UiState ui;
  const Image img = render_offscreen(1100, 640, 3, [&] { draw_editor(s, ui); });
  write_png(dir + "/editor.png", img);
  const std::string golden = test::source_path("tests/golden/editor.png");
  if (std::getenv("CRASHSIM_UPDATE_GOLDEN")) write_png(golden, img);
  const Image ref = read_png(golden);
  REQUIRE(ref.width == img.width);
  REQUIRE(ref.height == img.height);
  // Tolerant of rasteriser rounding at edges (identical on the same Mesa), not of a moved or missing element.
  long differing = 0;
  double total = 0;
  for (size_t i = 0; i < img.rgba.size(); i += 4) {
    int d = 0;
    for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(img.rgba[i + c]) - int(ref.rgba[i + c])));
    total += d;
    differing += d > 48;
  }
  const double pixels = img.rgba.size() / 4.0;
  INFO("pixels differing by more than 48: ", differing, "; mean difference: ", total / pixels);
  CHECK(differing / pixels < 5e-4);  // 350 px: two event markers with their labels are 384 px
  CHECK(total / pixels < 0.5);
  // The picture is not blank: the dark background, the grey road and the red path are all there.
  long road = 0, path_px = 0;
  for (size_t i = 0; i < img.rgba.size(); i += 4) {
    road += img.rgba[i] == 95 && img.rgba[i + 1] == 95 && img.rgba[i + 2] == 100;
    path_px += img.rgba[i] == 255 && img.rgba[i + 1] == 70 && img.rgba[i + 2] == 60;
  }
  CHECK(road > 1000);
  CHECK(path_px > 50);

  // An invalid value is marked: its field turns red (ImGui frame colour kBad = (0.55, 0.10, 0.10)).
  auto red_fields = [](const Image& im) {
    long n = 0;
    for (size_t i = 0; i < im.rgba.size(); i += 4) n += im.rgba[i] == 140 && im.rgba[i + 1] == 26 && im.rgba[i + 2] == 26;
    return n;
  };
  CHECK(red_fields(img) == 0);
  s.doc().set("/vehicle/mass_kg", -5);
  UiState ui2;
  const Image bad = render_offscreen(1100, 640, 3, [&] { draw_editor(s, ui2); });
  write_png(dir + "/editor-invalid.png", bad);
  CHECK(red_fields(bad) > 1000);  // about one 110 x 19 px input box
}

TEST_CASE("scripted mouse on the drawn editor: drag a bump, zoom, pan, undo, save") {
  const std::string dir = test::scratch_dir("editor_mouse");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  FakeEngine engine;
  Session s(engine, Catalogue{});
  s.open(path);
  UiState ui;
  P2 grab, target;
  double scale_before = 0, scale_after = 0;
  P2 centre_before, centre_after;
  // Before each frame the mouse is where a user's hand would put it, using what the frames before have drawn.
  auto input = [&](int frame) {
    switch (frame) {
      case 1:
        grab = ui.view.to_screen({30, 0});  // the bump's handle
        target = ui.view.to_screen({45, 0});
        set_mouse(grab.x, grab.y, false);
        break;
      case 2: set_mouse(grab.x, grab.y, true); break;
      case 3: set_mouse((grab.x + target.x) / 2, grab.y, true); break;
      case 4: set_mouse(target.x, target.y, true); break;
      case 5: set_mouse(target.x, target.y, false); break;
      case 6:
        scale_before = ui.view.px_per_m;
        set_mouse(target.x, target.y + 40, false, false, 2.0f);  // two wheel notches over empty ground
        break;
      case 7:
        scale_after = ui.view.px_per_m;
        centre_before = {ui.view.cx_m, ui.view.cy_m};
        set_mouse(target.x, target.y + 40, false, true);
        break;
      case 8: set_mouse(target.x - 100, target.y + 40, false, true); break;
      case 9: set_mouse(target.x - 100, target.y + 40, false, true); break;
      case 10:
        centre_after = {ui.view.cx_m, ui.view.cy_m};
        set_mouse(target.x - 100, target.y + 40, false, false);
        break;
      default: break;
    }
  };
  render_offscreen(1100, 640, 12, [&] { draw_editor(s, ui); }, input);
  const double px_m = 1 / scale_before;  // ImGui floors mouse positions to whole pixels
  CHECK(std::fabs(s.doc().tree()["road"]["bumps"][0]["x_m"].get<double>() - 45) <= px_m);
  CHECK(scale_after == doctest::Approx(scale_before * 1.15 * 1.15));
  // 100 px right-drag to the left moves the view 100 px worth of metres to the right (within a floored pixel).
  CHECK(std::fabs(centre_after.x - centre_before.x - 100 / scale_after) <= 1 / scale_after);
  CHECK(centre_after.y == doctest::Approx(centre_before.y));
  REQUIRE(s.save());
  Json expected = load_json_file(test::source_path("cases/default.json"));
  expected["road"]["bumps"][0]["x_m"] = s.doc().tree()["road"]["bumps"][0]["x_m"];
  CHECK(load_json_file(path) == expected);
  s.doc().undo();  // the whole drag is one step
  CHECK(s.doc().tree() == load_json_file(test::source_path("cases/default.json")));
}

TEST_CASE("asset names: the surface library is offered for surface keys") {
  Catalogue c;
  c.add_asset_names(test::source_path("assets"));
  const auto& lib = c.surface_library();
  CHECK(std::find(lib.begin(), lib.end(), "dry_asphalt") != lib.end());
  CHECK(std::find(lib.begin(), lib.end(), "ice") != lib.end());
  CHECK(c.check("/vehicle/preset", Json("my_own_truck")).empty());  // suggestions are not rules
}

TEST_CASE("adding a field: the catalogue's keys, the preset's values as overrides") {
  const std::string dir = test::scratch_dir("editor_add_field");
  fs::create_directories(dir + "/assets/vehicles");
  fs::copy_file(test::source_path("assets/surfaces.json"), dir + "/assets/surfaces.json");
  test::write_text(dir + "/assets/vehicles/compact_car.json",
                   R"({"schema": "crashsim-vehicle/1", "name": "Compact", "mass_kg": 1250, "wheelbase_m": 2.6})");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  FakeEngine engine;
  Catalogue c;
  c.add_asset_names(dir + "/assets");
  c.merge_schema(Json::parse(R"({"properties": {"simulation": {"properties": {
      "integrator": {"type": "string", "enum": ["rk4", "euler"]}, "substeps": {"type": "integer", "default": 4}}}}})"));
  Session s(engine, std::move(c));
  s.open(path);
  CHECK(s.addable_keys("/vehicle") == std::vector<std::string>{"wheelbase_m"});  // mass_kg is there already
  CHECK(s.new_value("/vehicle/wheelbase_m") == 2.6);
  CHECK(s.addable_keys("/initial") == std::vector<std::string>{"yaw_rate_degps"});
  CHECK(s.new_value("/initial/yaw_rate_degps") == 0.0);  // the middle of [-360, 360]
  CHECK(s.addable_keys("/simulation") == std::vector<std::string>{"integrator", "substeps"});
  CHECK(s.new_value("/simulation/integrator") == "rk4");
  CHECK(s.new_value("/simulation/substeps") == 4);
  CHECK(s.new_value("/road/width_m") == 1.0);  // (0, inf): a positive number
  s.doc().set("/vehicle/wheelbase_m", s.new_value("/vehicle/wheelbase_m"));
  CHECK(s.addable_keys("/vehicle").empty());
  s.doc().set("/vehicle/preset", "no_such_preset");
  CHECK(s.addable_keys("/vehicle").empty());
}

// With the engine rooms merged (their case parsers exist), the same session runs on the real engine.
#if __has_include("case/parse_vehicle.cpp") && __has_include("case/parse_road.cpp") && \
    __has_include("case/parse_brakes.cpp") && __has_include("case/parse_guardrails.cpp")
#include "editor/engine_link.h"

TEST_CASE("real engine: validation, a reader error marked in place, a scripted run and save") {
  const std::string dir = test::scratch_dir("editor_engine");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  const auto engine = make_crashsim_engine(test::source_path("assets"));
  Session s(*engine, Catalogue{});
  s.open(path);
  CHECK(s.validate().ok());
  s.doc().set("/simulation/output_hz", 5000);  // in its own range, above 1/dt_s = 2000 Hz
  CHECK(s.validate().engine_pointer == "/simulation/output_hz");
  CHECK_FALSE(s.save());
  s.doc().undo();
  run_script(s, "run\nsave " + dir + "/saved.json\n");
  REQUIRE(s.current());
  const Results& r = s.current()->results;
  CHECK(r.end_reason == EndReason::rest);
  // It cannot stop sooner than friction allows: 60 km/h for 0.5 s before the pedal, then v^2 / (2 mu g) with
  // the highest peak friction of the road's surfaces (dry asphalt, 1.17).
  const double v0 = 60 / 3.6;
  CHECK(r.vehicles[0].samples.back().x_m > v0 * 0.5 + v0 * v0 / (2 * 1.17 * kGravity));
  CHECK(load_json_file(dir + "/saved.json") == load_json_file(test::source_path("cases/default.json")));
}

TEST_CASE("crashsim edit without a display says so in one line and exits 2") {
  const std::string cmd = "env -u DISPLAY -u WAYLAND_DISPLAY " + test::crashsim_binary() + " edit " +
                          test::source_path("cases/default.json") + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  for (size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int status = pclose(p);
  CHECK(WEXITSTATUS(status) == 2);
  CHECK(out == "crashsim: error: edit: no display (set DISPLAY or use crashsim validate/run)\n");
}

// The whole command, as a user runs it headless: a script edits, runs and saves; a snapshot is drawn. This also
// catches symbol clashes that only the full binary has (ImGui builds its font atlas with stb_truetype).
TEST_CASE("crashsim edit --script and --snapshot without a display") {
  const std::string dir = test::scratch_dir("editor_command");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  test::write_text(dir + "/edits.txt", "set /initial/speed_kmh 50\nrun\nsave " + dir + "/saved.json\n");
  const auto r = test::run_crashsim("edit " + path + " --script " + dir + "/edits.txt --snapshot " + dir +
                                    "/shot.png --size 800x500");
  INFO(r.out);
  REQUIRE(r.exit_code == 0);
  Json expected = load_json_file(path);
  expected["initial"]["speed_kmh"] = 50;
  CHECK(load_json_file(dir + "/saved.json") == expected);
  const Image shot = read_png(dir + "/shot.png");
  CHECK(shot.width == 800);
  CHECK(shot.height == 500);
  const auto bad = test::run_crashsim("edit " + path + " --script " + dir + "/no-such-script.txt");
  CHECK(bad.exit_code == 2);
}
#endif

TEST_CASE("render's scene through the ImGui back end: one filled quad per mesh quad, colours and strokes kept") {
  // A 2 x 1 element strip (two quads of two triangles each, the second quad ice-blue), a dashed line, a text.
  render::Scene sc;
  render::Mesh m;
  m.verts = {{0, 0}, {10, 0}, {20, 0}, {0, 10}, {10, 10}, {20, 10}};
  m.tris = {{0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}};
  const render::Color grey{0.58f, 0.58f, 0.58f, 1}, ice{0.78f, 0.90f, 0.97f, 1};
  m.tri_color = {grey, grey, ice, ice};
  sc.add(m);
  render::Polyline dash{{{0, 20}, {100, 20}}, {1, 1, 1, 1}, 2.0};
  dash.dash_px = 10, dash.gap_px = 15;  // pieces at 0-10, 25-35, 50-60, 75-85
  sc.add(dash);
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // no imgui.ini left in the working directory
  io.DisplaySize = ImVec2(200, 100);
  unsigned char* px = nullptr;
  int w = 0, h = 0;
  io.Fonts->GetTexDataAsRGBA32(&px, &w, &h);  // headless: build the font atlas, no GL
  ImGui::NewFrame();
  ImDrawList* dl = ImGui::GetForegroundDrawList();
  const int before = dl->VtxBuffer.Size;
  draw_scene(dl, sc);
  // Two quads as fans of four vertices (not four triangles of three), exactly at the mesh's corners.
  int grey_v = 0, ice_v = 0;
  for (int i = before; i < before + 8; ++i) {
    grey_v += dl->VtxBuffer[i].col == im_colour(grey);
    ice_v += dl->VtxBuffer[i].col == im_colour(ice);
  }
  CHECK(grey_v == 4);
  CHECK(ice_v == 4);
  // The grey fan's four vertices are the first quad's corners (its diagonal 0-4 first): x + y sums 0, 10, 20, 10.
  float sum = 0;
  for (int i = before; i < before + 4; ++i) sum += dl->VtxBuffer[i].pos.x + dl->VtxBuffer[i].pos.y;
  CHECK(sum == 40.0f);
  CHECK(dl->VtxBuffer[before].pos.x + dl->VtxBuffer[before].pos.y == 0.0f);
  CHECK(vertex_estimate(sc) >= static_cast<std::size_t>(dl->VtxBuffer.Size - before));
  // The dashes: four pieces, white, nothing drawn in the gaps.
  float max_x = 0;
  bool in_gap = false;
  for (int i = before + 8; i < dl->VtxBuffer.Size; ++i) {
    const float x = dl->VtxBuffer[i].pos.x;
    max_x = std::max(max_x, x);
    in_gap |= (x > 11 && x < 24) || (x > 36 && x < 49);
  }
  CHECK(max_x <= 86);
  CHECK_FALSE(in_gap);
  ImGui::EndFrame();
  ImGui::DestroyContext();
}
