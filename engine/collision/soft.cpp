// Soft contact: the overlap of the two contours as crushed structure, springs of the zones' CRASH3 stiffness in
// series over the crushed width, unloading along a line that returns e^2 of the loading work (docs/collision.md).
#include <algorithm>
#include <cmath>

#include "collision/internal.h"

namespace crashsim {

namespace {

constexpr double kSlipSpeed = 0.05;  // m/s, regularised Coulomb friction between the bodies (as the guardrail)

// Each vehicle's crush across the width at the deepest mutual crush: the overlap's thickness along the normal at
// stations across it, shared in inverse proportion to the zones' stiffness.
void record_profile(const Overlap& o, const std::array<Vec3, 2>& pose, const std::array<CrushZone, 2>& zone,
                    double series_B, std::array<CrushProfile, 2>& out) {
  const Vec2 n = o.contact.normal, t(-n.y(), n.x());
  double tlo = 1e300, thi = -1e300;
  for (int i = 0; i < o.common.n; ++i) tlo = std::min(tlo, t.dot(o.common.p[i])), thi = std::max(thi, t.dot(o.common.p[i]));
  for (int v = 0; v < 2; ++v) {
    CrushProfile& pr = out[v];
    pr.width_m = thi - tlo;
    pr.max_depth_m = 0;
    const double share = series_B / zone[v].B_N_per_m2, elastic = zone[v].A_N_per_m / zone[v].B_N_per_m2;
    const double c = std::cos(pose[v].z()), s = std::sin(pose[v].z());
    for (int k = 0; k < kCrushStations; ++k) {
      const double along = tlo + (k + 0.5) / kCrushStations * (thi - tlo);
      double lo = 0, hi = 0;
      if (!chord(o.common, n, along, lo, hi)) lo = hi = 0;
      // Vehicle 1's outline reaches into 2 up to `hi`, vehicle 2's into 1 down to `lo`.
      const Vec2 q = along * t + (v == 0 ? hi : lo) * n - pose[v].head<2>();
      pr.point_body_m[k] = Vec2(c * q.x() + s * q.y(), -s * q.x() + c * q.y());
      pr.depth_m[k] = (hi - lo) * share;
      pr.residual_m[k] = std::max(0.0, pr.depth_m[k] - elastic);
      pr.max_depth_m = std::max(pr.max_depth_m, pr.depth_m[k]);
    }
  }
}

}  // namespace

namespace {

// The structure's force as the crush grows: the loading curve (springs in series over the crushed area) past the
// deepest crush so far, below it the reloading line from the residual crush up to (deepest, its force).
double envelope_force(const PairState& st, double series_B, double area_m2, double depth) {
  if (depth >= st.max_depth_m) return series_B * area_m2;
  const double span = st.max_depth_m - st.set_depth_m;
  return span > 0 ? st.max_force_N * std::max(0.0, (depth - st.set_depth_m) / span) : 0.0;
}

}  // namespace

Vec3 soft_force(const CollisionParams& params, const Overlap& o, const Vec3& u, const std::array<Vec3, 2>& pose,
                PairState& st) {
  const ContourContact& c = o.contact;
  const Vec3 n(c.normal.x(), c.normal.y(), 0);
  const std::array<CrushZoneId, 2> ids = {zone_of(n, pose[0].z()), zone_of(-n, pose[1].z())};
  // A contact on other zones meets undamaged structure.
  if (!st.active && st.max_depth_m > 0 && (ids[0] != st.crush[0].zone || ids[1] != st.crush[1].zone)) reset_crush(st);
  const std::array<CrushZone, 2> zone = {params.crush[0].zone(ids[0]), params.crush[1].zone(ids[1])};
  const double B1 = zone[0].B_N_per_m2, B2 = zone[1].B_N_per_m2, series_B = B1 * B2 / (B1 + B2);
  const double depth = c.depth_m, e = params.restitution;
  if (!(st.last_force_N > 0)) start_cycle(st);  // a new contact: its own loading/unloading cycle
  double F = 0;
  if (depth >= st.cycle_peak_m) {
    // Crushing further: along the envelope. Each cycle (a contact) unloads along a line that returns e^2 of its own
    // loading work, so a re-contact on the crushed structure keeps the target restitution too.
    const bool past_deepest = depth >= st.max_depth_m;
    F = envelope_force(st, series_B, c.area_m2, depth);
    st.cycle_work_J += 0.5 * (F + st.last_force_N) * std::max(0.0, depth - st.last_depth_m);
    st.cycle_peak_m = depth;
    st.cycle_force_N = F;
    st.cycle_set_m = F > 0 ? std::max(0.0, depth - 2 * e * e * st.cycle_work_J / F) : depth;
    if (past_deepest) {
      st.max_depth_m = depth;
      st.max_force_N = F;
      st.set_depth_m = st.cycle_set_m;
      record_profile(o, pose, zone, series_B, st.crush);
      for (int v = 0; v < 2; ++v) st.crush[v].zone = ids[v];
    }
  } else {
    // Unloading (and reloading below the cycle's peak) on the cycle's line.
    const double span = st.cycle_peak_m - st.cycle_set_m;
    F = span > 0 ? st.cycle_force_N * std::max(0.0, (depth - st.cycle_set_m) / span) : 0.0;
  }
  st.last_depth_m = depth;
  st.last_force_N = F;
  if (!(F > 0)) return Vec3::Zero();
  const Vec3 ut = u - u.dot(n) * n;  // vehicle 1's point sliding over 2's drags 2 along
  return F * n + (params.contact_friction * F / std::sqrt(ut.squaredNorm() + kSlipSpeed * kSlipSpeed)) * ut;
}

void end_cycle(PairState& st) {
  // Unloaded to the cycle's set, the structure starts the next contact there: the reloading line from it, no force
  // jump.
  if (st.cycle_peak_m > 0) st.set_depth_m = std::max(st.set_depth_m, st.cycle_set_m);
}

void start_cycle(PairState& st) { st.cycle_peak_m = st.cycle_force_N = st.cycle_work_J = st.cycle_set_m = 0; }

void reset_crush(PairState& st) {
  start_cycle(st);
  st.max_depth_m = st.max_force_N = st.set_depth_m = st.last_depth_m = st.last_force_N = 0;
  st.crush = {};
}

}  // namespace crashsim
