// Contact of two body contours: their convex hulls in the world, the overlap polygon (Sutherland-Hodgman), the
// contact normal from the overlap's boundary (docs/collision.md: the struck edge, or the common chord).
#include <algorithm>
#include <cmath>

#include "collision/internal.h"

namespace crashsim {

namespace {

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// The contour's corners in the world (horizontal projection), as a counter-clockwise convex hull; the mean
// height of the corners in `z`.
void world_hull(const VehicleParams& p, const VehicleState& s, Polygon& hull, double& z) {
  using namespace vs;
  const Mat3 R = body_rotation(s.x);
  const Vec3 pos = s.x.segment<3>(kX);
  const double zb = p.bumper_height_m - p.cg_height_m;
  std::array<Vec2, kMaxHull> pts{};
  const int n = std::min<int>(static_cast<int>(p.contour_m.size()), kMaxHull - 1);
  z = 0;
  for (int i = 0; i < n; ++i) {
    const Vec3 w = pos + R * Vec3(p.contour_m[i].x(), p.contour_m[i].y(), zb);
    pts[i] = w.head<2>();
    z += w.z() / n;
  }
  // Andrew's monotone chain: sorted by x then y, lower then upper hull.
  std::sort(pts.begin(), pts.begin() + n,
            [](const Vec2& a, const Vec2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  int k = 0;
  for (int i = 0; i < n; ++i) {
    while (k >= 2 && cross(hull.p[k - 1] - hull.p[k - 2], pts[i] - hull.p[k - 2]) <= 0) --k;
    hull.p[k++] = pts[i];
  }
  for (int i = n - 2, lower = k + 1; i >= 0; --i) {
    while (k >= lower && cross(hull.p[k - 1] - hull.p[k - 2], pts[i] - hull.p[k - 2]) <= 0) --k;
    hull.p[k++] = pts[i];
  }
  hull.n = k - 1;  // the last point repeats the first
}

// The part of `subject` inside the convex `clip` (both counter-clockwise).
void clip_polygon(const Polygon& subject, const Polygon& clip, Polygon& out) {
  Polygon cur = subject, next;
  for (int e = 0; e < clip.n && cur.n > 0; ++e) {
    const Vec2 a = clip.p[e], d = clip.p[(e + 1) % clip.n] - a;
    next.n = 0;
    for (int i = 0; i < cur.n; ++i) {
      const Vec2 P = cur.p[i], Q = cur.p[(i + 1) % cur.n];
      const double fp = cross(d, P - a), fq = cross(d, Q - a);
      if (fp >= 0) next.p[next.n++] = P;
      if ((fp >= 0) != (fq >= 0)) next.p[next.n++] = P + (fp / (fp - fq)) * (Q - P);
    }
    cur = next;
  }
  out = cur;
}

// The length of segment [a, b] inside the convex `poly` (Cyrus-Beck).
double length_inside(const Vec2& a, const Vec2& b, const Polygon& poly) {
  double lo = 0, hi = 1;
  const Vec2 ab = b - a;
  for (int e = 0; e < poly.n && lo < hi; ++e) {
    const Vec2 c = poly.p[e], d = poly.p[(e + 1) % poly.n] - c;
    const double f0 = cross(d, a - c), df = cross(d, ab);  // inside: f0 + t df >= 0
    if (df == 0) {
      if (f0 < 0) return 0;
    } else if (df > 0) {
      lo = std::max(lo, -f0 / df);
    } else {
      hi = std::min(hi, -f0 / df);
    }
  }
  return hi > lo ? (hi - lo) * ab.norm() : 0.0;
}

double bounding_radius(const VehicleParams& p) {
  double r = 0;
  for (const Vec2& c : p.contour_m) r = std::max(r, c.norm());
  return r;
}

}  // namespace

bool chord(const Polygon& poly, const Vec2& n, double s, double& lo, double& hi) {
  const Vec2 t(-n.y(), n.x());
  lo = 1e300, hi = -1e300;
  for (int i = 0; i < poly.n; ++i) {
    const Vec2 P = poly.p[i], Q = poly.p[(i + 1) % poly.n];
    const double sp = t.dot(P) - s, sq = t.dot(Q) - s;
    if ((sp >= 0) != (sq >= 0) || sp == 0) {
      const double f = (sp == sq) ? 0.0 : sp / (sp - sq);
      const double a = n.dot(P + f * (Q - P));
      lo = std::min(lo, a), hi = std::max(hi, a);
    }
  }
  return hi >= lo;
}

void overlap(const VehicleParams& p1, const VehicleState& s1, const VehicleParams& p2, const VehicleState& s2,
             Overlap& o) {
  using namespace vs;
  o.contact = ContourContact{};
  o.common.n = 0;
  const Vec2 c1 = s1.x.segment<2>(kX), c2 = s2.x.segment<2>(kX);
  if ((c2 - c1).norm() > bounding_radius(p1) + bounding_radius(p2)) return;
  double z1 = 0, z2 = 0;
  world_hull(p1, s1, o.a, z1);
  world_hull(p2, s2, o.b, z2);
  clip_polygon(o.a, o.b, o.common);
  const Polygon& q = o.common;
  double area2 = 0;
  Vec2 centroid6 = Vec2::Zero();
  for (int i = 0; i < q.n; ++i) {
    const Vec2 P = q.p[i], Q = q.p[(i + 1) % q.n];
    const double c = cross(P, Q);
    area2 += c;
    centroid6 += c * (P + Q);
  }
  if (!(area2 > 1e-12)) return;
  // Normal: vehicle 1's outward edge normals weighted by the length of each edge inside vehicle 2. By the
  // overlap's closure this is the inward normal of what vehicle 2 presents: its struck edge, or the common chord.
  Vec2 N = Vec2::Zero();
  for (int i = 0; i < o.a.n; ++i) {
    const Vec2 P = o.a.p[i], Q = o.a.p[(i + 1) % o.a.n], d = Q - P;
    const double len = d.norm();
    if (len > 0) N += Vec2(d.y(), -d.x()) * (length_inside(P, Q, o.b) / len);
  }
  const Vec2 centroid = centroid6 / (3.0 * area2);
  o.contact.point = Vec3(centroid.x(), centroid.y(), 0.5 * (z1 + z2));
  o.contact.area_m2 = 0.5 * area2;
  measure_along(o, N.norm() > 1e-9 ? Vec2(N.normalized()) : Vec2((c2 - c1).normalized()));
}

void measure_along(Overlap& o, const Vec2& normal) {
  const Polygon& q = o.common;
  ContourContact& c = o.contact;
  c.normal = normal;
  const Vec2 t(-c.normal.y(), c.normal.x());
  // Depth: the overlap's largest thickness along the normal. The thickness of a convex polygon is piecewise linear
  // across it, so its largest value is at a vertex; the plain extent along the normal would add width x tilt.
  double depth = 0, tlo = 1e300, thi = -1e300;
  for (int i = 0; i < q.n; ++i) {
    const double s = t.dot(q.p[i]);
    double lo = 0, hi = 0;
    if (chord(q, c.normal, s, lo, hi)) depth = std::max(depth, hi - lo);
    tlo = std::min(tlo, s), thi = std::max(thi, s);
  }
  c.touching = true;
  c.depth_m = depth;
  c.width_m = thi - tlo;
}

ContourContact contour_contact(const VehicleParams& p1, const VehicleState& s1, const VehicleParams& p2,
                               const VehicleState& s2) {
  Overlap o;
  overlap(p1, s1, p2, s2, o);
  return o.contact;
}

}  // namespace crashsim
