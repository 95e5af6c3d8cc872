// RoadMesh: orientation, uniform-grid point location, shape-function interpolation, off-road continuation.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "crashsim/errors.h"
#include "crashsim/road.h"

namespace crashsim {

namespace {

// Barycentric tolerance (relative to twice the element area): points this close outside an edge count as in,
// so a point on a shared edge is never missed by both neighbours.
constexpr double kInsideTol = 1e-9;
// Cell-coordinate band around cell lines within which a query also looks into the neighbouring cell.
constexpr double kCellTol = 1e-9;
// Limits of the point-location grid (build_index), per element on average: cells its box reaches, pairs of
// elements sharing a cell. Shipped roads reach 4 and 22 (patch edges are lined with slivers h/20 wide).
constexpr double kMaxCellsPerTriangle = 16;
constexpr double kMaxPairsPerTriangle = 500;
// Elements a hinted query walks through before it falls back to the grid: a wheel's footprint ends move a few
// centimetres per step and lie at most a footprint apart, one or two elements of a 0.5 m mesh.
constexpr int kMaxWalk = 4;

// Twice the signed area of (u, v, p): the edge function of edge u->v evaluated at p. Written so that the
// reversed edge v->u gives exactly the negated value in floating point.
inline double edge_fn(double ux, double uy, double vx, double vy, double px, double py) {
  return (ux - px) * (vy - py) - (uy - py) * (vx - px);
}

[[noreturn]] void broken(const std::string& what) { throw InputError("road mesh: " + what); }

}  // namespace

RoadMesh::RoadMesh(std::vector<RoadNode> nodes, std::vector<RoadTriangle> triangles,
                   std::vector<std::string> surface_names, int off_road_surface, SurfaceFriction off_road_friction)
    : nodes_(std::move(nodes)),
      surface_names_(std::move(surface_names)),
      off_road_surface_(off_road_surface),
      off_road_friction_(off_road_friction) {
  if (triangles.empty()) broken("no triangles");
  nodes_.shrink_to_fit(), triangles.shrink_to_fit();  // the mesh lives for the whole run: no growth slack
  if (nodes_.size() >= std::numeric_limits<std::uint32_t>::max()) broken("too many nodes");
  for (size_t i = 0; i < nodes_.size(); ++i) {
    const RoadNode& n = nodes_[i];
    if (!std::isfinite(n.x) || !std::isfinite(n.y) || !std::isfinite(n.z))
      broken("node " + std::to_string(i) + " has a non-finite coordinate");
    if (n.surface >= surface_names_.size()) broken("node " + std::to_string(i) + " has an unknown surface");
  }
  double e2_max = 0;
  for (size_t k = 0; k < triangles.size(); ++k) {
    RoadTriangle& t = triangles[k];
    for (std::uint32_t id : t.n)
      if (id >= nodes_.size()) broken("triangle " + std::to_string(k) + " refers to a missing node");
    const RoadNode &a = nodes_[t.n[0]], &b = nodes_[t.n[1]], &c = nodes_[t.n[2]];
    double d = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    const auto len = [](const RoadNode& u, const RoadNode& v) { return std::hypot(u.x - v.x, u.y - v.y); };
    const double e = std::max({len(a, b), len(b, c), len(c, a)}), e2 = e * e;
    if (!(std::abs(d) > 1e-9 * e2))
      broken("triangle " + std::to_string(k) + " has a degenerate (zero-area or vertical) footprint near (" +
             std::to_string(a.x) + ", " + std::to_string(a.y) + ")");
    if (d < 0) std::swap(t.n[1], t.n[2]);
    e2_max = std::max(e2_max, e2);
  }
  // An element accepts points up to kInsideTol times its height outside an edge; heights and edges are at most
  // the longest edge L, so edge functions above 2 kInsideTol L^2 (a factor 2 to spare) put the point out of
  // every other element's reach.
  hint_edge_min_ = 4.0 * kInsideTol * e2_max;
  std::vector<Corners> corners(triangles.size());
  for (size_t k = 0; k < triangles.size(); ++k) {
    for (int e = 0; e < 3; ++e) {
      const RoadNode& n = nodes_[triangles[k].n[e]];
      corners[k].x[e] = n.x, corners[k].y[e] = n.y, corners[k].z[e] = n.z;
    }
    const RoadNode &a = nodes_[triangles[k].n[0]], &b = nodes_[triangles[k].n[1]], &c = nodes_[triangles[k].n[2]];
    const auto same = [&](float RoadNode::*f) { return a.*f == b.*f && a.*f == c.*f; };
    corners[k].first_node = triangles[k].n[0];
    corners[k].uniform = a.surface == b.surface && a.surface == c.surface && same(&RoadNode::mu_long_peak) &&
                         same(&RoadNode::mu_long_slide) && same(&RoadNode::mu_lat_peak) &&
                         same(&RoadNode::mu_lat_slide) && same(&RoadNode::slip_peak);
  }
  corners_ = Shared<Corners>(std::move(corners));
  tris_ = Shared<RoadTriangle>(std::move(triangles));
  build_neighbours();
  std::vector<Vec3> normals(tris_.size());
  for (size_t k = 0; k < tris_.size(); ++k) {
    const RoadNode &a = nodes_[tris_[k].n[0]], &b = nodes_[tris_[k].n[1]], &c = nodes_[tris_[k].n[2]];
    const Vec3 ab(b.x - a.x, b.y - a.y, b.z - a.z), ac(c.x - a.x, c.y - a.y, c.z - a.z);
    normals[k] = ab.cross(ac).normalized();  // counter-clockwise in plan, so z > 0
  }
  normals_ = Shared<Vec3>(std::move(normals));
  build_index();
  build_planar();
  if (off_road_surface_ >= 0) build_off_road_field();
}

// Element x lies on element r's plane: the same normal bits, and its corners within 1e-12 m of r's plane at heights
// below 10 km (so rounding in any height interpolated on either stays far below the footprint's 1e-9 m test).
bool RoadMesh::same_plane(int r, int x) const {
  const Vec3 &nr = normals_[r], &nx = normals_[x];
  if (nr.x() != nx.x() || nr.y() != nx.y() || nr.z() != nx.z()) return false;
  const Corners &a = corners_[r], &b = corners_[x];
  const double gx = -nr.x() / nr.z(), gy = -nr.y() / nr.z();
  for (int k = 0; k < 3; ++k) {
    const double on = a.z[0] + gx * (b.x[k] - a.x[0]) + gy * (b.y[k] - a.y[0]);
    if (!(std::abs(b.z[k] - on) <= 1e-12 && std::abs(b.z[k]) <= 1e4)) return false;
  }
  return true;
}

// planar_between(e, f) for f across an edge of e: their quadrilateral is strictly convex (a segment between points
// within the inside tolerance of e and f stays within it of the pair), and every element listed in a grid cell
// that either box reaches (widened by 1 um: any element a point near the pair can be sampled in) is on e's plane
// with all three neighbours (no mesh edge, so no off-road sample, near the pair).
void RoadMesh::build_planar() {
  const size_t n = tris_.size();
  std::vector<std::int32_t> cell_plane(static_cast<size_t>(nx_) * ny_, -1);  // an element of its one plane
  for (size_t c = 0; c < cell_plane.size(); ++c) {
    bool one = cell_start_[c] < cell_start_[c + 1];
    const int r = one ? static_cast<int>(cell_tris_[cell_start_[c]]) : -1;
    for (std::uint32_t k = cell_start_[c]; one && k < cell_start_[c + 1]; ++k) {
      const int x = static_cast<int>(cell_tris_[k]);
      one = same_plane(r, x) && neighbours_[3 * x] >= 0 && neighbours_[3 * x + 1] >= 0 && neighbours_[3 * x + 2] >= 0;
    }
    if (one) cell_plane[c] = r;
  }
  constexpr double kReach_m = 1e-6;
  std::vector<bool> flat(n);
  for (size_t e = 0; e < n; ++e) {
    const Corners& k = corners_[e];
    const auto cell = [&](double v, double o) { return static_cast<int>(std::floor((v - o) * inv_cell_)); };
    const int i0 = cell(std::min({k.x[0], k.x[1], k.x[2]}) - kReach_m, origin_.x());
    const int i1 = cell(std::max({k.x[0], k.x[1], k.x[2]}) + kReach_m, origin_.x());
    const int j0 = cell(std::min({k.y[0], k.y[1], k.y[2]}) - kReach_m, origin_.y());
    const int j1 = cell(std::max({k.y[0], k.y[1], k.y[2]}) + kReach_m, origin_.y());
    bool ok = i0 >= 0 && j0 >= 0 && i1 < nx_ && j1 < ny_;
    for (int j = j0; ok && j <= j1; ++j)
      for (int i = i0; ok && i <= i1; ++i) {
        const int r = cell_plane[static_cast<size_t>(j) * nx_ + i];
        ok = r >= 0 && same_plane(r, static_cast<int>(e));
      }
    flat[e] = ok;
  }
  std::vector<std::uint8_t> across(3 * n, 0);
  for (size_t e = 0; e < n; ++e)
    for (int s = 0; s < 3; ++s) {
      const int f = neighbours_[3 * e + s];
      if (f < 0 || !flat[e] || !flat[static_cast<size_t>(f)]) continue;
      const Corners &k = corners_[e], &l = corners_[static_cast<size_t>(f)];
      const int u = (s + 1) % 3, v = (s + 2) % 3;  // the shared edge; s is e's corner opposite it
      int q = 0;  // f's corner opposite it
      while (q < 2 && ((l.x[q] == k.x[u] && l.y[q] == k.y[u]) || (l.x[q] == k.x[v] && l.y[q] == k.y[v]))) ++q;
      const double px = k.x[s], py = k.y[s], qx = l.x[q], qy = l.y[q];
      const double su = edge_fn(px, py, qx, qy, k.x[u], k.y[u]), sv = edge_fn(px, py, qx, qy, k.x[v], k.y[v]);
      const double margin = 1e-6 * ((qx - px) * (qx - px) + (qy - py) * (qy - py));
      across[3 * e + s] = (su > margin && sv < -margin) || (su < -margin && sv > margin);
    }
  planar_across_ = Shared<std::uint8_t>(std::move(across));
}

bool RoadMesh::planar_between(int a, int b) const {
  if (a < 0 || static_cast<size_t>(a) >= tris_.size()) return false;
  const size_t k = 3 * static_cast<size_t>(a);
  for (int e = 0; e < 3; ++e)
    if (neighbours_[k + e] == b) return planar_across_[k + e] != 0;
  return false;
}

void RoadMesh::set_drawing(std::vector<RoadMarking> markings, std::vector<std::vector<Vec2>> bump_outlines) {
  markings_ = std::move(markings);
  bump_outlines_ = std::move(bump_outlines);
}

// Across edge e of a triangle (the edge opposite its node e) lies the triangle sharing that pair of nodes.
void RoadMesh::build_neighbours() {
  std::vector<std::pair<std::uint64_t, std::uint32_t>> edges(3 * tris_.size());  // node pair, 3 tri + edge
  for (size_t k = 0; k < tris_.size(); ++k)
    for (int e = 0; e < 3; ++e) {
      const std::uint64_t u = tris_[k].n[(e + 1) % 3], v = tris_[k].n[(e + 2) % 3];
      edges[3 * k + e] = {std::min(u, v) << 32 | std::max(u, v), static_cast<std::uint32_t>(3 * k + e)};
    }
  std::sort(edges.begin(), edges.end());
  std::vector<std::int32_t> neighbours(3 * tris_.size(), -1);
  for (size_t i = 0; i + 1 < edges.size(); ++i)
    if (edges[i].first == edges[i + 1].first && (i + 2 == edges.size() || edges[i + 2].first != edges[i].first) &&
        (i == 0 || edges[i - 1].first != edges[i].first)) {  // an edge shared by exactly two triangles
      neighbours[edges[i].second] = static_cast<std::int32_t>(edges[i + 1].second / 3);
      neighbours[edges[i + 1].second] = static_cast<std::int32_t>(edges[i].second / 3);
    }
  neighbours_ = Shared<std::int32_t>(std::move(neighbours));
}

void RoadMesh::build_index() {
  bbox_min_ = {nodes_[tris_[0].n[0]].x, nodes_[tris_[0].n[0]].y};
  bbox_max_ = bbox_min_;
  double area2 = 0;
  for (const RoadTriangle& t : tris_) {
    const RoadNode &a = nodes_[t.n[0]], &b = nodes_[t.n[1]], &c = nodes_[t.n[2]];
    for (const RoadNode* n : {&a, &b, &c}) {
      bbox_min_ = bbox_min_.cwiseMin(Vec2(n->x, n->y));
      bbox_max_ = bbox_max_.cwiseMax(Vec2(n->x, n->y));
    }
    area2 += (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  }
  // A cell about one element across keeps a cell's list short; bound the cell count for sparse footprints.
  cell_ = std::sqrt(area2 / static_cast<double>(tris_.size()));
  const Vec2 ext = bbox_max_ - bbox_min_;
  const double max_cells = 4.0 * static_cast<double>(tris_.size()) + 1024.0;
  const double cells = (ext.x() / cell_ + 3) * (ext.y() / cell_ + 3);
  if (cells > max_cells) cell_ *= std::sqrt(cells / max_cells);
  inv_cell_ = 1.0 / cell_;
  origin_ = bbox_min_ - Vec2(cell_, cell_);  // one empty ring of cells around the mesh
  nx_ = static_cast<int>(std::ceil(ext.x() * inv_cell_)) + 2;
  ny_ = static_cast<int>(std::ceil(ext.y() * inv_cell_)) + 2;

  // Cells a triangle's bounding box reaches, computed with the query's own formula.
  struct Span { int i0, i1, j0, j1; };
  std::vector<Span> spans(tris_.size());
  // A cell about one element across holds a handful; these bounds keep the index linear in the element count
  // (and check_no_overlap's pairs per cell bounded) whatever the elements' shapes.
  const double max_entries = kMaxCellsPerTriangle * static_cast<double>(tris_.size()) + 4096.0;
  double entries = 0;
  // Cells grown for a sparse footprint hold proportionally more elements of average size.
  const double per_cell_expected = cell_ * cell_ / (0.5 * area2 / static_cast<double>(tris_.size()));
  const double max_pairs = kMaxPairsPerTriangle * std::max(1.0, 0.5 * per_cell_expected) * tris_.size() + 1e5;
  std::vector<std::uint32_t> count(static_cast<size_t>(nx_) * ny_ + 1, 0);
  for (size_t k = 0; k < tris_.size(); ++k) {
    const RoadTriangle& t = tris_[k];
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (std::uint32_t id : t.n) {
      x0 = std::min(x0, nodes_[id].x), x1 = std::max(x1, nodes_[id].x);
      y0 = std::min(y0, nodes_[id].y), y1 = std::max(y1, nodes_[id].y);
    }
    // A box reaching a cell line by less than kCellTol does not claim the cell beyond; locate() probes it.
    const auto lo = [](double v) { return static_cast<int>(std::floor(v + kCellTol)); };
    const auto hi = [](double v, int l) { return std::max(l, static_cast<int>(std::ceil(v - kCellTol)) - 1); };
    Span s;
    s.i0 = lo((x0 - origin_.x()) * inv_cell_), s.i1 = hi((x1 - origin_.x()) * inv_cell_, s.i0);
    s.j0 = lo((y0 - origin_.y()) * inv_cell_), s.j1 = hi((y1 - origin_.y()) * inv_cell_, s.j0);
    spans[k] = s;
    entries += (double(s.i1) - s.i0 + 1) * (double(s.j1) - s.j0 + 1);
    if (entries > max_entries)
      broken("elements too long and thin for point location (their boxes reach more than " +
             std::to_string(long(kMaxCellsPerTriangle)) + " grid cells each on average; slivers or a fan?)");
    for (int j = s.j0; j <= s.j1; ++j)
      for (int i = s.i0; i <= s.i1; ++i) ++count[static_cast<size_t>(j) * nx_ + i + 1];
  }
  // Point location tests a cell's elements one by one and check_no_overlap every pair in a cell: bound the pairs.
  double pairs = 0;
  for (std::uint32_t c : count) pairs += 0.5 * double(c) * c;
  if (pairs > max_pairs)
    broken("elements too long and thin for point location (" + std::to_string(long(pairs)) +
           " pairs of elements share grid cells, limit " + std::to_string(long(max_pairs)) + "; slivers or a fan?)");
  std::partial_sum(count.begin(), count.end(), count.begin());
  std::vector<std::uint32_t> cell_tris(count.back(), 0), fill = count;
  for (size_t k = 0; k < tris_.size(); ++k) {
    const Span& s = spans[k];
    for (int j = s.j0; j <= s.j1; ++j)
      for (int i = s.i0; i <= s.i1; ++i) cell_tris[fill[static_cast<size_t>(j) * nx_ + i]++] = k;
  }
  sort_cells_by_overlap(count, cell_tris);
  cell_start_ = Shared<std::uint32_t>(std::move(count));
  cell_tris_ = Shared<std::uint32_t>(std::move(cell_tris));
}

// Triangles that cover most of a cell first: a query usually stops at the first or second test.
void RoadMesh::sort_cells_by_overlap(const std::vector<std::uint32_t>& start,
                                     std::vector<std::uint32_t>& cell_tris) const {
  std::vector<double> box(4 * tris_.size());
  for (size_t k = 0; k < tris_.size(); ++k) {
    double* b = &box[4 * k];
    b[0] = b[2] = 1e300, b[1] = b[3] = -1e300;
    for (std::uint32_t id : tris_[k].n) {
      b[0] = std::min(b[0], nodes_[id].x), b[1] = std::max(b[1], nodes_[id].x);
      b[2] = std::min(b[2], nodes_[id].y), b[3] = std::max(b[3], nodes_[id].y);
    }
  }
  for (int j = 0; j < ny_; ++j)
    for (int i = 0; i < nx_; ++i) {
      const size_t c = static_cast<size_t>(j) * nx_ + i;
      const double cx0 = origin_.x() + i * cell_, cy0 = origin_.y() + j * cell_;
      const auto overlap = [&](std::uint32_t k) {
        const double* b = &box[4 * k];
        const double w = std::min(b[1], cx0 + cell_) - std::max(b[0], cx0);
        const double h = std::min(b[3], cy0 + cell_) - std::max(b[2], cy0);
        return std::max(w, 0.0) * std::max(h, 0.0);
      };
      std::sort(cell_tris.begin() + start[c], cell_tris.begin() + start[c + 1],
                [&](std::uint32_t a, std::uint32_t b) {
                  const double oa = overlap(a), ob = overlap(b);
                  return oa != ob ? oa > ob : a < b;
                });
    }
}

void RoadMesh::edge_functions(int tri, double x, double y, double w[3]) const {
  const Corners& k = corners_[tri];
  w[0] = edge_fn(k.x[1], k.y[1], k.x[2], k.y[2], x, y);
  w[1] = edge_fn(k.x[2], k.y[2], k.x[0], k.y[0], x, y);
  w[2] = edge_fn(k.x[0], k.y[0], k.x[1], k.y[1], x, y);
}

int RoadMesh::find_in_cell(int i, int j, double x, double y, double w[3]) const {
  if (i < 0 || j < 0 || i >= nx_ || j >= ny_) return -1;
  const size_t c = static_cast<size_t>(j) * nx_ + i;
  for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
    edge_functions(static_cast<int>(cell_tris_[k]), x, y, w);
    const double tol = -kInsideTol * (w[0] + w[1] + w[2]);
    if (w[0] >= tol && w[1] >= tol && w[2] >= tol) return static_cast<int>(cell_tris_[k]);
  }
  return -1;
}

int RoadMesh::locate(double x, double y) const {
  double w[3];
  return locate(x, y, w);
}

int RoadMesh::locate(double x, double y, double w[3]) const {
  if (!std::isfinite(x) || !std::isfinite(y)) return -1;
  const double fx = (x - origin_.x()) * inv_cell_, fy = (y - origin_.y()) * inv_cell_;
  if (!(fx >= 0 && fy >= 0 && fx < nx_ && fy < ny_)) return -1;
  const int i = static_cast<int>(fx), j = static_cast<int>(fy);
  int k = find_in_cell(i, j, x, y, w);
  if (k >= 0) return k;
  // Within kCellTol of a cell line the triangle may be listed only on the other side (see build_index).
  const int di = fx - i < kCellTol ? -1 : (i + 1 - fx < kCellTol ? 1 : 0);
  const int dj = fy - j < kCellTol ? -1 : (j + 1 - fy < kCellTol ? 1 : 0);
  if (di && (k = find_in_cell(i + di, j, x, y, w)) >= 0) return k;
  if (dj && (k = find_in_cell(i, j + dj, x, y, w)) >= 0) return k;
  if (di && dj) k = find_in_cell(i + di, j + dj, x, y, w);
  return k;
}

inline void RoadMesh::fill(int tri, const double w[3], TerrainSample& out) const {
  const Corners& k = corners_[tri];
  const double d = w[0] + w[1] + w[2];
  const double l0 = w[0] / d, l1 = w[1] / d, l2 = w[2] / d;  // divisions, not a reciprocal: exact at vertices
  out.z = l0 * k.z[0] + l1 * k.z[1] + l2 * k.z[2];
  out.normal = normals_[tri];
  out.on_mesh = true;
  out.element = tri;
  if (k.uniform) {  // what the interpolation below gives for equal values, without reading three nodes
    const RoadNode& a = nodes_[k.first_node];
    out.friction = SurfaceFriction{a.mu_long_peak, a.mu_long_slide, a.mu_lat_peak, a.mu_lat_slide, a.slip_peak};
    out.surface = a.surface;
    return;
  }
  const RoadTriangle& t = tris_[tri];
  const RoadNode &a = nodes_[t.n[0]], &b = nodes_[t.n[1]], &c = nodes_[t.n[2]];
  // Equal node values are passed through exactly, not re-summed: a uniform surface then reads the same
  // friction bit for bit everywhere (the wheels' tyre-curve memo keys on it).
  const auto mix = [&](float RoadNode::*f) {
    return a.*f == b.*f && a.*f == c.*f ? double(a.*f) : l0 * a.*f + l1 * b.*f + l2 * c.*f;
  };
  out.friction.mu_long_peak = mix(&RoadNode::mu_long_peak);
  out.friction.mu_long_slide = mix(&RoadNode::mu_long_slide);
  out.friction.mu_lat_peak = mix(&RoadNode::mu_lat_peak);
  out.friction.mu_lat_slide = mix(&RoadNode::mu_lat_slide);
  out.friction.slip_peak = mix(&RoadNode::slip_peak);
  const RoadNode& heaviest = l0 >= l1 ? (l0 >= l2 ? a : c) : (l1 >= l2 ? b : c);
  out.surface = heaviest.surface;
}

// From the hint, step across the edge the point lies farthest beyond until an element holds the point clearly
// inside (then it is the one locate() finds: no other element's tolerance reaches it) or the walk is given up.
inline int RoadMesh::walk(int tri, double x, double y, double w[3]) const {
  if (tri < 0 || static_cast<size_t>(tri) >= tris_.size()) return -1;
  for (int step = 0; step < kMaxWalk; ++step) {
    edge_functions(tri, x, y, w);
    if (w[0] > hint_edge_min_ && w[1] > hint_edge_min_ && w[2] > hint_edge_min_) return tri;
    const int e = w[0] <= w[1] ? (w[0] <= w[2] ? 0 : 2) : (w[1] <= w[2] ? 1 : 2);
    if (!(w[e] < 0)) return -1;  // within the tolerance band of an edge: only locate() decides
    tri = neighbours_[3 * static_cast<size_t>(tri) + e];
    if (tri < 0) return -1;
  }
  return -1;
}

bool RoadMesh::sample(double x, double y, TerrainSample& out) const {
  double w[3];
  int tri = walk(out.element, x, y, w);
  if (tri < 0) tri = locate(x, y, w);
  if (tri >= 0) {
    fill(tri, w, out);
    return true;
  }
  out.element = -1;
  if (off_road_surface_ < 0 || !std::isfinite(x) || !std::isfinite(y)) return false;
  off_road(x, y, out);
  return true;
}

// Off the mesh the ground is the bilinear interpolation of heights at the cell-grid corners: corners on the mesh
// take the mesh height, the others the mean of their already-known neighbours, ring by ring outwards. Beyond
// the grid the outermost values continue. The result is continuous off the mesh and meets the mesh edge to
// within the mesh's own variation over one cell.
void RoadMesh::build_off_road_field() {
  const int cx = nx_ + 1, cy = ny_ + 1;
  std::vector<float> corner_z(static_cast<size_t>(cx) * cy, 0.0f);
  std::vector<char> known(corner_z.size(), 0);
  bool any = false;
  TerrainSample s;
  for (int j = 0; j < cy; ++j)
    for (int i = 0; i < cx; ++i) {
      double w[3];
      const int tri = locate(origin_.x() + i * cell_, origin_.y() + j * cell_, w);
      if (tri < 0) continue;
      fill(tri, w, s);
      corner_z[static_cast<size_t>(j) * cx + i] = static_cast<float>(s.z);
      known[static_cast<size_t>(j) * cx + i] = 1, any = true;
    }
  if (!any) {  // a mesh smaller than one cell: a level plane at its mean height
    double z = 0;
    for (const RoadNode& n : nodes_) z += n.z;
    std::fill(corner_z.begin(), corner_z.end(), static_cast<float>(z / nodes_.size()));
    corner_z_ = Shared<float>(std::move(corner_z));
    return;
  }
  // Layer by layer outwards (breadth first): each new corner averages its neighbours of earlier layers.
  std::vector<size_t> layer, next;
  for (size_t c = 0; c < known.size(); ++c)
    if (known[c]) layer.push_back(c);
  std::vector<char> queued = known;
  while (!layer.empty()) {
    next.clear();
    for (size_t c : layer) {
      const int i = static_cast<int>(c % cx), j = static_cast<int>(c / cx);
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int ii = i + di, jj = j + dj;
          if (ii < 0 || jj < 0 || ii >= cx || jj >= cy) continue;
          const size_t cc = static_cast<size_t>(jj) * cx + ii;
          if (!queued[cc]) queued[cc] = 1, next.push_back(cc);
        }
    }
    std::sort(next.begin(), next.end());
    for (size_t c : next) {
      const int i = static_cast<int>(c % cx), j = static_cast<int>(c / cx);
      double sum = 0;
      int n = 0;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int ii = i + di, jj = j + dj;
          if (ii < 0 || jj < 0 || ii >= cx || jj >= cy) continue;
          const size_t cc = static_cast<size_t>(jj) * cx + ii;
          if (known[cc]) sum += corner_z[cc], ++n;
        }
      corner_z[c] = static_cast<float>(sum / n);
    }
    for (size_t c : next) known[c] = 1;
    layer.swap(next);
  }
  corner_z_ = Shared<float>(std::move(corner_z));
}

