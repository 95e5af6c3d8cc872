// Harsh bumps (issue 15): tyre enveloping, suspension end stops, tyre bottoming on the rim; events; contact
// smooth over element edges.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "crashsim/road.h"
#include "crashsim/sim.h"
#include "support.h"
#include "vehicle/envelope.h"

using namespace crashsim;
using namespace crashsim::test;

namespace {

SurfaceTable table() { return {Surface{"dry_asphalt", SurfaceFriction{0.9, 0.75, 0.9, 0.75, 0.15}}}; }

RoadSpec straight(double length, double h) {
  RoadSpec spec;
  spec.sections = {RoadSection{RoadSection::Kind::straight, length, 0, true, std::nullopt}};
  spec.width_m = 7;
  spec.node_spacing_m = h;
  return spec;
}

// The footprint mean by brute force: the midpoint rule on 20 000 point samples.
double brute_mean(const RoadMesh& m, double x, double y, double dx, double dy, double a) {
  const int n = 20000;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double s = -a + (i + 0.5) * 2 * a / n;
    TerrainSample g;
    REQUIRE(m.sample(x + s * dx, y + s * dy, g));
    sum += g.z;
  }
  return sum / n;
}

}  // namespace

TEST_CASE("footprint mean: exact on a mesh, C1 across element edges, slope = derivative of the height") {
  RoadSpec spec = straight(60, 0.5);
  spec.bumps = {Bump{Bump::Profile::circular, 20, 0.5, 0.1, 0, -1e9, 1e9}};
  spec.roughness = Roughness{'C', 3};
  spec.crossfall_pct = 2;
  const RoadMesh m = build_road(spec, table());
  const double a = 0.095;
  for (const double heading : {0.0, 0.3}) {
    const double dx = std::cos(heading), dy = std::sin(heading);
    double worst_exact = 0, worst_step = 0, worst_slope = 0;
    TerrainSample prev;
    double prev_x = 0;
    const double ds = 1e-4;
    for (double u = 18.0; u < 22.0; u += ds) {
      const double x = u * dx + 0.3, y = -1.75 + u * dy * 0.1;
      TerrainSample g;
      REQUIRE(footprint_ground(m, x, y, dx, dy, a, 10, 4, g));
      if (std::fmod(u, 0.05) < ds) worst_exact = std::max(worst_exact, std::abs(g.z - brute_mean(m, x, y, dx, dy, a)));
      if (u > 18.0) {
        // Height changes by the slope times the move (C1), and the slope itself moves continuously.
        const double moved = (x - prev_x) / dx;
        const double slope_prev = -(prev.normal.x() * dx + prev.normal.y() * dy) / prev.normal.z();
        const double slope = -(g.normal.x() * dx + g.normal.y() * dy) / g.normal.z();
        worst_step = std::max(worst_step, std::abs(g.z - prev.z - 0.5 * (slope + slope_prev) * moved * 1.0));
        worst_slope = std::max(worst_slope, std::abs(slope - slope_prev));
      }
      prev = g, prev_x = x;
    }
    MESSAGE("heading " << heading << ": mean vs brute force " << worst_exact << " m, height step beyond slope "
                       << worst_step << " m, slope step " << worst_slope);
    CHECK(worst_exact < 1e-9);
    CHECK(worst_step < 1e-6);   // no height step: C0
    CHECK(worst_slope < 1e-3);  // no slope step over 0.1 mm (the point road's facets jump by up to 0.2): C1
  }
}

