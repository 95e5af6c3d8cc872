// Top level of a case file: schema, simulation, surfaces, initial conditions, driver; the rooms'
// sections are read by their own parse_<room>.cpp.
#include <cmath>
#include <filesystem>

#include "case/en1317.h"
#include "case/parse_collision.h"
#include "case/world.h"
#include "case/reader.h"
#include "case/source.h"
#include "crashsim/guardrail.h"
#include "crashsim/road.h"
#include "crashsim/vehicle.h"

namespace crashsim {
namespace {


// The work a run may ask for, bounded before it starts (docs/case-format.md): a step that small cannot change a
// result at the models' time scales, and beyond those counts a run would take hours or its outputs gigabytes.
constexpr double kMinStep_s = 1e-5;
constexpr double kMaxSteps = 4e7;         // e.g. 3600 s at 0.09 ms
constexpr double kMaxOutputRows = 2e5;    // e.g. 200 s at 1000 Hz; a row holds about 80 numbers

void check_work(const SimSettings& s, const std::string& path) {
  const double steps = s.duration_s / s.dt_s, rows = s.duration_s * s.output_hz;
  if (steps > kMaxSteps)
    fail(path, "/simulation/dt_s", "expected at most " + std::to_string(long(kMaxSteps)) +
                                       " steps (duration_s / dt_s; got " + std::to_string(long(steps)) + ")");
  if (rows > kMaxOutputRows)
    fail(path, "/simulation/output_hz", "expected at most " + std::to_string(long(kMaxOutputRows)) +
                                            " output rows (duration_s * output_hz; got " +
                                            std::to_string(long(rows)) + ")");
}

void read_friction(ObjReader& r, const std::string& ptr, SurfaceFriction& f) {
  const Range mu{0.0, 2.0, true};
  f.mu_long_peak = r.number("mu_long_peak", mu, f.mu_long_peak);
  f.mu_long_slide = r.number("mu_long_slide", mu, f.mu_long_slide);
  f.mu_lat_peak = r.number("mu_lat_peak", mu, f.mu_lat_peak);
  f.mu_lat_slide = r.number("mu_lat_slide", mu, f.mu_lat_slide);
  // Up to 0.5: beyond, no Burckhardt curve with its peak there falls to every sliding value by full slip.
  f.slip_peak = r.number("slip_peak", Range{0.0, 0.5, true}, f.slip_peak);
  r.ignore("source");
  r.finish();
  if (f.mu_long_slide > f.mu_long_peak || f.mu_lat_slide > f.mu_lat_peak)
    fail(r.file(), ptr, "expected sliding friction not above peak friction (got mu_long " +
                            std::to_string(f.mu_long_peak) + "/" + std::to_string(f.mu_long_slide) + ", mu_lat " +
                            std::to_string(f.mu_lat_peak) + "/" + std::to_string(f.mu_lat_slide) + ")");
}

// Surfaces from assets/surfaces.json, then the case's own "surfaces" add or override by name.
void read_surfaces(const Json& j, const std::string& file, const std::string& ptr, SurfaceTable& table,
                   bool require_all_keys) {
  if (!j.is_object()) fail(file, ptr, "expected an object of named surfaces (got " + describe(j) + ")");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string p = ptr + "/" + pointer_token(it.key());
    Surface* s = nullptr;
    for (auto& e : table)
      if (e.name == it.key()) s = &e;
    if (!s) {
      table.push_back(Surface{it.key(), SurfaceFriction{}});
      s = &table.back();
      require_all_keys = true;
    }
    ObjReader r(it.value(), file, p);
    if (require_all_keys)
      for (const char* k : {"mu_long_peak", "mu_long_slide", "mu_lat_peak", "mu_lat_slide", "slip_peak"})
        if (!r.has(k)) fail(file, p + "/" + k, "required number is missing for a new surface");
    read_friction(r, p, s->friction);
  }
}

// The surface library, then the case's own surfaces over it.
void read_surface_tables(ObjReader& top, const Json& j, const std::string& path, const CaseContext& ctx,
                         SurfaceTable& table) {
  const AssetFile file = asset_file(ctx, "surfaces.json");
  const std::string& surfaces_file = file.path;
  const Json& lib = *file.json;
  {
    ObjReader r(lib, surfaces_file, "");
    r.string("schema");
    r.ignore("sources");
    r.ignore("surfaces");  // read below, name by name
    r.finish();
  }
  if (!lib.contains("surfaces")) fail(surfaces_file, "/surfaces", "required object is missing");
  read_surfaces(lib["surfaces"], surfaces_file, "/surfaces", table, true);
  if (top.has("surfaces")) {
    top.ignore("surfaces");
    top.record("surfaces", "object");
    read_surfaces(j["surfaces"], path, "/surfaces", table, false);
  }
}

// How much of the source's road a compile may reuse: all of it (values leave /road and /surfaces alone), its
// geometry (values change only surfaces' friction: the nodes take the new friction by surface id, as
// build_road would give them), or nothing.
enum class RoadReuse { none, whole, geometry };

// The road, or the source's shared one.
void build_road_of(Model& m, const CaseSource& src, RoadReuse reuse) {
  const std::string& path = m.case_path;
  auto build = [&]() -> std::shared_ptr<const RoadMesh> {
    try {
      return std::make_shared<const RoadMesh>(build_road(m.road_spec, m.surfaces));
    } catch (const InputError& e) {
      fail(path, "/road", e.what());
    }
  };
  if (reuse == RoadReuse::whole) {
    m.road = src.shared_road(build);
  } else if (reuse == RoadReuse::geometry) {
    const auto geometry = src.shared_road_geometry(build);
    const SurfaceFriction off = m.road_spec.off_road_surface >= 0
                                    ? m.surfaces.at(m.road_spec.off_road_surface).friction
                                    : SurfaceFriction{};
    m.road = std::make_shared<const RoadMesh>(geometry->with_friction(m.surfaces, off));
  } else {
    m.road = build();
  }
}

// The step must keep the explicit integration stable on every vehicle's fastest mode (past that bound a run blows
// up within a few steps). With ABS a step longer than the control period must be a whole number of periods, at most
// 1 + kMaxTicksWithinStep: the ticks within it are taken again once the step's end is known (docs/brakes.md
// section 4), which needs each at a known offset of the step and the hydraulics' sub-steps to meet the step's ends.
void check_steps(const Model& m) {
  const auto refuse = [&m](const char* what, double limit_s, const WorldVehicle& w, const char* why) {
    char msg[300];
    std::snprintf(msg, sizeof msg, "expected at most %.3g s (got %.3g s), %s vehicle %s's %s", limit_s, m.sim.dt_s,
                  what, w.name.c_str(), why);
    fail(m.case_path, "/simulation/dt_s", msg);
  };
  for (const WorldVehicle& w : m.vehicles) {
    const StepLimit limit = stable_step(w.vehicle_model);
    if (m.sim.dt_s > limit.dt_s)
      refuse("the stability limit of the explicit integration on", limit.dt_s, w,
             (std::string(limit.mode) + ": its springs, dampers or tyres are too stiff for this step").c_str());
    const AbsParams& abs = w.brakes->abs;
    const double periods = m.sim.dt_s / abs.control_period_s;
    if (abs.enabled && periods > 1 + 1e-9 && std::abs(periods - std::round(periods)) > 1e-9 * periods) {
      char msg[300];
      std::snprintf(msg, sizeof msg, "expected at most the ABS control period of vehicle %s (%.3g s) or a whole "
                    "number of them (got %.3g s: %.4g periods)", w.name.c_str(), abs.control_period_s, m.sim.dt_s,
                    periods);
      fail(m.case_path, "/simulation/dt_s", msg);
    }
    constexpr int kMaxPeriods = 1 + kMaxTicksWithinStep;
    if (abs.enabled && periods > kMaxPeriods + 1e-9) {
      char what[64];
      std::snprintf(what, sizeof what, "%d control periods of", kMaxPeriods);
      refuse(what, kMaxPeriods * abs.control_period_s, w, "ABS");
    }
  }
}

// The cars are settled on the road at t = 0; where that fails (no ground under a wheel, no equilibrium found: a
// road at 1e30 m), `validate` must say so, not the run after it has made its output directory.
void check_settles(const Model& m, bool list_form) {
  for (size_t k = 0; k < m.vehicles.size(); ++k) {
    const WorldVehicle& w = m.vehicles[k];
    try {  // the settling is vehicle_init's, the one part of init_state that can fail
      VehicleState s;
      VehicleScratch scratch;
      vehicle_init(w.vehicle_model, VehicleEnv{m.road.get(), w.contact.get()}, w.initial, s, scratch);
    } catch (const std::runtime_error& e) {
      fail(m.case_path, (list_form ? "/vehicles/" + std::to_string(k) : std::string()) + "/initial",
           std::string("expected the vehicle to settle on the road at its start; the static settling failed (") +
               e.what() + "): no road surface within reach of the wheels?");
    }
  }
}

// The "simulation" block: duration, step, output rate, stop at rest; its defaults are SimSettings'.
void read_simulation(ObjReader& top, const std::string& path, SimSettings& sim) {
  auto r = top.optional_object("simulation");
  if (!r) return;
  sim.duration_s = r->number("duration_s", Range{0.0, 3600.0, true}, sim.duration_s);
  sim.dt_s = r->number("dt_s", Range{kMinStep_s, 0.01}, sim.dt_s);
  sim.output_hz = r->number("output_hz", Range{1.0, 10000.0}, sim.output_hz);
  sim.stop_at_rest = r->boolean("stop_at_rest", sim.stop_at_rest);
  r->finish();
  if (sim.output_hz * sim.dt_s > 1.0 + 1e-9)
    fail(path, "/simulation/output_hz", "expected at most 1/dt_s = " + std::to_string(1.0 / sim.dt_s) +
                                            " Hz (got " + std::to_string(sim.output_hz) + ")");
  check_work(sim, path);
}

bool touches(const std::vector<CaseValue>& values, const std::string& section) {
  for (const CaseValue& v : values)
    if (v.pointer == section || v.pointer.rfind(section + "/", 0) == 0) return true;
  return false;
}

RoadReuse road_reuse(const std::vector<CaseValue>& values) {
  if (touches(values, "/road")) return RoadReuse::none;
  return touches(values, "/surfaces") ? RoadReuse::geometry : RoadReuse::whole;
}

// `settle`: check here that every vehicle settles on the road (load_case), or leave it to the run.
Model compile(Json j, const CaseSource& src, RoadReuse reuse, bool settle) {
  const std::string& path = src.path;
  const CaseOptions& options = src.options;
  Model m;
  m.case_path = path;
  m.case_sha256 = src.sha256;
  CaseContext ctx;
  ctx.case_file = path;
  ctx.case_dir = std::filesystem::absolute(path).parent_path().string();
  ctx.assets_dir = options.assets_dir;
  ctx.surfaces = &m.surfaces;
  ctx.assets = src.assets;
  // An EN 1317-2 test code supplies the vehicle mass, impact speed and angle unless the case gives them.
  std::optional<En1317Test> test;
  if (j.is_object() && j.contains("test")) {
    if (!j["test"].is_string()) fail(path, "/test", "expected an EN 1317-2 test code such as \"TB11\" (got " +
                                                        describe(j["test"]) + ")");
    test = parse_en1317_test(j["test"].get<std::string>(), "/test", ctx);
    if (j.contains("vehicle") && j["vehicle"].is_object() && !j["vehicle"].contains("mass_kg"))
      j["vehicle"]["mass_kg"] = test->mass_kg;
  }
  ObjReader top(j, path, "");
  top.ignore("test");
  top.record("test", "string");

  const std::string schema = top.string("schema");
  if (schema != "crashsim-case/1") fail(path, "/schema", "expected \"crashsim-case/1\" (got " + quoted(schema) + ")");
  m.name = top.string("name");
  if (m.name.empty()) fail(path, "/name", "expected a non-empty name (it titles every output)");
  m.description = top.string("description", "");

  read_simulation(top, path, m.sim);
  read_surface_tables(top, j, path, ctx, m.surfaces);
  // One vehicle at the top level, or a "vehicles" list: never both.
  const bool list_form = top.has("vehicles");
  if (list_form) {
    top.record("vehicles", "required");  // the schema's two forms: this list, or the top-level vehicle
    for (const char* k : {"vehicle", "initial", "driver", "brakes", "test"})
      if (top.record(k, "refused"), top.has(k)) fail(path, std::string("/") + k, std::string("expected no top-level \"") + k + "\" beside /vehicles (each vehicle holds its own)");
  } else {
    m.vehicles.resize(1);
    m.vehicles[0].name = "A";
    read_vehicle_params(top, ctx, m.vehicles[0]);
  }
  {
    ObjReader r = top.object("road");
    parse_road(r, ctx, m.road_spec);
    r.finish();
  }
  if (const Json* rails = top.array("guardrails", 0, 1000)) parse_guardrails(*rails, "/guardrails", ctx, m.guardrails);
  if (list_form) read_vehicle_list(top, m, ctx, m.vehicles);
  else read_vehicle_start(top, m, ctx, test, m.vehicles[0]);
  resolve_driver_triggers(m, list_form);
  // Collisions between vehicles: the case's settings, or the defaults with each preset's crush class.
  auto collision = top.optional_object("collision");
  if (collision || m.vehicles.size() > 1) {
    std::vector<std::string> names, presets;
    for (const WorldVehicle& w : m.vehicles) names.push_back(w.name), presets.push_back(w.params().name);
    m.collision = parse_collision(collision ? &*collision : nullptr, ctx, names, presets);
  }
  // A plain run ignores the reconstruction keys, but they are checked here so `validate` catches mistakes.
  std::vector<std::string> vehicle_names;
  if (list_form)
    for (const WorldVehicle& w : m.vehicles) vehicle_names.push_back(w.name);
  read_study_lists(top, path, vehicle_names);
  read_uncertain_key(top, path);
  top.finish();
  for (WorldVehicle& w : m.vehicles) {
    w.vehicle_model = compile_vehicle(w.params());
    w.brake_model = std::make_shared<const BrakeModel>(compile_brakes(*w.brakes));
  }
  m.pair_collision = compile_pairs(m.collision, static_cast<int>(m.vehicles.size()));
  build_road_of(m, src, reuse);
  check_vehicle_starts(m, list_form);
  check_steps(m);
  if (settle) check_settles(m, list_form);
  return m;
}

}  // namespace

