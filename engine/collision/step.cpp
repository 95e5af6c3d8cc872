// One world step of a pair of vehicles: contact, the model's exchange, the record when the contact ends.
#include <algorithm>
#include <cmath>

#include "collision/internal.h"

namespace crashsim {

namespace {

// Equal and opposite impulses at the point; the kinetic energy they remove (J . u - J K J / 2).
double exchange(const VehicleModel& m1, VehicleState& s1, const VehicleModel& m2, VehicleState& s2,
                const Vec3& point, const Vec3& J, const Vec3& u, const Mat3& K) {
  apply_impulse(m1, s1, point, -J);
  apply_impulse(m2, s2, point, J);
  return J.dot(u) - 0.5 * J.dot(K * J);
}

// The pair's mean heading (the two yaws' mean across the shorter arc).
double mean_yaw(const VehicleState& s1, const VehicleState& s2) {
  using namespace vs;
  return s1.x[kYaw] + 0.5 * std::remainder(s2.x[kYaw] - s1.x[kYaw], 2 * kPi);
}

// The soft contact measures the crush along the plane of the cycle's first contact. The outlines' own normal (the
// chord through the points where they cross) turns as the structure crushes: a front driven 0.6 m into a rear 0.6 m
// off-centre has the striking car's side inside the struck outline, and its normal turns 50 deg toward the side,
// shedding the contact sideways before the cars reach a common speed (RICSAC 4, docs/collision.md).
void keep_plane(const VehicleState& s1, const VehicleState& s2, PairState& st, Overlap& o) {
  const double yaw = mean_yaw(s1, s2);
  if (!(st.last_force_N > 0)) {  // a new cycle: its plane is the outlines' at first contact
    st.plane_rad = std::atan2(o.contact.normal.y(), o.contact.normal.x()) - yaw;
    return;
  }
  measure_along(o, Vec2(std::cos(st.plane_rad + yaw), std::sin(st.plane_rad + yaw)));
}

// The body's generalised speeds: CG velocity and angular velocity, world.
using BodySpeeds = Eigen::Matrix<double, 6, 1>;
BodySpeeds body_speeds(const VehicleState& s) { return s.x.segment<6>(vs::kU); }

// Moves the body's pose on by time `t` at the speeds `du` (CG, and the ZYX angles at their rates from the angular
// velocity, as engine/vehicle integrates them), the rates those of the pose it starts from.
void move_pose(VehicleState& s, const BodySpeeds& du, double t) {
  using namespace vs;
  const double yaw = s.x[kYaw], pitch = s.x[kPitch];
  const Vec3 rates = euler_rates(std::cos(yaw), std::sin(yaw), std::cos(pitch), std::sin(pitch), du.tail<3>());
  s.x.segment<3>(kX) += t * du.head<3>();
  s.x[kRoll] += t * rates[0];
  s.x[kPitch] += t * rates[1];
  s.x[kYaw] += t * rates[2];
}

// The impact's point and normal: the outlines' at kImpactDepth_m of mutual approach, their poses moved on from the
// step's end by `dt` (back when negative) at their speeds. At a smaller depth the overlap is a sliver at one corner
// of the polygonal outlines, and its centroid and normal jump with the depth the step happens to give (in the
// shipped offset head-on by 7 cm and 6 deg between 4 mm and 2 cm); at a fixed depth they do not depend on the step.
void impact_geometry(const VehicleModel& m1, const VehicleState& s1, const VehicleModel& m2, const VehicleState& s2,
                     double dt, Vec3& point, Vec3& n) {
  VehicleState b1 = s1, b2 = s2;
  move_pose(b1, body_speeds(s1), dt);
  move_pose(b2, body_speeds(s2), dt);
  Overlap o;
  overlap(m1.params, b1, m2.params, b2, o);
  if (!o.contact.touching) return;
  point = o.contact.point;
  n = Vec3(o.contact.normal.x(), o.contact.normal.y(), 0);
}

// The points' approach speed along the contact's normal.
double approach_speed(const VehicleState& s1, const VehicleState& s2, const ContourContact& c) {
  return Vec3(c.normal.x(), c.normal.y(), 0).dot(point_velocity(s1, c.point) - point_velocity(s2, c.point));
}

// How long before the step's end outlines that met in it first touched: the overlap grew to its depth at the
// points' approach speed.
double lead_time(const VehicleState& s1, const VehicleState& s2, const ContourContact& c, double dt_s) {
  const double un = approach_speed(s1, s2, c);
  return un > 0 ? std::min(c.depth_m / un, dt_s) : 0.0;
}

// The impact: the impulse exchange with restitution at first touch, tau before the poses' instant (docs/collision.md).
// A fresh contact takes its geometry at kImpactDepth_m of approach from first touch, or as far as the points approach
// within a crash pulse's time.
void impact(const CollisionParams& params, const VehicleModel& m1, VehicleState& s1, const VehicleModel& m2,
            VehicleState& s2, double t_s, double tau, const ContourContact& c, bool fresh, PairState& st) {
  Vec3 point = c.point, n(c.normal.x(), c.normal.y(), 0);
  const double un = approach_speed(s1, s2, c);
  if (fresh && un > 0) impact_geometry(m1, s1, m2, s2, std::min(kImpactDepth_m / un, kContactHold_s) - tau, point, n);
  // So the poses move back by tau, the bodies exchange the impulse there, and move on by tau at their new speeds.
  if (tau > 0) move_pose(s1, body_speeds(s1), -tau), move_pose(s2, body_speeds(s2), -tau);
  const Vec3 u = point_velocity(s1, point) - point_velocity(s2, point);
  const Mat3 K = point_compliance(m1, s1, point) + point_compliance(m2, s2, point);
  const ImpulseExchange ex = impulse_exchange(K, u, n, params.restitution, params.contact_friction);
  if (ex.happened) {
    begin_contact(st, t_s - tau, rigid_body(m1, s1), rigid_body(m2, s2), n, ex.closing_speed_mps);
    const double energy = exchange(m1, s1, m2, s2, point, ex.impulse, u, K);
    add_to_contact(st, point, n, ex.impulse, energy, ex.separating_speed_mps);
  }
  if (tau > 0) move_pose(s1, body_speeds(s1), tau), move_pose(s2, body_speeds(s2), tau);
}

// After the impact, while the contact lasts, the crushed faces are pressed or swept together by the tyres and the
// turning bodies: a force, not a pulse. A spring on the outlines' overlap (the zones' crush stiffness in series over
// kPressWidth_m of the face) with the critical damper of the pair's normal mass, so it only pushes, stops an approach
// without a bounce (restitution only at the impact) and dissipates; Coulomb friction mu_c F along the points' slip, at
// most the impulse that stops it. Applied after the vehicles' step as impulses F dt (first order in dt, as the soft
// contact): equal and opposite at one point, so the pair's momentum is conserved exactly.
void press(const CollisionParams& params, const VehicleModel& m1, VehicleState& s1, const VehicleModel& m2,
           VehicleState& s2, double dt_s, const ContourContact& c) {
  using namespace vs;
  const Vec3 n(c.normal.x(), c.normal.y(), 0);
  const Vec3 u = point_velocity(s1, c.point) - point_velocity(s2, c.point);
  const Mat3 K = point_compliance(m1, s1, c.point) + point_compliance(m2, s2, c.point);
  const double B1 = params.crush[0].zone(zone_of(n, s1.x[kYaw])).B_N_per_m2;
  const double B2 = params.crush[1].zone(zone_of(-n, s2.x[kYaw])).B_N_per_m2;
  const double k = B1 * B2 / (B1 + B2) * kPressWidth_m, mass_n = 1.0 / n.dot(K * n), un = u.dot(n);
  const double F = std::max(0.0, k * c.depth_m + 2 * std::sqrt(k * mass_n) * un);
  if (!(F > 0)) return;
  Vec3 J = F * dt_s * n;
  const Vec3 ut = u - un * n;
  if (ut.norm() > 0) {
    const Vec3 s = ut.normalized();
    J += std::min(params.contact_friction * F * dt_s, ut.norm() / s.dot(K * s)) * s;
  }
  exchange(m1, s1, m2, s2, c.point, J, u, K);
}

}  // namespace

void collision_impact(const CollisionParams& params, const VehicleModel& m1, VehicleState& s1, const VehicleModel& m2,
                      VehicleState& s2, double t_s, const ContourContact& at_end, PairState& st) {
  st.touching = true;
  impact(params, m1, s1, m2, s2, t_s, 0.0, at_end, true, st);
}

bool collision_step(const CollisionParams& params, const VehicleModel& m1, VehicleState& s1,
                    const VehicleModel& m2, VehicleState& s2, double t_s, double dt_s, PairState& st,
                    Collision& out, DeferredImpact* deferred) {
  Overlap o;
  overlap(m1.params, s1, m2.params, s2, o);
  const ContourContact& c = o.contact;
  if (!c.touching) {
    if (params.model == CollisionModel::impulse) {
      if (st.touching) st.apart_s = t_s;
      st.touching = false;
      if (st.active && t_s - st.apart_s < kContactHold_s) return false;
    }
    const bool ended = st.active;
    if (ended) finish_contact(params, st, out);
    st.active = false;
    // Apart: the crushed structure stays (a re-contact on the same zones reloads it), the cycle ends.
    end_cycle(st);
    start_cycle(st);
    st.last_depth_m = st.last_force_N = 0;
    return ended;
  }
  if (params.model == CollisionModel::impulse) {
    // The contact's first exchange is the impact; while it lasts (the outlines overlapped, or touching again within
    // kContactHold_s of parting) the faces press (docs/collision.md). That is not the collision: its record is the
    // impact's, as the tyre forces of a lasting contact are left out of it.
    const bool fresh = !st.touching;
    const double tau = fresh ? lead_time(s1, s2, c, dt_s) : 0.0;
    if (!st.active && tau > 0 && deferred) {  // the caller steps the pair to first touch and calls collision_impact
      *deferred = {tau, c};
      return false;
    }
    st.touching = true;
    if (st.active)
      press(params, m1, s1, m2, s2, dt_s, c);
    else
      impact(params, m1, s1, m2, s2, t_s, tau, c, fresh, st);
    return false;
  }
  keep_plane(s1, s2, st, o);
  const Vec3 n(c.normal.x(), c.normal.y(), 0);
  const Vec3 u = point_velocity(s1, c.point) - point_velocity(s2, c.point);
  const Mat3 K = point_compliance(m1, s1, c.point) + point_compliance(m2, s2, c.point);
  using namespace vs;
  const std::array<Vec3, 2> pose = {Vec3(s1.x[kX], s1.x[kY], s1.x[kYaw]), Vec3(s2.x[kX], s2.x[kY], s2.x[kYaw])};
  const Vec3 F = soft_force(params, o, u, pose, st);
  if (F.squaredNorm() == 0) {
    if (!st.active) return false;
    st.active = false;  // unloaded: the contact ends at zero force
    finish_contact(params, st, out);
    end_cycle(st);
    return true;
  }
  const Vec3 J = F * dt_s;
  if (!st.active && !(u.dot(n) > kImpactSpeed)) {
    exchange(m1, s1, m2, s2, c.point, J, u, K);
    return false;
  }
  if (!st.active) begin_contact(st, t_s, rigid_body(m1, s1), rigid_body(m2, s2), n, u.dot(n));
  const double energy = exchange(m1, s1, m2, s2, c.point, J, u, K);
  add_to_contact(st, c.point, n, J, energy, -n.dot(u - K * J));
  return false;
}

bool collision_finish(const CollisionParams& params, const PairState& st, Collision& out) {
  if (!st.active) return false;
  finish_contact(params, st, out);
  return true;
}

}  // namespace crashsim

namespace crashsim {

CollisionParams CollisionSettings::for_pair(int i, int j) const {
  CollisionParams p = defaults;
  for (const Pair& q : pairs)
    if ((q.vehicles[0] == i && q.vehicles[1] == j) || (q.vehicles[0] == j && q.vehicles[1] == i)) p = q.params;
  const std::array<int, 2> ij = {i, j};
  for (int k = 0; k < 2; ++k)
    p.crush[k] = ij[k] >= 0 && ij[k] < static_cast<int>(vehicle_crush.size()) ? vehicle_crush[ij[k]] : CrushStiffness{};
  return p;
}

std::vector<CollisionParams> compile_pairs(const CollisionSettings& settings, int vehicles) {
  std::vector<CollisionParams> out;
  for (int i = 0; i < vehicles; ++i)
    for (int j = i + 1; j < vehicles; ++j) out.push_back(settings.for_pair(i, j));
  return out;
}

}  // namespace crashsim
