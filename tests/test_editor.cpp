// The case editor (issue 9): document round trips, undo/redo, validation, background runs, scripted edits,
// top-view geometry, the catalogue as the schema has it, and the UI's frames run headless (ImGui without a
// renderer) with their draw lists read back. The engine is a fake here (the editor's logic must not depend on
// it); the tests at the end use the real one once the engine rooms are in the tree.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <functional>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <set>

#include "scene/scene_input.h"
#include "editor/catalogue.h"
#include "editor/document.h"
#include "editor/scene.h"
#include "editor/scene_imgui.h"
#include "editor/script.h"
#include "editor/session.h"
#include "editor/ui.h"
#include "render_fixture.h"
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
  r.vehicles[0].events.push_back(Event{t_b, EventKind::brake_on, -1, v0 * t_b, y0, 0});
  r.vehicles[0].events.push_back(Event{t_stop, EventKind::rest, -1, r.vehicles[0].samples.back().x_m, y0, 0});
  return r;
}

// Stands in for load_case + simulate: records what it was given, answers what it is told.
class FakeEngine : public EngineLink {
 public:
  std::string check_answer;   // "" or an error line in which "{FILE}" is replaced by the path checked
  bool give_road = false;     // an accepted case's road: render's test road (80 m, ice patch, bump, parapet)
  Json last_run_case;
  int checks = 0;
  bool block = false;         // run() waits until release()

