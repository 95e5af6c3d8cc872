// Observers of the world step: what one vehicle's run records (totals, events, samples, impacts, rest).
#pragma once
#include "crashsim/guardrail.h"
#include "crashsim/sim.h"

namespace crashsim {

// Fed once after every successful step with the vehicle's state; the vehicle's part of Results at the end.
class VehicleRecorder {
 public:
  VehicleRecorder(const Model& m, int vehicle, const VehicleSimState& start, VehicleResults& out);
  // After a step from t_before to t (= steps * dt). `sample`: this step is an output step.
  void observe(const VehicleSimState& s, double t_before, double t, bool sample);
  // At rest (CG speed below kRestSpeed_mps) since when; -1 while moving. Updated by observe_rest.
  void observe_rest(const VehicleSimState& s, double t);
  bool rested_long_enough(double t) const;
  // After the run, in this order: rest and the last sample; then (with the run's end time) impacts and the
  // driver's reaction as events, all events in time order.
  void finish_samples(const VehicleSimState& s, double t_now, EndReason end);
  void finish_events(const VehicleSimState& s, double t_end);

 private:
  void add_event(const VehicleSimState& s, double t, EventKind kind, int index = -1);
  Event event_at(double t, EventKind kind, int index = -1) const;
  void brake_on(const VehicleSimState& s, double t_before, double t);
  void wheels(const VehicleSimState& s, double t);
  void rim_events(const VehicleSimState& s, double t);

  const Model& m_;
  const WorldVehicle& w_;
  VehicleResults& out_;
  ImpactMonitor monitor_;
  double brake_input_t_;  // where the pedal schedule first rises above zero (may lie inside a step)
  Vec3 pos_before_{0, 0, 0};
  double yaw_before_ = 0, speed_before_ = 0;
  bool locked_seen_ = false, abs_seen_ = false;
  PerWheel<double> rim_last_{-1, -1, -1, -1};
  double rest_since_ = -1;
  Vec3 velocity_before_{0, 0, 0};
  double first_standstill_ = -1, standstill_path_ = 0;  // of the motion that may end at rest
  Vec3 standstill_pos_{0, 0, 0};
};

}  // namespace crashsim
