// Driver and powertrain against independent numbers: circular-path kinematics, the ISO 3888-2 track geometry,
// published acceleration times, the road-load equation, v t of a reaction.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "crashsim/case.h"
#include "crashsim/units.h"
#include "crashsim/geometry.h"
#include "crashsim/sim.h"
#include "support.h"

using namespace crashsim;
using nlohmann::json;

namespace {

json base_case(const std::string& preset) {
  return json{{"schema", "crashsim-case/1"},
              {"name", "driver test"},
              {"simulation", {{"duration_s", 10.0}, {"dt_s", 0.002}, {"output_hz", 100}, {"stop_at_rest", false}}},
              {"vehicle", {{"preset", preset}}},
              {"road",
               {{"generator", "straight"}, {"length_m", 400}, {"width_m", 7.0}, {"node_spacing_m", 1.0},
                {"surface", "dry_asphalt"}}},
              {"initial", {{"x_m", 0}, {"y_m", -1.75}, {"speed_kmh", 0}}}};
}

Model load(const json& c, const std::string& name) {
  const std::string path = test::scratch_dir("driver_" + name) + "/case.json";
  test::write_text(path, c.dump(2));
  return load_case(path, test::case_options());
}

double published_0_100_s(const std::string& preset) {
  const auto j = test::read_json(test::source_path("assets/vehicles/" + preset + ".json"));
  return j["powertrain"]["published_0_100_kmh_s"].get<double>();
}

// First time the speed reaches v, linear between output samples; -1 if never.
double time_to(const Results& r, double v) {
  for (size_t i = 1; i < r.vehicles[0].samples.size(); ++i)
    if (r.vehicles[0].samples[i].speed_mps >= v) {
      const Sample &a = r.vehicles[0].samples[i - 1], &b = r.vehicles[0].samples[i];
      return a.t_s + (b.t_s - a.t_s) * (v - a.speed_mps) / (b.speed_mps - a.speed_mps);
    }
  return -1;
}

const Event* find_event(const Results& r, EventKind kind) {
  for (const Event& e : r.vehicles[0].events)
    if (e.kind == kind) return &e;
  return nullptr;
}

}  // namespace

TEST_CASE("engine braking: the motored engine's friction torque is Heywood's tfmep V_d / (4 pi)") {
  PowertrainParams p;
  p.displacement_m3 = 2.0e-3;
  // 3000 rpm: 0.97 + 0.45 + 0.45 = 1.87 bar; 1.87e5 Pa * 2e-3 m^3 / (4 pi) = 29.76 Nm.
  CHECK(p.friction_Nm(3000 * kPi / 30) == doctest::Approx(1.87e5 * 2.0e-3 / (4 * kPi)).epsilon(1e-12));
}

TEST_CASE("open differentials: wheel torques are the carrier's split by the axle shares, each side equal") {
  PowertrainParams p;
  p.driven = PowertrainParams::Driven::all;
  p.front_share = 0.6;
  p.full_load_torque = {{100.0, 200.0}, {600.0, 200.0}};
  p.gear_ratios = {3.0, 2.0};
  p.final_drive_ratio = 4.0;
  p.efficiency = 0.9;
  PowertrainState s{1, -1};
  const double omega = 300.0 / 12.0 + 1.0;  // engine above the launch speed in first, below the upshift speed
  const PowertrainOutput o = powertrain_step(p, 1.0, PerWheel<double>{omega, omega, omega, omega}, omega, 1.0, 0.0, s);
  REQUIRE(o.clutch_closed);
  const double carrier = 200.0 * 12.0 * 0.9;
  CHECK(o.drive_torque_Nm[kFL] == doctest::Approx(0.3 * carrier));
  CHECK(o.drive_torque_Nm[kFR] == doctest::Approx(0.3 * carrier));
  CHECK(o.drive_torque_Nm[kRL] == doctest::Approx(0.2 * carrier));
  CHECK(o.drive_torque_Nm[kRR] == doctest::Approx(0.2 * carrier));
  // Kinetic energy of the engine 0.5 I (i omega)^2 equals the wheels' added 0.5 sum(I_w) omega^2.
  double added = 0;
  for (double i : o.added_inertia_kgm2) added += i;
  CHECK(added == doctest::Approx(p.engine_inertia_kgm2 * 144.0));
}

