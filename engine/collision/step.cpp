// One world step of a pair of vehicles: contact, the model's exchange, the record when the contact ends.
#include "collision/internal.h"

namespace crashsim {

namespace {

// Equal and opposite impulses at the point; the kinetic energy they remove (J . u - J K J / 2).
double exchange(const VehicleParams& p1, VehicleState& s1, const VehicleParams& p2, VehicleState& s2,
                const Vec3& point, const Vec3& J, const Vec3& u, const Mat3& K) {
  apply_impulse(p1, s1, point, -J);
  apply_impulse(p2, s2, point, J);
  return J.dot(u) - 0.5 * J.dot(K * J);
}

}  // namespace

bool collision_step(const CollisionParams& params, const VehicleParams& p1, VehicleState& s1,
                    const VehicleParams& p2, VehicleState& s2, double t_s, double dt_s, PairState& st,
                    Collision& out) {
  Overlap o;
  overlap(p1, s1, p2, s2, o);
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
  const Vec3 n(c.normal.x(), c.normal.y(), 0);
  const Vec3 u = point_velocity(s1, c.point) - point_velocity(s2, c.point);
  const Mat3 K = point_compliance(p1, s1, c.point) + point_compliance(p2, s2, c.point);
  if (params.model == CollisionModel::impulse) {
    const ImpulseExchange ex = impulse_exchange(K, u, n, params.restitution, params.contact_friction);
    if (!ex.happened) return false;
    const bool first = !st.active;
    if (first) begin_contact(st, t_s, rigid_body(p1, s1), rigid_body(p2, s2), n, ex.closing_speed_mps);
    exchange(p1, s1, p2, s2, c.point, ex.impulse, u, K);
    // The restitution is the main exchange's: later ones in the same overlap are the tyres pushing the points
    // together again at walking pace.
    add_to_contact(st, c.point, n, ex.impulse, ex.energy_dissipated_J,
                   first ? ex.separating_speed_mps : st.separating_speed_mps);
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
    exchange(p1, s1, p2, s2, c.point, J, u, K);
    return false;
  }
  if (!st.active) begin_contact(st, t_s, rigid_body(p1, s1), rigid_body(p2, s2), n, u.dot(n));
  const double energy = exchange(p1, s1, p2, s2, c.point, J, u, K);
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

}  // namespace crashsim
