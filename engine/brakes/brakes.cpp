// Brake hydraulics: tandem master cylinder (eqs. 5-6), lines as 1-D compressible flow (eqs. 7-8, first-order
// Godunov scheme for the acoustic system) or lumped, ABS valves, accumulators, return pumps, calipers.
// Derivation and validation: docs/brakes.md.
#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "crashsim/abs.h"
#include "brakes/fluid.h"
#include "brakes/lines.h"
#include "crashsim/brakes.h"

namespace crashsim {

namespace {

constexpr double kStopStiffness = 2e7;  // piston end stops and cage, N/m (penalty, integrated implicitly)
constexpr double kStopDamping = 2e3;    // N s/m
constexpr double kOrificeLinearPa = 1e4;  // below this drop orifice flow becomes linear (smooth at zero)


// Orifice conductance Q / dp for a drop dp: sharp-edged sqrt law, linear near zero.
double orifice_conductance(double cd_area, double rho, double dp) {
  return cd_area * std::sqrt(2.0 / rho) / std::sqrt(std::abs(dp) + kOrificeLinearPa);
}

// Wall friction as a velocity decay rate (1/s): Hagen-Poiseuille below Re 2300, Blasius above.
double friction_rate(double v, double bore, double nu) {
  const double re = std::abs(v) * bore / nu;
  if (re < 2300.0) return 32.0 * nu / (bore * bore);
  return 0.3164 * std::pow(re, -0.25) * std::abs(v) / (2.0 * bore);
}

struct Face {
  double v, pl, pr;
};

// Linear acoustic Riemann problem at a face with an optional quadratic loss dp = beta v|v| (pinch, valve).
// Z = 0 on a side makes it a reservoir at its pressure. Closed faces reflect as walls.
Face face_solve(double pL, double vL, double zL, double pR, double vR, double zR, double beta, bool closed) {
  if (closed) return {0.0, pL + zL * vL, pR - zR * vR};
  const double d = (pL + zL * vL) - (pR - zR * vR);
  const double zs = zL + zR;
  const double v = beta > 0.0 ? 2.0 * d / (zs + std::sqrt(zs * zs + 4.0 * beta * std::abs(d)))  // beta v|v| + zs v = d
                              : d / zs;
  return {v, pL - zL * (v - vL), pR + zR * (v - vR)};
}

double cavity_volume(const BrakeModel& m, const BrakeState& s, int c) {
  const BrakeParams& bp = m.params;
  if (c == 0) return bp.primary_dead_volume_m3 + m.master_area * (bp.primary_stroke_m - (s.x1 - s.x2));
  return bp.secondary_dead_volume_m3 + m.master_area * (bp.secondary_stroke_m - s.x2);
}

bool connected(const BrakeParams& bp, int w) { return !bp.isolated[w]; }

// Lumped lines fold their compression into the cavity node: total "volume" and wall compliance volume.
void cavity_lumps(const BrakeModel& m, const BrakeState& s, int c, double& vol, double& wall) {
  vol = cavity_volume(m, s, c) + m.lumped_volume[c];
  wall = m.lumped_wall[c];
}

// The cavity node's uptake per pascal (volume / mixture modulus), and its pressure for the excess volume it holds:
// constants of the run where its fluid is linear (air-free without line walls: distributed lines); air-free with the
// walls of lumped lines, the liquid's and the walls' compliance volumes added.
double cavity_uptake(const BrakeModel& m, const BrakeState& s, int c, double vol, double wall) {
  const BrakeFluid& f = m.params.fluid;
  if (m.cavity_modulus[c] > 0.0) return vol / m.cavity_modulus[c];
  if (f.air_fraction == 0.0) return vol * m.liquid_compliance + wall;
  return vol / fluid::bulk_modulus(f, wall / vol, s.cav_p[c]);
}
double cavity_pressure(const BrakeModel& m, const BrakeState& s, int c) {
  const BrakeFluid& f = m.params.fluid;
  double vol, wall;
  cavity_lumps(m, s, c, vol, wall);
  if (m.cavity_compliance[c] > 0.0) return fluid::liquid_pressure(f, m.cavity_compliance[c], s.cav_excess[c] / vol);
  if (f.air_fraction == 0.0) return std::max(s.cav_excess[c] / (vol * m.liquid_compliance + wall), fluid::min_gauge(f));
  return fluid::pressure(f, wall / vol, s.cav_excess[c] / vol);
}

// Linear (air-free) pressures p = strain x stiffness, floored. Restrict pointers let the compiler vectorise the
// loop; each cell's arithmetic is the scalar one, so the bits are too.
void linear_pressures(int n, double floor_p, const double* __restrict strain, const double* __restrict stiffness,
                      double* __restrict p) {
  for (int i = 0; i < n; ++i) p[i] = std::max(strain[i] * stiffness[i], floor_p);
}

void update_line_pressures(const BrakeParams& bp, const LineGrid& g, LineState& ls) {
  const double floor_p = fluid::min_gauge(bp.fluid);
  if (bp.fluid.air_fraction <= 0.0) return linear_pressures(g.n, floor_p, ls.strain.data(), g.stiffness.data(), ls.p.data());
  for (int i = 0; i < g.n; ++i) {
    ls.p[i] = fluid::pressure(bp.fluid, g.compliance[i], ls.strain[i]);
    ls.z[i] = std::sqrt(bp.fluid.density_kg_m3 * fluid::bulk_modulus(bp.fluid, g.compliance[i], ls.p[i]));
  }
}

// The start of the next sub-step on the hydraulics' own clock.
double hydraulic_time(const BrakeModel& m, const BrakeState& s) { return static_cast<double>(s.sub_steps) * m.dt_sub; }

bool leaking(const BrakeParams& bp, int c, double t) { return bp.failed_circuit == c && t >= bp.failure_time_s; }
bool prescribing(const BrakeParams& bp, double t) { return bp.prescribed_wheel >= 0 && t >= bp.prescribed_from_s; }

int valve_mode(const BrakeParams& bp, const BrakeState& s, int w) {
  return bp.abs.stuck_valve[w] >= 0 ? bp.abs.stuck_valve[w] : s.abs.valve[w];
}

// The wheel cylinder's pressure per uptake where it is (air-free: the constants of its inverse).
double wheel_stiffness(const BrakeModel& m, const BrakeState& s, int w) {
  const BrakeParams& bp = m.params;
  if (bp.fluid.air_fraction > 0.0) return 1.0 / fluid::caliper_compliance(bp.fluid, bp.calipers[w], s.p_wheel[w]);
  const CaliperInverse& k = m.caliper_inverse[w];
  return k.clearance && s.uptake_m3[w] < k.knee ? k.inv_soft : k.inv_stiff;
}

// A lumped line's outlet flow Q = alpha + beta p_cavity (outlet_coefficients), apply valve open.
void lumped_outlet(const BrakeModel& m, const BrakeState& s, int w, double h, double& alpha, double& beta) {
  const BrakeParams& bp = m.params;
  const LineGrid& g = m.lines[w];
  const double q = s.lines[w].lumped_flow, v = q * g.inv_area;
  const double friction = std::abs(v) < g.turbulent_speed
                              ? g.laminar_rate
                              : friction_rate(v, bp.lines[w].tube_bore_m, bp.fluid.viscosity_m2_s);
  const double resist = g.inertance * friction + g.valve_beta * std::abs(v) * g.inv_area;
  // The wheel cylinder's pressure is implicit in the flow too (with its stiffness at the sub-step's start): the
  // line's LC mode is then stable at any sub-step.
  beta = 1.0 / (g.inertance_rate + resist + h * wheel_stiffness(m, s, w));
  alpha = (g.inertance_rate * q - s.p_wheel[w]) * beta;
}

// Outlet flow of each line at its master-cylinder end as Q = alpha + beta p_cavity (linear in the new cavity
// pressure, so the piston/cavity solve stays implicit).
void outlet_coefficients(const BrakeModel& m, const BrakeState& s, int w, double h, double& alpha, double& beta) {
  const BrakeParams& bp = m.params;
  alpha = beta = 0.0;
  if (!connected(bp, w)) return;
  if (bp.distributed_lines) {
    const LineState& ls = s.lines[w];
    const double z = ls.z[0], area = m.lines[w].area;
    beta = area / z;
    alpha = -area * (ls.p[0] - z * ls.v[0]) / z;
    return;
  }
  if (valve_mode(bp, s, w) != kAbsApply) return;
  lumped_outlet(m, s, w, h, alpha, beta);
}

// Tandem master cylinder over one sub-step, implicit: primary piston with mass, spring, Coulomb stick-slip seal
// friction; massless floating piston; both cavities' flow balance (eq. 6) with the line outflows.
void master_step(const BrakeModel& m, BrakeState& s, double push_N, double h, PerWheel<double>& q_out) {
  const BrakeParams& bp = m.params;
  const double S = m.master_area;
  PerWheel<double> al{}, be{};
  for (int w = 0; w < kWheels; ++w) outlet_coefficients(m, s, w, h, al[w], be[w]);
  std::array<double, 2> a{}, b{}, alpha{}, beta{}, leak_g{};
  for (int c = 0; c < 2; ++c) {
    for (int w = 0; w < kWheels; ++w)
      if (m.circuit_of[w] == c) alpha[c] += al[w], beta[c] += be[w];
    if (leaking(bp, c, hydraulic_time(m, s)))
      leak_g[c] = orifice_conductance(bp.abs.discharge_coeff * bp.leak_area_m2, bp.fluid.density_kg_m3, s.cav_p[c]);
    beta[c] += leak_g[c];
    double vol, wall;
    cavity_lumps(m, s, c, vol, wall);
    const double compliance = cavity_uptake(m, s, c, vol, wall) / h;
    const double strain = s.cav_excess[c] / vol;
    b[c] = S * (1.0 + strain) / (compliance + beta[c]);  // p_c = a + b * (displacement rate)
    a[c] = (compliance * s.cav_p[c] - alpha[c]) / (compliance + beta[c]);
  }
  // Gap element between the pistons (spring, cage, contact) and floating-piston element (spring, stops):
  // force = f0 + f1 * rate; stops are active where the explicit prediction crosses them.
  const double g = s.x1 - s.x2, g_pred = g + h * (s.u1 - s.u2), x2_pred = s.x2 + h * s.u2;
  double G0 = bp.primary_preload_N + bp.primary_spring_N_per_m * g, G1 = bp.primary_spring_N_per_m * h;
  double H0 = bp.secondary_preload_N + bp.secondary_spring_N_per_m * s.x2, H1 = bp.secondary_spring_N_per_m * h;
  const double kh = kStopStiffness * h + kStopDamping;
  if (g_pred < 0.0) G0 += kStopStiffness * g, G1 += kh;
  if (g_pred > bp.primary_stroke_m) G0 += kStopStiffness * (g - bp.primary_stroke_m), G1 += kh;
  if (x2_pred < 0.0) H0 += kStopStiffness * s.x2, H1 += kh;
  if (x2_pred > bp.secondary_stroke_m) H0 += kStopStiffness * (s.x2 - bp.secondary_stroke_m), H1 += kh;
  const double E0 = G0 + S * a[0], E = G1 + S * b[0];
  const double R2 = H0 + S * a[1], D2 = H1 + S * b[1];
  const double mh = bp.piston_mass_kg / h;
  // Stick: u1 = 0 needs this seal force; slip otherwise, against the would-be motion.
  double u1 = 0.0, u2 = (E0 - R2) / (E + D2);
  const double need = mh * s.u1 + push_N - E0 + E * u2;
  if (std::abs(need) > bp.static_friction_N) {
    const double r1 = mh * s.u1 + push_N - E0 - std::copysign(bp.friction_N, need), r2 = E0 - R2;
    const double det = (mh + E) * (E + D2) - E * E;
    u1 = (r1 * (E + D2) + E * r2) / det;
    u2 = ((mh + E) * r2 + E * r1) / det;
  }
  const std::array<double, 2> rate{u1 - u2, u2};
  for (int c = 0; c < 2; ++c) {
    const double p_new = a[c] + b[c] * rate[c];
    double q_total = leak_g[c] * p_new;
    s.leaked_m3 += h * q_total;
    for (int w = 0; w < kWheels; ++w)
      if (m.circuit_of[w] == c) q_out[w] = al[w] + be[w] * p_new, q_total += q_out[w];
    s.cav_excess[c] += h * (S * rate[c] - q_total);
  }
  s.u1 = u1;
  s.u2 = u2;
  s.x1 += h * u1;
  s.x2 += h * u2;
  for (int c = 0; c < 2; ++c) s.cav_p[c] = cavity_pressure(m, s, c);
}

// Low-pressure accumulator: spring-loaded piston; once full it is as stiff as its end stop.
double accumulator_pressure(const AbsParams& a, double volume) {
  const double over = std::max(0.0, volume - a.accumulator_capacity_m3);
  return a.accumulator_preload_Pa + a.accumulator_stiffness_Pa_per_m3 * volume + 1e16 * over;
}

// Release paths of circuit c: wheel cylinders to the low-pressure accumulator, each flow linearised implicitly in
// its wheel's pressure drop, all against the accumulator's pressure at the sub-step's start (a wheel taken after
// another must not see the accumulator the first has just filled, or a mirror-symmetric stop does not stay so).
// A full accumulator takes no more: its piston is at the stop, so the flows shrink to what fits.
void release_circuit(const BrakeModel& m, BrakeState& s, int c, double h) {
  const BrakeParams& bp = m.params;
  const double p_acc = accumulator_pressure(bp.abs, s.accumulator_m3[c]);
  PerWheel<double> q{};
  double total = 0.0;
  for (int w = 0; w < kWheels; ++w) {
    const double dp = s.p_wheel[w] - p_acc;
    if (m.circuit_of[w] != c || valve_mode(bp, s, w) != kAbsRelease || dp <= 0.0) continue;  // check valve
    const double g = orifice_conductance(bp.abs.discharge_coeff * bp.abs.outlet_area_m2, bp.fluid.density_kg_m3, dp);
    const double c_wheel = fluid::caliper_compliance(bp.fluid, bp.calipers[w], s.p_wheel[w]);
    q[w] = g * dp / (1.0 + h * g / c_wheel);
    total += h * q[w];
  }
  if (total <= 0.0) return;
  const double room = std::max(0.0, bp.abs.accumulator_capacity_m3 - s.accumulator_m3[c]);
  const double fits = total > room ? room / total : 1.0;
  for (int w = 0; w < kWheels; ++w) s.uptake_m3[w] -= h * q[w] * fits;
  s.accumulator_m3[c] += total * fits;
}

// Return pump: empties the accumulator back into the circuit (line end for distributed, cavity for lumped).
void pump_step(const BrakeModel& m, BrakeState& s, double h) {
  if (!s.abs.engaged) return;
  const BrakeParams& bp = m.params;
  for (int c = 0; c < 2; ++c) {
    const double q = std::min(bp.abs.pump_flow_m3_s, s.accumulator_m3[c] / h);
    if (q <= 0.0) continue;
    s.accumulator_m3[c] -= h * q;
    if (!bp.distributed_lines || m.pump_outlets[c] == 0) {
      s.cav_excess[c] += h * q;
      continue;
    }
    for (int w = 0; w < kWheels; ++w) {
      if (m.circuit_of[w] != c || !connected(bp, w)) continue;
      const LineGrid& g = m.lines[w];
      s.lines[w].strain[g.n - 1] += h * q / m.pump_outlets[c] * g.inv_volume[g.n - 1];
    }
  }
}

// A face with a pinch loss or beside a cell held at a prescribed pressure (a reservoir: impedance 0).
Face special_face(const LineGrid& g, const LineState& ls, int f, bool held) {
  const int k = held ? g.prescribed_cell : -2;
  const double zl = f - 1 == k ? 0.0 : ls.z[f - 1], zr = f == k ? 0.0 : ls.z[f];
  const bool pinch = f == g.pinch_face;
  return face_solve(ls.p[f - 1], ls.v[f - 1], zl, ls.p[f], ls.v[f], zr, pinch ? g.pinch_beta : 0.0,
                    pinch && g.pinch_closed);
}

// One Godunov sub-step of a distributed line (at Courant 1 the method of characteristics); face 0's flow comes
// from the master solve. Faces and cells in one pass: cell i is updated as soon as face i + 1 is known (the faces
// read only the old cell values of their two sides), from face values held in registers; a face's right cell's
// old values (and its z v) stay in registers as the next face's left cell.
void line_step(const BrakeModel& m, BrakeState& s, int w, double h, double q0) {
  const BrakeParams& bp = m.params;
  const LineGrid& g = m.lines[w];
  LineState& ls = s.lines[w];
  const int n = g.n;
  const bool held = g.prescribed_cell >= 0 && prescribing(bp, hydraulic_time(m, s));
  const int k = g.prescribed_cell;
  const double* p = ls.p.data();
  const double* z = ls.z.data();
  double* v = ls.v.data();
  double* strain = ls.strain.data();
  const double decay = 1.0 / (1.0 + h * g.laminar_rate);
  // Cell i from its faces' flows, the pressures it sees there and its old velocity.
  const auto cell = [&](int i, double flow_l, double flow_r, double pr_l, double pl_r, double v_old) {
    strain[i] += h * (flow_l - flow_r) * g.inv_volume[i];
    const double u = v_old + h * (pr_l - pl_r) * g.inv_rho_dx[i];
    v[i] = std::abs(u) < g.turbulent_speed
               ? u * decay
               : u / (1.0 + h * friction_rate(u, bp.lines[w].tube_bore_m, bp.fluid.viscosity_m2_s));
  };
  // Face 0 is the master end (a wall when the line is isolated).
  double flow_left = q0, pr_left = p[0] + z[0] * (q0 / g.area - v[0]);
  double pc = p[0], zc = z[0], vc = v[0], zvc = zc * vc;  // the old values of the cell left of face f
  for (int f = 1; f < n; ++f) {
    const double pn = p[f], zn = z[f], vn = v[f], zvn = zn * vn;
    double flow_right, pl_right, pr_right;
    if (f == g.pinch_face || (held && f >= k && f <= k + 1)) {
      const Face fc = special_face(g, ls, f, held);
      flow_right = g.area * fc.v, pl_right = fc.pl, pr_right = fc.pr;
    } else {  // the exact linear acoustic Riemann solver
      const double cl = pc + zvc, cr = pn - zvn;
      const double vf = (cl - cr) / (zc + zn);
      flow_right = g.area * vf;
      pl_right = cl - zc * vf;
      pr_right = cr + zn * vf;
    }
    cell(f - 1, flow_left, flow_right, pr_left, pl_right, vc);
    flow_left = flow_right, pr_left = pr_right;
    pc = pn, zc = zn, vc = vn, zvc = zvn;
  }
  // Face n, the inlet valve into the wheel cylinder (a reservoir at the caliper pressure during the sub-step).
  const Face fe = face_solve(pc, vc, zc, s.p_wheel[w], 0.0, 0.0, g.valve_beta, valve_mode(bp, s, w) != kAbsApply);
  ls.valve_flow = g.area * fe.v;
  ls.valve_p = fe.pl;
  cell(n - 1, flow_left, ls.valve_flow, pr_left, ls.valve_p, vc);
  if (held) {
    s.prescribed_m3 += (g.prescribed_strain - strain[k]) / g.inv_volume[k];
    strain[k] = g.prescribed_strain;
  }
  s.uptake_m3[w] += h * ls.valve_flow;
}

void substep(const BrakeModel& m, BrakeState& s, double push_N, double h) {
  const BrakeParams& bp = m.params;
  PerWheel<double> q_out{};
  master_step(m, s, push_N, h, q_out);
  for (int w = 0; w < kWheels; ++w) {
    if (bp.distributed_lines) {
      line_step(m, s, w, h, q_out[w]);
    } else {
      s.lines[w].lumped_flow = q_out[w];
      s.uptake_m3[w] += h * q_out[w];
    }
  }
  for (int c = 0; c < 2; ++c) release_circuit(m, s, c, h);
  pump_step(m, s, h);
  for (int w = 0; w < kWheels; ++w) {
    if (bp.distributed_lines) update_line_pressures(bp, m.lines[w], s.lines[w]);
    s.p_wheel[w] =
        fluid::caliper_pressure(bp.fluid, bp.calipers[w], m.caliper_inverse[w], s.uptake_m3[w], s.p_wheel[w]);
  }
  ++s.sub_steps;
}

// The fastest wheel's circumferential speed: what the controller's reference speed follows.
double fastest_wheel_speed(const BrakeInputs& in, const PerWheel<double>& omega) {
  double fastest = 0.0;
  for (int w = 0; w < kWheels; ++w) fastest = std::max(fastest, omega[w] * in.wheel_radius_m);
  return fastest;
}

double torque_capacity(const Caliper& c, double p) {
  const bool pads_on = p >= c.seal_pressure_Pa || c.pad_clearance_m <= 0.0;
  return pads_on ? 2.0 * c.pad_mu * std::max(0.0, p) * c.piston_area_m2 * c.effective_radius_m : 0.0;
}

// Through a step with ticks within it: the capacity's impulse, and each wheel's spin carried on from the step's
// start for the ticks whose speeds the caller does not know: the tyre and drive torques held, the brake's Coulomb
// friction at the capacity (a wheel it stops stays held until the capacity falls below the other torques).
struct WithinStep {
  PerWheel<double> omega, impulse{}, capacity{}, inv_inertia{}, inertia_rate{};
  PerWheel<bool> held{};
  WithinStep(const BrakeModel& m, const BrakeState& s, const BrakeInputs& in) : omega(in.omega_radps) {
    for (int w = 0; w < kWheels; ++w) {
      held[w] = omega[w] == 0.0;
      capacity[w] = torque_capacity(m.params.calipers[w], s.p_wheel[w]);
      inv_inertia[w] = 1.0 / in.spin_inertia_kgm2[w], inertia_rate[w] = in.spin_inertia_kgm2[w] / m.dt_sub;
    }
  }
  // One hydraulic sub-step (BrakeModel::dt_sub) done.
  void advance(const BrakeModel& m, const BrakeState& s, const BrakeInputs& in) {
    const double h = m.dt_sub;
    for (int w = 0; w < kWheels; ++w) {
      const double after = torque_capacity(m.params.calipers[w], s.p_wheel[w]), cap = 0.5 * (capacity[w] + after);
      capacity[w] = after;
      impulse[w] += cap * h;
      const double T = in.wheel_torque_Nm[w];
      const double stop = held[w] ? T : inertia_rate[w] * omega[w] + T;  // the brake torque that holds it over h
      held[w] = std::abs(stop) <= cap;
      omega[w] = held[w] ? 0.0 : omega[w] + (T - std::copysign(cap, stop)) * inv_inertia[w] * h;
    }
  }
};

// The controller wakes up with the wheels rolling freely: its estimate starts at their speed.
void abs_wake(const BrakeParams& bp, AbsController& c, const BrakeInputs& in) {
  if (c.ref.v_mps >= 0.0) return;
  c.ref.v_mps = bp.abs.true_reference ? in.true_speed_mps : fastest_wheel_speed(in, in.omega_radps);
  abs_reference_restart(bp.abs, c.ref);
  const PerWheel<double> omega = abs_control_speeds(bp.abs, in.omega_radps);
  for (int w = 0; w < kWheels; ++w) c.channel[w].omega_prev = omega[w];
}

// One controller tick (every control period), on the wheel speeds and pressures at it.
void abs_tick_all(const BrakeParams& bp, AbsController& c, const PerWheel<double>& p_wheel, const BrakeInputs& in,
                  const PerWheel<double>& speeds, double period) {
  const AbsParams& a = bp.abs;
  if (a.true_reference)
    c.ref.v_mps = in.true_speed_mps;
  else
    abs_reference_update(a, c.ref, fastest_wheel_speed(in, speeds), period);
  // The deceleration is learned within a brake application; without one the prior is the physical bound (a
  // coasting car's 0.3 m/s^2 would make the first cycles of the next application release far too much).
  if (in.pedal_force_N <= 0.0) abs_reference_restart(a, c.ref);
  if (!a.enabled) {
    c.valve.fill(kAbsApply);
    return;
  }
  const PerWheel<double> omega = abs_control_speeds(a, speeds);
  for (int w = 0; w < kWheels; ++w) {
    abs_tick(a, c.channel[w], c.ref.v_mps, omega[w], in.wheel_radius_m, period);
    c.engaged = c.engaged || c.channel[w].cycles > 0;
    c.ref.cycled = c.ref.cycled || c.channel[w].phase == kAbsRelease;
  }
  abs_yaw_moment_delay(a, c.channel, p_wheel, c.ref.v_mps, period, c.axle, c.valve);
}

// Clock comparisons allow this fraction of a sub-step of round-off (k P against n dt_sub, steps x dt).
constexpr double kClockTolerance = 1e-6;

HydraulicSample sample_of(const BrakeModel& m, const BrakeState& s) {
  const BrakeParams& bp = m.params;
  HydraulicSample h{s.cav_p[0], s.cav_p[1], s.x1, 0.0, 0.0, s.p_wheel};
  const LineGrid& g = m.lines[bp.probe_wheel];
  const LineState& probe = s.lines[bp.probe_wheel];
  if (bp.distributed_lines) {
    h.probe_p = probe.p[g.probe_cell];
    h.probe_v = probe.v[g.probe_cell];
  } else {
    h.probe_p = s.cav_p[m.circuit_of[bp.probe_wheel]];
    h.probe_v = probe.lumped_flow / g.area;
  }
  return h;
}

// The booster's output over a step, the pedal linear from the step's start: holding the start value lagged every
// pressure build-up by dt / 2, so the ABS's first decisions (and every later cycle's phase) moved with dt. A
// sub-step that straddles the step's end takes the ramp's continuation (its midpoint may lie past the end).
struct PushOverStep {
  const BrakeParams& bp;
  double t0, pedal_N, rate_N_per_s;
  double held = push(pedal_N);  // a held pedal (most steps) needs the booster once
  double push(double pedal) const { return booster_output_N(bp, std::max(0.0, pedal) * bp.pedal_ratio); }
  double at(double t) const { return rate_N_per_s == 0.0 ? held : push(pedal_N + rate_N_per_s * (t - t0)); }
};

// Whole sub-steps of the hydraulic clock up to the first boundary at or after t (none if it is there already),
// each with the push at its midpoint; `within` follows them through a step with ticks within it.
void advance_to(const BrakeModel& m, BrakeState& s, const PushOverStep& push, double t, const BrakeInputs& in,
                WithinStep* within) {
  const double until = t - kClockTolerance * m.dt_sub;
  while (static_cast<double>(s.sub_steps) * m.dt_sub < until) {
    if (static_cast<double>(s.sub_steps + 1) * m.dt_sub >= until) s.before = sample_of(m, s);  // the last one
    substep(m, s, push.at((static_cast<double>(s.sub_steps) + 0.5) * m.dt_sub), m.dt_sub);
    if (within) within->advance(m, s, in);
  }
}

// The outputs at time t, between the last two boundaries of the hydraulic clock (linear in time).
void controller_outputs(const BrakeParams& bp, const BrakeState& s, const BrakeInputs& in, BrakeOutputs& out) {
  out.reference_speed_mps = s.abs.ref.v_mps;
  for (int w = 0; w < kWheels; ++w) {
    out.abs_mode[w] = valve_mode(bp, s, w);
    out.slip[w] = abs_slip(bp.abs, s.abs.ref.v_mps, in.omega_radps[w], in.wheel_radius_m);
  }
}

void write_outputs(const BrakeModel& m, const BrakeState& s, const BrakeInputs& in, double t, BrakeOutputs& out) {
  const BrakeParams& bp = m.params;
  const HydraulicSample now = sample_of(m, s);
  const double back = (static_cast<double>(s.sub_steps) * m.dt_sub - t) / m.dt_sub;  // in [0, 1)
  auto at_t = [back](double before, double after) {
    return back <= kClockTolerance ? after : after - back * (after - before);
  };
  out.p_master_Pa = at_t(s.before.p_master, now.p_master);
  out.p_secondary_Pa = at_t(s.before.p_secondary, now.p_secondary);
  out.pedal_travel_m = at_t(s.before.x1, now.x1) * bp.pedal_ratio;
  out.probe_pressure_Pa = at_t(s.before.probe_p, now.probe_p);
  out.probe_velocity_mps = at_t(s.before.probe_v, now.probe_v);
  for (int w = 0; w < kWheels; ++w) {
    const double p = at_t(s.before.p_wheel[w], now.p_wheel[w]);
    out.p_wheel_Pa[w] = p;
    out.torque_capacity_Nm[w] = torque_capacity(bp.calipers[w], p);
  }
  controller_outputs(bp, s, in, out);
}

}  // namespace

void brakes_init(const BrakeModel& m, BrakeState& s) {
  s = BrakeState{};
  for (int w = 0; w < kWheels; ++w) {
    const LineGrid& g = m.lines[w];
    LineState& ls = s.lines[w];
    ls.strain.assign(g.n, 0.0);
    ls.p.assign(g.n, 0.0);
    ls.v.assign(g.n, 0.0);
    ls.z = g.z;
  }
}

void brakes_advance(const BrakeModel& m, BrakeState& s, const BrakeInputs& in, double dt, BrakeOutputs& out,
                    StepTicks* ticks) {
  const BrakeParams& bp = m.params;
  const PushOverStep push{bp, in.t_s, in.pedal_force_N, in.pedal_rate_N_per_s};
  const double end = in.t_s + dt, period = bp.abs.control_period_s, tolerance = kClockTolerance * m.dt_sub;
  abs_wake(bp, s.abs, in);
  // Ticks after the step's start: the wheels' spin carried through it and the capacity's impulse (WithinStep).
  std::optional<WithinStep> within;
  if (brakes_ticks_within(m, s, in.t_s, dt) > 0) within.emplace(m, s, in);
  WithinStep* follow = within ? &*within : nullptr;
  if (ticks) ticks->count = 0;
  // Every tick k P in [t, t + dt): the hydraulics are brought to it (a boundary of their clock), then the
  // valves change there.
  int k = 0;
  for (double tick = static_cast<double>(s.abs.ticks) * period; tick < end - tolerance;
       tick = static_cast<double>(++s.abs.ticks) * period) {
    advance_to(m, s, push, tick, in, follow);
    if (tick <= in.t_s + tolerance) {
      abs_tick_all(bp, s.abs, s.p_wheel, in, in.omega_radps, period);
      continue;
    }
    if (k == kMaxTicksWithinStep) throw std::logic_error("brakes_advance: more ABS ticks within a step than kMaxTicksWithinStep");
    const bool known = ticks && k < ticks->known;
    const PerWheel<double> p_seen = s.p_wheel;
    abs_tick_all(bp, s.abs, s.p_wheel, in, known ? ticks->omega_radps[k] : within->omega, period);
    if (ticks) {
      ticks->offset_s[k] = tick - in.t_s, ticks->p_wheel_Pa[k] = p_seen, ticks->impulse_Nms[k] = within->impulse;
      ticks->valve[k] = s.abs.valve;
      ticks->count = k + 1;
    }
    ++k;
  }
  advance_to(m, s, push, end, in, follow);
  if (ticks && within) ticks->step_impulse_Nms = within->impulse;
  s.t = end;
  write_outputs(m, s, in, end, out);
}

bool brakes_retick(const BrakeModel& m, const BrakeState& start, const BrakeInputs& in, double dt,
                   const StepTicks& ticks, BrakeState& s, BrakeOutputs& out) {
  const BrakeParams& bp = m.params;
  const double period = bp.abs.control_period_s, tolerance = kClockTolerance * m.dt_sub;
  AbsController c = start.abs;
  abs_wake(bp, c, in);
  for (int k = 0; static_cast<double>(c.ticks) * period < in.t_s + dt - tolerance; ++c.ticks) {
    if (static_cast<double>(c.ticks) * period <= in.t_s + tolerance) {  // at the step's start: as before
      abs_tick_all(bp, c, start.p_wheel, in, in.omega_radps, period);
      continue;
    }
    abs_tick_all(bp, c, ticks.p_wheel_Pa[k], in, ticks.omega_radps[k], period);
    if (c.valve != ticks.valve[k++]) return false;
  }
  s.abs = c;
  controller_outputs(bp, s, in, out);
  return true;
}

int brakes_ticks_within(const BrakeModel& m, const BrakeState& s, double t_s, double dt) {
  const double period = m.params.abs.control_period_s, tolerance = kClockTolerance * m.dt_sub;
  int n = 0;
  for (long k = s.abs.ticks; static_cast<double>(k) * period < t_s + dt - tolerance; ++k)
    n += static_cast<double>(k) * period > t_s + tolerance;
  return n;
}

double fluid_volume_stored(const BrakeModel& m, const BrakeState& s) {
  double v = s.cav_excess[0] + s.cav_excess[1] + s.accumulator_m3[0] + s.accumulator_m3[1] + s.leaked_m3 -
             s.prescribed_m3;
  for (int w = 0; w < kWheels; ++w) {
    v += s.uptake_m3[w];
    if (!m.params.distributed_lines) continue;
    const LineState& ls = s.lines[w];
    for (int i = 0; i < m.lines[w].n; ++i) v += ls.strain[i] / m.lines[w].inv_volume[i];
  }
  return v;
}

}  // namespace crashsim
