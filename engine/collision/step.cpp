// One world step of a pair of vehicles: contact, the model's exchange, the record when the contact ends.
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

}  // namespace

bool collision_step(const CollisionParams& params, const VehicleModel& m1, VehicleState& s1,
                    const VehicleModel& m2, VehicleState& s2, double t_s, double dt_s, PairState& st,
                    Collision& out) {
  Overlap o;
  overlap(m1.params, s1, m2.params, s2, o);
  const ContourContact& c = o.contact;
  if (!c.touching) {
    const bool ended = st.active;
    if (ended) finish_contact(params, st, out);
    st.active = false;
    // Apart: the crushed structure stays (a re-contact on the same zones reloads it), the cycle ends.
    end_cycle(st);
    start_cycle(st);
    st.last_depth_m = st.last_force_N = 0;
    return ended;
  }
  if (params.model == CollisionModel::soft) keep_plane(s1, s2, st, o);
  const Vec3 n(c.normal.x(), c.normal.y(), 0);
  const Vec3 u = point_velocity(s1, c.point) - point_velocity(s2, c.point);
  const Mat3 K = point_compliance(m1, s1, c.point) + point_compliance(m2, s2, c.point);
  if (params.model == CollisionModel::impulse) {
    // The overlap's first exchange is the impact: compression and restitution at first contact. While the outlines
    // stay overlapped, later exchanges only stop the points' approach (no restitution): the tyres pressing the cars
    // together, or the point moving over the overlap as the bodies turn (docs/collision.md). They act, but they are
    // not the collision: its record is the impact's, as the tyre forces of a lasting contact are left out of it.
    const bool first = !st.active;
    const ImpulseExchange ex =
        impulse_exchange(K, u, n, first ? params.restitution : 0.0, params.contact_friction);
    if (!ex.happened) return false;
    if (first) begin_contact(st, t_s, rigid_body(m1, s1), rigid_body(m2, s2), n, ex.closing_speed_mps);
    exchange(m1, s1, m2, s2, c.point, ex.impulse, u, K);
    if (first) add_to_contact(st, c.point, n, ex.impulse, ex.energy_dissipated_J, ex.separating_speed_mps);
    return false;
  }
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