std::shared_ptr<const RoadMesh> CaseSource::shared_road(
    const std::function<std::shared_ptr<const RoadMesh>()>& build) const {
  std::lock_guard<std::mutex> lock(road_mutex_);
  if (!road_) road_ = build();
  return road_;
}

std::shared_ptr<const RoadMesh> CaseSource::shared_road_geometry(
    const std::function<std::shared_ptr<const RoadMesh>()>& build) const {
  std::lock_guard<std::mutex> lock(road_mutex_);
  if (!geometry_) geometry_ = build();
  return geometry_;
}

static std::shared_ptr<const CaseSource> read_case_text(const std::string& bytes, const std::string& path,
                                                 const CaseOptions& options) {
  auto src = std::make_shared<CaseSource>();
  src->path = path;
  src->sha256 = sha256_hex(bytes);
  src->json = parse_json_text(path, bytes);
  src->options = options;
  return src;
}

std::shared_ptr<const CaseSource> read_case(const std::string& path, const CaseOptions& options) {
  return read_case_text(read_file_bytes(path), path, options);  // regular files only, size-limited
}

Model load_case(const CaseSource& source, const std::vector<CaseValue>& values, BrakeLines lines) {
  return compile(apply_values(source, values, lines), source, road_reuse(values), true);
}

Model load_case_unsettled(const CaseSource& source, const std::vector<CaseValue>& values, BrakeLines lines) {
  return compile(apply_values(source, values, lines), source, road_reuse(values), false);
}

Model load_case(const std::string& path, const CaseOptions& options) { return load_case(*read_case(path, options)); }

Model load_case_text(const std::string& text, const std::string& path, const CaseOptions& options) {
  return load_case(*read_case_text(text, path, options));
}

std::string case_text(const CaseSource& source, const std::vector<CaseValue>& values) {
  return apply_values(source, values).dump(2) + "\n";
}

const std::string& case_path(const CaseSource& source) { return source.path; }
const std::string& case_sha256(const CaseSource& source) { return source.sha256; }

}  // namespace crashsim
