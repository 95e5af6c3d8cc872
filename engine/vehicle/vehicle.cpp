// The seven-mass vehicle: equations of motion, RK4 step, contact clamping (eq. 4), brake stick.
// Derivation in docs/vehicle.md. Kinematics: the body is a rigid body (CG position, ZYX angles,
// world angular velocity as quasi-velocity); axles and wheel bottom nodes move vertically on their
// own coordinates and horizontally with fixed body points, so the mass matrix has a dense 6x6 body
// block (solved through its 3x3 Schur complement) and a diagonal rest. The horizontal tyre forces act
// at contact points that keep the design wheelbase and track (ContactArm), a CG height below the CG:
// load transfer through the springs.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include <Eigen/LU>

#include "crashsim/vehicle.h"
#include "vehicle/envelope.h"
#include "vehicle/sincos.h"

namespace crashsim {

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat2 = Eigen::Matrix2d;
using Vec2 = Eigen::Vector2d;

// A node within this distance above the road still counts as touching it: RK4 stages between two
// clamped end points see the road curve away by about xi'' dt^2 / 2.
constexpr double kContactTolerance_m = 1e-4;
constexpr double kMaxSpeed_mps = 500.0 * kKmh;
// Below this contact speed the tyre's transient deflections are limited towards the deflections that carry the
// sliding friction: a wheel that slid to a stop keeps only what its sliding patch transmitted, not the sliding
// slip (which would push the stopped car back by a relaxation length) nor the peak (which would push it back by
// the deflection at peak friction: 2 cm fore-aft on dry asphalt; sideways, after a spin, 17 cm with a 6 deg roll).
constexpr double kDeflectionLimitSpeed_mps = 1.5;
// Progression of the end stops' rate, F = k c (1 + (c/c_p)^2): a microcellular jounce bumper's rate rises about
// fivefold (secant) over its last 40 mm (docs/vehicle.md); the bottomed tyre's pinched rubber likewise.
constexpr double kStopProgression_m = 0.02;
constexpr double kRimProgression_m = 0.02;
// Footprint averaging: bisection depth of a window's integral where no element identity proves a piece planar
// (analytic test terrains), and on meshes (every verified piece is exact; the limit only bounds the work).
constexpr int kEnvelopeDepthUnknown = 4, kEnvelopeDepthMesh = 10;
// A wheel's spin/deflection mode is integrated by exponential time differencing (WheelModeStep) where the step
// resolves it coarsely, |lambda| dt above this: there RK4's per-step amplification of the mode (roots near 118
// degrees in the complex plane) is 57 % off the exact one, and RK4 turns unstable at 2.6. Below it RK4 is the
// more accurate of the two (at 5 ms on the bench manoeuvre 0.03 mm against 0.13 mm at the end of the steer).
constexpr double kCoarseMode = 2.0;

int axle_of(int w) { return w / 2; }
double side_of(int w) { return (w % 2 == 0) ? 1.0 : -1.0; }  // +1 left (y+), -1 right


VehicleDerived derive(const VehicleParams& p, double g) {
  VehicleDerived d;
  d.g = g;
  d.L = p.cg_to_front_axle_m + p.cg_to_rear_axle_m;
  d.axle_x = {p.cg_to_front_axle_m, -p.cg_to_rear_axle_m};
  const double h = p.cg_height_m, R = p.wheel_radius_m;
  // Static body weight per corner, then per tyre (plus half the axle).
  const std::array<double, 2> body_corner = {p.body_mass_kg * g * p.cg_to_rear_axle_m / (2 * d.L),
                                             p.body_mass_kg * g * p.cg_to_front_axle_m / (2 * d.L)};
  for (int k = 0; k < 2; ++k) {
    d.half_track[k] = 0.5 * p.track_m[k];
    const double tyre_load = body_corner[k] + 0.5 * p.axle_mass_kg[k] * g;
    d.static_tyre_defl[k] = tyre_load / p.tyre_stiffness_N_per_m;
    // The suspension top sits at axle height R above the road at design ride, so the static spring
    // length (top minus axle end) equals the static tyre deflection.
    d.spring_free_len[k] = d.static_tyre_defl[k] + body_corner[k] / p.spring_N_per_m[k];
    // The chord of the undeflected tyre circle at the static deflection.
    const double dz = d.static_tyre_defl[k];
    d.half_footprint[k] = std::sqrt(std::max(0.0, 2 * R * dz - dz * dz));
    d.s_axle[k] = Vec3(d.axle_x[k], 0, -(h - R));
  }
  for (int w = 0; w < kWheels; ++w) {
    const int k = axle_of(w);
    d.s_node[w] = Vec3(d.axle_x[k], side_of(w) * d.half_track[k], -h);
  }
  d.fz_nominal = p.total_mass_kg() * g / kWheels;
  d.spin_mass_per_load = p.wheel_spin_inertia_kgm2 / (R * R * d.fz_nominal);
  const auto add_point_mass = [&d](double m, const Vec3& s) {
    d.m_h += m;
    d.m_s += m * s;
    d.J_s += m * s * s.transpose();
  };
  for (int k = 0; k < 2; ++k) add_point_mass(p.axle_mass_kg[k], d.s_axle[k]);
  for (int w = 0; w < kWheels; ++w) add_point_mass(p.wheel_mass_kg, d.s_node[w]);
  d.inv_sigma_x = 1.0 / p.relaxation_length_long_m;
  d.inv_sigma_y = 1.0 / p.relaxation_length_m;
  d.inv_wheel_mass = 1.0 / p.wheel_mass_kg;
  d.ax = p.body_mass_kg + d.m_h, d.az = p.body_mass_kg;
  d.inv_ax = 1.0 / d.ax;
  d.inv_az = 1.0 / d.az;
  for (int k = 0; k < 2; ++k) {
    d.inv_axle_mass[k] = 1.0 / p.axle_mass_kg[k];
    d.inv_axle_roll_inertia[k] = 1.0 / p.axle_roll_inertia_kgm2[k];
  }
  // A braking force (F_x < 0) lifts the body at the front and pulls it down at the rear.
  d.jacking_per_fx = {-std::tan(p.brake_support_angle_rad[0]), std::tan(p.brake_support_angle_rad[1])};
  return d;
}

struct Trig {
  double cr, sr, cp, sp, cy, sy;
  Trig(double roll, double pitch, double yaw) {
    const SinCos r = sin_cos(roll), p = sin_cos(pitch), y = sin_cos(yaw);
    cr = r.c, sr = r.s, cp = p.c, sp = p.s, cy = y.c, sy = y.s;
  }
};

// A 3x3 matrix from its rows, as an expression.
inline Mat3 by_rows(double a, double b, double c, double d, double e, double f, double g, double h, double i) {
  Mat3 m;
  m(0, 0) = a, m(0, 1) = b, m(0, 2) = c, m(1, 0) = d, m(1, 1) = e, m(1, 2) = f, m(2, 0) = g, m(2, 1) = h, m(2, 2) = i;
  return m;
}

Mat3 rotation(const Trig& t) {
  const double cr = t.cr, sr = t.sr, cp = t.cp, sp = t.sp, cy = t.cy, sy = t.sy;
  return by_rows(cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
                 sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,   //
                 -sp, cp * sr, cp * cr);
}

// The inverse of a symmetric positive definite 3x3 S (a mass matrix, well conditioned) by its adjugate: one
// division, and independent cofactors rather than a chain of pivots.
Mat3 spd3_inverse(const Mat3& S) {
  const double c00 = S(1, 1) * S(2, 2) - S(1, 2) * S(1, 2), c01 = S(0, 2) * S(1, 2) - S(0, 1) * S(2, 2);
  const double c02 = S(0, 1) * S(1, 2) - S(0, 2) * S(1, 1), c11 = S(0, 0) * S(2, 2) - S(0, 2) * S(0, 2);
  const double c12 = S(0, 1) * S(0, 2) - S(0, 0) * S(1, 2), c22 = S(0, 0) * S(1, 1) - S(0, 1) * S(0, 1);
  const double inv_det = 1.0 / (S(0, 0) * c00 + S(0, 1) * c01 + S(0, 2) * c02);
  return inv_det * by_rows(c00, c01, c02, c01, c11, c12, c02, c12, c22);
}

// The body's 6x6 block of the mass matrix at orientation R, [[A, B], [B^T, D]]: A = diag(m + m_h, m + m_h, m)
// (the point masses move only horizontally), B = -P [m_r]x, D = I_world + the point masses' second moments.
struct BodyBlock {
  Vec3 m_r = Vec3::Zero();            // first moment of the point masses, world
  Mat3 J = Mat3::Zero(), Iw = Mat3::Zero(), B = Mat3::Zero(), D = Mat3::Zero();  // J = sum m r r^T, world
};

// M R^T where the product is known to be symmetric (M = R X with X symmetric): the upper triangle, mirrored.
inline Mat3 symmetric_times_transpose(const Mat3& M, const Mat3& R) {
  const auto e = [&](int i, int j) { return M(i, 0) * R(j, 0) + M(i, 1) * R(j, 1) + M(i, 2) * R(j, 2); };
  const double a = e(0, 0), b = e(0, 1), c = e(0, 2), d = e(1, 1), f = e(1, 2), g = e(2, 2);
  return by_rows(a, b, c, b, d, f, c, f, g);
}

void body_block(const VehicleParams& p, const VehicleDerived& d, const Mat3& R, BodyBlock& b) {
  b.m_r.noalias() = R * d.m_s;
  b.J = symmetric_times_transpose(R * d.J_s, R);
  b.Iw = symmetric_times_transpose(R * p.body_inertia_kgm2.asDiagonal(), R);
  const Vec3& m = b.m_r;
  b.B = by_rows(0, m.z(), -m.y(), -m.z(), 0, m.x(), 0, 0, 0);
  const Mat3& J = b.J;
  b.D = b.Iw + by_rows(J(2, 2), 0, -J(0, 2), 0, J(2, 2), -J(1, 2), -J(0, 2), -J(1, 2), J(0, 0) + J(1, 1));
}

// Everything a derivative evaluation needs besides the state vector.
struct Ctx {
  const VehicleParams& p;
  const VehicleDerived& d;
  const VehicleEnv& env;
  const VehicleInputs& in;
  double dt;
  const PerWheel<bool>& locked;
  std::array<double, 2> steer;  // front left, front right road-wheel angles
  bool frozen_spin = false;     // init: wheel spin and horizontal motion held
  std::array<SinCos, 2> steer_sc{sin_cos(steer[0]), sin_cos(steer[1])};
  PerWheel<double> spin_inertia{wheel_spin_inertia(p, in, 0), wheel_spin_inertia(p, in, 1),
                                wheel_spin_inertia(p, in, 2), wheel_spin_inertia(p, in, 3)};
  PerWheel<double> spin_inertia_per_dt{spin_inertia[0] / dt, spin_inertia[1] / dt, spin_inertia[2] / dt,
                                       spin_inertia[3] / dt};
  PerWheel<double> inv_spin_inertia{1.0 / spin_inertia[0], 1.0 / spin_inertia[1], 1.0 / spin_inertia[2],
                                    1.0 / spin_inertia[3]};
};

// The brake torque that stops a wheel spinning at omega within one step (against the other torques on it).
double stopping_torque(const Ctx& c, int w, double omega, double torque_other) {
  return c.spin_inertia_per_dt[w] * omega + torque_other;
}

struct WheelEval {
  TerrainSample ground;
  Vec3 contact{0, 0, 0};
  double xi_rate = 0, gap = 0, load = 0, normal = 0;
  double fx = 0, fy = 0, vx = 0, vy = 0, tyre_defl = 0, tyre_torque = 0, torque_other = 0, brake = 0;
  double ref_speed = 0, lat_peak = 1;  // contact speed for relaxation; tan(slip angle) at peak
  double spring_len = 0, node_rate = 0;  // suspension length; vertical speed of the bottom node
  bool contact_on = false;
};

struct Eval {
  PerWheel<WheelEval> w;
  PerWheel<TyreCurveMemo>* curves = nullptr;  // the state's cache
  PerWheel<GroundMemo>* grounds = nullptr;    // likewise; none: every query is asked
  BodyBlock body;
  Vec3 accel{0, 0, 0};
  double rail_force = 0, rail_penetration = 0;
  StepStatus status = StepStatus::ok;
  int bad_wheel = -1;
};

using StateIn = StateView<const double>;  // the state a derivative is evaluated at
using Rates = StateView<double>;          // its derivative: each name the rate of its quantity

// Wheel spin with Coulomb brake friction, given the tyre's torque on the wheel. The brake takes what stops the
// wheel within one step, up to its capacity: no chatter at zero speed; a held wheel stays at exactly zero.
void spin(const Ctx& c, int w, double omega, WheelEval& we, const Rates& dq) {
  we.torque_other = we.tyre_torque + c.in.drive_torque_Nm[w];
  const double cap = std::max(0.0, c.in.brake_torque_capacity_Nm[w]);
  if (c.locked[w] || c.frozen_spin) {
    we.brake = -we.torque_other;
    dq.wheel[w].spin = 0;
  } else {
    we.brake = -std::clamp(stopping_torque(c, w, omega, we.torque_other), -cap, cap);
    dq.wheel[w].spin = (we.torque_other + we.brake) * c.inv_spin_inertia[w];
  }
  dq.wheel[w].spin_angle = omega;
}

// The ground the tyre feels (tyre enveloping): the road averaged over the footprint along the wheel's heading.
bool wheel_ground(const Ctx& c, int w, double x, double y, double cyaw, double syaw, TerrainSample& g,
                  GroundMemo* memo) {
  const SinCos st = w < 2 ? c.steer_sc[w] : SinCos{0.0, 1.0};
  const std::array<double, 5> query{x, y, cyaw * st.c - syaw * st.s, syaw * st.c + cyaw * st.s,
                                    c.d.half_footprint[axle_of(w)]};
  if (memo && memo->valid && memo->terrain == c.env.terrain &&
      std::memcmp(memo->query.data(), query.data(), sizeof query) == 0) {
    g = memo->ground;
    return true;
  }
  int front = memo ? memo->front_element : -1;
  if (!footprint_ground(*c.env.terrain, query[0], query[1], query[2], query[3], query[4], kEnvelopeDepthMesh,
                        kEnvelopeDepthUnknown, g, &front))
    return false;
  if (memo) *memo = GroundMemo{query, c.env.terrain, g, true, front};
  return true;
}

// A progressive end stop, F = k c (1 + (c/c_p)^2) for a compression c > 0, and its potential.
double stop_force(double c, double k, double cp) { return c > 0 ? k * c * (1 + c * c / (cp * cp)) : 0.0; }
double stop_energy(double c, double k, double cp) {
  return c > 0 ? k * c * c * (0.5 + 0.25 * c * c / (cp * cp)) : 0.0;
}

// The suspension's end stops at corner w for spring length len (static length = the static tyre deflection, by
// the choice of the free length): the jounce bumper pushes body and axle apart, the rebound stop pulls them
// together. Returns the force on the body (up), and the stops' potential energy in `energy`.
double end_stops(const VehicleParams& p, const VehicleDerived& d, int w, double len, double* energy = nullptr) {
  const int k = axle_of(w);
  const double jounce = d.static_tyre_defl[k] - len - p.jounce_travel_m[k];
  const double rebound = len - d.static_tyre_defl[k] - p.rebound_travel_m[k];
  if (energy)
    *energy = stop_energy(jounce, p.bump_stop_stiffness_N_per_m, kStopProgression_m) +
              stop_energy(rebound, p.rebound_stop_stiffness_N_per_m, kStopProgression_m);
  return stop_force(jounce, p.bump_stop_stiffness_N_per_m, kStopProgression_m) -
         stop_force(rebound, p.rebound_stop_stiffness_N_per_m, kStopProgression_m);
}

// The contact point's horizontal offset from the CG: the point h below the CG along the body's z axis (`drop`: the
// lever of the load transfer) plus the axle's position and half-track turned by the yaw alone (`plan`), so that
// wheelbase and track stay at their design values as the body pitches and rolls. With both in the body frame the
// wheelbase shrank by L (1 - cos theta) in a dive and grew back after the stop, which every held tyre then carried as
// a wind-up of 15-55 % of its load (docs/vehicle.md, "Kinematics" and "After rest").
struct ContactArm {
  Vec3 drop, plan;
  Vec3 offset() const { return Vec3(drop.x() + plan.x(), drop.y() + plan.y(), drop.z()); }
};

ContactArm contact_arm(const VehicleDerived& d, const Mat3& R, const Trig& t, int w) {
  const Vec3& s = d.s_node[w];
  return {s.z() * R.col(2), Vec3(t.cy * s.x() - t.sy * s.y(), t.sy * s.x() + t.cy * s.y(), 0)};
}

// Working values of one derivative evaluation, handed from stage to stage.
struct Work {
  Vec3 pos, v, om;  // CG position, velocity and angular velocity, world
  Trig tr;
  Mat3 R, AinvB, S_inv;  // body to world; the body block's A^-1 B and Schur complement inverse
  Vec6 Q = Vec6::Zero();                 // generalized forces on the body's (v, w)
  std::array<double, 2> q_az{}, q_ar{};  // on each axle's height and roll angle
  PerWheel<Vec3> r_node, r_top;          // wheel node's body point and suspension top (a wheel radius above), world
  PerWheel<ContactArm> arm;              // where the tyre's horizontal force acts
  PerWheel<Vec3> vh;                     // horizontal velocity of the contact point
  PerWheel<double> z_end, z_end_rate, len_rate{};  // axle end under the wheel; suspension length rate
  PerWheel<Vec3> e1, e2;                 // wheel frame on the road's tangent plane
  PerWheel<double> Ft{}, rr{};           // tyre radial force; rolling resistance per unit load
  PerWheel<TyreSlip> ts;
  PerWheel<const TyreCurves*> curves{};
  Vec3 yaw_gain;    // d(yaw)/dt = yaw_gain . om
  double yaw_rate;  // d(yaw)/dt
  explicit Work(const StateIn& q)
      : pos(q.body.position()), v(q.body.velocity()), om(q.body.angular_velocity()),
        tr(q.body.roll, q.body.pitch, q.body.yaw), R(rotation(tr)),
        yaw_gain(tr.sp / tr.cp * tr.cy, tr.sp / tr.cp * tr.sy, 1.0), yaw_rate(yaw_gain.dot(om)) {}
  void add_force(const Vec3& F, const Vec3& r) {
    Q.head<3>() += F;
    Q.tail<3>() += r.cross(F);
  }
  // A horizontal force at a contact point: the yaw moment of `plan` works through the yaw rate, which is
  // yaw_gain . w (ZYX angles: yaw' = w_z + tan(pitch) (cos(yaw) w_x + sin(yaw) w_y)).
  void add_tyre_force(const Vec3& F, const ContactArm& arm) {
    add_force(F, arm.drop);
    Q.tail<3>() += (arm.plan.x() * F.y() - arm.plan.y() * F.x()) * yaw_gain;
  }
};

// The body block at the pose, and the body's own inertial forces: gravity, gyroscopic, and the velocity-product
// forces of the horizontally moving point masses.
void body_inertia(const Ctx& c, Work& k, Eval& ev) {
  body_block(c.p, c.d, k.R, ev.body);
  const BodyBlock& bb = ev.body;
  // The body block is solved through its 3x3 Schur complement S = D - B^T A^-1 B (symmetric positive definite
  // like M); row 2 of B is zero, so A^-1 B needs only the horizontal mass. S depends on the pose alone, so its
  // inverse is formed here, while the wheels are still being evaluated.
  k.AinvB = bb.B * c.d.inv_ax;
  k.S_inv = spd3_inverse(bb.D - bb.B.transpose() * k.AinvB);
  const Vec3& om = k.om;
  k.Q.tail<3>() = -om.cross(bb.Iw * om);
  k.Q[2] = -c.p.body_mass_kg * c.d.g;
  // The point masses' velocity is P (v + w x r) with P the horizontal projection, so each feels
  // -m P (w x (w x r)) = -m P (w (w.r) - r |w|^2) at r; summed over the points with the moments m_r and J.
  const double w2 = om.squaredNorm();
  Vec3 Fc = om.dot(bb.m_r) * om - w2 * bb.m_r;
  Fc.z() = 0;
  k.Q.head<3>() -= Fc;
  k.Q.tail<3>() -= (bb.J * om).cross(Vec3(om.x(), om.y(), 0)) + w2 * Vec3(bb.J(1, 2), -bb.J(0, 2), 0);
}

// The vertical force (0, 0, f) on the body at corner w's suspension top (with its moment about the CG) and -f on
// the axle's end.
void vertical_pair(const VehicleDerived& d, int w, double f, Work& k) {
  const int a = axle_of(w);
  k.Q[2] += f;
  k.Q[3] += k.r_top[w].y() * f;
  k.Q[4] -= k.r_top[w].x() * f;
  k.q_az[a] -= f;
  k.q_ar[a] -= side_of(w) * d.half_track[a] * f;
}

// Springs, dampers, anti-roll bars and end stops between the body and the axle ends.
void suspension(const Ctx& c, const StateIn& q, Work& k, Eval& ev) {
  const VehicleParams& p = c.p;
  const VehicleDerived& d = c.d;
  std::array<double, 2> len_diff{};
  for (int w = 0; w < kWheels; ++w) {
    const int a = axle_of(w);
    const double s = side_of(w), ht = d.half_track[a];
    k.r_node[w] = k.R * d.s_node[w];
    k.r_top[w] = k.r_node[w] + p.wheel_radius_m * k.R.col(2);
    const Vec3& ra = k.r_top[w];
    const double z_top = k.pos.z() + ra.z(), z_top_rate = k.v.z() + (k.om.x() * ra.y() - k.om.y() * ra.x());
    k.z_end[w] = q.axle[a].z + s * ht * q.axle[a].roll;
    k.z_end_rate[w] = q.axle[a].z_rate + s * ht * q.axle[a].roll_rate;
    ev.w[w].spring_len = z_top - k.z_end[w];
    k.len_rate[w] = z_top_rate - k.z_end_rate[w];
    len_diff[a] += s * ev.w[w].spring_len;
  }
  for (int w = 0; w < kWheels; ++w) {
    const int a = axle_of(w);
    const double s = side_of(w), ht = d.half_track[a];
    // Anti-roll bar: U = k_ar/2 * (relative roll)^2 with relative roll = (L_left - L_right) / track.
    const double rel_roll = len_diff[a] / (2 * ht);
    const double f = p.spring_N_per_m[a] * (d.spring_free_len[a] - ev.w[w].spring_len) -
                     p.damper_Ns_per_m[a] * k.len_rate[w] - s * p.antiroll_Nm_per_rad[a] * rel_roll / (2 * ht) +
                     end_stops(p, d, w, ev.w[w].spring_len);
    vertical_pair(c.d, w, f, k);
  }
}

// The wheels in passes (ground, radial tyre and contact, slip, forces): each pass has four independent chains of
// divisions and square roots that the processor overlaps.
bool wheel_grounds(const Ctx& c, const StateIn& q, Work& k, Eval& ev) {
  for (int w = 0; w < kWheels; ++w) {
    k.arm[w] = contact_arm(c.d, k.R, k.tr, w);
    const Vec3 rn = k.arm[w].offset();
    WheelEval& we = ev.w[w];
    if (!wheel_ground(c, w, k.pos.x() + rn.x(), k.pos.y() + rn.y(), k.tr.cy, k.tr.sy, we.ground,
                      ev.grounds ? &(*ev.grounds)[w] : nullptr)) {
      we.contact = Vec3(k.pos.x() + rn.x(), k.pos.y() + rn.y(), q.wheel[w].node_z);
      ev.bad_wheel = w;
      return false;
    }
  }
  return true;
}

// The tyre's radial Kelvin-Voigt element between axle end and bottom node, and contact (eq. 4).
void tyre_radial(const Ctx& c, const StateIn& q, Work& k, Eval& ev, const Rates& dq) {
  const VehicleParams& p = c.p;
  for (int w = 0; w < kWheels; ++w) {
    WheelEval& we = ev.w[w];
    const int a = axle_of(w);
    const double s = side_of(w), ht = c.d.half_track[a];
    const ContactArm& arm = k.arm[w];
    const Vec3 rn = arm.offset();
    const Vec3& n = we.ground.normal;
    Vec3& vh = k.vh[w];
    vh = k.v + k.om.cross(arm.drop) + k.yaw_rate * Vec3(-arm.plan.y(), arm.plan.x(), 0);
    vh.z() = 0;
    we.xi_rate = -(n.x() * vh.x() + n.y() * vh.y()) / n.z();
    we.gap = q.wheel[w].node_z - we.ground.z;
    // Compression positive.
    double zn = 0;
    const auto tyre = [&](double z, double z_rate) {
      zn = z, we.node_rate = z_rate;
      we.tyre_defl = p.wheel_radius_m - (k.z_end[w] - zn);
      // Beyond the rim contact deflection the rim flange pinches the tyre against the road: a stiff spring.
      k.Ft[w] = p.tyre_stiffness_N_per_m * we.tyre_defl + p.tyre_damping_Ns_per_m * (z_rate - k.z_end_rate[w]) +
                stop_force(we.tyre_defl - p.rim_contact_deflection_m, p.rim_stiffness_N_per_m, kRimProgression_m);
      we.load = k.Ft[w] + p.wheel_mass_kg * c.d.g;  // what the road must carry to hold the node (eq. 4)
    };
    // eq. (4): a node on the road (within the tolerance) is the road point, z_c = xi and z_c' = xi'; it stays
    // there while the road has to push. Otherwise it moves freely from its own coordinates.
    we.contact_on = false;
    if (we.gap <= kContactTolerance_m) {
      tyre(we.ground.z, we.xi_rate);
      we.contact_on = we.load > 0;
    }
    if (!we.contact_on) tyre(q.wheel[w].node_z, q.wheel[w].node_rate);
    k.q_az[a] += k.Ft[w];
    k.q_ar[a] += s * ht * k.Ft[w];
    we.contact = Vec3(k.pos.x() + rn.x(), k.pos.y() + rn.y(), zn);
    dq.wheel[w].node_z = we.node_rate;
  }
}

// The wheel frame on the road's tangent plane, the contact velocity in it and the transient slip.
void wheel_slip(const Ctx& c, const StateIn& q, Work& k, Eval& ev, const Rates& dq) {
  const VehicleParams& p = c.p;
  const double cyaw = k.tr.cy, syaw = k.tr.sy;
  for (int w = 0; w < kWheels; ++w) {
    WheelEval& we = ev.w[w];
    const Vec3& n = we.ground.normal;
    const Vec3& vh = k.vh[w];
    const SinCos st = w < 2 ? c.steer_sc[w] : SinCos{0.0, 1.0};
    const Vec3 eh(cyaw * st.c - syaw * st.s, syaw * st.c + cyaw * st.s, 0);  // heading yaw + steer
    const Vec3 t = eh - eh.dot(n) * n, tn = n.cross(t);  // along and across the wheel, unnormalised
    const Vec3 vc(vh.x(), vh.y(), we.xi_rate);             // contact point velocity along the road
    const double inv_t = 1.0 / t.norm(), vt = vc.dot(t), vn = vc.dot(tn);
    k.e1[w] = inv_t * t;
    k.e2[w] = inv_t * tn;
    we.vx = inv_t * vt;
    we.vy = inv_t * vn;
    const double omega_R = q.wheel[w].spin * p.wheel_radius_m;
    const double slip_vx = we.vx - omega_R;
    we.ref_speed = std::max(inv_t * std::sqrt(vt * vt + vn * vn), std::abs(omega_R));
    // Transient slip: first-order deflections, steady state deflection = sigma * slip.
    TyreSlip& ts = k.ts[w];
    ts.slip_long = q.wheel[w].defl_long * c.d.inv_sigma_x;
    ts.tan_slip_angle = q.wheel[w].defl_lat * c.d.inv_sigma_y;
    ts.slip_vel_long = slip_vx;
    ts.slip_vel_lat = we.vy;
    ts.ref_speed = we.ref_speed;
    TyreCurveMemo& memo = (*ev.curves)[w];
    k.curves[w] = &memo.get(we.ground.friction);
    const TyreCurveMemo::Constants& tc = memo.constants(p.relaxation_length_long_m, c.d.spin_mass_per_load, c.d.g);
    ts.carcass_damping = tc.carcass_damping;
    ts.standstill_long = tc.standstill_long;
    ts.defl_rate_long = deflection_rate_long(*k.curves[w], slip_vx, we.ref_speed, ts.slip_long, ts.carcass_damping);
    dq.wheel[w].defl_long = ts.defl_rate_long;
    dq.wheel[w].defl_lat = we.vy - we.ref_speed * ts.tan_slip_angle;
    const double ca = cornering_stiffness_per_load(p.cornering_stiffness_per_load, p.load_sensitivity, std::max(we.load, 0.0),
                                                   c.d.fz_nominal);
    we.lat_peak = lateral_peak_slip(*k.curves[w], ca);
    // Rolling resistance with a smooth sign (0.1 m/s wide): no force at rest, so no creep.
    k.rr[w] = -p.rolling_resistance * we.vx / std::sqrt(we.vx * we.vx + 0.01);
  }
}

// Tyre forces, the road's reaction on the body and on the nodes, and the wheels' spin.
void tyre_loads(const Ctx& c, const StateIn& q, Work& k, Eval& ev, const Rates& dq) {
  const VehicleParams& p = c.p;
  PerWheel<TyreCoeffs> tc;
  for (int w = 0; w < kWheels; ++w)
    tc[w] = tyre_coefficients(*k.curves[w], k.ts[w], ev.w[w].lat_peak, p.relaxation_length_long_m,
                              p.relaxation_length_m, c.d.g);
  for (int w = 0; w < kWheels; ++w) {
    WheelEval& we = ev.w[w];
    const Vec3& n = we.ground.normal;
    we.normal = we.fx = we.fy = 0;
    if (we.contact_on) {
      const double fxt = tc[w].fx + k.rr[w], fy = tc[w].fy;
      // Vertical balance of the node: N (n_z + tangential z-part) = load.
      we.normal = we.load / (n.z() + fxt * k.e1[w].z() + fy * k.e2[w].z());
      we.fx = we.normal * tc[w].fx;
      we.fy = we.normal * fy;
      // Anti-dive and anti-lift: the wheel carrier's linkage, which reacts the brake, carries this vertical share.
      vertical_pair(c.d, w, c.d.jacking_per_fx[axle_of(w)] * we.fx, k);
      Vec3 Fr = we.normal * (n + fxt * k.e1[w] + fy * k.e2[w]);
      Fr.z() = 0;  // the vertical part is the constraint reaction on the node itself
      k.add_tyre_force(Fr, k.arm[w]);
      dq.wheel[w].node_rate = 0;
    } else {
      dq.wheel[w].node_rate = -k.Ft[w] * c.d.inv_wheel_mass - c.d.g;
    }
    we.tyre_torque = -we.fx * p.wheel_radius_m;
    spin(c, w, q.wheel[w].spin, we, dq);
  }
}

// Guardrails (point forces from BodyContact) and air drag at the CG.
void external_forces(const Ctx& c, Work& k, Eval& ev) {
  if (c.env.contact) {
    BodyPose pose{k.pos, k.R};
    BodyTwist twist{k.v, k.om};
    ContactForces cf;
    c.env.contact->forces(pose, twist, cf);
    for (int i = 0; i < cf.count; ++i) k.add_force(cf.f[i].force, cf.f[i].point - k.pos);
    ev.rail_force = cf.total_normal_force_N;
    ev.rail_penetration = cf.max_penetration_m;
  }
  k.add_force(-0.5 * c.env.air_density_kg_m3 * c.p.drag_area_m2 * k.v.norm() * k.v, Vec3::Zero());
}

// [M] u' = Q for the body (through the Schur complement) and the axles; the coordinates' rates.
void accelerations(const Ctx& c, const StateIn& q, const Work& k, Eval& ev, const Rates& dq) {
  const VehicleDerived& d = c.d;
  const BodyBlock& bb = ev.body;
  const Vec3 Qv = k.Q.head<3>(), Qw = k.Q.tail<3>();
  const Vec3 Ainv_Qv(Qv.x() * d.inv_ax, Qv.y() * d.inv_ax, Qv.z() * d.inv_az);
  const Vec3 alpha = k.S_inv * (Qw - bb.B.transpose() * Ainv_Qv);
  const Vec3 acc = Ainv_Qv - k.AinvB * alpha;
  dq.body.position() = k.v;
  const Vec3 angle_rates = euler_rates(k.tr.cy, k.tr.sy, k.tr.cp, k.tr.sp, k.om);
  dq.body.roll = angle_rates[0];
  dq.body.pitch = angle_rates[1];
  dq.body.yaw = angle_rates[2];
  dq.body.velocity() = acc;
  dq.body.angular_velocity() = alpha;
  for (int a = 0; a < 2; ++a) {
    dq.axle[a].z = q.axle[a].z_rate;
    dq.axle[a].roll = q.axle[a].roll_rate;
    dq.axle[a].z_rate = k.q_az[a] * d.inv_axle_mass[a] - d.g;
    dq.axle[a].roll_rate = k.q_ar[a] * d.inv_axle_roll_inertia[a];
  }
  ev.accel = acc;
}

// dx/dt at x. Fills ev (forces, contact). Returns no_ground when a wheel has no terrain.
StepStatus derivative(const Ctx& c, const StateVector& x, StateVector& dx, Eval& ev) {
  const StateIn q = state_view(x);
  const Rates dq = state_view(dx);
  Work k(q);
  body_inertia(c, k, ev);
  suspension(c, q, k, ev);
  if (!wheel_grounds(c, q, k, ev)) return StepStatus::no_ground;
  tyre_radial(c, q, k, ev, dq);
  wheel_slip(c, q, k, ev, dq);
  tyre_loads(c, q, k, ev, dq);
  external_forces(c, k, ev);
  accelerations(c, q, k, ev, dq);
  return StepStatus::ok;
}

// Kinetic + potential + elastic energy at x, from the evaluation there (conservation tests).
double mechanical_energy(const VehicleParams& p, const VehicleDerived& d, const StateVector& x, const Eval& ev) {
  const StateIn q = state_view(x);
  const BodyBlock& bb = ev.body;
  const Vec3 pos = q.body.position(), v = q.body.velocity(), om = q.body.angular_velocity();
  double ke = 0.5 * (d.ax * (v.x() * v.x() + v.y() * v.y()) + d.az * v.z() * v.z() + om.dot(bb.D * om)) +
              v.dot(bb.B * om);
  double pe = p.body_mass_kg * d.g * pos.z(), elastic = 0;
  for (int k = 0; k < 2; ++k) {
    const double vz = q.axle[k].z_rate, vr = q.axle[k].roll_rate;
    ke += 0.5 * p.axle_mass_kg[k] * vz * vz + 0.5 * p.axle_roll_inertia_kgm2[k] * vr * vr;
    pe += p.axle_mass_kg[k] * d.g * q.axle[k].z;
    const double rel_roll = (ev.w[2 * k].spring_len - ev.w[2 * k + 1].spring_len) / p.track_m[k];
    elastic += 0.5 * p.antiroll_Nm_per_rad[k] * rel_roll * rel_roll;
  }
  for (int w = 0; w < kWheels; ++w) {
    const WheelEval& we = ev.w[w];
    const double spring = d.spring_free_len[axle_of(w)] - we.spring_len, spin_rate = q.wheel[w].spin;
    double stops = 0;
    end_stops(p, d, w, we.spring_len, &stops);
    elastic += 0.5 * p.spring_N_per_m[axle_of(w)] * spring * spring +
               0.5 * p.tyre_stiffness_N_per_m * we.tyre_defl * we.tyre_defl + stops +
               stop_energy(we.tyre_defl - p.rim_contact_deflection_m, p.rim_stiffness_N_per_m, kRimProgression_m);
    pe += p.wheel_mass_kg * d.g * we.contact.z();
    ke += 0.5 * p.wheel_mass_kg * we.node_rate * we.node_rate + 0.5 * p.wheel_spin_inertia_kgm2 * spin_rate * spin_rate;
  }
  return ke + pe + elastic;
}

Ctx make_ctx(const VehicleParams& p, const VehicleDerived& d, const VehicleEnv& env, const VehicleInputs& in,
             double dt, const PerWheel<bool>& locked) {
  const auto st = ackermann_angles(p, in.steering_wheel_rad);
  return Ctx{p, d, env, in, dt, locked, st, false};
}

template <class... A>
void say(VehicleOutputs& out, const char* fmt, A... a) {
  std::snprintf(out.diagnostic.data(), out.diagnostic.size(), fmt, a...);
}

void fill_outputs(const Ctx& c, const VehicleState& s, const Eval& ev, VehicleOutputs& out) {
  const StateIn q = state_view(s.x);
  out.position = q.body.position();
  out.roll_rad = q.body.roll;
  out.pitch_rad = q.body.pitch;
  out.yaw_rad = q.body.yaw;
  out.velocity_world = q.body.velocity();
  const SinCos yaw = sin_cos(q.body.yaw);
  const double cy = yaw.c, sy = yaw.s;
  const Vec3& v = out.velocity_world;
  out.vx_mps = cy * v.x() + sy * v.y();
  out.vy_mps = -sy * v.x() + cy * v.y();
  out.speed_mps = v.norm();
  out.accel_body = Vec3(cy * ev.accel.x() + sy * ev.accel.y(), -sy * ev.accel.x() + cy * ev.accel.y(), ev.accel.z());
  out.yaw_rate_radps = q.body.wz;
  out.contact_force_N = ev.rail_force;
  out.contact_penetration_m = ev.rail_penetration;
  out.energy_J = mechanical_energy(c.p, c.d, s.x, ev);
  for (int w = 0; w < kWheels; ++w) {
    const WheelEval& we = ev.w[w];
    WheelOutputs& o = out.wheels[w];
    o.omega_radps = q.wheel[w].spin;
    const double roll_speed = o.omega_radps * c.p.wheel_radius_m;
    // eq. (9) while braking; bounded in [-1, 1] when spinning and defined at rest.
    o.slip = (we.vx - roll_speed) / std::max({std::abs(we.vx), std::abs(roll_speed), 0.1});
    o.slip_angle_rad = std::atan2(we.vy, std::abs(we.vx));
    o.fz_N = we.normal;
    o.fx_N = we.fx;
    o.fy_N = we.fy;
    o.mu = we.normal > 0 ? std::sqrt(we.fx * we.fx + we.fy * we.fy) / we.normal : 0.0;
    o.zc_m = q.wheel[w].node_z;
    o.x_m = we.contact.x();
    o.y_m = we.contact.y();
    o.steer_rad = w < 2 ? c.steer[w] : 0.0;
    o.brake_torque_Nm = we.brake;
    o.wheel_torque_Nm = we.torque_other;
    o.in_contact = we.contact_on;
    o.on_mesh = we.ground.on_mesh;
    o.rim_contact = we.tyre_defl > c.p.rim_contact_deflection_m;
    o.tyre_deflection_m = we.tyre_defl;
    o.spring_compression_m = c.d.static_tyre_defl[axle_of(w)] - we.spring_len;
  }
}

StepStatus check(const VehicleParams& p, double t_s, const VehicleState& s, const Eval& ev, VehicleOutputs& out) {
  for (int i = 0; i < s.x.size(); ++i)
    if (!std::isfinite(s.x[i])) {
      say(out, "diverged at t=%.4f s: state[%d] is not finite", t_s, i);
      return StepStatus::diverged;
    }
  // Physical limits (end stops, rim contact) bound the deflections; a deflection or penetration as large as the
  // wheel radius (the road above the hub) is a numerical failure.
  for (int w = 0; w < kWheels; ++w)
    if (ev.w[w].tyre_defl > p.wheel_radius_m || ev.w[w].gap < -p.wheel_radius_m) {
      say(out, "diverged at t=%.4f s: wheel %s sunk %.3f m (tyre deflection %.3f m)", t_s, kWheelNames[w],
          -ev.w[w].gap, ev.w[w].tyre_defl);
      return StepStatus::diverged;
    }
  const double speed = state_view(s.x).body.velocity().norm();
  if (speed > kMaxSpeed_mps) {
    say(out, "diverged at t=%.4f s: body speed %.1f km/h above 500 km/h", t_s, speed * kKmhPerMps);
    return StepStatus::diverged;
  }
  return StepStatus::ok;
}

// The step is not taken; the outputs say which wheel found no ground, and where.
StepStatus report_no_ground(double t_s, const Eval& ev, VehicleOutputs& out) {
  const int w = ev.bad_wheel;
  out.wheels[w].x_m = ev.w[w].contact.x(), out.wheels[w].y_m = ev.w[w].contact.y();
  out.wheels[w].on_mesh = false;
  say(out, "t=%.4f s: no ground under wheel %s at (%.2f, %.2f) m", t_s, kWheelNames[w], ev.w[w].contact.x(),
      ev.w[w].contact.y());
  return StepStatus::no_ground;
}

// A free wheel's spin and fore-aft deflection (rows and columns: spin rate, deflection) linearised at state x
// from its evaluation there: u' = (V_sx - V_r u / sigma) / D (deflection_rate_long) and I Omega' = -R N f_x(u, u'),
// f_x's rates from the tyre. The wheel/tread mode: at free rolling on dry asphalt about -140 +- 264i s^-1 (compact
// car, front), so RK4 resolves it at 2 ms (|lambda| dt 0.6) and turns unstable beyond about 8.7 ms.
PerWheel<Mat2> wheel_modes(const Ctx& c, const StateVector& x, const Eval& ev) {
  const VehicleDerived& d = c.d;
  const double R = c.p.wheel_radius_m, X = kCoarseMode / c.dt;
  PerWheel<Mat2> modes;
  for (int w = 0; w < kWheels; ++w) {
    const WheelEval& we = ev.w[w];
    modes[w].setZero();
    if (!we.contact_on || !(we.normal > 0)) continue;
    TyreCurveMemo& memo = (*ev.curves)[w];
    const TyreCurves& curves = memo.get(we.ground.friction);
    const double cd = memo.constants(c.p.relaxation_length_long_m, d.spin_mass_per_load, d.g).carcass_damping;
    const double torque = -R * we.normal * c.inv_spin_inertia[w];  // spin acceleration per unit f_x
    // u' per unit slip velocity: deflection_rate_long's 1 / D.
    const double inv_D = deflection_rate_long(curves, 1.0, we.ref_speed, 0.0, cd);
    const double du_dspin = -R * inv_D, du_du = -we.ref_speed * d.inv_sigma_x * inv_D;
    // |lambda| <= max(sqrt(det), 2 |m|), and the entries' signs are fixed: |m| and det grow with |A_00| <= |torque| c R
    // / D and |A_01| <= |torque| C_k / sigma, the rates' values at zero slip (the curve's slope falls towards the
    // peak). Where even that bound is finely resolved, WheelModeStep leaves the wheel to RK4 and the curve need not
    // be evaluated.
    const double k0 = slip_stiffness_per_load(curves) * d.inv_sigma_x;
    const double a00 = -torque * cd * -du_dspin, a01 = -torque * k0;  // magnitudes
    const double m0 = 0.5 * (a00 - du_du), det0 = a00 * -du_du + a01 * -du_dspin;
    if (std::max(det0, 4 * m0 * m0) <= X * X) continue;
    TyreSlip ts;
    ts.slip_long = x[vs::kDeflLong + w] * d.inv_sigma_x;
    ts.tan_slip_angle = x[vs::kDeflLat + w] * d.inv_sigma_y;
    ts.ref_speed = we.ref_speed;
    ts.carcass_damping = cd;
    const TyreLongRates r = tyre_long_rates(curves, ts, we.lat_peak);
    if (r.per_slip == 0) continue;  // at or past the peak, or slow: no fast oscillation
    modes[w] << torque * r.per_defl_rate * du_dspin,
        torque * (r.per_slip * d.inv_sigma_x + r.per_defl_rate * du_du), du_dspin, du_du;
  }
  return modes;
}

using Cplx = std::complex<double>;
Cplx exp_c(Cplx z) {  // own sine and cosine: the same bits with and without FMA (sincos.h)
  const SinCos sc = sin_cos(z.imag());
  return std::exp(z.real()) * Cplx(sc.c, sc.s);
}

Vec2 fast(const StateVector& x, int w) { return {x[vs::kSpinRate + w], x[vs::kDeflLong + w]}; }
void set_fast(StateVector& x, int w, const Vec2& v) { x[vs::kSpinRate + w] = v.x(), x[vs::kDeflLong + w] = v.y(); }

// Exponential time differencing RK4 (Cox & Matthews, J. Comput. Phys. 176 (2002) 430-455, eqs. 26-29) on the wheel
// modes the step resolves coarsely: with a mode's linear part A held over the step, d = y - x the change over it and
// n = f - A d the remainder, the stages are a = h/2 P n1, b = h/2 P n2, c = E a + h/2 P (2 n3 - n1) (E = exp(A h/2),
// P = phi1(A h/2)) and d' = h (F1 n1 + 2 F2 (n2 + n3) + F3 n4), F the Cox-Matthews weights of A h. The linear mode
// and a constant forcing of it are integrated exactly (an integrating factor alone, Lawson's, puts the forcing's
// quasi-static response through RK4's quadrature: 10 times RK4's error at 5 ms here). Fourth order classically
// (lower for stiff problems, Hochbruck & Ostermann 2005); for A -> 0 it is RK4, whose stage times it keeps (the
// other rows are RK4's).
class WheelModeStep {
 public:
  // Wheels that are free (not held, the brake not stopping them within the step), resolved coarsely, and with
  // distinct roots (a critically damped mode's divided differences are ill-conditioned: RK4 takes it).
  WheelModeStep(const Ctx& c, const VehicleState& s, const Eval& ev, const PerWheel<Mat2>& modes) : h_(c.dt) {
    for (int w = 0; w < kWheels; ++w) {
      const Mat2& A = modes[w];
      if (s.locked[w] || A.isZero(0.0)) continue;
      const double cap = std::max(0.0, c.in.brake_torque_capacity_Nm[w]);
      if (cap > 0 && std::abs(stopping_torque(c, w, s.x[vs::kSpinRate + w], ev.w[w].torque_other)) <= cap) continue;
      const double m = 0.5 * A.trace();
      const Cplx root = std::sqrt(Cplx(m * m - A.determinant())), l1 = m + root, l2 = m - root;
      const double radius = std::max(std::abs(l1), std::abs(l2));
      on_[w] = std::abs(root) > 1e-3 * radius && radius * h_ > kCoarseMode;
      if (!on_[w]) continue;
      any_ = true;
      A_[w] = A;
      prepare(w, h_ * A, h_ * l1, h_ * l2);
    }
  }
  // n_i = k_i - A (Y_i - x) for stage i (0-3) evaluated at y.
  void record(int i, const StateVector& x, const StateVector& y, const StateVector& k) {
    if (!any_) return;
    for (int w = 0; w < kWheels; ++w)
      if (on_[w]) n_[i][w] = fast(k, w) - A_[w] * (fast(y, w) - fast(x, w));
  }
  // The next stage's wheel rows (y holds RK4's stage i + 2).
  void stage(int i, const StateVector& x, StateVector& y) {
    if (!any_) return;
    for (int w = 0; w < kWheels; ++w) {
      if (!on_[w]) continue;
      Vec2 d;
      if (i == 0) d = a_[w] = 0.5 * h_ * (phi_[w] * n_[0][w]);
      else if (i == 1) d = 0.5 * h_ * (phi_[w] * n_[1][w]);
      else d = half_[w] * a_[w] + 0.5 * h_ * (phi_[w] * (2.0 * n_[2][w] - n_[0][w]));
      set_fast(y, w, fast(x, w) + d);
    }
  }
  // The step: RK4's for the other rows, these for the wheel rows.
  void finish(StateVector& x, const StateVector& k1, const StateVector& k2, const StateVector& k3,
              const StateVector& k4) const {
    PerWheel<Vec2> x0;
    for (int w = 0; w < kWheels; ++w)
      if (on_[w]) x0[w] = fast(x, w);
    x += h_ / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    for (int w = 0; w < kWheels; ++w)
      if (on_[w])
        set_fast(x, w, x0[w] + h_ * (F_[0][w] * n_[0][w] + 2.0 * (F_[1][w] * (n_[1][w] + n_[2][w])) +
                                     F_[2][w] * n_[3][w]));
  }