void RoadMesh::off_road(double x, double y, TerrainSample& out) const {
  const int cx = nx_ + 1;
  const double fx = std::clamp((x - origin_.x()) * inv_cell_, 0.0, static_cast<double>(nx_));
  const double fy = std::clamp((y - origin_.y()) * inv_cell_, 0.0, static_cast<double>(ny_));
  const int i = std::min(static_cast<int>(fx), nx_ - 1), j = std::min(static_cast<int>(fy), ny_ - 1);
  const double u = fx - i, v = fy - j;
  const size_t c = static_cast<size_t>(j) * cx + i;
  const double z00 = corner_z_[c], z10 = corner_z_[c + 1], z01 = corner_z_[c + cx], z11 = corner_z_[c + cx + 1];
  out.z = (1 - v) * ((1 - u) * z00 + u * z10) + v * ((1 - u) * z01 + u * z11);
  // Gradient of the bilinear patch; zero along an axis where the point was clamped to the grid.
  const bool in_x = (x - origin_.x()) * inv_cell_ == fx, in_y = (y - origin_.y()) * inv_cell_ == fy;
  const double dzdx = in_x ? ((1 - v) * (z10 - z00) + v * (z11 - z01)) * inv_cell_ : 0.0;
  const double dzdy = in_y ? ((1 - u) * (z01 - z00) + u * (z11 - z10)) * inv_cell_ : 0.0;
  out.normal = Vec3(-dzdx, -dzdy, 1.0).normalized();
  out.friction = off_road_friction_;
  out.surface = off_road_surface_;
  out.on_mesh = false;
}