namespace {

using Json = nlohmann::ordered_json;

// A straight 40 m road with one circular bump at x = 20 m (or ISO 8608 roughness), the car coasting at kmh from
// 4 m before it; duration: over the bump and 5 m beyond.
Json coast_case(const std::string& preset, double H, double L, double kmh, double dt) {
  Json j;
  j["schema"] = "crashsim-case/1";
  j["name"] = "bump";
  const double v = kmh / 3.6;
  j["simulation"] = {{"duration_s", 8.0 / v + 0.6}, {"dt_s", dt}, {"output_hz", std::min(1000.0, std::round(1 / dt))},
                     {"stop_at_rest", false}};
  j["vehicle"] = {{"preset", preset}};
  j["road"] = {{"generator", "straight"}, {"length_m", 40}, {"width_m", 7.0}, {"node_spacing_m", 0.5}};
  if (H > 0) j["road"]["bumps"] = Json::array({{{"x_m", 20}, {"length_m", L}, {"height_m", H}, {"profile", "circular"}}});
  j["initial"] = {{"x_m", 16}, {"y_m", -1.75}, {"heading_deg", 0}, {"speed_kmh", kmh}};
  j["driver"] = {{"brake", Json::array({{{"t_s", 0.0}, {"pedal_force_N", 0}}})}};
  j["brakes"] = {{"abs", false}, {"braked_wheels", "all"}};
  return j;
}

Model load(const Json& j, const std::string& dir_name) {
  const std::string path = scratch_dir(dir_name) + "/case.json";
  write_text(path, j.dump(2));
  return load_case(path, case_options());
}

struct BumpRun {
  bool complete = true;
  std::string diagnostic;
  double peak_front_N = 0, peak_rear_N = 0;
  bool rim = false, jounce_stop = false, rebound_stop = false;
};

// Steps the model to its end, recording the peak normal reactions per axle and which limits were reached.
BumpRun run_bump(const Model& m) {
  BumpRun r;
  State s;
  Scratch scratch;
  init_state(m, s, scratch);
  const long n = std::lround(m.sim.duration_s / m.sim.dt_s);
  for (long i = 0; i < n; ++i) {
    if (step(m, s, scratch) != StepStatus::ok) {
      r.complete = false;
      r.diagnostic = s.vehicles[0].vehicle_out.diagnostic.data();
      break;
    }
    for (int w = 0; w < kWheels; ++w) {
      const WheelOutputs& o = s.vehicles[0].vehicle_out.wheels[w];
      double& peak = w < 2 ? r.peak_front_N : r.peak_rear_N;
      peak = std::max(peak, o.fz_N);
      r.rim = r.rim || o.rim_contact;
      r.jounce_stop = r.jounce_stop || o.spring_compression_m > m.vehicles[0].params().jounce_travel_m[w / 2];
      r.rebound_stop = r.rebound_stop || -o.spring_compression_m > m.vehicles[0].params().rebound_travel_m[w / 2];
    }
  }
  return r;
}

// Every cell of the harsh-bump matrix of issue 15 (heights x lengths x speeds) for one preset.
template <class F>
void for_each_bump(const char* preset, F&& f) {
  for (double H : {0.05, 0.075, 0.10, 0.12, 0.15})
    for (double L : {0.5, 0.9})
      for (double kmh : {10.0, 30.0, 60.0, 80.0}) {
        CAPTURE(preset);
        CAPTURE(H);
        CAPTURE(L);
        CAPTURE(kmh);
        f(H, L, kmh);
      }
}

}  // namespace

TEST_CASE("harsh bumps: 5 heights x 2 lengths x 4 speeds complete for every preset, none diverges") {
  for (const char* preset : {"compact_car", "mid_sedan", "suv"}) {
    int rims = 0, stops = 0, runs = 0;
    for_each_bump(preset, [&](double H, double L, double kmh) {
      const BumpRun r = run_bump(load(coast_case(preset, H, L, kmh, 5e-4), "bumps_grid"));
      CAPTURE(r.diagnostic);
      CHECK(r.complete);
      ++runs, rims += r.rim, stops += r.jounce_stop;
    });
    MESSAGE(preset << ": " << runs << " runs, " << stops << " reach the bump stops, " << rims << " the rim");
  }
}