 private:
  // exp(Z/2), phi1(Z/2) and the weights of Z = A h, each g(Z) the line alpha I + beta Z through g at Z's distinct
  // roots z1, z2 (Cayley-Hamilton): real for a real Z; for a conjugate pair g(z2) = conj g(z1).
  void prepare(int w, const Mat2& Z, Cplx z1, Cplx z2) {
    struct G {
      Cplx half, phi, f1, f2, f3;
    };
    const auto at = [](Cplx z) {
      const Cplx e = exp_c(0.5 * z), ez = e * e, iz = 1.0 / z, iz3 = iz * iz * iz;
      return G{e, 2.0 * (e - 1.0) * iz, (-4.0 - z + ez * (4.0 - 3.0 * z + z * z)) * iz3,
               (2.0 + z + ez * (z - 2.0)) * iz3, (-4.0 - 3.0 * z - z * z + ez * (4.0 - z)) * iz3};
    };
    const G g1 = at(z1);
    const G g2 = z1.imag() != 0 ? G{std::conj(g1.half), std::conj(g1.phi), std::conj(g1.f1), std::conj(g1.f2),
                                    std::conj(g1.f3)}
                                : at(z2);
    const Cplx inv_dz = 1.0 / (z1 - z2);
    const auto line = [&](Cplx a, Cplx b, double scale) -> Mat2 {  // g(scale Z) from g at scale z1, scale z2
      const Cplx beta = (a - b) * inv_dz / scale, alpha = a - beta * (scale * z1);
      return alpha.real() * Mat2::Identity() + (beta.real() * scale) * Z;
    };
    half_[w] = line(g1.half, g2.half, 0.5);
    phi_[w] = line(g1.phi, g2.phi, 0.5);
    F_[0][w] = line(g1.f1, g2.f1, 1.0);
    F_[1][w] = line(g1.f2, g2.f2, 1.0);
    F_[2][w] = line(g1.f3, g2.f3, 1.0);
  }