TEST_CASE("optimal preview on a circle at the single-track model's steady state asks its steady-state steer") {
  // On a circle of radius R at the model's steady state (lateral velocity and yaw rate of the linear single-track
  // model), holding the steady-state angle delta = (L + K u^2) / R keeps the car on the circle, so the least-squares
  // preview returns it (Gillespie, Fundamentals of Vehicle Dynamics, SAE 1992, ch. 6: K = m (b / C_f - a / C_r) / L).
  const Model m = load(base_case("mid_sedan"), "preview_circle");
  const SingleTrack st = single_track(m.vehicles[0].vehicle_model);
  const double R = 200;
  std::vector<Vec2> pts;
  for (int i = 0; i <= 3000; ++i) pts.emplace_back(R * std::sin(i * 1e-3), R * (1 - std::cos(i * 1e-3)));
  PathFollowing f;
  f.path = make_path(pts);
  for (double u : {10.0, 20.0, 30.0}) {
    CAPTURE(u);
    const double delta = (st.wheelbase_m() + st.understeer_s2_per_m() * u * u) / R, r = u / R;
    // Steady state of the model: the rear axle carries m u r a / L = C_r (b r - v) / u.
    const double v = st.b_m * r - st.mass_kg * u * u * r * st.a_m / (st.wheelbase_m() * st.rear_N_per_rad);
    // Heading along the circle's tangent turned by the sideslip, velocity along the tangent.
    const double beta = std::atan2(v, u), chi = 0.5;
    DriverView view;
    view.position_m = Vec2(R * std::sin(chi), R * (1 - std::cos(chi)));
    view.yaw_rad = chi - beta, view.yaw_rate_radps = r, view.speed_mps = std::hypot(u, v);
    view.velocity_mps = Vec2(std::cos(chi), std::sin(chi)) * view.speed_mps;
    DriverScratch s;
    const double steer = preview_steer(f, st, view, delta, s);
    MESSAGE("u " << u << " m/s: preview " << steer << " rad, steady state " << delta << " rad");
    CHECK(steer == doctest::Approx(delta).epsilon(0.01));
  }
}

TEST_CASE("optimal preview: a car beside a straight path steers towards it, more for a larger offset") {
  const Model m = load(base_case("mid_sedan"), "preview_offset");
  const SingleTrack st = single_track(m.vehicles[0].vehicle_model);
  PathFollowing f;
  f.path = make_path({Vec2(-10, 0), Vec2(200, 0)});
  const auto steer_at = [&](double y) {
    DriverView view;
    view.position_m = Vec2(0, y), view.velocity_mps = Vec2(20, 0), view.speed_mps = 20;
    DriverScratch s;
    return preview_steer(f, st, view, 0.0, s);
  };
  CHECK(steer_at(0.0) == doctest::Approx(0.0));
  CHECK(steer_at(-0.5) > 0);  // right of the path: steer left
  CHECK(steer_at(0.5) == doctest::Approx(-steer_at(-0.5)));
  CHECK(steer_at(-1.0) == doctest::Approx(2 * steer_at(-0.5)));  // linear in the offset
}

