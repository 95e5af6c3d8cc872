// A synthetic run for render tests and the render benchmark: no engine involved, every number known.
// Straight road 0..80 m, 7 m carriageway (y -3.5..3.5) on a 0.5 m node grid, 1.5 m gravel shoulders,
// an ice patch x 40..60 on the right lane, a bump at x 30, a parapet at y = 5. The vehicle starts at
// x = 0, y = -1.75 at 60 km/h, brakes from t = 0.5 s at a constant deceleration (7 m/s^2) and stops; rear wheels
// lock between 0.8 s and 1.3 s, fronts slide (slip 0.4) after 1.5 s.
#pragma once
#include <cmath>
#include <memory>

#include "crashsim/render.h"
#include "crashsim/units.h"

namespace crashsim::fixture {

constexpr double kV0 = 60 * crashsim::kKmh, kBrakeT = 0.5, kHz = 100;
inline double stop_time(double decel) { return kBrakeT + kV0 / decel; }  // 2.881 s at 7 m/s^2
inline double x_at(double t, double decel) {
  if (t <= kBrakeT) return kV0 * t;
  const double tb = std::min(t, stop_time(decel)) - kBrakeT;
  return kV0 * kBrakeT + kV0 * tb - 0.5 * decel * tb * tb;
}

inline double yaw_at(double t) { return 0.05 * std::sin(t * 1.2); }

// `in` holds a copy of `results` as its one vehicle: a test that changes the run changes in.vehicles[0].
struct Run {
  Results results;
  SceneInput in;
};

inline std::unique_ptr<Run> make_run(double decel = 7.0,
                                     const char* title = "Straight braking, dry asphalt, 60 km/h") {
  const double stop_t = stop_time(decel);
  auto run = std::make_unique<Run>();
  run->results.vehicles.resize(1);
  run->results.vehicles[0].name = "A";
  VehicleResults& r = run->results.vehicles[0];
  const int n = static_cast<int>(std::ceil(stop_t * kHz)) + 1;
  const PerWheel<Vec2> wp = {Vec2{1.25, 0.75}, Vec2{1.25, -0.75}, Vec2{-1.40, 0.75}, Vec2{-1.40, -0.75}};
  for (int i = 0; i < n; ++i) {
    Sample s;
    s.t_s = std::min(i / kHz, stop_t);
    s.x_m = x_at(s.t_s, decel);
    s.y_m = -1.75 + 0.4 * (1 - std::cos(std::min(s.t_s, stop_t) * 1.2)) * 0.5;
    s.yaw_rad = yaw_at(s.t_s);
    s.speed_mps = s.t_s <= kBrakeT ? kV0 : std::max(0.0, kV0 - decel * (s.t_s - kBrakeT));
    s.vx_mps = s.speed_mps;
    s.ax_mps2 = s.t_s > kBrakeT && s.t_s < stop_t ? -decel : 0;
    s.pedal_force_N = s.t_s > kBrakeT ? 500 : 0;
    s.probe_p_Pa = s.t_s > kBrakeT ? 80e5 * (1 - std::exp(-(s.t_s - kBrakeT) / 0.05)) : 0;
    s.probe_v_mps = s.t_s > kBrakeT ? 2.0 * std::exp(-(s.t_s - kBrakeT) / 0.05) : 0;
    for (int w = 0; w < kWheels; ++w) {
      WheelSample& ws = s.w[w];
      const double c = std::cos(s.yaw_rad), sn = std::sin(s.yaw_rad);
      ws.x_m = s.x_m + c * wp[w].x() - sn * wp[w].y();
      ws.y_m = s.y_m + sn * wp[w].x() + c * wp[w].y();
      const bool rear = w >= 2;
      ws.slip = rear && s.t_s > 0.8 && s.t_s < 1.3 ? -1.0 : (!rear && s.t_s > 1.5 && s.t_s < stop_t ? -0.4 : -0.05);
      if (s.t_s <= kBrakeT) ws.slip = 0;
      ws.fz_N = (rear ? 2800.0 : 3600.0) + 300 * std::exp(-std::pow((s.x_m + wp[w].x() - 30) / 0.4, 2));
      ws.zc_m = 0.075 * std::exp(-std::pow((s.x_m + wp[w].x() - 30) / 0.4, 2));
      ws.mu = s.t_s > kBrakeT ? 0.71 : 0;
      ws.fx_N = -ws.mu * ws.fz_N;
      ws.omega_radps = s.speed_mps * (1 + ws.slip) / 0.3;
      ws.p_Pa = s.probe_p_Pa * (rear ? 0.6 : 1.0);
    }
    r.samples.push_back(s);
  }
  std::vector<SceneEvent> shown;  // the same events as the pictures get them, named by the fixture
  auto event = [&](double t, EventKind kind, SceneEventKind shown_kind, const char* label) {
    const Sample& s = r.samples[static_cast<std::size_t>(std::lround(std::min(t, stop_t) * kHz))];
    r.events.push_back({t, kind, -1, s.x_m, s.y_m, s.yaw_rad});
    shown.push_back({t, shown_kind, label, s.x_m, s.y_m, s.yaw_rad});
  };
  event(kBrakeT, EventKind::brake_on, SceneEventKind::brake_on, "Brake on");
  event(0.8, EventKind::first_lock, SceneEventKind::first_lock, "First wheel lock");
  event(1.0, EventKind::abs_start, SceneEventKind::abs_start, "ABS active");
  event(stop_t, EventKind::rest, SceneEventKind::rest, "Rest");
  run->results.end_reason = EndReason::rest;
  run->results.t_end_s = stop_t;

  SceneInput& in = run->in;
  in.title = title;
  in.case_name = "cases/test/synthetic_braking.json";
  in.tool_version = "crashsim 0.1.0";
  in.case_sha256 = "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";
  in.end_reason = run->results.end_reason;
  SceneVehicle veh;
  veh.name = "A";
  veh.contour_m = {{2.10, -0.70}, {2.20, -0.50}, {2.20, 0.50}, {2.10, 0.70}, {1.9, 0.86}, {-1.9, 0.86},
                   {-2.05, 0.75}, {-2.05, -0.75}, {-1.9, -0.86}, {1.9, -0.86}};
  veh.wheel_pos_m = wp;
  veh.wheel_radius_m = 0.3;
  veh.wheel_width_m = 0.2;
  veh.mass_kg = 1400;
  veh.samples = r.samples;
  veh.events = shown;
  in.vehicles.push_back(veh);
  in.surface_names = {"dry_asphalt", "gravel", "ice"};
  const double dx = 0.5;
  const int nx = 161, ny = 21;  // x 0..80, y -5..5
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = i * dx, y = -5 + j * dx;
      std::uint16_t surf = std::abs(y) > 3.5 ? 1 : (x >= 40 && x <= 60 && y <= 0 ? 2 : 0);
      in.road_nodes.push_back({x, y, 0, 0.9f, 0.75f, 0.9f, 0.75f, 0.15f, surf});
    }
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const auto a = static_cast<std::uint32_t>(j * nx + i), b = a + 1, c = a + nx, d = c + 1;
      in.road_triangles.push_back({{a, b, d}});
      in.road_triangles.push_back({{a, d, c}});
    }
  in.markings.push_back({RoadMarking::Kind::edge, false, {Vec2{0, -3.4}, Vec2{80, -3.4}}});
  in.markings.push_back({RoadMarking::Kind::edge, false, {Vec2{0, 3.4}, Vec2{80, 3.4}}});
  in.markings.push_back({RoadMarking::Kind::centre, true, {Vec2{0, 0}, Vec2{80, 0}}});
  in.bump_outlines_m.push_back({Vec2{29.55, -3.5}, Vec2{30.45, -3.5}, Vec2{30.45, 3.5}, Vec2{29.55, 3.5}});
  Guardrail g;
  g.type = "concrete_parapet";
  g.nodes_m = {Vec3{0, 5.0, 0}, Vec3{80, 5.0, 0}};
  in.guardrails.push_back(g);
  return run;
}