  double h_;
  bool any_ = false;
  PerWheel<bool> on_{};
  PerWheel<Mat2> A_, half_, phi_;
  std::array<PerWheel<Mat2>, 3> F_;
  std::array<PerWheel<Vec2>, 4> n_;
  PerWheel<Vec2> a_;
};

// The step's first stage: the end-of-step derivative of the last step when nothing it read has changed (only the
// spin rows redone for the new torques), else evaluated.
bool first_stage(const Ctx& c, const VehicleState& s, FirstStage& fs, StateVector& k1, Eval& ev,
                 PerWheel<Mat2>& modes) {
  const VehicleInputs& in = c.in;
  if (fs.valid && fs.steering_wheel_rad == in.steering_wheel_rad && fs.dt_s == c.dt && fs.locked == s.locked &&
      std::memcmp(fs.x.data(), s.x.data(), sizeof(double) * vs::kSize) == 0) {  // the same bits
    k1 = fs.dx;
    modes = fs.wheel_mode;
    const StateIn q = state_view(s.x);
    const Rates dq = state_view(k1);
    for (int w = 0; w < kWheels; ++w) {
      ev.w[w].tyre_torque = fs.tyre_torque_Nm[w];
      spin(c, w, q.wheel[w].spin, ev.w[w], dq);
    }
    return true;
  }
  if (derivative(c, s.x, k1, ev) != StepStatus::ok) return false;
  modes = wheel_modes(c, s.x, ev);
  return true;
}

// A held wheel slips as soon as the torque needed to hold it exceeds the brake's capacity.
bool release_locks(const VehicleInputs& in, const Eval& ev, VehicleState& s) {
  bool released = false;
  for (int w = 0; w < kWheels; ++w)
    if (s.locked[w] && std::abs(ev.w[w].torque_other) > std::max(0.0, in.brake_torque_capacity_Nm[w])) {
      s.locked[w] = false;
      released = true;
    }
  return released;
}

// After the step: eq. (4) relative to the road, the tyre deflection limits at low speed and the brakes' stick.
// Returns whether anything the derivative reads changed (then the end-of-step derivative is stale).
bool clamp_after_step(const Ctx& c, const Eval& ev, VehicleState& s, VehicleScratch& scratch) {
  const VehicleParams& p = c.p;
  // The derivative ignores a contact node's own coordinates (it is the road point), so moving it onto the
  // road keeps the end-of-step derivative valid for the next step; any other change below does not.
  bool changed = false;
  const auto set = [&changed](double& v, double to) {
    changed = changed || v != to;
    v = to;
  };
  const Rates q = state_view(s.x);
  for (int w = 0; w < kWheels; ++w) {
    const WheelEval& we = ev.w[w];
    WheelView<double> qw = q.wheel[w];
    // A pressed node moves with the surface, a node below it is lifted onto it and loses only its velocity into
    // the surface.
    if (we.contact_on) {
      qw.node_z = we.ground.z;
      qw.node_rate = we.xi_rate;
    } else if (we.gap < 0) {
      set(qw.node_z, we.ground.z);
      set(qw.node_rate, std::max(qw.node_rate, we.xi_rate));
    }
    s.in_contact[w] = we.contact_on;
    const double blend = std::min(1.0, we.ref_speed / kDeflectionLimitSpeed_mps);
    const TyreCurves& curves = (*ev.curves)[w].curves;
    const double hold = we.ground.friction.slip_peak * curves.lon_rho_slide_hold;
    const double hold_lat = we.lat_peak * curves.lat_rho_slide_hold;
    const double lim_long = p.relaxation_length_long_m * (hold + (2.0 - hold) * blend);
    const double lim_lat = p.relaxation_length_m * (hold_lat + (1.0 - hold_lat) * blend);
    set(qw.defl_long, std::clamp(qw.defl_long, -lim_long, lim_long));
    set(qw.defl_lat, std::clamp(qw.defl_lat, -lim_lat, lim_lat));
    const double cap = std::max(0.0, c.in.brake_torque_capacity_Nm[w]);
    if (!s.locked[w] && cap > 0 && std::abs(stopping_torque(c, w, qw.spin, we.torque_other)) <= cap) {
      s.locked[w] = true;
      set(qw.spin, 0);
    }
    scratch.first_stage.tyre_torque_Nm[w] = we.tyre_torque;
    scratch.ground_element[w] = we.ground.element;
  }
  return changed;
}

[[noreturn]] void no_ground_at_init(int w) {
  throw std::runtime_error(std::string("vehicle_init: no ground under wheel ") + kWheelNames[w]);
}

// The first guess of the start pose: body parallel to the plane through the four contact points, springs at
// their static length, wheel nodes on the ground.
void initial_pose(const VehicleModel& m, const VehicleEnv& env, const VehicleStart& start, StateVector& x) {
  const VehicleParams& p = m.params;
  const Rates q = state_view(x);
  q.body.x = start.x_m;
  q.body.y = start.y_m;
  q.body.yaw = start.heading_rad;
  PerWheel<TerrainSample> ground;
  const auto sample_all = [&]() {
    const Trig t(q.body.roll, q.body.pitch, q.body.yaw);
    const Mat3 R = rotation(t);
    for (int w = 0; w < kWheels; ++w) {
      const Vec3 r = contact_arm(m.derived, R, t, w).offset();
      if (!env.terrain->sample(q.body.x + r.x(), q.body.y + r.y(), ground[w])) no_ground_at_init(w);
    }
  };
  sample_all();
  const double front = 0.5 * (ground[kFL].z + ground[kFR].z), rear = 0.5 * (ground[kRL].z + ground[kRR].z);
  q.body.pitch = std::atan((rear - front) / m.derived.L);
  q.body.roll = std::atan(0.5 * ((ground[kFL].z - ground[kFR].z) / p.track_m[0] +
                                 (ground[kRL].z - ground[kRR].z) / p.track_m[1]));
  sample_all();
  q.body.z = 0.25 * (ground[0].z + ground[1].z + ground[2].z + ground[3].z) + p.cg_height_m;
  for (int k = 0; k < 2; ++k) {
    const auto& gl = ground[2 * k];
    const auto& gr = ground[2 * k + 1];
    q.axle[k].z = 0.5 * (gl.z + gr.z) + p.wheel_radius_m - m.derived.static_tyre_defl[k];
    q.axle[k].roll = (gl.z - gr.z) / p.track_m[k];
  }
  for (int w = 0; w < kWheels; ++w) q.wheel[w].node_z = ground[w].z;
}

// At rest: tyre deflections that make the tyres carry the slope's share of gravity, in proportion to load.
void preload_tyres(const Ctx& c, const Eval& ev, StateVector& x) {
  const VehicleParams& p = c.p;
  const Rates q = state_view(x);
  Vec3 n = Vec3::Zero();
  double load = 0;
  for (const auto& we : ev.w) {
    n += we.ground.normal;
    load += std::max(we.normal, 0.0);
  }
  n.normalize();
  const Vec3 G(0, 0, -p.total_mass_kg() * c.d.g);
  const Vec3 hold = -(G - G.dot(n) * n);  // tangential reaction the tyres must give
  for (int w = 0; w < kWheels; ++w) {
    const WheelEval& we = ev.w[w];
    if (load <= 0 || we.normal <= 0) continue;
    const double heading = q.body.yaw + (w < 2 ? c.steer[w] : 0.0);
    const Vec3 eh(std::cos(heading), std::sin(heading), 0), nw = we.ground.normal;
    const Vec3 e1 = (eh - eh.dot(nw) * nw).normalized(), e2 = nw.cross(e1);
    const Vec3 Fw = hold * (we.normal / load);
    const SurfaceFriction& f = we.ground.friction;
    const double fx = Fw.dot(e1) / we.normal / f.mu_long_peak, fy = Fw.dot(e2) / we.normal / f.mu_lat_peak;
    const double y = std::hypot(fx, fy);
    if (!(y > 0) || y >= 1) continue;
    const TyreCurves& curves = (*ev.curves)[w].get(f);
    const double rho = curves.lon.rising_inverse(y * curves.lon.mu_peak);
    const double ca = cornering_stiffness_per_load(p.cornering_stiffness_per_load, p.load_sensitivity, we.load,
                                                   c.d.fz_nominal);
    const double ap = lateral_peak_slip(curves, ca);
    q.wheel[w].defl_long = -rho * fx / y * f.slip_peak * p.relaxation_length_long_m;
    q.wheel[w].defl_lat = -rho * fy / y * ap * p.relaxation_length_m;
  }
}

// The static equilibrium of the vertical coordinates (body height, roll and pitch; axle heights and rolls) with the
// horizontal motion and the spin held: Newton's method on their accelerations at rest, the Jacobian by forward
// differences, each step halved until the residual falls (the contact and end-stop forces are only piecewise
// smooth). The wheel nodes stay on the ground. Converges in a few iterations; a pose that is already in
// equilibrium (a flat road) costs one evaluation.
class StaticSettle {
 public:
  StaticSettle(const Ctx& c, Eval& ev) : c_(c), ev_(ev) {}