TEST_CASE("without throttle or speed keys the car coasts declutched: no drive torque, no engine braking") {
  json c = base_case("mid_sedan");
  c["initial"]["speed_kmh"] = 60;
  c["driver"] = {{"steer", {{{"t_s", 0}, {"steering_wheel_deg", 0}}}}};
  const Model m = load(c, "coast");
  State s;
  Scratch scratch;
  init_state(m, s, scratch);
  for (int k = 0; k < 200; ++k) step(m, s, scratch);
  CHECK_FALSE(s.vehicles[0].command.engaged);
  for (int w = 0; w < kWheels; ++w) CHECK(s.vehicles[0].powertrain_out.drive_torque_Nm[w] == 0.0);
  // With the throttle closed in gear the engine brakes the driven wheels.
  c["driver"]["throttle"] = {{{"t_s", 0}, {"throttle", 0}}};
  const Model mg = load(c, "coast_in_gear");
  init_state(mg, s, scratch);
  for (int k = 0; k < 200; ++k) step(mg, s, scratch);
  CHECK(s.vehicles[0].powertrain_out.clutch_closed);
  CHECK(s.vehicles[0].powertrain_out.drive_torque_Nm[kFL] < -10.0);
}

TEST_CASE("speed held within 1 km/h and lateral offset within 0.2 m on a 100 m radius curve at 0.5 g") {
  const double radius = 100, v = std::sqrt(0.5 * kGravity * radius);  // 22.15 m/s, 79.7 km/h
  json c = base_case("mid_sedan");
  c["simulation"]["duration_s"] = 14.0;
  c["road"] = {{"generator", "sections"}, {"width_m", 7.0}, {"node_spacing_m", 1.0}, {"surface", "dry_asphalt"},
               {"sections",
                {{{"type", "straight"}, {"length_m", 50}},
                 {{"type", "arc"}, {"length_m", 300}, {"radius_m", radius}, {"direction", "left"}}}}};
  c["initial"] = {{"x_m", 0}, {"y_m", 0}, {"speed_kmh", v / kKmh}};
  c["driver"] = {{"speed_kmh", {{{"t_s", 0}, {"speed_kmh", v / kKmh}}}}, {"path", {{"offset_m", 0}}}};
  const Results r = simulate(load(c, "curve"));
  REQUIRE(r.end_reason == EndReason::duration);
  const Vec2 centre(50, radius);  // the arc starts at (50, 0) heading +x, turning left
  double worst_speed = 0, worst_offset = 0, ay = 0;
  int n = 0;
  for (const Sample& p : r.vehicles[0].samples) {
    if (p.t_s < 50 / v + 4.0 || p.t_s > 13.5) continue;  // settled in the arc (4 s after its start)
    worst_speed = std::max(worst_speed, std::abs(p.speed_mps - v) / kKmh);
    worst_offset = std::max(worst_offset, std::abs((Vec2(p.x_m, p.y_m) - centre).norm() - radius));
    ay += p.ay_mps2, ++n;
  }
  REQUIRE(n > 100);
  MESSAGE("worst speed error " << worst_speed << " km/h, worst offset " << worst_offset << " m, mean ay "
                               << ay / n << " m/s^2");
  CHECK(worst_speed < 1.0);
  CHECK(worst_offset < 0.2);
  CHECK(std::abs(ay / n / (v * v / radius) - 1) < 0.03);
}

TEST_CASE("on ice the path follower turns the front wheels at most 8 deg beyond the front axle's direction of travel") {
  // A car 3 m right of its path at 50 km/h on ice: the plan asks more lock than the sliding tyres can use; the angle
  // is held at the limit (front axle's velocity angle (v + a r) / u plus 8 deg), and the integral does not wind up.
  json c = base_case("mid_sedan");
  c["road"]["surface"] = "ice";
  c["initial"] = {{"x_m", 0}, {"y_m", -1.5}, {"speed_kmh", 50}};
  c["driver"] = {{"speed_kmh", {{{"t_s", 0}, {"speed_kmh", 50}}}}, {"path", {{"offset_m", 1.5}}}};
  const Model m = load(c, "ice_slip_limit");
  const SingleTrack st = single_track(m.vehicles[0].vehicle_model);
  State s;
  Scratch scratch;
  init_state(m, s, scratch);
  double worst = 0;
  for (int k = 0; k < 1500; ++k) {
    const VehicleOutputs& o = s.vehicles[0].vehicle_out;
    const double beta_f = (o.vy_mps + st.a_m * o.yaw_rate_radps) / std::max(o.vx_mps, 2.0);
    REQUIRE(step(m, s, scratch) == StepStatus::ok);
    const double delta = s.vehicles[0].command.steering_wheel_rad / m.vehicles[0].params().steering_ratio;
    worst = std::max(worst, std::abs(delta - beta_f));
  }
  MESSAGE("largest front slip asked " << worst / kDeg << " deg; integral "
                                      << s.vehicles[0].driver.curvature_integral_rad / kDeg << " deg");
  CHECK(worst / kDeg > 7.9);  // the limit acts
  CHECK(worst / kDeg < 8.0 + 1e-6);
}

