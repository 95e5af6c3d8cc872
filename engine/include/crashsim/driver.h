// The driver: open-loop pedal and steering schedules, a throttle schedule, speed holding, path following and an
// emergency reaction. Owner: engine/driver. Driver is constant per vehicle; DriverState is all that changes.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "crashsim/vehicle.h"

namespace crashsim {

// A polyline in plan with its arc length at each point (two points or more).
struct DriverPath {
  std::vector<Vec2> points_m;
  std::vector<double> s_m;
};
DriverPath make_path(std::vector<Vec2> points_m);  // drops repeated points

// Optimal preview steering after MacAdam (C. C. MacAdam, An optimal preview control for linear systems, ASME J. Dyn.
// Syst. Meas. Control 102, 1980; Application of an optimal preview control for simulation of closed-loop automobile
// driving, IEEE Trans. SMC 11(6), 1981) planned as a steering sequence over the preview, as in predictive driver
// models (docs/driver.md): the driver plans one road-wheel angle per preview interval, the sequence whose predicted
// lateral path (a linear single-track model of this vehicle, from its state now) deviates least from the path at
// kPreviewPoints points, each angle change weighted, and applies the first angle (receding horizon). A slow integral takes up what the linear model misses (the tyres' saturation: understeer at
// high lateral acceleration); the steering wheel's rate is limited.
struct PathFollowing {
  DriverPath path;
  double preview_time_s = 1.0;
  double max_steering_rate_radps = 520 * kPi / 180;  // steering wheel (Rice 1974, docs/driver.md)
  double integral_time_s = 1.0;
};
constexpr int kPreviewPoints = 10;

// The linear single-track (bicycle) model of a vehicle: total mass, yaw inertia with the axles and wheels, CG to the
// axles, axle cornering stiffnesses at the static loads (N/rad).
struct SingleTrack {
  double mass_kg = 0, yaw_inertia_kgm2 = 0, a_m = 0, b_m = 0, front_N_per_rad = 0, rear_N_per_rad = 0;
  double wheelbase_m() const { return a_m + b_m; }
  double understeer_s2_per_m() const;  // K in delta = (L + K u^2) / R
};
SingleTrack single_track(const VehicleModel&);

// PI control of the speed on one demand u: throttle u in [0, 1]; below -kBrakeDeadband the brake pedal.
struct SpeedHolding {
  Schedule speed_mps;
  double gain_per_mps = 0.5;            // u per m/s of speed error
  double integral_gain_per_m = 0.25;    // du/dt per m/s of speed error
  double full_pedal_force_N = 400;      // pedal force at u = -1
};

// What starts a reaction: a time, the CG reaching a world x, or another vehicle's CG coming within a distance of
// this one's.
struct ReactionTrigger {
  enum class Kind { time, position, proximity } kind = Kind::time;
  double t_s = 0;  // time
  double x_m = 0;  // position: the CG reaching this world x
  std::string vehicle_name;  // proximity: the other vehicle as the case names it, resolved to ...
  int vehicle = -1;          // ... its index in the world (load_case)
  double within_m = 0;       // proximity: CG to CG
};

// Trigger, perception-reaction time, then the action: brake and steering schedules relative to the action's
// start; the throttle closes and speed holding ends. Without a steering schedule the path follower (or the
// open-loop steering) keeps steering.
struct Reaction {
  ReactionTrigger trigger;
  double reaction_time_s = 1.5;
  Schedule pedal_force_N;
  Schedule steering_wheel_rad;
};

struct Driver {
  Schedule pedal_force_N;       // open loop (not with speed holding)
  Schedule steering_wheel_rad;  // open loop (not with a path)
  Schedule throttle;            // open loop, in [0, 1] (not with speed holding)
  std::optional<SpeedHolding> speed;
  std::optional<PathFollowing> path;
  std::optional<Reaction> reaction;
  // The powertrain is engaged only for a driver who drives: without these keys the car coasts declutched.
  bool drives() const { return !throttle.points.empty() || speed.has_value(); }
};

struct DriverState {
  double speed_integral = 0;
  double curvature_integral_rad = 0;  // road-wheel angle
  double steering_wheel_rad = 0;      // last command (rate limit)
  double trigger_t_s = -1, action_t_s = -1;
  double last_t_s = 0, last_x_m = 0;  // the previous step's start, for the position trigger's exact time
  double last_distance_m = -1;        // ... and the proximity trigger's (-1: no previous step)
};

// A pure speed-up of the driver (held in the world's Scratch): a fresh one gives the same commands.
struct DriverScratch {
  int path_segment = -1;  // the path segment nearest the car at the last step: search hint; -1: search the whole path
};

// What the driver sees at the start of a step: its own vehicle, and the CG positions of the world's vehicles at the
// step's start (indexed as the world's, its own included; null for a lone vehicle).
struct DriverView {
  double t_s = 0;
  Vec2 position_m{0, 0}, velocity_mps{0, 0};  // CG, world
  double yaw_rad = 0, speed_mps = 0, yaw_rate_radps = 0;
  const Vec2* vehicle_positions_m = nullptr;
  int vehicles = 0;
};

struct DriverCommand {
  double pedal_force_N = 0, steering_wheel_rad = 0, throttle = 0;
  // pedal_force_N is the step's start value and this its rate over the step: a schedule is a known function of time
  // (the brakes follow it linearly to the step's end); the speed holder's command is held (0). A scheduled steer
  // and throttle are their mid-step values (held over the step: the midpoint rule); a controller's are sampled at
  // the step's start.
  double pedal_rate_N_per_s = 0;
  bool engaged = false;  // clutch may close (Driver::drives)
};

void driver_init(const Driver&, const DriverView& start, DriverState&);
DriverCommand driver_step(const Driver&, const VehicleModel&, const DriverView&, double dt, DriverState&,
                          DriverScratch&);

// The throttle that holds speed v in `gear` on a level road against rolling resistance and aerodynamic drag.
double level_road_throttle(const VehicleParams&, const VehicleEnv&, double speed_mps, int gear);

// The road-wheel angle of the optimal preview for the first interval (before the integral and the rate limit; exposed
// for tests), rad, + left; road_wheel_rad: the model's angle now, from which the first change is weighted.
double preview_steer(const PathFollowing&, const SingleTrack&, const DriverView&, double road_wheel_rad,
                     DriverScratch&);

}  // namespace crashsim