  void solve(StateVector& x) {
    constexpr int kMaxIterations = 50, kMaxHalvings = 30;
    double r_norm = residual(x, r_);
    for (int it = 0; it < kMaxIterations && r_norm > kStillAccel; ++it) {
      const Coordinates step = -jacobian(x).partialPivLu().solve(r_);
      double scale = 1;
      for (int h = 0; h < kMaxHalvings; ++h, scale *= 0.5) {
        StateVector trial = x;
        add(trial, scale * step);
        Coordinates r;
        const double n = residual(trial, r);
        if (n < r_norm) {
          x = trial, r_ = r, r_norm = n;
          break;
        }
      }
      if (scale * step.cwiseAbs().maxCoeff() < kStillStep) break;  // at the floor of round-off
    }
    if (!(r_norm <= kStillAccel)) {
      char msg[160];
      std::snprintf(msg, sizeof msg, "vehicle_init: no static equilibrium at the start (vertical acceleration %.3g "
                    "left); check the start pose and the suspension", r_norm);
      throw std::runtime_error(msg);
    }
    residual(x, r_);  // leaves the evaluation (loads, grounds) at the solution
  }

 private:
  static constexpr int kN = 7;
  static constexpr std::array<int, kN> kRows = {vs::kZ, vs::kRoll, vs::kPitch, vs::kAxleZ[0], vs::kAxleRoll[0],
                                                vs::kAxleZ[1], vs::kAxleRoll[1]};
  // A residual of 1e-8 m/s^2 leaves the pose within about 1e-9 m of equilibrium (the body modes' omega^2 are
  // 10-100 s^-2); steps below 1e-13 are round-off.
  static constexpr double kStillAccel = 1e-8, kStillStep = 1e-13, kDifference = 1e-7;
  using Coordinates = Eigen::Matrix<double, kN, 1>;