TEST_CASE("harsh bumps: peak normal reactions converge with the step over the whole matrix (dt against dt/2)") {
  // Every cell of the matrix, every preset, including the 15 cm x 0.5 m bump at 60-80 km/h where the rim pinches
  // the tyre (peaks of 100-300 kN). Measured worst: mid_sedan 15 cm x 0.5 m at 80 km/h, front 285.7 / 295.3 kN
  // (3.3 %); every other cell within 2 %.
  for (const char* preset : {"compact_car", "mid_sedan", "suv"}) {
    double worst = 0;
    for_each_bump(preset, [&](double H, double L, double kmh) {
      const BumpRun a = run_bump(load(coast_case(preset, H, L, kmh, 2.5e-4), "bumps_dt"));
      const BumpRun b = run_bump(load(coast_case(preset, H, L, kmh, 1.25e-4), "bumps_dt"));
      REQUIRE(a.complete);
      REQUIRE(b.complete);
      CHECK(a.peak_front_N == doctest::Approx(b.peak_front_N).epsilon(0.05));
      CHECK(a.peak_rear_N == doctest::Approx(b.peak_rear_N).epsilon(0.05));
      worst = std::max({worst, std::abs(a.peak_front_N / b.peak_front_N - 1), std::abs(a.peak_rear_N / b.peak_rear_N - 1)});
    });
    MESSAGE(preset << ": largest change of a peak normal reaction between 0.25 and 0.125 ms " << 100 * worst << " %");
  }
}

TEST_CASE("rim contact: its own event in summary.json when a tyre bottoms") {
  const std::string dir = scratch_dir("bumps_rim");
  write_text(dir + "/case.json", coast_case("mid_sedan", 0.10, 0.5, 60, 5e-4).dump(2));
  const CommandResult r = run_crashsim("run " + dir + "/case.json -o " + dir + "/out --no-images");
  REQUIRE(r.exit_code == 0);
  const auto summary = read_json(dir + "/out/summary.json");
  std::vector<std::string> labels;
  for (const auto& e : summary["vehicles"][0]["events"])
    if (e["kind"] == "rim_contact") labels.push_back(e["label"].get<std::string>());
  CHECK(std::find(labels.begin(), labels.end(), "rim contact fl") != labels.end());
  CHECK(std::find(labels.begin(), labels.end(), "rim contact fr") != labels.end());
}

TEST_CASE("ISO 8608 class B at 80 km/h: no wheel drops to zero load at element edges (default 2 ms step)") {
  for (int seed : {1, 2, 3}) {
    CAPTURE(seed);
    Json j = coast_case("compact_car", 0, 0, 80, 2e-3);
    j["road"]["length_m"] = 120;
    j["road"]["roughness"] = {{"iso_class", "B"}, {"seed", seed}};
    j["simulation"]["duration_s"] = 4.0;
    j["initial"]["x_m"] = 8;
    const Model m = load(j, "bumps_rough");
    State s;
    Scratch scratch;
    init_state(m, s, scratch);
    double lowest = 1e9;
    for (long i = 0; i < std::lround(m.sim.duration_s / m.sim.dt_s); ++i) {
      REQUIRE(step(m, s, scratch) == StepStatus::ok);
      for (const WheelOutputs& w : s.vehicles[0].vehicle_out.wheels) lowest = std::min(lowest, w.fz_N);
    }
    MESSAGE("lowest wheel load " << lowest << " N");
    CHECK(lowest > 1000);  // the car is never airborne on class B; static loads are 2.5-3.1 kN
  }
}