// A vehicle moving at a constant velocity (heading along it) until t_c, where it is at cg_c; from there at v_post,
// decelerating at `decel` to rest while it spins at `spin` rad/s, its tyres sliding sideways (yaw marks).
inline SceneVehicle kinematic_vehicle(const std::string& name, int k, double mass_kg, Vec2 cg_c, Vec2 v_pre,
                                      Vec2 v_post, double t_c, double decel, double spin, double t_end) {
  SceneVehicle veh;
  veh.name = name;
  veh.colour = vehicle_colour(k);
  veh.mass_kg = mass_kg;
  veh.contour_m = {{2.2, -0.85}, {2.2, 0.85}, {-2.0, 0.85}, {-2.0, -0.85}};
  veh.wheel_pos_m = {Vec2{1.3, 0.75}, Vec2{1.3, -0.75}, Vec2{-1.4, 0.75}, Vec2{-1.4, -0.75}};
  const double yaw0 = std::atan2(v_pre.y(), v_pre.x()), t_rest = v_post.norm() / decel;
  for (int i = 0; i <= static_cast<int>(std::lround(t_end * kHz)); ++i) {
    Sample s;
    s.t_s = i / kHz;
    const double after = std::min(std::max(s.t_s - t_c, 0.0), t_rest);
    Vec2 cg = cg_c + v_pre * std::min(s.t_s - t_c, 0.0), v = v_pre;
    if (s.t_s > t_c) {
      const Vec2 dir = v_post.norm() > 0 ? Vec2(v_post.normalized()) : Vec2(1, 0);
      cg = cg_c + dir * (v_post.norm() * after - 0.5 * decel * after * after);
      v = dir * std::max(0.0, v_post.norm() - decel * after);
    }
    s.x_m = cg.x(), s.y_m = cg.y();
    s.yaw_rad = yaw0 + spin * after;
    const double c = std::cos(s.yaw_rad), sn = std::sin(s.yaw_rad);
    s.vx_mps = c * v.x() + sn * v.y(), s.vy_mps = -sn * v.x() + c * v.y(), s.speed_mps = v.norm();
    for (int w = 0; w < kWheels; ++w) {
      WheelSample& ws = s.w[w];
      ws.x_m = s.x_m + c * veh.wheel_pos_m[w].x() - sn * veh.wheel_pos_m[w].y();
      ws.y_m = s.y_m + sn * veh.wheel_pos_m[w].x() + c * veh.wheel_pos_m[w].y();
      ws.fz_N = mass_kg * 9.81 / 4;
      ws.slip_angle_rad = after > 0 && after < t_rest ? 0.5 : 0.0;
      ws.omega_radps = s.vx_mps / 0.3;
    }
    veh.samples.push_back(s);
  }
  const Sample& rest = veh.samples.back();
  veh.events.push_back({t_c + t_rest, SceneEventKind::rest, "Rest", rest.x_m, rest.y_m, rest.yaw_rad});
  return veh;
}