  static void add(StateVector& x, const Coordinates& d) {
    for (int i = 0; i < kN; ++i) x[kRows[i]] += d[i];
  }
  // Accelerations of the vertical coordinates at rest; leaves the wheel nodes on the ground found.
  double residual(StateVector& x, Coordinates& r) {
    if (derivative(c_, x, dx_, ev_) != StepStatus::ok) no_ground_at_init(ev_.bad_wheel);
    const Rates q = state_view(x);
    for (int w = 0; w < kWheels; ++w) q.wheel[w].node_z = ev_.w[w].ground.z;
    for (int i = 0; i < kN; ++i) r[i] = dx_[vs::kU + kRows[i]];
    return r.cwiseAbs().maxCoeff();
  }
  Eigen::Matrix<double, kN, kN> jacobian(const StateVector& x) {
    Eigen::Matrix<double, kN, kN> J;
    for (int j = 0; j < kN; ++j) {
      StateVector xp = x;
      xp[kRows[j]] += kDifference;
      Coordinates rp;
      residual(xp, rp);
      J.col(j) = (rp - r_) / kDifference;
    }
    return J;
  }

  const Ctx& c_;
  Eval& ev_;
  StateVector dx_;
  Coordinates r_;
};

// Settles the vehicle at its start pose. At rest the tyres are preloaded for the slope and the pose settled again
// until the preload no longer moves (it changes the pitch moment a little, which changes the loads it uses).
void settle(const Ctx& c, bool at_rest, StateVector& x, Eval& ev) {
  constexpr int kMaxPreloads = 20;
  constexpr double kStillDeflection = 1e-12;  // m
  const auto deflections = [](StateVector& v) { return v.segment<2 * kWheels>(vs::kDeflLong); };
  StaticSettle equilibrium(c, ev);
  x.segment<vs::kQ>(vs::kU).setZero();
  equilibrium.solve(x);
  for (int i = 0; at_rest && i < kMaxPreloads; ++i) {
    const auto before = deflections(x).eval();
    preload_tyres(c, ev, x);
    if ((deflections(x) - before).cwiseAbs().maxCoeff() < kStillDeflection) break;
    equilibrium.solve(x);
  }
}

// Start motion: along the road under the CG, wheels rolling freely at their contact speed.
void start_motion(const Ctx& c, const VehicleStart& start, Eval& ev, VehicleState& s) {
  const Rates q = state_view(s.x);
  const Vec3 eh(std::cos(start.heading_rad), std::sin(start.heading_rad), 0);
  Vec3 n = Vec3::Zero();
  for (const auto& we : ev.w) n += we.ground.normal;
  n.normalize();
  const Vec3 dir = (eh - eh.dot(n) * n).normalized();
  q.body.velocity() = start.speed_mps * dir;
  q.body.angular_velocity() = start.yaw_rate_radps * n;
  StateVector dx;
  if (derivative(c, s.x, dx, ev) != StepStatus::ok) no_ground_at_init(ev.bad_wheel);
  for (int w = 0; w < kWheels; ++w) {
    q.wheel[w].spin = ev.w[w].vx / c.p.wheel_radius_m;
    q.wheel[w].node_rate = ev.w[w].xi_rate;
    s.in_contact[w] = ev.w[w].contact_on;
  }
  for (int k = 0; k < 2; ++k) q.axle[k].z_rate = 0.5 * (ev.w[2 * k].xi_rate + ev.w[2 * k + 1].xi_rate);
}

}  // namespace