TEST_CASE("brake_on is logged at the brake input's start, with the position there") {
  Json j = coast_case("compact_car", 0, 0, 50, 5e-4);
  j["simulation"]["duration_s"] = 1.0;
  // The pedal leaves zero at 0.20013 s, inside the step [0.2, 0.2005].
  j["driver"]["brake"] = Json::array({{{"t_s", 0.20013}, {"pedal_force_N", 0}}, {{"t_s", 0.25}, {"pedal_force_N", 400}}});
  const Model m = load(j, "bumps_brake_on");
  const Results r = simulate(m);
  REQUIRE(!r.vehicles[0].events.empty());
  const auto on = std::find_if(r.vehicles[0].events.begin(), r.vehicles[0].events.end(), [](const Event& e) { return e.kind == EventKind::brake_on; });
  REQUIRE(on != r.vehicles[0].events.end());
  CHECK(on->t_s == doctest::Approx(0.20013).epsilon(1e-12));
  CHECK(r.vehicles[0].totals.brake_on_t_s == doctest::Approx(0.20013).epsilon(1e-12));
  // Coasting at 50 km/h until then: the CG has moved v t less a t^2 / 2 of rolling resistance and drag
  // (a = 0.012 g + 0.07 m/s^2: 3.7 mm); the sample interpolated at that time agrees to 0.1 mm.
  const double v = 50 / 3.6, t = 0.20013, a = 0.012 * kGravity + 0.5 * 1.2 * m.vehicles[0].params().drag_area_m2 * v * v / m.vehicles[0].params().total_mass_kg();
  CHECK(on->x_m == doctest::Approx(r.vehicles[0].samples.front().x_m + v * t - 0.5 * a * t * t).epsilon(2e-5));
  const Sample at = interpolate(r.vehicles[0].samples, 0.20013);
  CHECK(std::abs(on->x_m - at.x_m) < 1e-4);
  // A pedal leaving zero exactly at a step boundary (step 400 ends at 0.2 s) is logged there, not a step later.
  j["driver"]["brake"] = Json::array({{{"t_s", 0.2}, {"pedal_force_N", 0}}, {{"t_s", 0.25}, {"pedal_force_N", 400}}});
  const Results edge = simulate(load(j, "bumps_brake_on_edge"));
  CHECK(edge.vehicles[0].totals.brake_on_t_s == doctest::Approx(0.2).epsilon(1e-12));
}

namespace {
struct Flat : Terrain {
  bool sample(double, double, TerrainSample& out) const override {
    out = TerrainSample{};
    out.friction = SurfaceFriction{0, 0, 0, 0, 0.15};
    return true;
  }
};
}  // namespace

TEST_CASE("end stops and rim contact are conservative springs: energy kept when the body is slammed onto them") {
  VehicleParams p;
  p.damper_Ns_per_m = {0, 0};
  p.tyre_damping_Ns_per_m = 0;
  p.drag_area_m2 = 0;
  p.rolling_resistance = 0;
  Flat flat;
  VehicleEnv env;
  env.terrain = &flat;
  // Down at 3 m/s onto the bump stops and the rims; up at 3 m/s onto the rebound stops (the wheels are lifted).
  // A wheel landing loses its speed into the road (eq. 4), so energy is compared until the first landing.
  for (const double vz : {-3.0, 3.0}) {
    CAPTURE(vz);
    const VehicleModel m = compile_vehicle(p);
    VehicleState s;
    VehicleScratch scratch;
    vehicle_init(m, env, VehicleStart{}, s, scratch);
    s.x[vs::kU + 2] = vz;
    VehicleInputs in;
    VehicleOutputs out;
    const double dt = 1e-4;
    vehicle_outputs(m, env, in, dt, 0.0, s, out);
    const double e0 = out.energy_J, kinetic = 0.5 * p.body_mass_kg * vz * vz;
    bool jounce = false, rebound = false, rim = false, lifted = false;
    double drift = 0;
    for (int i = 0; i < 10000; ++i) {
      REQUIRE(vehicle_step(m, env, in, dt, i * dt, s, scratch, out) == StepStatus::ok);
      bool landed = false;
      for (int w = 0; w < kWheels; ++w) {
        jounce = jounce || out.wheels[w].spring_compression_m > p.jounce_travel_m[w / 2];
        rebound = rebound || -out.wheels[w].spring_compression_m > p.rebound_travel_m[w / 2];
        rim = rim || out.wheels[w].rim_contact;
        landed = landed || (lifted && out.wheels[w].in_contact);
        lifted = lifted || !out.wheels[w].in_contact;
      }
      if (landed) break;
      drift = std::max(drift, std::abs(out.energy_J - e0));
    }
    MESSAGE("energy drift " << drift / kinetic << " of the slam's kinetic energy");
    if (vz < 0) CHECK(jounce);
    if (vz < 0) CHECK(rim);
    if (vz > 0) CHECK(rebound);
    CHECK(drift < 1e-4 * kinetic);
  }
}