// Two vehicles on the fixture's road: A (1400 kg) at 14 m/s in the right lane and B (1200 kg) at 9.2 m/s
// coming the other way and cutting across, front to front at t = 1.5 s (an offset head-on impact). The exchange
// conserves momentum exactly: both leave at the common velocity P / (m_A + m_B) plus and minus an impulse
// d = (-1000, 1500) N s divided by each mass.
inline std::unique_ptr<Run> make_two_vehicle_run() {
  auto run = make_run(7.0, "Offset head-on impact, synthetic");
  constexpr double tc = 1.5, mA = 1400, mB = 1200;
  const Vec2 vA(14, 0), vB(-9, -2), d(-1000, 1500);
  const Vec2 vc = (mA * vA + mB * vB) / (mA + mB);
  SceneCollision c;
  c.t_s = tc;
  c.point_m = {32.2, -1.45};
  c.v_pre_mps = {vA, vB};
  c.v_post_mps = {Vec2(vc + d / mA), Vec2(vc - d / mB)};
  SceneInput& in = run->in;
  const Vec2 dirB = vB.normalized();
  in.vehicles = {kinematic_vehicle("A", 0, mA, {30.0, -1.75}, vA, c.v_post_mps[0], tc, 6.0, 1.2, 3.5),
                 kinematic_vehicle("B", 1, mB, Vec2(c.point_m - 2.2 * dirB), vB, c.v_post_mps[1], tc, 6.0, -1.6, 3.5)};
  in.collisions = {c};  // a collision between vehicles is the run's, not a vehicle event (as crashsim run gives it)
  in.end_reason = EndReason::rest;
  return run;
}

}  // namespace crashsim::fixture