  std::string check(const std::string& path, CompiledRoad* road) override {
    ++checks;
    if (road && give_road && check_answer.empty()) {
      road->scene = fixture::make_run()->in;
      road->scene.vehicles.clear();
      road->sections = {RoadSection{RoadSection::Kind::straight, 80, 0, true, std::nullopt}};
    }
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
    SceneVehicle v;  // what the top view draws of the run
    v.contour_m = {{2.0, 0.85}, {-2.0, 0.85}, {-2.0, -0.85}, {2.0, -0.85}};
    v.samples = out.results.vehicles[0].samples;
    for (const Event& e : out.results.vehicles[0].events)
      v.events.push_back(scene_event(e));
    v.colour = vehicle_colour(0);
    out.scene.vehicles.push_back(v);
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

// The catalogue `crashsim edit` uses: the shipped schema, and the asset names.
Catalogue shipped_catalogue() {
  Catalogue c;
  REQUIRE(c.merge_schema_file(test::source_path("assets/schema/case.schema.json")));
  c.add_asset_names(test::source_path("assets"));
  return c;
}

// Frames of the editor without a window or GL: an ImGui context with its font atlas built and, as the OpenGL 3
// back end of the window sets it, vertex offsets allowed (draw commands beyond 65536 vertices of a draw list).
// input(i) runs before frame i; the last frame's draw data stays readable until the Frames go.
class Frames {
 public:
  Frames(int width, int height) : ctx_(ImGui::CreateContext()) {
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;  // no imgui.ini left in the working directory
    io.DisplaySize = ImVec2(static_cast<float>(width), static_cast<float>(height));
    io.DeltaTime = 1.0f / 60.0f;
    io.BackendFlags |= ImGuiBackendFlags_RendererHasVtxOffset;
    unsigned char* px = nullptr;
    int w = 0, h = 0;
    io.Fonts->GetTexDataAsRGBA32(&px, &w, &h);
    ImGui::StyleColorsDark();
  }
  ~Frames() { ImGui::DestroyContext(ctx_); }
  Frames(const Frames&) = delete;
  Frames& operator=(const Frames&) = delete;
  const ImDrawData& run(int frames, const std::function<void()>& draw, const std::function<void(int)>& input = {}) {
    for (int i = 0; i < frames; ++i) {
      if (input) input(i);
      ImGui::NewFrame();
      draw();
      ImGui::Render();
    }
    return *ImGui::GetDrawData();
  }

 private:
  ImGuiContext* ctx_;
};

// The mouse for the coming frame.
void set_mouse(double x_px, double y_px, bool left_down, bool right_down = false, float wheel = 0) {
  ImGuiIO& io = ImGui::GetIO();
  io.MousePos = ImVec2(static_cast<float>(x_px), static_cast<float>(y_px));
  io.MouseDown[0] = left_down;
  io.MouseDown[1] = right_down;
  io.MouseWheel = wheel;
}

// Vertices of the draw data with colour `c` (any alpha when ignore_alpha).
long vertices_of(const ImDrawData& d, ImU32 c, bool ignore_alpha = false) {
  const ImU32 mask = ignore_alpha ? 0x00ffffffu : 0xffffffffu;
  long n = 0;
  for (int l = 0; l < d.CmdListsCount; ++l)
    for (const ImDrawVert& v : d.CmdLists[l]->VtxBuffer) n += (v.col & mask) == (c & mask);
  return n;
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
    Session s(engine, shipped_catalogue());
    s.open(path);
    const std::string out = dir + "/" + fs::path(path).filename().string();
    REQUIRE(s.save_as(out));
    const Json original = load_json_file(path), saved = load_json_file(out);
    CHECK(saved == original);
    CHECK(saved.dump() == original.dump());  // key order too
    // Saving what was saved changes no byte.
    Session again(engine, shipped_catalogue());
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
  Session s(engine, shipped_catalogue());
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
  Session s(engine, shipped_catalogue());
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
  Session s(engine, shipped_catalogue());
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

TEST_CASE("catalogue: units, patterns, ranges, schema merge") {
  CHECK(pattern_of("/road/patches/3/polygon_m/0/1") == "/road/patches/*/polygon_m/*/*");
  CHECK(pattern_of("") == "");

  Catalogue c = shipped_catalogue();
  CHECK(c.lookup("/guardrails/2/nodes_m/1/0").unit == "m");
  CHECK(c.lookup("/initial/speed_kmh").unit == "km/h");
  CHECK(c.lookup("/vehicles/1/vehicle/front_spring_N_per_m").unit == "N/m");  // the shared vehicle definition
  CHECK(c.lookup("/vehicle/rolling_resistance").unit == "");
  CHECK(c.lookup("/surfaces/my_wet/mu_long_peak").hi == 2.0);  // named maps match their "*" entry
  CHECK(c.lookup("/initial/speed_kmh").description == "start speed (wheels rolling freely)");
  CHECK(c.check("/simulation/dt_s", Json(0.0)).find("[1e-05, 0.01]") != std::string::npos);
  CHECK(c.check("/simulation/dt_s", Json(0.01)).empty());
  CHECK(c.check("/schema", Json("crashsim-case/2")) == "expected one of crashsim-case/1 (got \"crashsim-case/2\")");
  CHECK(c.lookup("/no/such/key").unit.empty());  // unknown: nothing claimed, the reader will say so

  const Json schema = Json::parse(R"({
    "$defs": {"point": {"type": "array", "items": {"type": "number", "minimum": -1000, "maximum": 1000, "x-unit": "m"}}},
    "properties": {
      "vehicle": {"properties": {"tyre_stiffness_N_per_m": {"exclusiveMinimum": 0, "maximum": 1e7,
                                                            "description": "radial", "x-unit": "N/m"}}},
      "road": {"properties": {"patches": {"items": {"properties": {"polygon_m": {"items": {"$ref": "#/$defs/point"}}}}}}},
      "brakes": {"properties": {"failed_circuit": {"enum": ["front", "rear", null]}}},
      "surfaces": {"type": "object", "additionalProperties": {"type": "object", "additionalProperties": false,
                   "properties": {"slip_peak": {"exclusiveMinimum": 0, "maximum": 0.5}}}},
      "schema": {"const": "crashsim-case/1"}}})");
  Catalogue m;
  m.merge_schema(schema);
  const FieldInfo t = m.lookup("/vehicle/tyre_stiffness_N_per_m");
  CHECK(t.unit == "N/m");
  CHECK(t.description == "radial");
  CHECK(m.check("/vehicle/tyre_stiffness_N_per_m", Json(0)) != "");
  CHECK(m.check("/vehicle/tyre_stiffness_N_per_m", Json(2e5)) == "");
  CHECK(m.check("/road/patches/0/polygon_m/2/1", Json(2000)) != "");
  CHECK(m.lookup("/road/patches/0/polygon_m/2/1").unit == "m");
  CHECK(m.lookup("/brakes/failed_circuit").choices == std::vector<std::string>{"front", "rear"});
  CHECK(m.lookup("/brakes/failed_circuit").nullable);
  CHECK(m.lookup("/surfaces/my_wet/slip_peak").hi == 0.5);  // a map of named objects (the generated schema's form)
  CHECK(m.lookup("/schema").choices == std::vector<std::string>{"crashsim-case/1"});

  const size_t n = m.size();
  CHECK_FALSE(m.merge_schema_file(test::source_path("no/such/schema.json")));
  CHECK(m.size() == n);
}

namespace {
// The schema node of a catalogue pattern ("*": list items or a map's names), through $refs; null if none.
const Json* schema_node(const Json& root, const std::string& pattern) {
  const Json* n = &root;
  size_t i = 0;
  while (i < pattern.size()) {
    const size_t next = pattern.find('/', i + 1);
    const std::string seg = pattern.substr(i + 1, next == std::string::npos ? std::string::npos : next - i - 1);
    if (n->contains("$ref")) n = &root.at(Json::json_pointer((*n)["$ref"].get<std::string>().substr(1)));
    const char* via = seg != "*" ? "properties" : n->contains("items") ? "items" : "additionalProperties";
    if (!n->contains(via)) return nullptr;
    n = seg == "*" ? &(*n)[via] : (*n)[via].contains(seg) ? &(*n)[via][seg] : nullptr;
    if (!n) return nullptr;
    if (next == std::string::npos) break;
    i = next;
  }
  if (n->contains("$ref")) n = &root.at(Json::json_pointer((*n)["$ref"].get<std::string>().substr(1)));
  return n;
}
}  // namespace

TEST_CASE("the catalogue is the schema's: every field's range, unit and words; slip_peak as the reader has it") {
  const Json schema = load_json_file(test::source_path("assets/schema/case.schema.json"));
  const Catalogue c = shipped_catalogue();
  int numbers = 0;
  for (const auto& [pattern, f] : c.fields()) {
    INFO(pattern);
    const Json* n = schema_node(schema, pattern);
    REQUIRE(n);
    const auto num = [&](const char* k) { return n->contains(k) ? std::optional<double>((*n)[k].get<double>()) : std::nullopt; };
    const std::optional<double> lo = n->contains("exclusiveMinimum") ? num("exclusiveMinimum") : num("minimum");
    CHECK(f.lo == lo);
    CHECK(f.lo_open == n->contains("exclusiveMinimum"));
    CHECK(f.hi == num("maximum"));
    CHECK(f.unit == n->value("x-unit", std::string()));
    if (n->contains("enum")) CHECK(f.choices == (*n)["enum"].get<std::vector<std::string>>());
    numbers += lo.has_value();
  }
  CHECK(numbers > 150);  // the reader's numbers, not a handful copied by hand
  // slip_peak: (0, 0.5] in the reader (it once was [0, 1] here).
  const FieldInfo slip = c.lookup("/surfaces/my_wet/slip_peak");
  CHECK(slip.lo == 0.0);
  CHECK(slip.lo_open);
  CHECK(slip.hi == 0.5);
  const std::string surface = R"({"schema": "crashsim-case/1", "name": "s", "road": {"generator": "straight",
    "length_m": 50, "width_m": 7, "node_spacing_m": 1, "surface": "dry_asphalt"}, "vehicle": {"preset": "compact_car"},
    "initial": {"x_m": 5, "y_m": -1.75, "speed_kmh": 30},
    "surfaces": {"my_wet": {"mu_long_peak": 0.5, "mu_long_slide": 0.4, "mu_lat_peak": 0.5, "mu_lat_slide": 0.4, "slip_peak": SLIP}}})";
  for (double v : {0.0, 0.25, 0.5, 0.51}) {
    CAPTURE(v);
    std::string text = surface;
    text.replace(text.find("SLIP"), 4, std::to_string(v));
    const std::string reader = test::case_error(text, "editor_slip_peak");
    CHECK(reader.empty() == c.check("/surfaces/my_wet/slip_peak", Json(v)).empty());
    CHECK(reader.empty() == (v > 0 && v <= 0.5));
  }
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
  // The reference line as the engine compiled it (what Session::road_sections() holds): one straight section.
  const auto road = load_case(test::source_path("cases/default.json"), test::case_options()).road_spec.sections;
  REQUIRE(road.size() == 1);
  const auto hs = scene_handles(d.tree(), road);
  // 4 patch vertices, 1 bump, 2 guardrail nodes, start and heading.
  REQUIRE(hs.size() == 9);
  CHECK(hs[4].kind == HandleKind::bump);
  CHECK(hs[4].pos.x == 30);
  CHECK(hs[6].pointer == "/guardrails/0/nodes_m/1");
  CHECK(hs[8].pos.x == doctest::Approx(kHeadingArm_m));  // heading 0: straight ahead of (0, -1.75)
  CHECK(hs[8].pos.y == doctest::Approx(-1.75));
  CHECK(hit_test(hs, v, v.to_screen({60.2, -3.4}), 7) == 1);
  CHECK(hit_test(hs, v, v.to_screen({100, 2}), 7) == -1);

  move_handle(d, hs[6], {150.004, 3.5}, "drag", road);
  move_handle(d, hs[6], {149.996, 3.0}, "drag", road);
  CHECK(d.tree()["guardrails"][0]["nodes_m"][1] == Json::parse("[150.0, 3.0, 0]"));  // z kept, cm grid
  move_handle(d, hs[4], {35, 2}, "drag2", road);
  CHECK(d.tree()["road"]["bumps"][0]["x_m"] == 35.0);
  CHECK(d.tree()["road"]["bumps"][0]["length_m"] == 0.9);
  move_handle(d, hs[7], {10, 4}, "drag3", road);
  CHECK(d.tree()["initial"]["x_m"] == 10.0);
  CHECK(d.tree()["initial"]["y_m"] == 4.0);
  move_handle(d, hs[8], {13, 7}, "drag4", road);  // 3 ahead, 3 left of the start: 45 degrees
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
  const std::string text = R"({"schema": "crashsim-case/1", "name": "curve", "vehicle": {"preset": "compact_car"},
    "road": {"generator": "sections", "width_m": 7,
    "sections": [{"type": "straight", "length_m": 40},
                 {"type": "arc", "length_m": 300, "radius_m": 150, "direction": "left"}],
    "patches": [{"surface": "ice", "polygon_m": [[100, -3.5], [120, -3.5], [120, 0], [100, 0]]}],
    "bumps": [{"x_m": 40, "length_m": 0.9, "height_m": 0.05}]},
    "guardrails": [{"type": "concrete_parapet", "nodes_m": [[0, 4, 0], [40, 4, 0]]}],
    "initial": {"x_m": 0, "y_m": -1.75, "speed_kmh": 0}})";
  Document d(Json::parse(text));
  // The handles follow the road the engine compiled (the editor reads no road keys itself).
  const auto road = load_case_text(text, "curve.json", test::case_options()).road_spec.sections;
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

  const auto hs = scene_handles(d.tree(), road);
  // A patch vertex at s = 100, t = 0: 60 m into the arc, at angle 60/150 rad.
  CHECK(hs[3].pos.x == doctest::Approx(40 + 150 * std::sin(0.4)));
  CHECK(hs[3].pos.y == doctest::Approx(150 * (1 - std::cos(0.4))));
  CHECK(hs[5].pointer == "/guardrails/0/nodes_m/0");
  CHECK(hs[5].pos.y == 4.0);  // guardrails are plan coordinates: not mapped

  // Dragging the vertex to a plan point stores the road coordinates of that point.
  move_handle(d, hs[3], plan_of(road, {110, 2}), "drag", road);
  CHECK(d.tree()["road"]["patches"][0]["polygon_m"][3] == Json::parse("[110.0, 2.0]"));
  move_handle(d, hs[4], plan_of(road, {55.5, 1}), "drag2", road);  // a bump moves along s only
  CHECK(d.tree()["road"]["bumps"][0]["x_m"] == 55.5);

}

