// ABS controller (engine/abs; Fig 6 of the paper): reference speed, slip (eq. 9), wheel deceleration, and the
// classic hold / release / reapply cycle per wheel. Pure logic: valve commands out, no hydraulics (engine/brakes
// applies them).
#pragma once
#include "crashsim/types.h"

namespace crashsim {

// One wheel's valve command; also the outputs' abs_mode (0 apply, 1 hold, 2 release).
enum AbsMode : int { kAbsApply = 0, kAbsHold = 1, kAbsRelease = 2 };

struct AbsParams {
  bool enabled = true;
  bool true_reference = false;       // "reference": "true" uses the true vehicle speed
  double control_period_s = 0.002;   // controller loop
  double slip_release = 0.15;        // release above this slip
  double slip_reapply = 0.06;        // ... and may reapply below it
  double decel_threshold_mps2 = 12.0;  // wheel circumferential deceleration that starts a hold
  double accel_threshold_mps2 = 10.0;  // +a: a held wheel accelerating faster than this is still recovering
  double release_end_accel_mps2 = -1.0;  // a release ends (hold) once the wheel stops decelerating
  // Second acceleration threshold (+A, Bosch's cycle; 0: off): a held wheel back within accel_high_slip_max of
  // the reference that still accelerates faster than this is under-braked, and the pressure is built up at once.
  double accel_high_threshold_mps2 = 16.0, accel_high_slip_max = 0.01;
  double release_min_dv_mps = 1.0;  // release also needs v_ref - wR above this (low-speed slip is tread rate)
  double ref_decel_max_mps2 = 11.0;  // bounded slope of the reference-speed estimate
  // The slope is learned as well: once the controller has cycled, the estimate never falls faster than
  // ref_decel_factor times the deceleration it has itself followed over about ref_decel_memory_s (on ice, four
  // wheels slipping together would otherwise pull it down at ref_decel_max, ten times the car's deceleration, and
  // the slip they show would vanish). Before the first cycle only ref_decel_max holds: the estimate is learning.
  double ref_decel_factor = 1.5, ref_decel_memory_s = 0.3;
  double ref_accel_max_mps2 = 5.0;
  double min_speed_mps = 1.5;        // control off below this reference speed
  double pulse_apply_s = 0.004, pulse_hold_s = 0.016;  // stepped reapply after the first cycle
  double inlet_area_m2 = 0.45e-6, outlet_area_m2 = 0.5e-6, discharge_coeff = 0.65;
  double accumulator_preload_Pa = 2e5, accumulator_stiffness_Pa_per_m3 = 1e11;
  double accumulator_capacity_m3 = 3e-6;
  double pump_flow_m3_s = 3e-6;      // return pump displacement per circuit
  PerWheel<int> stuck_valve{-1, -1, -1, -1};  // -1 free, else the AbsMode the valve pair is stuck in
  // Split-mu (docs/brakes.md section 5): the rear wheels share the command of the one closer to locking, and
  // once the controller first stops a front wheel's build-up, the other front wheel may exceed that wheel's
  // lock pressure only by a margin that grows at yaw_moment_rate_Pa_per_s.
  bool rear_select_low = true;
  bool yaw_moment_delay = true;
  double yaw_moment_rate_Pa_per_s = 30e5;
};

struct AbsChannel {
  int phase = 0;       // AbsMode of the cycle phase
  int mode = 0;        // valve command after pulsing
  double phase_time = 0;
  int cycles = 0;      // releases in the current control episode (resets below the cut-off speed)
  double omega_prev = 0, accel_mps2 = 0;
};

// Axle coordination state of the split-mu logic.
struct AbsAxleState {
  int low_front = -1;           // the front wheel the controller stopped building up first; -1 before
  double low_lock_Pa = 0;       // its pressure then: the ECU's estimate of the low-mu wheel's lock pressure
  double front_margin_Pa = 0;   // how far above it the other front wheel may build up
};

// The controller's estimate of the vehicle speed: v_mps, and the deceleration it has recently followed.
struct AbsReference {
  double v_mps = -1.0;  // < 0 before the controller wakes
  double decel_mps2 = 0.0;
  bool cycled = false;  // a release in this brake application: the learned slope bounds the estimate
};

// Everything the controller keeps from tick to tick: a plain value (a copy is a checkpoint).
struct AbsController {
  PerWheel<AbsChannel> channel;
  AbsAxleState axle;
  PerWheel<int> valve{};  // valve command after the axle coordination (AbsMode)
  AbsReference ref;
  bool engaged = false;   // a channel has cycled
  long ticks = 0;         // ticks done: the next is at ticks x control_period_s
};

// The reference speed after elapsed_s, following the fastest wheel with a slope bounded by ref_decel_max and, once
// the controller has cycled in this application (ref.cycled), by the deceleration it learned (AbsParams).
void abs_reference_update(const AbsParams& a, AbsReference& ref, double v_candidate, double elapsed_s);
// Nothing learned (a new brake application): the learned deceleration at ref_decel_max / ref_decel_factor, so the
// bound it gives is the physical one, and not cycled.
void abs_reference_restart(const AbsParams& a, AbsReference& ref);

// Slip of eq. (9), 0 when the reference speed is below the control threshold.
double abs_slip(const AbsParams& a, double v_ref, double omega, double radius);

// One controller tick for one wheel: updates the cycle phase and the valve command ch.mode.
void abs_tick(const AbsParams& a, AbsChannel& ch, double v_ref, double omega, double radius, double elapsed_s);

// Wheel speeds the channels control on: with select-low both rear channels get the slower rear wheel.
PerWheel<double> abs_control_speeds(const AbsParams& a, const PerWheel<double>& omega);

// Valve commands from the channels' commands, with the yaw-moment build-up delay on the front axle (judged
// from the wheel pressures, which an ECU's pressure model estimates).
void abs_yaw_moment_delay(const AbsParams& a, const PerWheel<AbsChannel>& ch, const PerWheel<double>& p_wheel_Pa,
                          double v_ref, double elapsed_s, AbsAxleState& axle, PerWheel<int>& valve);

}  // namespace crashsim