VehicleModel compile_vehicle(const VehicleParams& p, double gravity_mps2) {
  return VehicleModel{p, derive(p, gravity_mps2)};
}

StepLimit stable_step(const VehicleModel& m) {
  const VehicleParams& p = m.params;
  // |lambda dt| 10 % inside RK4's 2.78 on the negative real axis: the axle's motion relative to the body has a
  // reduced mass 4-5 % below its own (a car with 1e5 N s/m dampers ran at 0.92 of 2.78 and rolled over at 0.97).
  constexpr double kRk4Bound = 2.5;
  StepLimit limit{1e300, ""};
  // The fastest root of mass s^2 + damping s + stiffness = 0.
  const auto mode = [&](const char* name, double mass, double damping, double stiffness) {
    const double disc = damping * damping - 4 * mass * stiffness;
    const double rate = disc >= 0 ? (damping + std::sqrt(disc)) / (2 * mass) : std::sqrt(stiffness / mass);
    if (kRk4Bound / rate < limit.dt_s) limit = {kRk4Bound / rate, name};
  };
  static constexpr const char* kHeave[2] = {"front axle heave", "rear axle heave"};
  static constexpr const char* kRoll[2] = {"front axle roll", "rear axle roll"};
  for (int k = 0; k < 2; ++k) {
    const double c = 2 * (p.damper_Ns_per_m[k] + p.tyre_damping_Ns_per_m);
    const double s = 2 * (p.spring_N_per_m[k] + p.tyre_stiffness_N_per_m);
    const double h2 = m.derived.half_track[k] * m.derived.half_track[k];
    mode(kHeave[k], p.axle_mass_kg[k], c, s);
    mode(kRoll[k], p.axle_roll_inertia_kgm2[k], c * h2, s * h2 + p.antiroll_Nm_per_rad[k]);
  }
  return limit;
}