TEST_CASE("a run happens in the background and a second one can be kept for comparison") {
  const std::string dir = test::scratch_dir("editor_run");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  FakeEngine engine;
  engine.block = true;
  Session s(engine, shipped_catalogue());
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
  Session s(engine, shipped_catalogue());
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

namespace {
// The bounding box of the draw data's vertices whose colour is one of `colours`.
struct PxBox {
  float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
  long n = 0;
};
PxBox box_of(const ImDrawData& d, const std::vector<ImU32>& colours) {
  PxBox b;
  for (int l = 0; l < d.CmdListsCount; ++l)
    for (const ImDrawVert& v : d.CmdLists[l]->VtxBuffer)
      if (std::find(colours.begin(), colours.end(), v.col) != colours.end())
        b.x0 = std::min(b.x0, v.pos.x), b.y0 = std::min(b.y0, v.pos.y), b.x1 = std::max(b.x1, v.pos.x),
        b.y1 = std::max(b.y1, v.pos.y), ++b.n;
  return b;
}
// The distinct colours of a scene's meshes (the road's elements), as ImGui colours.
std::vector<ImU32> mesh_colours(const render::Scene& sc) {
  std::vector<ImU32> out;
  for (const render::Item& it : sc.items)
    if (const auto* m = std::get_if<render::Mesh>(&it))
      for (const render::Color& c : m->tri_color)
        if (std::find(out.begin(), out.end(), im_colour(c)) == out.end()) out.push_back(im_colour(c));
  return out;
}
// The colour of a scene's widest polyline (a run's CG path is drawn wider than its wheel tracks).
ImU32 widest_line(const render::Scene& sc, float alpha = 1) {
  const render::Polyline* best = nullptr;
  for (const render::Item& it : sc.items)
    if (const auto* l = std::get_if<render::Polyline>(&it))
      if (!best || l->width_px > best->width_px) best = l;
  REQUIRE(best);
  return im_colour(best->color, alpha);
}
constexpr ImU32 kRedField = IM_COL32(140, 26, 26, 255);  // ui.cpp's kBad frame colour (0.55, 0.10, 0.10)
}  // namespace

TEST_CASE("the editor's frame: the compiled road and both runs drawn from render's scenes; invalid fields red") {
  const std::string dir = test::scratch_dir("editor_frame");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  FakeEngine engine;
  engine.give_road = true;
  Session s(engine, shipped_catalogue());
  s.open(path);
  Frames frames(1100, 640);
  UiState ui;
  // Before any run: the road the reader accepted, nothing of a run.
  const ImDrawData& before = frames.run(3, [&] { draw_editor(s, ui); });
  REQUIRE(s.road());
  const render::Scene road = render::build_video_background(
      *s.road(), render_view(ui.view), static_cast<int>(std::ceil(ui.view.ox_px + ui.view.w_px)),
      static_cast<int>(std::ceil(ui.view.oy_px + ui.view.h_px)), false);
  const std::vector<ImU32> road_colours = mesh_colours(road);
  REQUIRE(road_colours.size() >= 3);  // asphalt, gravel shoulders, the ice patch
  // Every element of the road, where the view puts the road's nodes (0..80 m, -5 .. 5 m with the shoulders).
  const PxBox b = box_of(before, road_colours);
  const P2 lo = ui.view.to_screen({0, -5}), hi = ui.view.to_screen({80, 5});
  CHECK(b.x0 == doctest::Approx(lo.x).epsilon(1e-4));
  CHECK(b.x1 == doctest::Approx(hi.x).epsilon(1e-4));
  CHECK(b.y0 == doctest::Approx(hi.y).epsilon(1e-4));  // y left is up on screen
  CHECK(b.y1 == doctest::Approx(lo.y).epsilon(1e-4));
  CHECK(b.n >= static_cast<long>(2 * s.road()->road_triangles.size()));  // a fan of 4 per quad of 2 triangles
  CHECK(vertices_of(before, kRedField) == 0);

  // Two runs, the first kept: both drawn from render's run scene, the kept one faded.
  REQUIRE(s.start_run());
  s.wait();
  s.keep_current();
  s.doc().set("/initial/speed_kmh", 70);
  REQUIRE(s.start_run());
  s.wait();
  const ImDrawData& after = frames.run(2, [&] { draw_editor(s, ui); });
  const render::Scene run = run_scene(ui.view, s.current()->scene);
  CHECK(vertices_of(after, widest_line(run)) > 50);
  CHECK(vertices_of(after, widest_line(run, 0.45f)) > 50);
  // The current run's path ends where its analytic stop is (v0 t_b + v0^2 / (2 a), 70 km/h, 7 m/s^2, 0.6 s).
  const double v0 = 70 / 3.6, x_stop = v0 * 0.6 + v0 * v0 / 14;
  CHECK(box_of(after, {widest_line(run)}).x1 >= ui.view.to_screen({x_stop, 0}).x - 1);

  // An invalid value turns its field red.
  s.doc().set("/vehicle/mass_kg", -5);
  const ImDrawData& bad = frames.run(2, [&] { draw_editor(s, ui); });
  CHECK(vertices_of(bad, kRedField) >= 4);
}

TEST_CASE("scripted mouse on the drawn editor: drag a bump, zoom, pan, undo, save") {
  const std::string dir = test::scratch_dir("editor_mouse");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  FakeEngine engine;
  Session s(engine, shipped_catalogue());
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
  Frames(1100, 640).run(12, [&] { draw_editor(s, ui); }, input);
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
      "integrator": {"type": "string", "enum": ["rk4", "euler"]}, "substeps": {"type": "integer", "default": 4}}},
      "vehicle": {"properties": {"preset": {"type": "string"}, "mass_kg": {"type": "number", "minimum": 100}}},
      "initial": {"properties": {"x_m": {}, "y_m": {}, "heading_deg": {}, "speed_kmh": {},
                                 "yaw_rate_degps": {"type": "number", "minimum": -360, "maximum": 360}}},
      "road": {"properties": {"width_m": {"type": "number", "exclusiveMinimum": 0}}}}})"));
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
  CHECK(s.road_sections().empty());  // nothing accepted yet
  CHECK(s.validate().ok());
  // The handles' reference line is the compiled Model's: one straight section as long as the road.
  REQUIRE(s.road_sections().size() == 1);
  CHECK(s.road_sections()[0].length_m == 150);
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

