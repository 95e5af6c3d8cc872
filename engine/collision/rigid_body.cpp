// The vehicle as one rigid body, and impulses into the seven-mass model (derivation: docs/collision.md).
// The masses and body points are the compiled vehicle's (VehicleModel), and the kinematics those of
// engine/vehicle/vehicle.cpp: the axles and wheel nodes move horizontally with fixed body points and vertically on
// their own coordinates, so an impulse at a body point changes only the body's (v, w),
// through the body's 6x6 block of the mass matrix. tests/test_collision.cpp checks this against vehicle_step.
#include <Eigen/Cholesky>
#include <cmath>

#include "collision/internal.h"

namespace crashsim {

namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

Mat3 skew(const Vec3& a) {
  Mat3 m;
  m << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return m;
}

// The six point masses (front axle, rear axle, wheel nodes fl fr rl rr) at their body points (body frame), as the
// compiled vehicle places them (VehicleDerived::s_axle, s_node).
struct PointMasses {
  std::array<double, 6> m{};
  std::array<Vec3, 6> s{};
};

PointMasses point_masses(const VehicleModel& vm) {
  PointMasses pm;
  for (int k = 0; k < 2; ++k) pm.m[k] = vm.params.axle_mass_kg[k], pm.s[k] = vm.derived.s_axle[k];
  for (int w = 0; w < kWheels; ++w) pm.m[2 + w] = vm.params.wheel_mass_kg, pm.s[2 + w] = vm.derived.s_node[w];
  return pm;
}

// Vertical speeds of the point masses' own coordinates.
std::array<double, 6> point_vertical_speeds(const StateVector& x) {
  using namespace vs;
  return {x[kU + kAxleZ[0]], x[kU + kAxleZ[1]], x[kU + kNodeZ], x[kU + kNodeZ + 1], x[kU + kNodeZ + 2],
          x[kU + kNodeZ + 3]};
}

// The body block [[A, B], [B^T, D]] of the mass matrix at orientation R: A = diag(m + m_h, m + m_h, m) (the
// compiled translational masses), B = -P [m_r]x, D = I_world + sum m [r]x^T P [r]x (P: horizontal projection).
Mat6 body_mass_matrix(const VehicleModel& vm, const Mat3& R) {
  const PointMasses pm = point_masses(vm);
  Mat3 P = Mat3::Identity();
  P(2, 2) = 0;
  Mat6 M = Mat6::Zero();
  Mat3 D = R * vm.params.body_inertia_kgm2.asDiagonal() * R.transpose();
  Vec3 m_r = Vec3::Zero();
  for (int i = 0; i < 6; ++i) {
    const Vec3 r = R * pm.s[i];
    const Mat3 S = skew(r);
    D += pm.m[i] * S.transpose() * P * S;
    m_r += pm.m[i] * r;
  }
  M(0, 0) = M(1, 1) = vm.derived.ax;
  M(2, 2) = vm.derived.az;
  const Mat3 B = -P * skew(m_r);
  M.block<3, 3>(0, 3) = B;
  M.block<3, 3>(3, 0) = B.transpose();
  M.block<3, 3>(3, 3) = D;
  return M;
}

}  // namespace

Mat3 body_rotation(const StateVector& x) {
  using namespace vs;
  const double cr = std::cos(x[kRoll]), sr = std::sin(x[kRoll]), cp = std::cos(x[kPitch]), sp = std::sin(x[kPitch]);
  const double cy = std::cos(x[kYaw]), sy = std::sin(x[kYaw]);
  Mat3 R;
  R << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,    //
      -sp, cp * sr, cp * cr;
  return R;
}

