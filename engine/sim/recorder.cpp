#include "sim/recorder.h"

#include <algorithm>

namespace crashsim {
namespace {

// Locked (kLockedSlip) counts only while the car still moves.
constexpr double kLockMinSpeed_mps = 1.0;
// At rest: CG speed below this for kRestHold_s (pitch rebound after a stop must not count as rest).
constexpr double kRestSpeed_mps = 0.02;
constexpr double kRestHold_s = 0.3;
// After a standstill, this far from it is moving off again. Rocking on the tyres and springs stays within a few
// centimetres (a car jostled sideways after a collision swings up to 0.1 m at up to 0.53 m/s, which a speed test
// took for moving off at some steps and not at others).
constexpr double kMovingOffDistance_m = 0.25;
// A rim contact episode counts as new when the wheel's last one ended longer ago than this (one hit that
// bounces on the rim is one event).
constexpr double kRimEventGap_s = 0.05;

Sample make_sample(const VehicleSimState& s, double t) {
  const VehicleOutputs& v = s.vehicle_out;
  const BrakeOutputs& b = s.brake_out;
  Sample o;
  o.t_s = t;
  o.x_m = v.position.x(), o.y_m = v.position.y(), o.z_m = v.position.z();
  o.roll_rad = v.roll_rad, o.pitch_rad = v.pitch_rad, o.yaw_rad = v.yaw_rad;
  o.vx_mps = v.vx_mps, o.vy_mps = v.vy_mps, o.speed_mps = v.speed_mps;
  o.ax_mps2 = v.accel_body.x(), o.ay_mps2 = v.accel_body.y(), o.az_mps2 = v.accel_body.z();
  o.yaw_rate_radps = v.yaw_rate_radps;
  o.steer_rad = 0.5 * (v.wheels[kFL].steer_rad + v.wheels[kFR].steer_rad);
  o.pedal_force_N = s.pedal_force_N, o.p_master_Pa = b.p_master_Pa;
  o.probe_p_Pa = b.probe_pressure_Pa, o.probe_v_mps = b.probe_velocity_mps;
  o.rail_force_N = v.contact_force_N;
  for (int i = 0; i < kWheels; ++i) {
    const WheelOutputs& w = v.wheels[i];
    WheelSample& ws = o.w[i];
    ws.omega_radps = w.omega_radps, ws.slip = w.slip, ws.slip_angle_rad = w.slip_angle_rad, ws.mu = w.mu;
    ws.fz_N = w.fz_N, ws.fx_N = w.fx_N, ws.fy_N = w.fy_N, ws.zc_m = w.zc_m, ws.x_m = w.x_m, ws.y_m = w.y_m;
    ws.p_Pa = b.p_wheel_Pa[i], ws.brake_torque_Nm = w.brake_torque_Nm, ws.abs_mode = b.abs_mode[i];
    ws.in_contact = w.in_contact;
  }
  return o;
}

void vehicle_extent(const VehicleParams& p, double& length, double& width) {
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  for (const Vec2& c : p.contour_m)
    x0 = std::min(x0, c.x()), x1 = std::max(x1, c.x()), y0 = std::min(y0, c.y()), y1 = std::max(y1, c.y());
  length = x1 - x0, width = y1 - y0;
}

ImpactMonitor monitor_for(const Model& m, const VehicleParams& p) {
  double length = 0, width = 0;
  vehicle_extent(p, length, width);
  return ImpactMonitor(m.guardrails, length, width);
}

}  // namespace

VehicleRecorder::VehicleRecorder(const Model& m, int vehicle, const VehicleSimState& start, VehicleResults& out)
    : m_(m),
      w_(m.vehicles[vehicle]),
      out_(out),
      monitor_(monitor_for(m, w_.params())),
      brake_input_t_(w_.driver.pedal_force_N.first_time_above(0.0)) {
  const long total_steps = std::lround(m.sim.duration_s / m.sim.dt_s);
  const long steps_per_output = std::max(1L, std::lround(1.0 / (m.sim.output_hz * m.sim.dt_s)));
  out_.name = w_.name;
  out_.totals.initial_speed_mps = start.vehicle_out.speed_mps;
  out_.samples.reserve(static_cast<size_t>(total_steps / steps_per_output + 2));
  out_.samples.push_back(make_sample(start, 0.0));
  pos_before_ = start.vehicle_out.position, yaw_before_ = start.vehicle_out.yaw_rad;
  speed_before_ = start.vehicle_out.speed_mps;
  velocity_before_ = start.vehicle_out.velocity_world;
}

void VehicleRecorder::add_event(const VehicleSimState& s, double t, EventKind kind, int index) {
  const VehicleOutputs& v = s.vehicle_out;
  out_.events.push_back({t, kind, index, v.position.x(), v.position.y(), v.yaw_rad});
}

// An event found after the run (rest, impacts), placed at its time between the output samples.
Event VehicleRecorder::event_at(double t, EventKind kind, int index) const {
  const Sample p = interpolate(out_.samples, t);
  return Event{t, kind, index, p.x_m, p.y_m, p.yaw_rad};
}

// At the brake input's start, between this step's ends. A pedal the driver room commands (speed holding, a
// reaction) starts with the step it pushes in.
void VehicleRecorder::brake_on(const VehicleSimState& s, double t_before, double t) {
  RunTotals& tot = out_.totals;
  const VehicleOutputs& v = s.vehicle_out;
  const double dt = m_.sim.dt_s;
  const double input_t =
      s.command.pedal_force_N > 0 && (brake_input_t_ < 0 || t_before < brake_input_t_) ? t_before : brake_input_t_;
  if (tot.brake_on_t_s >= 0 || input_t < 0 || input_t >= t) return;
  const double f = std::clamp((input_t - t_before) / dt, 0.0, 1.0);
  const Vec3 at = pos_before_ + f * (v.position - pos_before_);
  // The speed linear over the step, as the path's trapezoid (observe) takes it.
  const double path_before = tot.path_length_m - 0.5 * (speed_before_ + v.speed_mps) * dt;
  tot.brake_on_t_s = input_t;
  tot.path_at_brake_m = path_before + f * dt * (speed_before_ + 0.5 * f * (v.speed_mps - speed_before_));
  out_.events.push_back({input_t, EventKind::brake_on, -1, at.x(), at.y(), yaw_before_ + f * (v.yaw_rad - yaw_before_)});
}

// When a tyre bottoms on its rim (once per episode and wheel).
void VehicleRecorder::rim_events(const VehicleSimState& s, double t) {
  for (int i = 0; i < kWheels; ++i) {
    if (!s.vehicle_out.wheels[i].rim_contact) continue;
    if (rim_last_[i] < 0 || t - rim_last_[i] > kRimEventGap_s)
      add_event(s, t, EventKind::rim_contact, i);
    rim_last_[i] = t;
  }
}

void VehicleRecorder::wheels(const VehicleSimState& s, double t) {
  RunTotals& tot = out_.totals;
  const VehicleOutputs& v = s.vehicle_out;
  for (int i = 0; i < kWheels; ++i) {
    tot.max_pressure_Pa[i] = std::max(tot.max_pressure_Pa[i], s.brake_out.p_wheel_Pa[i]);
    const bool locked = v.wheels[i].slip > kLockedSlip && v.speed_mps > kLockMinSpeed_mps;
    if (locked) tot.locked_time_s[i] += m_.sim.dt_s;
    if (locked && !locked_seen_) {
      locked_seen_ = true;
      add_event(s, t, EventKind::first_lock, i);
    }
    // ABS counts as active only while the driver brakes: valve states without pedal force move no fluid.
    if (!abs_seen_ && s.command.pedal_force_N > 0 && s.brake_out.abs_mode[i] != kAbsApply) {
      abs_seen_ = true;
      add_event(s, t, EventKind::abs_start);
    }
    if (!v.wheels[i].on_mesh && !out_.left_road_at_m) {  // first wheel off the mesh: where and when
      const WheelOutputs& w = v.wheels[i];
      out_.left_road_at_m = Vec2(w.x_m, w.y_m);
      out_.left_road_t_s = t;
      add_event(s, t, EventKind::left_road, i);
    }
  }
}

void VehicleRecorder::observe(const VehicleSimState& s, double t_before, double t, bool sample) {
  const VehicleOutputs& v = s.vehicle_out;
  monitor_.record(t, v.position, v.velocity_world, v.yaw_rad, v.accel_body, v.yaw_rate_radps, v.contact_force_N,
                  v.contact_penetration_m);
  RunTotals& tot = out_.totals;
  // The trapezoid: the end speed alone (the rectangle rule) fell short by half the speed's change over each step
  // times dt, a first-order error (0.09 m of an 18 m locked stop at a 10 ms step).
  tot.path_length_m += 0.5 * (speed_before_ + v.speed_mps) * m_.sim.dt_s;
  tot.max_decel_mps2 = std::max(tot.max_decel_mps2, -v.accel_body.x());
  brake_on(s, t_before, t);
  rim_events(s, t);
  wheels(s, t);
  if (sample) out_.samples.push_back(make_sample(s, t));
  pos_before_ = v.position, yaw_before_ = v.yaw_rad, speed_before_ = v.speed_mps;
}

void VehicleRecorder::observe_rest(const VehicleSimState& s, double t) {
  const double speed = s.vehicle_out.speed_mps;
  const Vec3& velocity = s.vehicle_out.velocity_world;
  // A car whose ground velocity passes within kRestSpeed_mps of zero during a step has stood still, even when no
  // step landed below it (a braked car's speed falls through it by up to 0.02 m/s a step): the velocity taken
  // linear within the step, its closest approach to zero. The whole horizontal velocity, not its part along the
  // heading: a car pushed sideways whose heading turns past its path has not stood still. Its sign turning round
  // within a step was the test until session 14: for a velocity that sweeps past zero in two dimensions (a car
  // yawing slowly after a collision) whether it turns by more than 90 degrees in one step depends on the step.
  const Vec2 a = velocity_before_.head<2>(), ab = velocity.head<2>() - a;
  const double along = ab.squaredNorm() > 0 ? std::clamp(-a.dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 1.0;
  const bool passed_zero = (a + along * ab).norm() < kRestSpeed_mps;
  velocity_before_ = velocity;
  const Vec3& pos = s.vehicle_out.position;
  if ((speed < kRestSpeed_mps || passed_zero) && first_standstill_ < 0)
    first_standstill_ = t, standstill_path_ = out_.totals.path_length_m, standstill_pos_ = pos;
  if (speed < kRestSpeed_mps) {
    if (rest_since_ < 0) rest_since_ = t;
  } else {
    rest_since_ = -1;
    // Rocking on the tyres and springs after a standstill is not travel; moving off again is.
    if (first_standstill_ >= 0 && (pos - standstill_pos_).head<2>().norm() > kMovingOffDistance_m) first_standstill_ = -1;
  }
}

bool VehicleRecorder::rested_long_enough(double t) const { return rest_since_ >= 0 && t - rest_since_ >= kRestHold_s; }

void VehicleRecorder::finish_samples(const VehicleSimState& s, double t_now, EndReason end) {
  if (rest_since_ >= 0 && (end == EndReason::rest || end == EndReason::duration)) {
    // The stop is the first standstill of the motion that ended at rest.
    out_.totals.stop_t_s = first_standstill_, out_.totals.stop_path_m = standstill_path_;
    out_.events.push_back(event_at(first_standstill_, EventKind::rest));
  }
  if (end != EndReason::diverged && out_.samples.back().t_s < t_now)
    out_.samples.push_back(make_sample(s, t_now));  // the final state is always kept
}

void VehicleRecorder::finish_events(const VehicleSimState& s, double t_end) {
  out_.impacts = monitor_.finish();
  for (size_t k = 0; k < out_.impacts.size(); ++k) {
    out_.events.push_back(event_at(out_.impacts[k].t_start_s, EventKind::impact_start, static_cast<int>(k)));
    out_.events.push_back(event_at(out_.impacts[k].t_end_s, EventKind::impact_end, static_cast<int>(k)));
  }
  // The driver's reaction, at its exact times (the position trigger is interpolated between steps).
  if (s.driver.trigger_t_s >= 0 && s.driver.trigger_t_s <= t_end)
    out_.events.push_back(event_at(s.driver.trigger_t_s, EventKind::reaction_start));
  if (s.driver.action_t_s >= 0 && s.driver.action_t_s <= t_end)
    out_.events.push_back(event_at(s.driver.action_t_s, EventKind::action_start));
  std::stable_sort(out_.events.begin(), out_.events.end(),
                   [](const Event& a, const Event& b) { return a.t_s < b.t_s; });
}

}  // namespace crashsim
