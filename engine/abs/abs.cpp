#include "crashsim/abs.h"

#include <algorithm>

namespace crashsim {

void abs_reference_update(const AbsParams& a, AbsReference& ref, double v_candidate, double elapsed_s) {
  // A real controller cannot see the vehicle speed: it follows the fastest wheel, but never believes the car
  // decelerates (or accelerates) faster than physics allows, nor, once it has cycled in this brake application,
  // much faster than it has recently fallen; so wheels that slip together do not drag the estimate down.
  const double fall = ref.cycled ? std::min(a.ref_decel_max_mps2, a.ref_decel_factor * ref.decel_mps2) : a.ref_decel_max_mps2;
  const double v = std::clamp(v_candidate, ref.v_mps - fall * elapsed_s, ref.v_mps + a.ref_accel_max_mps2 * elapsed_s);
  const double rate = std::max(0.0, ref.v_mps - v) / elapsed_s;
  ref.decel_mps2 += (rate - ref.decel_mps2) * std::min(1.0, elapsed_s / a.ref_decel_memory_s);
  ref.v_mps = v;
}

void abs_reference_restart(const AbsParams& a, AbsReference& ref) {
  ref.decel_mps2 = a.ref_decel_max_mps2 / a.ref_decel_factor;
  ref.cycled = false;
}

double abs_slip(const AbsParams& a, double v_ref, double omega, double radius) {
  if (v_ref < a.min_speed_mps) return 0.0;
  return 1.0 - omega * radius / v_ref;
}

void abs_tick(const AbsParams& a, AbsChannel& ch, double v_ref, double omega, double radius, double elapsed_s) {
  ch.accel_mps2 = (omega - ch.omega_prev) * radius / elapsed_s;  // circumferential acceleration
  ch.omega_prev = omega;
  ch.phase_time += elapsed_s;
  if (v_ref < a.min_speed_mps) {  // below the cut-off speed the driver brakes directly
    ch.phase = kAbsApply;
    ch.mode = kAbsApply;
    ch.cycles = 0;
    return;
  }
  const double s = abs_slip(a, v_ref, omega, radius);
  const double acc = ch.accel_mps2;
  // At low speed the wheel-speed slip is dominated by the tread's deflection rate (slip = u'/V + u/sigma), not
  // by the force-making slip: a minimum speed difference keeps that ringing from triggering releases.
  const bool slipping = s > a.slip_release && v_ref - omega * radius > a.release_min_dv_mps;
  // +A: a wheel still accelerating hard once back at the reference speed is under-braked (after a release it
  // would otherwise hold through its whole spin-up, 100-130 ms on the lightly loaded rear, issue 15). Only there:
  // a wheel judged against a reference dragged down by four slipping wheels would be reapplied while slipping.
  const bool under_braked =
      a.accel_high_threshold_mps2 > 0.0 && acc > a.accel_high_threshold_mps2 && s < a.accel_high_slip_max;
  auto go = [&ch](int phase) {
    if (phase == kAbsRelease && ch.phase != kAbsRelease) ++ch.cycles;
    ch.phase = phase;
    ch.phase_time = 0;
  };
  switch (ch.phase) {
    case kAbsApply:  // pressure rises until the wheel decelerates too hard or slips too much
      if (slipping) go(kAbsRelease);
      else if (acc < -a.decel_threshold_mps2) go(kAbsHold);
      break;
    case kAbsHold:  // either the wheel recovers (reapply) or keeps slipping (release)
      if (slipping && acc < a.accel_threshold_mps2) go(kAbsRelease);
      else if (under_braked || (acc > -a.decel_threshold_mps2 && acc < a.accel_threshold_mps2)) go(kAbsApply);
      break;
    default:  // release until the wheel stops decelerating (waiting for +a let it overshoot at low speed)
      if (acc > a.release_end_accel_mps2 || s < a.slip_reapply) go(kAbsHold);
      break;
  }
  ch.mode = ch.phase;
  if (ch.phase == kAbsApply && ch.cycles > 0) {
    // Stepped reapply: short apply pulses separated by holds, so pressure approaches the lock limit slowly.
    const double period = a.pulse_apply_s + a.pulse_hold_s;
    const double in_period = ch.phase_time - period * static_cast<double>(static_cast<long>(ch.phase_time / period));
    // Each period a hold first: a re-entered apply starts by holding the pressure the wheel just recovered at
    // (starting with the apply pulse re-locked it at once at low speed, issue 15).
    ch.mode = in_period < a.pulse_hold_s ? kAbsHold : kAbsApply;
  }
}

PerWheel<double> abs_control_speeds(const AbsParams& a, const PerWheel<double>& omega) {
  PerWheel<double> c = omega;
  // Select-low: both rear channels see the slower rear wheel, so they run in step and give both wheels the
  // pressure the low-mu wheel can take (the first one that needs a release releases both).
  if (a.rear_select_low) c[kRL] = c[kRR] = std::min(omega[kRL], omega[kRR]);
  return c;
}

void abs_yaw_moment_delay(const AbsParams& a, const PerWheel<AbsChannel>& ch, const PerWheel<double>& p_wheel_Pa,
                          double v_ref, double elapsed_s, AbsAxleState& axle, PerWheel<int>& valve) {
  for (int w = 0; w < kWheels; ++w) valve[w] = ch[w].mode;
  if (!a.yaw_moment_delay) return;
  if (v_ref < a.min_speed_mps) {  // the control episode is over
    axle = AbsAxleState{};
    return;
  }
  auto controlled = [](const AbsChannel& c) { return c.phase != kAbsApply || c.cycles > 0; };
  if (axle.low_front < 0) {
    // The first front wheel the controller stops building up (hold or release) is the low-mu one; its
    // pressure then is the lock pressure an ECU memorises. Both at once: a homogeneous surface, no delay.
    const bool fl = controlled(ch[kFL]), fr = controlled(ch[kFR]);
    if (fl == fr) return;
    axle.low_front = fl ? kFL : kFR;
    axle.low_lock_Pa = p_wheel_Pa[axle.low_front];
    axle.front_margin_Pa = 0;
  }
  // The high-mu wheel holds while above the low wheel's lock pressure plus the margin, so the braking-force
  // difference (the yaw moment) builds up no faster than the margin grows.
  const int high = axle.low_front == kFL ? kFR : kFL;
  if (valve[high] == kAbsApply && p_wheel_Pa[high] > axle.low_lock_Pa + axle.front_margin_Pa) valve[high] = kAbsHold;
  axle.front_margin_Pa += a.yaw_moment_rate_Pa_per_s * elapsed_s;
}

}  // namespace crashsim