RigidBody rigid_body(const VehicleModel& vm, const VehicleState& s) {
  using namespace vs;
  const VehicleParams& p = vm.params;
  const StateVector& x = s.x;
  const Mat3 R = body_rotation(x);
  const Vec3 v = x.segment<3>(kU), w = x.segment<3>(kU + 3);
  const PointMasses pm = point_masses(vm);
  const std::array<double, 6> zdot = point_vertical_speeds(x);
  // Every mass: offset from the body CG, velocity.
  std::array<double, 7> m{};
  std::array<Vec3, 7> rho{}, vel{};
  m[0] = p.body_mass_kg, rho[0] = Vec3::Zero(), vel[0] = v;
  for (int i = 0; i < 6; ++i) {
    m[1 + i] = pm.m[i];
    rho[1 + i] = R * pm.s[i];
    Vec3 vi = v + w.cross(rho[1 + i]);
    vi.z() = zdot[i];
    vel[1 + i] = vi;
  }
  RigidBody b;
  Vec3 first = Vec3::Zero(), momentum = Vec3::Zero();
  for (int j = 0; j < 7; ++j) {
    b.mass_kg += m[j];
    first += m[j] * rho[j];
    momentum += m[j] * vel[j];
  }
  const Vec3 d = first / b.mass_kg;
  // Axle roll: about the heading's horizontal axis (the ends move vertically, docs/vehicle.md).
  const Vec3 e_roll(std::cos(x[kYaw]), std::sin(x[kYaw]), 0);
  const Mat3 Iw = R * p.body_inertia_kgm2.asDiagonal() * R.transpose();
  b.inertia_kgm2 = Iw;
  b.angular_momentum_Nms = Iw * w;
  for (int k = 0; k < 2; ++k) {
    b.inertia_kgm2 += p.axle_roll_inertia_kgm2[k] * e_roll * e_roll.transpose();
    b.angular_momentum_Nms += p.axle_roll_inertia_kgm2[k] * x[kU + kAxleRoll[k]] * e_roll;
  }
  for (int j = 0; j < 7; ++j) {
    const Vec3 q = rho[j] - d;
    b.inertia_kgm2 += m[j] * (q.squaredNorm() * Mat3::Identity() - q * q.transpose());
    b.angular_momentum_Nms += m[j] * q.cross(vel[j]);
  }
  b.cg_m = x.segment<3>(kX) + d;
  b.velocity_mps = momentum / b.mass_kg;
  b.angular_velocity_radps = w;
  b.yaw_rad = x[kYaw];
  return b;
}

RigidBody rigid_body(double mass_kg, const Mat3& inertia_kgm2, const Vec3& cg_m, const Vec3& velocity_mps,
                     const Vec3& angular_velocity_radps, double yaw_rad) {
  RigidBody b;
  b.mass_kg = mass_kg;
  b.inertia_kgm2 = inertia_kgm2;
  b.cg_m = cg_m;
  b.velocity_mps = velocity_mps;
  b.angular_velocity_radps = angular_velocity_radps;
  b.angular_momentum_Nms = inertia_kgm2 * angular_velocity_radps;
  b.yaw_rad = yaw_rad;
  return b;
}

Vec3 point_velocity(const VehicleState& s, const Vec3& point_world) {
  using namespace vs;
  const Vec3 r = point_world - s.x.segment<3>(kX);
  return s.x.segment<3>(kU) + Vec3(s.x.segment<3>(kU + 3)).cross(r);
}

Vec3 point_velocity(const RigidBody& b, const Vec3& point_world) {
  return b.velocity_mps + b.angular_velocity_radps.cross(point_world - b.cg_m);
}

Mat3 point_compliance(const VehicleModel& vm, const VehicleState& s, const Vec3& point_world) {
  using namespace vs;
  const Mat6 M = body_mass_matrix(vm, body_rotation(s.x));
  const Vec3 r = point_world - s.x.segment<3>(kX);
  Eigen::Matrix<double, 6, 3> Gt;  // generalised impulse per unit J: (J, r x J)
  Gt.topRows<3>() = Mat3::Identity();
  Gt.bottomRows<3>() = skew(r);
  const Eigen::Matrix<double, 6, 3> du = M.ldlt().solve(Gt);
  return Gt.transpose() * du;  // G = Gt^T maps (v, w) to the point's velocity v - [r]x w = v + w x r
}

Mat3 point_compliance(const RigidBody& b, const Vec3& point_world) {
  const Mat3 S = skew(point_world - b.cg_m);
  return Mat3::Identity() / b.mass_kg - S * b.inertia_kgm2.inverse() * S;
}

void apply_impulse(const VehicleModel& vm, VehicleState& s, const Vec3& point_world, const Vec3& impulse_world) {
  using namespace vs;
  const Mat6 M = body_mass_matrix(vm, body_rotation(s.x));
  const Vec3 r = point_world - s.x.segment<3>(kX);
  Vec6 Q;
  Q.head<3>() = impulse_world;
  Q.tail<3>() = r.cross(impulse_world);
  const Vec6 du = M.ldlt().solve(Q);
  s.x.segment<6>(kU) += du;  // the vehicle's cached first derivative is keyed on these bits: it lapses by itself
}

void apply_impulse(RigidBody& b, const Vec3& point_world, const Vec3& impulse_world) {
  b.velocity_mps += impulse_world / b.mass_kg;
  b.angular_momentum_Nms += (point_world - b.cg_m).cross(impulse_world);
  b.angular_velocity_radps = b.inertia_kgm2.inverse() * b.angular_momentum_Nms;
}

}  // namespace crashsim
