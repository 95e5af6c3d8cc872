// Running a Model: the mutable State (cf. mjData), its speed-up Scratch, one step, and a whole run.
#pragma once
#include <functional>

#include "crashsim/brakes.h"
#include "crashsim/collision.h"
#include "crashsim/model.h"
#include "crashsim/results.h"
#include "crashsim/vehicle.h"

namespace crashsim {

// What evolves of one vehicle, with what its last step produced (outputs the next step and the observers read).
struct VehicleSimState {
  VehicleState vehicle;
  BrakeState brakes;
  VehicleOutputs vehicle_out;
  BrakeOutputs brake_out;
  double pedal_force_N = 0;  // at the last step's end (the command holds its start and its rate)
  DriverState driver;
  DriverCommand command;  // the driver's for the last step (computed at its start)
  PowertrainState powertrain;
  PowertrainOutput powertrain_out;
  VehicleInputs inputs;   // held over the last step (outputs are recomputed with them after a collision)
  std::array<char, 200> brake_diagnostic{};  // set when the brake system diverged in the last step
};

// The world's state: a copy is a checkpoint. Time is steps * dt (one clock).
struct State {
  long steps = 0;
  double t_s = 0;
  std::vector<VehicleSimState> vehicles;  // as Model::vehicles
  std::vector<PairState> pairs;           // every pair i < j, in the order (0,1), (0,2), ..., (1,2), ...
  std::vector<Collision> ended;           // per pair: the record of a contact that ended in the last step ...
  std::vector<char> pair_ended;           // ... when this is set
  int failed_vehicle = -1;  // the vehicle whose step diverged or lost the ground; -1 none
};

// Pure speed-up caches of a run, kept apart from State: a step from a fresh Scratch gives the same bits, so a
// State copied at any step and resumed with Scratch(m) continues the run exactly.
struct Scratch {
  std::vector<VehicleScratch> vehicles;  // as Model::vehicles: first RK stage, tyre curve memos, ground hints
  std::vector<DriverScratch> drivers;    // as Model::vehicles: path search hints
  std::vector<VehicleState> step_start;  // as Model::vehicles: within a step, each state at its start
  std::vector<BrakeState> brakes_start;  // likewise, each brake system's (a step with ABS ticks within it) ...
  std::vector<StepTicks> ticks;          // ... and those ticks
  Scratch() = default;
  explicit Scratch(const Model& m)
      : vehicles(m.vehicles.size()), drivers(m.vehicles.size()), step_start(m.vehicles.size()),
        brakes_start(m.vehicles.size()), ticks(m.vehicles.size()) {}
};

// The state at t = 0 (every vehicle settled on the road); `k` is sized for m and reset.
void init_state(const Model& m, State& s, Scratch& k);
// Advances one dt: for each vehicle its driver, brakes (sub-stepped) with the wheel speeds at the step's start,
// then its RK4 step (a step with ABS ticks within it: the brakes again with the wheel speeds at them, docs/brakes.md
// section 4); then the contacts between vehicles. `k` is Scratch(m) or the one the previous step used.
// Allocates nothing.
StepStatus step(const Model& m, State& s, Scratch& k);

// A whole run from t = 0 until duration, rest, leaving the road or divergence. `progress` gets t / duration.
Results simulate(const Model& m, const std::function<void(double)>& progress = {});

// Step convergence of a case: run at its dt_s and at dt_s / 2. Converged when both end the same way (not by
// divergence) and, for every vehicle, the final positions differ by less than `tolerance` of its path length and,
// if it came to rest in both, the stopping distances by less than `tolerance` of the finer one (coming to rest in
// only one is not converged).
struct StepVehicle {
  double path_m = 0, final_x_m = 0, final_y_m = 0, final_heading_rad = 0;
  std::optional<double> stop_distance_m;
};
struct StepRun {
  double dt_s = 0;
  EndReason end = EndReason::duration;
  double t_end_s = 0;
  std::vector<StepVehicle> vehicles;  // in the case's order
};
struct StepChange {  // one vehicle's, coarse against fine
  double position_change = 0;         // |final position difference| / fine path length
  std::optional<double> stop_change;  // |stop difference| / fine stop, when both stopped
  double heading_change_rad = 0;      // wrapped to [-pi, pi]
  bool converged = false;
};
// When dt is not converged, a third run at dt / 4 tells a discretisation error (the changes shrink as the step
// does, as first order at least: converged at dt / 2, or converging) from an outcome that scatters with any small
// difference (threshold decisions such as the ABS's, contacts), which no step settles; `diverged`: a finer run
// diverged.
enum class StepVerdict { converged, converged_at_half_step, converging, scatters, diverged };
struct StepCheck {
  StepRun coarse, fine;
  double tolerance = 0.005;
  std::vector<StepChange> vehicles;  // in the case's order
  bool converged = false;            // both runs end alike and every vehicle converged
  std::optional<StepRun> finest;     // dt / 4, when not converged (and dt / 2 did not diverge)
  std::vector<StepChange> finer_vehicles;  // dt / 2 against dt / 4
  StepVerdict verdict = StepVerdict::converged;
};
const char* to_string(StepVerdict v);
StepCheck check_step(const Model& m, double tolerance = 0.005);

}  // namespace crashsim