std::array<double, 2> ackermann_angles(const VehicleParams& p, double steering_wheel_rad) {
  const double mean = std::clamp(steering_wheel_rad / p.steering_ratio, -p.max_road_wheel_angle_rad,
                                 p.max_road_wheel_angle_rad);
  const double L = p.cg_to_front_axle_m + p.cg_to_rear_axle_m, t = std::tan(mean), ht = 0.5 * p.track_m[0];
  // Both wheels point at the same turn centre on the rear axle line (cot d_o - cot d_i = track / L).
  return {std::atan(L * t / (L - ht * t)), std::atan(L * t / (L + ht * t))};
}

StepStatus vehicle_outputs(const VehicleModel& m, const VehicleEnv& env, const VehicleInputs& in, double dt,
                           double t_s, const VehicleState& s, VehicleOutputs& out) {
  const Ctx c = make_ctx(m.params, m.derived, env, in, dt, s.locked);
  PerWheel<TyreCurveMemo> curves;  // a fresh cache: the results do not depend on it
  Eval ev;
  ev.curves = &curves;
  StateVector dx;
  if (derivative(c, s.x, dx, ev) != StepStatus::ok) return report_no_ground(t_s, ev, out);
  fill_outputs(c, s, ev, out);
  return StepStatus::ok;
}

