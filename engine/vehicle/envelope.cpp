// Footprint averaging of the road along a wheel's heading (docs/vehicle.md, "Tyre enveloping").
#include "vehicle/envelope.h"

#include <cmath>

namespace crashsim {

namespace {

// A point of the window's line: position s along it, height, slopes along and across (to the left of) it.
struct LinePoint {
  double s = 0, z = 0, slope = 0, cross = 0;
  int element = -1;
};

struct Line {
  const Terrain& t;
  double x, y, dx, dy;
  bool at(double s, int hint, TerrainSample& g, LinePoint& p) const {
    g.element = hint;
    if (!t.sample(x + s * dx, y + s * dy, g)) return false;
    const Vec3& n = g.normal;
    const double along = -(n.x() * dx + n.y() * dy), across = -(n.y() * dx - n.x() * dy);
    p = n.z() == 1.0 ? LinePoint{s, g.z, along, across, g.element}  // a level element: no division by 1
                     : LinePoint{s, g.z, along / n.z(), across / n.z(), g.element};
    return true;
  }
};

struct Integral {
  double z = 0, cross = 0;  // integrals of the height and of the cross slope over the window
  void add(const LinePoint& a, const LinePoint& b) {
    const double len = b.s - a.s;
    z += 0.5 * len * (a.z + b.z);
    cross += 0.5 * len * (a.cross + b.cross);
  }
};

// Half the gap left around an edge crossing: the kink inside it is integrated by one trapezoid (error below
// kNudge times the slope change, a fraction of a micrometre).
constexpr double kNudge_m = 1e-7;

bool coplanar(const LinePoint& a, const LinePoint& b) {
  return std::abs(a.slope - b.slope) <= 1e-12 && std::abs(a.cross - b.cross) <= 1e-12 &&
         std::abs(b.z - (a.z + a.slope * (b.s - a.s))) <= 1e-9;
}

// Integrates [a, b] of the piecewise linear road. A piece whose ends lie in one element is one plane (a segment
// inside a triangle stays in it). Otherwise the edge, if it is the only one, is where a's plane meets b's along
// the line: points just before and after that place in a's and b's elements prove it, and the pieces are exact;
// else the search goes on each side (bisecting where the planes do not meet in between). Ends on one plane
// (a planar road across an edge) are taken as planar when the midpoint is on it too.
void integrate(const Line& line, const LinePoint& a, const LinePoint& b, int depth, Integral& acc) {
  if ((a.element >= 0 && a.element == b.element) || depth == 0) return acc.add(a, b);
  TerrainSample g;
  LinePoint m;
  if (coplanar(a, b)) {
    // Across an edge the mesh knows to be one plane the midpoint test below is certain to pass.
    if (line.t.planar_between(a.element, b.element)) return acc.add(a, b);
    if (!line.at(0.5 * (a.s + b.s), a.element, g, m) || coplanar(a, m)) return acc.add(a, b);
    integrate(line, a, m, depth - 1, acc);
    return integrate(line, m, b, depth - 1, acc);
  }
  const double dm = a.slope - b.slope;
  const double meet = dm != 0 ? (b.z - a.z + a.slope * a.s - b.slope * b.s) / dm : a.s;
  if (meet - kNudge_m > a.s && meet + kNudge_m < b.s) {
    LinePoint lo, hi;
    if (!line.at(meet - kNudge_m, a.element, g, lo) || !line.at(meet + kNudge_m, b.element, g, hi))
      return acc.add(a, b);
    const bool single = lo.element >= 0 && lo.element == a.element && hi.element >= 0 && hi.element == b.element;
    if (single) acc.add(a, lo); else integrate(line, a, lo, depth - 1, acc);
    acc.add(lo, hi);
    if (single) acc.add(hi, b); else integrate(line, hi, b, depth - 1, acc);
    return;
  }
  if (!line.at(0.5 * (a.s + b.s), a.element, g, m)) return acc.add(a, b);
  integrate(line, a, m, depth - 1, acc);
  integrate(line, m, b, depth - 1, acc);
}

bool same_ground(const TerrainSample& a, const TerrainSample& b) {
  const SurfaceFriction &f = a.friction, &h = b.friction;
  return a.surface == b.surface && a.on_mesh == b.on_mesh && f.mu_long_peak == h.mu_long_peak &&
         f.mu_long_slide == h.mu_long_slide && f.mu_lat_peak == h.mu_lat_peak && f.mu_lat_slide == h.mu_lat_slide &&
         f.slip_peak == h.slip_peak;
}

}  // namespace

bool footprint_ground(const Terrain& t, double x, double y, double dx, double dy, double a, int depth_mesh,
                      int depth_unknown, TerrainSample& g, int* front_hint) {
  const Line line{t, x, y, dx, dy};
  TerrainSample lo_g, hi_g;
  LinePoint lo, hi;
  const int hint = g.element;
  if (!(a > 0) || !line.at(-a, hint, lo_g, lo) ||
      !line.at(a, front_hint && *front_hint >= 0 ? *front_hint : lo.element, hi_g, hi))
    return t.sample(x, y, g);
  if (front_hint) *front_hint = hi.element;
  Integral in;
  integrate(line, lo, hi, lo.element >= 0 && hi.element >= 0 ? depth_mesh : depth_unknown, in);
  // Friction and surface are the centre's; when both ends agree exactly they are the centre's too.
  if (same_ground(lo_g, hi_g)) {
    g = lo_g;
  } else {
    g.element = lo.element;
    if (!t.sample(x, y, g)) return false;
  }
  const double inv = 0.5 / a, along = (hi.z - lo.z) * inv, across = in.cross * inv;
  g.z = in.z * inv;
  const Vec3 up(-(along * dx - across * dy), -(along * dy + across * dx), 1.0);
  const double q = up.squaredNorm();
  g.normal = q == 1.0 ? up : Vec3(up / std::sqrt(q));  // Eigen's normalized(), without its division by 1 on the level
  g.element = lo.element;
  return true;
}

}  // namespace crashsim