// Signed distance from point k to a closed polygon: + outside, - inside.
double signed_distance(const std::vector<Vec2>& poly, const Vec2& k) {
  double d = 1e300;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vec2 a = poly[i], e = poly[(i + 1) % poly.size()] - a;
    const double u = std::clamp((k - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
    d = std::min(d, (a + u * e - k).norm());
  }
  return inside_polygon(poly, k.x(), k.y()) ? -d : d;
}

TEST_CASE("ISO 3888-2 obstacle avoidance at 60 km/h on dry asphalt: the path follower strikes no cone") {
  // ISO 3888-2:2011 Table 1 (docs/driver.md): sections of 12, 13.5, 11, 12.5, 12 m; lane widths 1.1 W + 0.25,
  // W + 1, 1.3 W + 0.25 (at most 3 m) for the vehicle width W; lane 3's right limit 1 m left of lane 1's left limit;
  // lanes 1 and 5 share the right limit. The cones stand outside the limits, their bases tangent to them: a cone is
  // struck when the body reaches its tangent point; five cones per limit here. The entry is at 60 km/h with the
  // throttle released (engine braking in gear).
  json c = base_case("mid_sedan");
  const Model probe = load(c, "lane_change_probe");
  const std::vector<Vec2>& contour = probe.vehicles[0].params().contour_m;
  double w_min = 0, w_max = 0;
  for (const Vec2& q : contour) w_min = std::min(w_min, q.y()), w_max = std::max(w_max, q.y());
  const double W = w_max - w_min;
  const double b1 = 1.1 * W + 0.25, b3 = W + 1.0, b5 = std::min(3.0, 1.3 * W + 0.25);
  struct Lane { double x0, x1, y0, y1; };
  const double X = 30;  // the track starts 30 m down the road (y = 0 is lane 1's right limit)
  const Lane lanes[3] = {{X, X + 12, 0, b1}, {X + 25.5, X + 36.5, b1 + 1.0, b1 + 1.0 + b3}, {X + 49, X + 61, 0, b5}};
  std::vector<Vec2> cones;
  for (const Lane& l : lanes)
    for (int k = 0; k <= 4; ++k)
      for (double y : {l.y0, l.y1}) cones.emplace_back(l.x0 + (l.x1 - l.x0) * k / 4, y);
  // The driver's line: lane centres joined by lateral steps at a constant lateral acceleration A (0.9 g at 60 km/h,
  // dry asphalt's friction) for l = 10 m, a straight diagonal, and -A for 10 m (the quickest step a car can make;
  // started 9.5 m into lane 1 and 2 m before lane 3's end it leaves the body clear of the limits by 0.13 m when
  // followed exactly with the heading along the line; a half-cosine step leaves none at any start and length). The
  // first step starts at 9.3 m, the second at 32 m (6.5 m into lane 3), the preview is 0.8 s, as a test driver finds
  // his line over several runs: every first start of 9.1-9.5 m with a preview of 0.8-1.0 s clears every cone
  // (docs/driver.md).
  const double y1 = 0.5 * b1, y3 = b1 + 1.0 + 0.5 * b3, y5 = 0.5 * b5;
  const double A = 0.9 * kGravity / std::pow(60 * kKmh, 2), l = 10;
  const auto step_y = [&](double x, double xa, double ya, double yb) {
    const double D = std::abs(yb - ya), sign = yb > ya ? 1.0 : -1.0, l0 = D / (A * l) - l, t = x - xa;
    const double rise = t <= 0          ? 0.0
                        : t < l         ? 0.5 * A * t * t
                        : t < l + l0    ? 0.5 * A * l * l + A * l * (t - l)
                        : t < 2 * l + l0 ? D - 0.5 * A * (2 * l + l0 - t) * (2 * l + l0 - t)
                                        : D;
    return ya + sign * rise;
  };
  json line = json::array();
  for (double x = -X; x <= 70; x += 0.5) line.push_back({X + x, step_y(x, 9.3, y1, y3) + step_y(x, 32, y3, y5) - y3});
  line.push_back({X + 120, y5});
  c["road"] = {{"generator", "straight"}, {"length_m", 140}, {"width_m", 14.0}, {"node_spacing_m", 1.0},
               {"surface", "dry_asphalt"}};
  c["initial"] = {{"x_m", 0}, {"y_m", y1}, {"speed_kmh", 60}};
  c["simulation"]["duration_s"] = 6.0;
  c["simulation"]["output_hz"] = 500;  // every step
  c["driver"] = {{"throttle", {{{"t_s", 0}, {"throttle", 0}}}}, {"path", {{"points_m", line}, {"preview_time_s", 0.8}}}};
  const Results r = simulate(load(c, "lane_change"));
  REQUIRE(r.end_reason == EndReason::duration);
  std::vector<double> clearance(cones.size(), 1e9);  // least distance of the body outline to each cone
  double margin[3] = {1e9, 1e9, 1e9};  // least clearance of a body corner to its lane's limits, per lane
  double peak_ay = 0;
  for (const Sample& p : r.vehicles[0].samples) {
    const double cy = std::cos(p.yaw_rad), sy = std::sin(p.yaw_rad);
    std::vector<Vec2> body;
    for (const Vec2& q : contour) body.emplace_back(p.x_m + cy * q.x() - sy * q.y(), p.y_m + sy * q.x() + cy * q.y());
    for (size_t k = 0; k < cones.size(); ++k) clearance[k] = std::min(clearance[k], signed_distance(body, cones[k]));
    for (int l = 0; l < 3; ++l)
      for (const Vec2& b : body)
        if (b.x() >= lanes[l].x0 && b.x() <= lanes[l].x1)
          margin[l] = std::min({margin[l], b.y() - lanes[l].y0, lanes[l].y1 - b.y()});
    peak_ay = std::max(peak_ay, std::abs(p.ay_mps2));
  }
  const size_t worst = std::min_element(clearance.begin(), clearance.end()) - clearance.begin();
  const auto gate = [&](int l) { return *std::min_element(clearance.begin() + 10 * l, clearance.begin() + 10 * l + 10); };
  MESSAGE("vehicle width " << W << " m; least clearance to a cone " << clearance[worst] << " m (cone at x = "
                           << cones[worst].x() << ", y = " << cones[worst].y() << "); per lane's cones " << gate(0)
                           << ", " << gate(1) << ", " << gate(2) << " m; to the limits: lane 1 "
                           << margin[0] << " m, lane 3 " << margin[1] << " m, lane 5 " << margin[2]
                           << " m; peak a_y " << peak_ay / kGravity << " g; exit speed "
                           << r.vehicles[0].samples.back().speed_mps / kKmh << " km/h");
  for (size_t k = 0; k < cones.size(); ++k) {
    CAPTURE(k);
    CHECK(clearance[k] > 0);
  }
  for (double m : margin) CHECK(m > 0);
}

TEST_CASE("0-100 km/h within 10 % of each preset's published time") {
  for (const std::string preset : {"compact_car", "mid_sedan", "suv"}) {
    CAPTURE(preset);
    json c = base_case(preset);
    c["simulation"]["duration_s"] = 20.0;
    c["driver"] = {{"throttle", {{{"t_s", 0}, {"throttle", 1}}}}};
    const Results r = simulate(load(c, "accel_" + preset));
    const double t = time_to(r, 100 * kKmh), published = published_0_100_s(preset);
    MESSAGE(preset << ": 0-100 km/h in " << t << " s, published " << published << " s");
    CHECK(std::abs(t / published - 1) < 0.10);
  }
}

TEST_CASE("a full-throttle launch on ice spins the driven wheels and not the others") {
  json c = base_case("compact_car");  // front-wheel drive
  c["road"]["surface"] = "ice";
  c["simulation"]["duration_s"] = 2.0;
  c["driver"] = {{"throttle", {{{"t_s", 0}, {"throttle", 1}}}}};
  const Model m = load(c, "ice_launch");
  const Results r = simulate(m);
  const Sample& end = r.vehicles[0].samples.back();
  const double R = m.vehicles[0].params().wheel_radius_m;
  MESSAGE("after 2 s: speed " << end.speed_mps << " m/s, front wheel " << end.w[kFL].omega_radps * R << " m/s, rear "
                              << end.w[kRL].omega_radps * R << " m/s");
  // Ice holds about mu g = 1 m/s^2 in total: the car reaches at most 2 m/s in 2 s.
  CHECK(end.speed_mps < 0.1 * kGravity * 2.0);
  for (int w : {kFL, kFR}) CHECK(end.w[w].omega_radps * R > 3.0 * end.speed_mps);
  for (int w : {kRL, kRR}) CHECK(std::abs(end.w[w].omega_radps * R - end.speed_mps) < 0.05 * end.speed_mps);
}

TEST_CASE("100 km/h held on a 4 % grade; the drive force matches m g sin + rolling + aerodynamic drag") {
  json c = base_case("mid_sedan");
  c["road"]["length_m"] = 1000;
  c["road"]["grade_pct"] = 4.0;
  c["initial"]["speed_kmh"] = 100;
  c["driver"] = {{"speed_kmh", {{{"t_s", 0}, {"speed_kmh", 100}}}}};
  const Model m = load(c, "grade");
  State s;
  Scratch scratch;
  init_state(m, s, scratch);
  const double dt = m.sim.dt_s;
  double worst = 0, force = 0, speed = 0;
  int n = 0;
  for (long k = 0; k < std::lround(30.0 / dt); ++k) {
    REQUIRE(step(m, s, scratch) == StepStatus::ok);
    if (s.t_s < 15.0) continue;  // the integral has settled
    worst = std::max(worst, std::abs(s.vehicles[0].vehicle_out.speed_mps / kKmh - 100));
    double torque = 0;
    for (double t : s.vehicles[0].powertrain_out.drive_torque_Nm) torque += t;
    force += torque / m.vehicles[0].params().wheel_radius_m, speed += s.vehicles[0].vehicle_out.speed_mps, ++n;
  }
  force /= n, speed /= n;
  const double mass = m.vehicles[0].params().total_mass_kg(), theta = std::atan(0.04);
  const double expected = mass * kGravity * (std::sin(theta) + m.vehicles[0].params().rolling_resistance * std::cos(theta)) +
                          0.5 * 1.2 * m.vehicles[0].params().drag_area_m2 * speed * speed;
  MESSAGE("worst speed error " << worst << " km/h; drive force " << force << " N, road load " << expected << " N, gear "
                               << s.vehicles[0].powertrain.gear << ", throttle " << s.vehicles[0].command.throttle);
  CHECK(worst < 1.0);
  CHECK(force == doctest::Approx(expected).epsilon(0.02));
}

TEST_CASE("a reaction at x = 50 m with 1.0 s perception-reaction time starts braking at 50 m + v 1.0 s") {
  json c = base_case("mid_sedan");
  c["initial"]["speed_kmh"] = 60;
  c["driver"] = {{"speed_kmh", {{{"t_s", 0}, {"speed_kmh", 60}}}},
                 {"reaction",
                  {{"trigger", {{"x_m", 50}}},
                   {"reaction_time_s", 1.0},
                   {"brake", {{{"t_s", 0}, {"pedal_force_N", 0}}, {{"t_s", 0.2}, {"pedal_force_N", 600}}}}}}};
  const Results r = simulate(load(c, "reaction"));
  const Event* react = find_event(r, EventKind::reaction_start);
  const Event* act = find_event(r, EventKind::action_start);
  const Event* brake = find_event(r, EventKind::brake_on);
  REQUIRE(react);
  REQUIRE(act);
  REQUIRE(brake);
  const double v = interpolate(r.vehicles[0].samples, react->t_s).speed_mps;
  MESSAGE("trigger at x = " << react->x_m << " m, t = " << react->t_s << " s; action at x = " << act->x_m
                            << " m; v = " << v / kKmh << " km/h; brake on at " << brake->t_s << " s");
  CHECK(std::abs(react->x_m - 50.0) < 0.005);
  CHECK(act->t_s - react->t_s == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(std::abs(act->x_m - (50.0 + v * 1.0)) < 0.01);
  // The pedal moves at the first step starting after the action's start.
  CHECK(r.vehicles[0].totals.brake_on_t_s >= act->t_s);
  CHECK(r.vehicles[0].totals.brake_on_t_s < act->t_s + 0.002);
  CHECK(r.vehicles[0].totals.stop_t_s > 0);
}

TEST_CASE("a reaction to another vehicle coming within 30 m starts when the closing speed says, acts 1.0 s later") {
  // Head-on in adjacent lanes (3.5 m apart), both holding speed: the CG distance falls below 30 m when the gap along
  // the road is sqrt(30^2 - 3.5^2), at t = (x_B0 - x_A0 - that) / (v_A + v_B).
  const double vA = 50 * kKmh, vB = 40 * kKmh, x_b0 = 200, lateral = 3.5, within = 30;
  const auto vehicle = [&](const std::string& name, double x, double y, double heading, double v) {
    return json{{"name", name},
                {"vehicle", {{"preset", "mid_sedan"}}},
                {"initial", {{"x_m", x}, {"y_m", y}, {"heading_deg", heading}, {"speed_kmh", v / kKmh}}},
                {"driver", {{"speed_kmh", {{{"t_s", 0}, {"speed_kmh", v / kKmh}}}}}}};
  };
  json c = base_case("mid_sedan");
  c.erase("vehicle"), c.erase("initial");
  c["road"]["length_m"] = 240;
  c["simulation"]["duration_s"] = 8.0;
  json a = vehicle("A", 0, -0.5 * lateral, 0, vA), b = vehicle("B", x_b0, 0.5 * lateral, 180, vB);
  a["driver"]["reaction"] = {{"trigger", {{"vehicle", "B"}, {"within_m", within}}},
                             {"reaction_time_s", 1.0},
                             {"brake", {{{"t_s", 0}, {"pedal_force_N", 0}}, {{"t_s", 0.2}, {"pedal_force_N", 600}}}}};
  c["vehicles"] = {a, b};
  const Model m = load(c, "proximity");
  REQUIRE(m.vehicles[0].driver.reaction->trigger.vehicle == 1);
  const Results r = simulate(m);
  const Event* react = find_event(r, EventKind::reaction_start);
  const Event* act = find_event(r, EventKind::action_start);
  REQUIRE(react);
  REQUIRE(act);
  const double expected = (x_b0 - std::sqrt(within * within - lateral * lateral)) / (vA + vB);
  MESSAGE("reaction_start at " << react->t_s << " s, analytic " << expected << " s (error " << react->t_s - expected
                               << " s); action_start at " << act->t_s << " s; brake on at "
                               << r.vehicles[0].totals.brake_on_t_s << " s");
  CHECK(std::abs(react->t_s - expected) < 0.002);  // within one step of the analytic crossing
  CHECK(act->t_s - react->t_s == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(r.vehicles[0].totals.brake_on_t_s >= act->t_s);
  CHECK(r.vehicles[0].totals.brake_on_t_s < act->t_s + 0.002);
  // B's driver has no reaction: it keeps its speed.
  CHECK(r.vehicles[1].events.end() == std::find_if(r.vehicles[1].events.begin(), r.vehicles[1].events.end(),
                                                   [](const Event& e) { return e.kind == EventKind::reaction_start; }));
}

TEST_CASE("driver keys: conflicting controls, a trigger with both kinds, gear ratios not decreasing are refused") {
  const auto refused = [](json c, const std::string& name, const std::string& what) {
    CAPTURE(name);
    try {
      load(c, name);
      FAIL("accepted");
    } catch (const InputError& e) {
      CHECK(std::string(e.what()).find(what) != std::string::npos);
    }
  };
  json c = base_case("mid_sedan");
  c["driver"] = {{"throttle", {{{"t_s", 0}, {"throttle", 1}}}}, {"speed_kmh", {{{"t_s", 0}, {"speed_kmh", 50}}}}};
  refused(c, "both", "/driver/speed_kmh: expected either throttle or speed_kmh");
  c["driver"] = {{"reaction", {{"trigger", {{"t_s", 1}, {"x_m", 3}}}, {"brake", {{{"t_s", 0}, {"pedal_force_N", 1}}}}}}};
  refused(c, "trigger", "/driver/reaction/trigger: expected exactly one of t_s, x_m, vehicle");
  c["driver"] = {{"reaction", {{"trigger", {{"vehicle", "B"}, {"within_m", 30}}}, {"brake", {{{"t_s", 0}, {"pedal_force_N", 1}}}}}}};
  refused(c, "lone", "/driver/reaction/trigger/vehicle: expected the name of another vehicle of the case (got \"B\")");
  c["driver"] = {{"throttle", {{{"t_s", 0}, {"throttle", 1}}}}};
  c["vehicle"]["powertrain"] = {{"gear_ratios", {3.0, 3.5}}};
  refused(c, "ratios", "/vehicle/powertrain/gear_ratios/1: expected ratios decreasing");
}

// A scheduled steer is held over each step at its mid-step value (the midpoint rule, second order); held from the
// step's start it lagged by dt / 2, which delays the whole manoeuvre and moves the car's lateral position at the end
// by its lateral speed times dt / 2 (8.9 mm at 4 ms here; measured before: 8.8 mm, halving with the step). A 60
// km/h coasting lane change (40 deg of steering wheel up over 1 s, back over 1 s), at 4 ms against 0.125 ms.
TEST_CASE("a scheduled steer is held at its mid-step value: no lag of half a step in the path") {
  struct End { double y_m, vy_world_mps; };
  const auto end_at = [](double dt) {
    json c = base_case("mid_sedan");
    c["simulation"]["duration_s"] = 3.0;
    c["simulation"]["dt_s"] = dt;
    c["simulation"]["output_hz"] = 50;
    c["road"]["width_m"] = 20.0;  // the car ends 8 m to the left
    c["initial"]["speed_kmh"] = 60;
    c["brakes"] = {{"abs", false}};  // the ABS bounds the step at its 2 ms control period
    c["driver"] = {{"steer", json::array({{{"t_s", 0.0}, {"steering_wheel_deg", 0}},
                                          {{"t_s", 1.0}, {"steering_wheel_deg", 40}},
                                          {{"t_s", 2.0}, {"steering_wheel_deg", 0}}})}};
    const Results r = simulate(load(c, "mid_step_steer"));
    REQUIRE(r.end_reason == EndReason::duration);
    const Sample& e = r.vehicles[0].samples.back();
    return End{e.y_m, e.vx_mps * std::sin(e.yaw_rad) + e.vy_mps * std::cos(e.yaw_rad)};
  };
  const End ref = end_at(0.000125), coarse = end_at(0.004);
  const double lag_shift = ref.vy_world_mps * 0.5 * 0.004;
  MESSAGE("lateral position at 4 ms off by ", coarse.y_m - ref.y_m, " m; a dt / 2 lag would move it ", lag_shift, " m");
  CHECK(lag_shift > 0.008);
  CHECK(std::abs(coarse.y_m - ref.y_m) < 0.02 * lag_shift);
}