StepStatus vehicle_step(const VehicleModel& m, const VehicleEnv& env, const VehicleInputs& in, double dt,
                        double t_s, VehicleState& s, VehicleScratch& scratch, VehicleOutputs& out) {
  out.diagnostic[0] = '\0';
  Ctx c = make_ctx(m.params, m.derived, env, in, dt, s.locked);
  Eval ev;
  ev.curves = &scratch.tyre_curves;
  ev.grounds = &scratch.grounds;
  for (int w = 0; w < kWheels; ++w) ev.w[w].ground.element = scratch.ground_element[w];
  StateVector k1, k2, k3, k4, y;
  FirstStage& fs = scratch.first_stage;
  PerWheel<Mat2> modes;
  if (!first_stage(c, s, fs, k1, ev, modes)) return report_no_ground(t_s, ev, out);
  if (release_locks(in, ev, s) && derivative(c, s.x, k1, ev) != StepStatus::ok)
    return report_no_ground(t_s, ev, out);
  // RK4, with the wheel modes it would resolve coarsely integrated by exponential time differencing (WheelModeStep).
  WheelModeStep mf(c, s, ev, modes);
  mf.record(0, s.x, s.x, k1);
  const StateVector* before[] = {&k1, &k2, &k3};
  StateVector* stages[] = {&k2, &k3, &k4};
  const double at[] = {0.5 * dt, 0.5 * dt, dt};  // each stage's state: x + at * the stage before's rate
  for (int i = 0; i < 3; ++i) {
    y = s.x + at[i] * *before[i];
    mf.stage(i, s.x, y);
    if (derivative(c, y, *stages[i], ev) != StepStatus::ok) return report_no_ground(t_s, ev, out);
    mf.record(i + 1, s.x, y, *stages[i]);
  }
  mf.finish(s.x, k1, k2, k3, k4);
  const double t_end = t_s + dt;
  fs.valid = false;
  if (derivative(c, s.x, fs.dx, ev) != StepStatus::ok) return report_no_ground(t_end, ev, out);
  fs.wheel_mode = wheel_modes(c, s.x, ev);
  const StepStatus st = check(m.params, t_end, s, ev, out);
  if (st != StepStatus::ok) return st;
  const bool changed = clamp_after_step(c, ev, s, scratch);
  fs.x = s.x;
  fs.locked = s.locked;
  fs.steering_wheel_rad = in.steering_wheel_rad;
  fs.dt_s = dt;
  fs.valid = !changed;
  fill_outputs(c, s, ev, out);
  return StepStatus::ok;
}

void vehicle_init(const VehicleModel& m, const VehicleEnv& env, const VehicleStart& start, VehicleState& s,
                  VehicleScratch& scratch) {
  if (!env.terrain) throw std::runtime_error("vehicle_init: no terrain");
  s = VehicleState{};
  scratch = VehicleScratch{};
  initial_pose(m, env, start, s.x);
  const bool at_rest = start.speed_mps == 0.0;
  const VehicleInputs in;
  s.locked.fill(true);
  Ctx c = make_ctx(m.params, m.derived, env, in, 1e-3, s.locked);
  c.frozen_spin = true;
  Eval ev;
  ev.curves = &scratch.tyre_curves;
  ev.grounds = &scratch.grounds;
  settle(c, at_rest, s.x, ev);
  c.frozen_spin = false;
  start_motion(c, start, ev, s);
  s.locked.fill(at_rest);
}

}  // namespace crashsim