namespace {
// The mesh's samples without its planar_between: the footprint then takes its midpoint test at every crossing.
struct SamplesOnly : Terrain {
  const RoadMesh& m;
  explicit SamplesOnly(const RoadMesh& mesh) : m(mesh) {}
  bool sample(double x, double y, TerrainSample& out) const override { return m.sample(x, y, out); }
};

bool same_bits(const TerrainSample& a, const TerrainSample& b) {
  return a.z == b.z && a.normal == b.normal && a.element == b.element && a.on_mesh == b.on_mesh &&
         a.surface == b.surface && a.friction.mu_long_peak == b.friction.mu_long_peak;
}
}  // namespace

TEST_CASE("planar_between: known on one plane away from bumps and the mesh edge; the footprint keeps every bit") {
  for (const double crossfall : {0.0, 2.0}) {
    CAPTURE(crossfall);
    RoadSpec spec = straight(30, 0.5);
    spec.bumps = {Bump{Bump::Profile::circular, 15, 0.9, 0.075, 0, -1e9, 1e9}};
    spec.crossfall_pct = crossfall;
    const RoadMesh m = build_road(spec, table());
    const SamplesOnly plain(m);
    const auto element = [&](double x, double y) { return m.locate(x, y); };
    const auto across = [&](int e) {  // e and some neighbour of e
      for (const double d : {0.01, 0.02, 0.05, 0.1, 0.2})
        for (const double ang : {0.0, 1.0, 2.0, 3.0, 4.0, 5.0}) {
          const RoadTriangle& t = m.triangles()[static_cast<size_t>(e)];
          const RoadNode& n0 = m.nodes()[t.n[0]];
          const int f = element(n0.x + d * std::cos(ang), n0.y + d * std::sin(ang));
          if (f >= 0 && f != e && m.planar_between(e, f)) return true;
        }
      return false;
    };
    // Level elements share their normal's bits; cross-fallen ones round differently, so there it is not known.
    if (crossfall == 0.0) CHECK(across(element(5.1, -1.2)));
    CHECK_FALSE(m.planar_between(element(15.0, -1.2), element(15.1, -1.2)));  // on the bump
    CHECK_FALSE(across(element(5.1, 3.45)));  // at the mesh edge (an off-road sample may be near)
    CHECK_FALSE(m.planar_between(-1, element(5.1, -1.2)));
    // Every footprint along a wheel's path over the bump and the lane, at two headings: the same bits as with the
    // midpoint test at every crossing.
    long differ = 0, known = 0;
    for (const double heading : {0.0, 0.4})
      for (double u = 1.0; u < 28.0; u += 0.0137) {
        const double dx = std::cos(heading), dy = std::sin(heading), x = u, y = -2.5 + 0.05 * u;
        TerrainSample g1, g2;
        REQUIRE(footprint_ground(m, x, y, dx, dy, 0.095, 10, 4, g1));
        REQUIRE(footprint_ground(plain, x, y, dx, dy, 0.095, 10, 4, g2));
        differ += !same_bits(g1, g2);
        TerrainSample a, b;
        known += m.sample(x - 0.095 * dx, y - 0.095 * dy, a) && m.sample(x + 0.095 * dx, y + 0.095 * dy, b) &&
                 a.element != b.element && m.planar_between(a.element, b.element);
      }
    CHECK(differ == 0);
    if (crossfall == 0.0) CHECK(known > 100);  // the shortcut was taken
  }
}