size_t RoadMesh::memory_bytes() const {
  return nodes_.capacity() * sizeof(RoadNode) + tris_.size() * sizeof(RoadTriangle) +
         normals_.size() * sizeof(Vec3) + neighbours_.size() * sizeof(std::int32_t) + corners_.size() * sizeof(Corners) +
         (cell_start_.size() + cell_tris_.size()) * sizeof(std::uint32_t) + corner_z_.size() * sizeof(float) +
         planar_across_.size();
}

RoadMesh RoadMesh::with_friction(const SurfaceTable& surfaces, SurfaceFriction off_road) const {
  if (surfaces.size() != surface_names_.size()) broken("surface table does not match the mesh's surfaces");
  for (std::size_t k = 0; k < surfaces.size(); ++k)
    if (surfaces[k].name != surface_names_[k]) broken("surface table does not match the mesh's surfaces");
  RoadMesh m = *this;
  for (RoadNode& n : m.nodes_) set_node_friction(n, surfaces[n.surface].friction);
  m.off_road_friction_ = off_road;
  return m;
}

void RoadMesh::check_no_overlap() const {
  // Separating-axis test on the footprints of every pair sharing a cell; touching edges do not count.
  const auto separated = [&](const RoadTriangle& p, const RoadTriangle& q) {
    for (const RoadTriangle* t : {&p, &q})
      for (int e = 0; e < 3; ++e) {
        const RoadNode &u = nodes_[t->n[e]], &v = nodes_[t->n[(e + 1) % 3]];
        const double axx = -(v.y - u.y), axy = v.x - u.x;
        const double len = std::hypot(axx, axy);
        double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
        int which = 0;
        for (const RoadTriangle* s : {&p, &q}) {
          for (std::uint32_t id : s->n) {
            const double d = axx * nodes_[id].x + axy * nodes_[id].y;
            lo[which] = std::min(lo[which], d), hi[which] = std::max(hi[which], d);
          }
          ++which;
        }
        if (std::min(hi[0], hi[1]) - std::max(lo[0], lo[1]) <= 1e-9 * len * len) return true;
      }
    return false;
  };
  for (size_t c = 0; c + 1 < cell_start_.size(); ++c)
    for (std::uint32_t a = cell_start_[c]; a < cell_start_[c + 1]; ++a)
      for (std::uint32_t b = a + 1; b < cell_start_[c + 1]; ++b)
        if (!separated(tris_[cell_tris_[a]], tris_[cell_tris_[b]])) {
          const RoadNode& n = nodes_[tris_[cell_tris_[a]].n[0]];
          broken("triangles " + std::to_string(cell_tris_[a]) + " and " + std::to_string(cell_tris_[b]) +
                 " overlap in plan near (" + std::to_string(n.x) + ", " + std::to_string(n.y) + ")");
        }
}

}  // namespace crashsim