// The whole command, as a user runs it headless: a script edits, runs and saves.
TEST_CASE("crashsim edit --script without a display") {
  const std::string dir = test::scratch_dir("editor_command");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  test::write_text(dir + "/edits.txt", "set /initial/speed_kmh 50\nrun\nsave " + dir + "/saved.json\n");
  const auto r = test::run_crashsim("edit " + path + " --script " + dir + "/edits.txt");
  INFO(r.out);
  REQUIRE(r.exit_code == 0);
  Json expected = load_json_file(path);
  expected["initial"]["speed_kmh"] = 50;
  CHECK(load_json_file(dir + "/saved.json") == expected);
  const auto bad = test::run_crashsim("edit " + path + " --script " + dir + "/no-such-script.txt");
  CHECK(bad.exit_code == 2);
  CHECK(bad.out == "crashsim: error: " + dir + "/no-such-script.txt: cannot open the script\n");
  const auto old = test::run_crashsim("edit " + path + " --snapshot " + dir + "/shot.png");
  CHECK(old.exit_code == 2);  // the editor draws no pictures of its own: `crashsim run` writes them
}

// A road finer than ImGui's 16-bit indices reach (65536 vertices per draw list): the OpenGL 3 back end's vertex
// offsets let one draw list hold it, in several draw commands, each addressing fewer than 65536 vertices.
TEST_CASE("a road of more than 65536 vertices is drawn whole, in draw commands at vertex offsets") {
  static_assert(sizeof(ImDrawIdx) == 2, "Debian's libimgui: 16-bit indices");
  const std::string dir = test::scratch_dir("editor_big_road");
  const std::string path = copy_case(test::source_path("cases/default.json"), dir);
  const auto engine = make_crashsim_engine(test::source_path("assets"));
  Session s(*engine, shipped_catalogue());
  s.open(path);
  s.doc().set("/road/node_spacing_m", 0.25);
  Frames frames(1100, 640);
  UiState ui;
  const ImDrawData& d = frames.run(2, [&] { draw_editor(s, ui); });
  REQUIRE(s.road());
  const size_t triangles = s.road()->road_triangles.size();
  CHECK(triangles > 60000);  // 150 m x 10 m at 0.25 m: 2 triangles per 0.0625 m^2
  const ImDrawList* top = nullptr;  // the window holding the top view: the largest list
  for (int l = 0; l < d.CmdListsCount; ++l)
    if (!top || d.CmdLists[l]->VtxBuffer.Size > top->VtxBuffer.Size) top = d.CmdLists[l];
  REQUIRE(top);
  CHECK(top->VtxBuffer.Size > 2 * 65536);
  std::set<unsigned> offsets;
  for (const ImDrawCmd& cmd : top->CmdBuffer) {
    unsigned highest = 0;
    for (unsigned e = 0; e < cmd.ElemCount; ++e) highest = std::max<unsigned>(highest, top->IdxBuffer[cmd.IdxOffset + e]);
    CHECK(cmd.VtxOffset + highest < static_cast<unsigned>(top->VtxBuffer.Size));  // every index reaches its vertex
    offsets.insert(cmd.VtxOffset);
  }
  CHECK(offsets.size() >= 3);
  // All of the road is there: the asphalt's vertices span the compiled road's nodes on screen.
  double x0 = 1e300, x1 = -1e300;
  for (const RoadNode& n : s.road()->road_nodes) x0 = std::min(x0, n.x), x1 = std::max(x1, n.x);
  const render::Scene road = render::build_video_background(
      *s.road(), render_view(ui.view), static_cast<int>(std::ceil(ui.view.ox_px + ui.view.w_px)),
      static_cast<int>(std::ceil(ui.view.oy_px + ui.view.h_px)), false);
  const PxBox b = box_of(d, mesh_colours(road));
  CHECK(b.x0 == doctest::Approx(ui.view.to_screen({x0, 0}).x).epsilon(1e-4));
  CHECK(b.x1 == doctest::Approx(ui.view.to_screen({x1, 0}).x).epsilon(1e-4));
  CHECK(b.n >= static_cast<long>(2 * triangles));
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
