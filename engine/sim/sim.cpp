#include "crashsim/sim.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "crashsim/road.h"
#include "sim/recorder.h"

namespace crashsim {
namespace {

bool brakes_finite(const BrakeOutputs& b) {
  bool ok = std::isfinite(b.p_master_Pa);
  for (int i = 0; i < kWheels; ++i) ok = ok && std::isfinite(b.p_wheel_Pa[i]) && std::isfinite(b.torque_capacity_Nm[i]);
  return ok;
}

DriverView driver_view(const VehicleSimState& s, double t_s) {
  const VehicleOutputs& v = s.vehicle_out;
  return DriverView{t_s, v.position.head<2>(), v.velocity_world.head<2>(), v.yaw_rad, v.speed_mps,
                    v.yaw_rate_radps};
}

VehicleEnv env_of(const Model& m, const WorldVehicle& w) { return VehicleEnv{m.road.get(), w.contact.get()}; }

void init_vehicle(const Model& m, const WorldVehicle& w, VehicleSimState& s, VehicleScratch& k) {
  const VehicleEnv env = env_of(m, w);
  vehicle_init(w.vehicle_model, env, w.initial, s.vehicle, k);
  brakes_init(*w.brake_model, s.brakes);
  // Outputs at t = 0: brakes released (BrakeOutputs' defaults), the vehicle described as is.
  s.inputs.steering_wheel_rad = w.driver.steering_wheel_rad.at(0.0);
  vehicle_outputs(w.vehicle_model, env, s.inputs, m.sim.dt_s, 0.0, s.vehicle, s.vehicle_out);
  driver_init(w.driver, driver_view(s, 0.0), s.driver);
  if (w.driver.drives()) {
    s.powertrain.gear = starting_gear(w.params().powertrain, w.initial.speed_mps, w.params().wheel_radius_m);
    // "Travelling at speed V": the speed holder starts with the throttle that holds V on a level road.
    if (w.driver.speed)
      s.driver.speed_integral = level_road_throttle(w.params(), VehicleEnv{}, w.initial.speed_mps, s.powertrain.gear);
  }
}

// The wheel speeds the brakes see come from the state at the step's start (ticks within the step: see
// tick_speeds).
BrakeInputs brake_inputs(const WorldVehicle& w, const VehicleSimState& s, double t_s) {
  BrakeInputs bi;
  bi.t_s = t_s;
  bi.pedal_force_N = s.command.pedal_force_N;
  bi.pedal_rate_N_per_s = s.command.pedal_rate_N_per_s;
  for (int i = 0; i < kWheels; ++i) {
    bi.omega_radps[i] = s.vehicle_out.wheels[i].omega_radps;
    bi.wheel_torque_Nm[i] = s.vehicle_out.wheels[i].wheel_torque_Nm;
    bi.spin_inertia_kgm2[i] = wheel_spin_inertia(w.params(), s.inputs, i);
  }
  bi.wheel_radius_m = w.params().wheel_radius_m;
  bi.true_speed_mps = s.vehicle_out.speed_mps;
  return bi;
}

void drive_inputs(const WorldVehicle& w, double t_s, VehicleSimState& s) {
  PerWheel<double> omega;
  for (int i = 0; i < kWheels; ++i) omega[i] = s.vehicle_out.wheels[i].omega_radps;
  s.powertrain_out = powertrain_step(w.params().powertrain, s.command.throttle, omega, s.vehicle_out.speed_mps,
                                     w.params().wheel_radius_m, t_s, s.powertrain);
  s.inputs.drive_torque_Nm = s.powertrain_out.drive_torque_Nm;
  s.inputs.drive_inertia_kgm2 = s.powertrain_out.added_inertia_kgm2;
}

// The capacity the vehicle's step holds: the mean of its start and end values (either end alone shifts every ABS
// cycle by dt, a first-order error in the stopping distance); over a step with ticks within it, where the valves
// switch, the mean of the capacity itself.
void hold_capacity(const BrakeOutputs& b, const PerWheel<double>& capacity_before, const StepTicks* ticks, double dt,
                   VehicleInputs& in) {
  for (int i = 0; i < kWheels; ++i)
    in.brake_torque_capacity_Nm[i] = ticks ? ticks->step_impulse_Nms[i] / dt
                                           : 0.5 * (capacity_before[i] + b.torque_capacity_Nm[i]);
}

// The wheel speeds at the ticks within a step, from the state at its two ends: the tyre's and drive's torque
// linear between their values there, the brake's as the hydraulics gave it (its impulse up to each tick), and the
// rest of the end speed's difference spread linearly over the step. A wheel does not turn back through zero.
void tick_speeds(const BrakeInputs& bi, const VehicleOutputs& end, double dt, StepTicks& b) {
  b.known = b.count;
  for (int i = 0; i < kWheels; ++i) {
    const double w0 = bi.omega_radps[i], w1 = end.wheels[i].omega_radps, I = bi.spin_inertia_kgm2[i];
    const double T0 = bi.wheel_torque_Nm[i], T1 = end.wheels[i].wheel_torque_Nm;
    const double turning = w0 != 0.0 ? std::copysign(1.0, w0) : w1 != 0.0 ? std::copysign(1.0, w1) : 0.0;
    const auto carried = [&](double tau, double impulse) {
      return w0 + (T0 * tau + (T1 - T0) * tau * tau / (2 * dt) - turning * impulse) / I;
    };
    const double rest = w1 - carried(dt, b.step_impulse_Nms[i]);
    for (int k = 0; k < b.count; ++k) {
      const double tau = b.offset_s[k];
      const double w = carried(tau, b.impulse_Nms[k][i]) + tau / dt * rest;
      b.omega_radps[k][i] = turning * std::max(0.0, turning * w);
    }
  }
}

// One vehicle over one dt from world time t_s: driver (who sees every vehicle's CG at the step's start), brakes,
// powertrain, then its RK4 step. With ABS ticks within the step (a step longer than the control period) the ticks
// first see each wheel's spin carried on under held torques (brakes_advance); once the step's end is known they are
// taken again with the speeds between its ends (brakes_retick), and when that changes a valve command the brakes and
// the vehicle's step are taken again from the step's start.
StepStatus step_vehicle(const Model& m, const WorldVehicle& w, double t_s, const Vec2* positions, VehicleSimState& s,
                        VehicleScratch& k, DriverScratch& dk, VehicleState& vehicle_start, BrakeState& brakes_start,
                        StepTicks& ticks) {
  const double dt = m.sim.dt_s;
  DriverView view = driver_view(s, t_s);
  view.vehicle_positions_m = positions, view.vehicles = static_cast<int>(m.vehicles.size());
  s.command = driver_step(w.driver, w.vehicle_model, view, dt, s.driver, dk);
  const PerWheel<double> capacity_before = s.brake_out.torque_capacity_Nm;
  const BrakeInputs bi = brake_inputs(w, s, t_s);
  StepTicks* within = brakes_ticks_within(*w.brake_model, s.brakes, t_s, dt) > 0 ? &ticks : nullptr;
  if (within) vehicle_start = s.vehicle, brakes_start = s.brakes, within->known = 0;
  brakes_advance(*w.brake_model, s.brakes, bi, dt, s.brake_out, within);
  s.pedal_force_N = s.command.pedal_force_N + s.command.pedal_rate_N_per_s * dt;  // at the step's end, as the outputs

  s.inputs = VehicleInputs{};
  s.inputs.steering_wheel_rad = s.command.steering_wheel_rad;
  if (s.command.engaged) drive_inputs(w, t_s, s);
  hold_capacity(s.brake_out, capacity_before, within, dt, s.inputs);
  StepStatus status = vehicle_step(w.vehicle_model, env_of(m, w), s.inputs, dt, t_s, s.vehicle, k, s.vehicle_out);
  if (within && status == StepStatus::ok) {
    tick_speeds(bi, s.vehicle_out, dt, ticks);
    if (!brakes_retick(*w.brake_model, brakes_start, bi, dt, ticks, s.brakes, s.brake_out)) {
      s.brakes = brakes_start;
      brakes_advance(*w.brake_model, s.brakes, bi, dt, s.brake_out, &ticks);
      s.vehicle = vehicle_start;
      hold_capacity(s.brake_out, capacity_before, within, dt, s.inputs);
      status = vehicle_step(w.vehicle_model, env_of(m, w), s.inputs, dt, t_s, s.vehicle, k, s.vehicle_out);
    }
  }
  s.brake_diagnostic[0] = '\0';
  if (!brakes_finite(s.brake_out)) {
    status = StepStatus::diverged;
    std::snprintf(s.brake_diagnostic.data(), s.brake_diagnostic.size(),
                  "diverged at t=%.4f s: brake system: non-finite pressure (master %g Pa, wheels %g %g %g %g Pa)",
                  t_s + dt, s.brake_out.p_master_Pa, s.brake_out.p_wheel_Pa[0], s.brake_out.p_wheel_Pa[1],
                  s.brake_out.p_wheel_Pa[2], s.brake_out.p_wheel_Pa[3]);
  }
  return status;
}

// An impulse impact within the step: the pair stepped again from the step's start to the instant of first touch
// (the same inputs), the exchange there, and on to the step's end, so every state of both vehicles, their wheels'
// spin and treads too, leaves the impact at the same time whatever the step. Returns the worse status.
StepStatus impact_within_step(const Model& m, State& s, Scratch& k, size_t p, double tau, const ContourContact& at_end) {
  const double dt = m.sim.dt_s, t0 = s.t_s, t_touch = t0 + (dt - tau);
  PairState& ps = s.pairs[p];
  StepStatus status = StepStatus::ok;
  const auto advance = [&](int v, double t, double h) {
    const WorldVehicle& w = m.vehicles[v];
    VehicleSimState& sv = s.vehicles[v];
    const StepStatus st = vehicle_step(w.vehicle_model, env_of(m, w), sv.inputs, h, t, sv.vehicle, k.vehicles[v], sv.vehicle_out);
    if (st != StepStatus::ok && status == StepStatus::ok) status = st, s.failed_vehicle = v;
  };
  for (int v : ps.vehicles) {
    s.vehicles[v].vehicle = k.step_start[v];
    if (dt - tau > 0) advance(v, t0, dt - tau);
  }
  const int i = ps.vehicles[0], j = ps.vehicles[1];
  collision_impact(m.pair_collision[p], m.vehicles[i].vehicle_model, s.vehicles[i].vehicle, m.vehicles[j].vehicle_model,
                   s.vehicles[j].vehicle, t_touch, at_end, ps);
  for (int v : ps.vehicles) advance(v, t_touch, tau);
  return status;
}

// Contacts between vehicles at the end of the step, pair by pair (engine/collision: an impulse exchange once per
// contact episode, or the soft contact's forces over the step). A vehicle whose state a contact changed gets its
// outputs anew, so the next step's driver and brakes see the state as it is.
StepStatus vehicle_contacts(const Model& m, State& s, Scratch& k) {
  const double t = static_cast<double>(s.steps + 1) * m.sim.dt_s;  // the step's end
  StepStatus status = StepStatus::ok;
  std::array<bool, kMaxVehicles> restepped{};
  for (size_t p = 0; p < s.pairs.size(); ++p) {
    PairState& ps = s.pairs[p];
    const int i = ps.vehicles[0], j = ps.vehicles[1];
    const WorldVehicle &wi = m.vehicles[i], &wj = m.vehicles[j];
    VehicleSimState &si = s.vehicles[i], &sj = s.vehicles[j];
    const StateVector xi = si.vehicle.x, xj = sj.vehicle.x;
    // A vehicle stepped again for one pair's impact is not stepped again for another's: that one moves the poses.
    DeferredImpact deferred;
    s.pair_ended[p] = collision_step(m.pair_collision[p], wi.vehicle_model, si.vehicle, wj.vehicle_model, sj.vehicle,
                                     t, m.sim.dt_s, ps, s.ended[p], restepped[i] || restepped[j] ? nullptr : &deferred);
    if (deferred.tau_s > 0) {
      const StepStatus st = impact_within_step(m, s, k, p, deferred.tau_s, deferred.contact);
      if (st != StepStatus::ok) status = st;
      restepped[i] = restepped[j] = true;
      continue;
    }
    if (si.vehicle.x != xi) vehicle_outputs(wi.vehicle_model, env_of(m, wi), si.inputs, m.sim.dt_s, t, si.vehicle, si.vehicle_out);
    if (sj.vehicle.x != xj) vehicle_outputs(wj.vehicle_model, env_of(m, wj), sj.inputs, m.sim.dt_s, t, sj.vehicle, sj.vehicle_out);
  }
  return status;
}

// The first room's diagnostic of the vehicle that failed, named when the world has several vehicles.
std::string diagnostic_of(const Model& m, const State& s) {
  if (s.failed_vehicle < 0) return {};
  const VehicleSimState& v = s.vehicles[s.failed_vehicle];
  const std::string text = v.brake_diagnostic[0] ? v.brake_diagnostic.data() : v.vehicle_out.diagnostic.data();
  return m.vehicles.size() > 1 ? m.vehicles[s.failed_vehicle].name + ": " + text : text;
}

}  // namespace

void init_state(const Model& m, State& s, Scratch& scratch) {
  s = State{};
  s.vehicles.resize(m.vehicles.size());
  scratch = Scratch(m);
  for (size_t k = 0; k < m.vehicles.size(); ++k) {
    init_vehicle(m, m.vehicles[k], s.vehicles[k], scratch.vehicles[k]);
    scratch.brakes_start[k] = s.vehicles[k].brakes;  // sized once: a step's copy allocates nothing
  }
  for (size_t i = 0; i < m.vehicles.size(); ++i)
    for (size_t j = i + 1; j < m.vehicles.size(); ++j) {
      PairState ps;
      ps.vehicles = {static_cast<int>(i), static_cast<int>(j)};
      s.pairs.push_back(ps);
    }
  if (m.pair_collision.size() != s.pairs.size())  // a Model not from load_case that lacks compile_pairs
    throw std::logic_error("init_state: the model's pair_collision is not compile_pairs(collision, vehicles)");
  s.ended.resize(s.pairs.size());
  s.pair_ended.assign(s.pairs.size(), 0);
}

StepStatus step(const Model& m, State& s, Scratch& scratch) {
  StepStatus world = StepStatus::ok;
  s.failed_vehicle = -1;
  std::array<Vec2, kMaxVehicles> positions;
  for (size_t k = 0; k < m.vehicles.size(); ++k) positions[k] = s.vehicles[k].vehicle_out.position.head<2>();
  for (size_t k = 0; k < m.vehicles.size(); ++k) {
    if (!s.pairs.empty()) scratch.step_start[k] = s.vehicles[k].vehicle;
    const StepStatus status = step_vehicle(m, m.vehicles[k], s.t_s, positions.data(), s.vehicles[k], scratch.vehicles[k],
                                           scratch.drivers[k], scratch.step_start[k], scratch.brakes_start[k],
                                           scratch.ticks[k]);
    // Divergence outranks a lost ground: the first vehicle of the worse kind is the one reported.
    if (status != StepStatus::ok && (world == StepStatus::ok || (world == StepStatus::no_ground && status == StepStatus::diverged)))
      world = status, s.failed_vehicle = static_cast<int>(k);
  }
  if (world != StepStatus::diverged) {
    const StepStatus contacts = vehicle_contacts(m, s, scratch);
    if (contacts != StepStatus::ok && world == StepStatus::ok) world = contacts;
  }
  ++s.steps;
  s.t_s = static_cast<double>(s.steps) * m.sim.dt_s;  // no accumulated round-off in time
  return world;
}

namespace {

// The run's loop: steps until duration, rest of every vehicle, a lost ground or divergence; the recorders
// observe every step.
void run_steps(const Model& m, State& s, Scratch& scratch, std::vector<VehicleRecorder>& rec, Results& r,
               const std::function<void(double)>& progress) {
  const double dt = m.sim.dt_s;
  const long total_steps = std::lround(m.sim.duration_s / dt);
  const long steps_per_output = std::max(1L, std::lround(1.0 / (m.sim.output_hz * dt)));
  const long steps_per_progress = std::max(1L, total_steps / 200);
  r.end_reason = EndReason::duration;
  while (s.steps < total_steps) {
    const double t_before = s.t_s;
    const StepStatus status = step(m, s, scratch);
    if (status == StepStatus::diverged) {  // nothing of the blown-up state enters the results
      r.end_reason = EndReason::diverged;
      r.diagnostic = diagnostic_of(m, s);
      return;
    }
    for (size_t p = 0; p < s.pairs.size(); ++p)
      if (s.pair_ended[p]) r.collisions.push_back(s.ended[p]);
    const bool sample = s.steps % steps_per_output == 0;
    for (size_t k = 0; k < rec.size(); ++k) rec[k].observe(s.vehicles[k], t_before, s.t_s, sample);
    if (progress && s.steps % steps_per_progress == 0) progress(static_cast<double>(s.steps) / total_steps);
    if (status == StepStatus::no_ground) {
      r.end_reason = EndReason::left_road;  // the wheel without ground is marked off the mesh by its recorder
      return;
    }
    bool all_rest = true;
    for (size_t k = 0; k < rec.size(); ++k) {
      rec[k].observe_rest(s.vehicles[k], s.t_s);
      all_rest = all_rest && rec[k].rested_long_enough(s.t_s);
    }
    if (all_rest && m.sim.stop_at_rest) {
      r.end_reason = EndReason::rest;
      return;
    }
  }
}

}  // namespace

Results simulate(const Model& m, const std::function<void(double)>& progress) {
  Results r;
  State s;
  Scratch scratch;
  init_state(m, s, scratch);
  r.vehicles.resize(m.vehicles.size());
  std::vector<VehicleRecorder> rec;
  rec.reserve(m.vehicles.size());
  for (size_t k = 0; k < m.vehicles.size(); ++k) rec.emplace_back(m, static_cast<int>(k), s.vehicles[k], r.vehicles[k]);
  run_steps(m, s, scratch, rec, r, progress);
  for (size_t k = 0; k < rec.size(); ++k) rec[k].finish_samples(s.vehicles[k], s.t_s, r.end_reason);
  for (size_t p = 0; p < s.pairs.size(); ++p) {  // contacts still in progress at the end
    Collision c;
    if (r.end_reason != EndReason::diverged && collision_finish(m.pair_collision[p], s.pairs[p], c))
      r.collisions.push_back(c);
  }
  std::stable_sort(r.collisions.begin(), r.collisions.end(), [](const Collision& a, const Collision& b) { return a.t_s < b.t_s; });
  r.steps = s.steps;
  r.t_end_s = r.end_reason == EndReason::diverged ? r.vehicles.front().samples.back().t_s : s.t_s;
  for (size_t k = 0; k < rec.size(); ++k) rec[k].finish_events(s.vehicles[k], r.t_end_s);
  return r;
}

std::optional<double> stop_distance_m(const RunTotals& t) {
  if (t.stop_t_s < 0 || t.brake_on_t_s < 0) return std::nullopt;
  return t.stop_path_m - t.path_at_brake_m;
}

namespace {
StepRun step_run(const Model& m, double dt) {
  Model run = m;
  run.sim.dt_s = dt;  // the brake models do not depend on the step (compile_brakes)
  const Results r = simulate(run);
  StepRun out{dt, r.end_reason, r.t_end_s, {}};
  for (const VehicleResults& v : r.vehicles) {
    const Sample& last = v.samples.back();
    out.vehicles.push_back({v.totals.path_length_m, last.x_m, last.y_m, last.yaw_rad, stop_distance_m(v.totals)});
  }
  return out;
}

StepChange step_change(const StepVehicle& coarse, const StepVehicle& fine, double tolerance) {
  StepChange c;
  c.position_change = std::hypot(coarse.final_x_m - fine.final_x_m, coarse.final_y_m - fine.final_y_m) /
                      std::max(fine.path_m, 1e-9);
  c.heading_change_rad = std::remainder(coarse.final_heading_rad - fine.final_heading_rad, 2 * kPi);
  const bool both = coarse.stop_distance_m && fine.stop_distance_m;
  if (both) c.stop_change = std::abs(*coarse.stop_distance_m - *fine.stop_distance_m) / *fine.stop_distance_m;
  c.converged = c.position_change < tolerance && both == (coarse.stop_distance_m || fine.stop_distance_m) &&
                (!both || *c.stop_change < tolerance);
  return c;
}

// Both runs end alike and every vehicle converged; `changes` is filled vehicle by vehicle.
bool compare_runs(const StepRun& coarse, const StepRun& fine, double tolerance, std::vector<StepChange>& changes) {
  bool converged = coarse.end == fine.end && fine.end != EndReason::diverged;
  for (size_t k = 0; k < fine.vehicles.size() && k < coarse.vehicles.size(); ++k) {
    changes.push_back(step_change(coarse.vehicles[k], fine.vehicles[k], tolerance));
    converged = converged && changes.back().converged;
  }
  return converged;
}

double largest_change(const StepChange& c) { return std::max(c.position_change, c.stop_change.value_or(0.0)); }

// A first-order error halves with the step; allow some slack for the ABS's phase.
constexpr double kConvergingRatio = 0.6;

// Every vehicle's change from dt / 2 to dt / 4 below tolerance or at most kConvergingRatio of its change from dt
// to dt / 2, and all three runs end alike.
bool shrinking(const StepCheck& c) {
  bool shrinks = c.coarse.end == c.fine.end && c.fine.end == c.finest->end;
  for (size_t k = 0; k < c.finer_vehicles.size() && k < c.vehicles.size(); ++k)
    shrinks = shrinks && (c.finer_vehicles[k].converged ||
                          largest_change(c.finer_vehicles[k]) <= kConvergingRatio * largest_change(c.vehicles[k]));
  return shrinks;
}
}  // namespace

const char* to_string(StepVerdict v) {
  switch (v) {
    case StepVerdict::converged: return "converged";
    case StepVerdict::converged_at_half_step: return "converged_at_half_step";
    case StepVerdict::converging: return "converging";
    case StepVerdict::scatters: return "scatters";
    default: return "diverged";
  }
}

StepCheck check_step(const Model& m, double tolerance) {
  StepCheck c;
  c.tolerance = tolerance;
  c.coarse = step_run(m, m.sim.dt_s);
  c.fine = step_run(m, 0.5 * m.sim.dt_s);
  c.converged = compare_runs(c.coarse, c.fine, tolerance, c.vehicles);
  if (c.converged || c.fine.end == EndReason::diverged) {
    c.verdict = c.converged ? StepVerdict::converged : StepVerdict::diverged;
    return c;
  }
  c.finest = step_run(m, 0.25 * m.sim.dt_s);
  if (c.finest->end == EndReason::diverged) {
    c.verdict = StepVerdict::diverged;
  } else if (compare_runs(c.fine, *c.finest, tolerance, c.finer_vehicles)) {
    c.verdict = StepVerdict::converged_at_half_step;
  } else {
    c.verdict = shrinking(c) ? StepVerdict::converging : StepVerdict::scatters;
  }
  return c;
}

}  // namespace crashsim
