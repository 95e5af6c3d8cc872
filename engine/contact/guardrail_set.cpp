// Vehicle outline against rigid rails: Kelvin-Voigt elements F_n = k*Delta + h*Delta' (paper eq. 11).
// Geometry and continuity arguments are in docs/guardrails.md.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "crashsim/geometry.h"
#include "crashsim/guardrail.h"

namespace crashsim {

namespace {

double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& t, double length) {
  const double along = std::clamp((p - a).dot(t), 0.0, length);
  return (p - (a + along * t)).norm();
}

}  // namespace

GuardrailSet::GuardrailSet(std::vector<Guardrail> rails, std::vector<Vec2> contour_m, double bumper_height_m,
                           double cg_height_m)
    : rails_(std::move(rails)) {
  if (contour_m.size() < 3 || contour_m.size() > static_cast<size_t>(kMaxContour))
    throw std::invalid_argument("guardrail contact: the contour needs 3 to 32 corners");
  const double zb = bumper_height_m - cg_height_m;
  for (const Vec2& c : contour_m) {
    contour_.emplace_back(c.x(), c.y(), zb);
    contour_extent_ = std::max(contour_extent_, contour_.back().cwiseAbs().maxCoeff());
  }

  double max_half = 0.0, max_blend = 0.0;
  for (int r = 0; r < static_cast<int>(rails_.size()); ++r) {
    max_blend = std::max(max_blend, add_rail(r));
    max_half = std::max(max_half, rails_[r].half_width_m);
  }
  reach_ = max_half + max_blend + 1e-3;
  if (!segs_.empty()) build_grid();
}

double GuardrailSet::add_rail(int r) {
  const auto& pts = rails_[r].nodes_m;
  const int n = static_cast<int>(pts.size());
  if (n < 2) throw std::invalid_argument("guardrail contact: a rail needs at least 2 nodes");
  const int first_node = static_cast<int>(nodes_.size());
  const int first_seg = static_cast<int>(segs_.size());
  for (int j = 0; j + 1 < n; ++j) {
    const Vec2 a = pts[j].head<2>(), d = pts[j + 1].head<2>() - a;
    const double length = d.norm();
    if (length < 1e-6) throw std::invalid_argument("guardrail contact: coincident rail nodes");
    const Vec2 t = d / length;
    segs_.push_back(Segment{a, t, Vec2(-t.y(), t.x()), length, pts[j].z(), pts[j + 1].z(), r, first_node + j});
  }
  double max_blend = 0.0;
  for (int j = 0; j < n; ++j) {
    Node node;
    node.p = pts[j].head<2>();
    node.z = pts[j].z();
    node.rail = r;
    node.free_end = (j == 0 || j == n - 1);
    if (node.free_end) {
      node.bisector = segs_[first_seg + (j == 0 ? 0 : j - 1)].t;
    } else {
      const Segment& before = segs_[first_seg + j - 1];
      const Segment& after = segs_[first_seg + j];
      const Vec2 sum = before.t + after.t;
      node.bisector = sum.norm() > 1e-9 ? Vec2(sum.normalized()) : after.t;
      node.turn = std::atan2(cross2(before.t, after.t), before.t.dot(after.t));
      // A zone short against both segments, so zones of neighbouring nodes never overlap; none where the
      // two lines coincide (a straight rail split into segments costs no more than one segment).
      if (std::abs(node.turn) > 1e-6)
        node.blend = std::min(kBlendMax, 0.25 * std::min(before.length, after.length));
      max_blend = std::max(max_blend, node.blend);
    }
    nodes_.push_back(node);
  }
  return max_blend;
}

void GuardrailSet::build_grid() {
  Vec2 lo = nodes_[0].p, hi = nodes_[0].p;
  for (const Node& nd : nodes_) lo = lo.cwiseMin(nd.p), hi = hi.cwiseMax(nd.p);
  lo.array() -= reach_;
  hi.array() += reach_;
  cell_ = std::max(1.0, 2.0 * reach_);
  const auto dims = [&] {
    nx_ = static_cast<int>(std::floor((hi.x() - lo.x()) / cell_)) + 1;
    ny_ = static_cast<int>(std::floor((hi.y() - lo.y()) / cell_)) + 1;
  };
  for (dims(); static_cast<double>(nx_) * ny_ > 4.0e6; dims()) cell_ *= 2.0;
  origin_ = lo;

  // Each segment goes into every cell it passes within reach of (a point query then needs one cell).
  std::vector<std::vector<int>> seg_cells(static_cast<size_t>(nx_) * ny_), node_cells(seg_cells.size());
  const double half_diag = cell_ * std::sqrt(0.5);
  for (int s = 0; s < static_cast<int>(segs_.size()); ++s) {
    const Segment& g = segs_[s];
    const Vec2 b = g.a + g.length * g.t;
    const int x0 = std::max(0, static_cast<int>((std::min(g.a.x(), b.x()) - reach_ - origin_.x()) / cell_));
    const int x1 = std::min(nx_ - 1, static_cast<int>((std::max(g.a.x(), b.x()) + reach_ - origin_.x()) / cell_));
    const int y0 = std::max(0, static_cast<int>((std::min(g.a.y(), b.y()) - reach_ - origin_.y()) / cell_));
    const int y1 = std::min(ny_ - 1, static_cast<int>((std::max(g.a.y(), b.y()) + reach_ - origin_.y()) / cell_));
    for (int iy = y0; iy <= y1; ++iy)
      for (int ix = x0; ix <= x1; ++ix) {
        const Vec2 centre = origin_ + cell_ * Vec2(ix + 0.5, iy + 0.5);
        if (point_segment_distance(centre, g.a, g.t, g.length) <= reach_ + half_diag)
          seg_cells[static_cast<size_t>(iy) * nx_ + ix].push_back(s);
      }
  }
  // Only nodes that can poke a contour edge: free ends and sharp kinks.
  for (int i = 0; i < static_cast<int>(nodes_.size()); ++i)
    if (nodes_[i].free_end || std::abs(nodes_[i].turn) >= kExposedKink)
      node_cells[cell_of(nodes_[i].p)].push_back(i);

  const auto flatten = [](const std::vector<std::vector<int>>& cells, std::vector<int>& start,
                          std::vector<int>& items) {
    start.assign(1, 0);
    for (const auto& c : cells) {
      items.insert(items.end(), c.begin(), c.end());
      start.push_back(static_cast<int>(items.size()));
    }
  };
  flatten(seg_cells, seg_start_, seg_items_);
  flatten(node_cells, node_start_, node_items_);
}

int GuardrailSet::cell_of(const Vec2& p) const {
  const double fx = (p.x() - origin_.x()) / cell_, fy = (p.y() - origin_.y()) / cell_;
  if (!(fx >= 0.0 && fy >= 0.0 && fx < nx_ && fy < ny_)) return -1;
  return static_cast<int>(fy) * nx_ + static_cast<int>(fx);
}

// A broad phase: a corner outside the grid finds no segment (cell_of), and node_contacts' cell range, the outline's
// box widened by the reach, is then empty too. |(R c)_x| <= (|R_x0| + |R_x1| + |R_x2|) max_j |c_j| bounds the
// corners about the CG for any rotation; the margin of 1 mm covers the round-off of the corners and the divisions.
bool GuardrailSet::beyond_grid(const BodyPose& pose) const {
  const Vec3& cg = pose.position;
  const double rx = pose.rotation.row(0).cwiseAbs().sum() * contour_extent_ + reach_ + 1e-3;
  const double ry = pose.rotation.row(1).cwiseAbs().sum() * contour_extent_ + reach_ + 1e-3;
  return cg.x() + rx < origin_.x() || cg.y() + ry < origin_.y() || cg.x() - rx > origin_.x() + nx_ * cell_ ||
         cg.y() - ry > origin_.y() + ny_ * cell_;
}

GuardrailSet::Element GuardrailSet::line(int seg, const Vec2& p, const Vec2& cg, double weight) const {
  const Segment& s = segs_[seg];
  // The rail pushes toward the side the CG is on, so a corner past the centre line is still pushed back.
  const Vec2 dir = (cg - s.a).dot(s.n) >= 0.0 ? s.n : Vec2(-s.n);
  const double along = std::clamp((p - s.a).dot(s.t), 0.0, s.length);
  const double top = s.z0 + (s.z1 - s.z0) * along / s.length + rails_[s.rail].height_m;
  return Element{dir, rails_[s.rail].half_width_m - (p - s.a).dot(dir), top, weight};
}

void GuardrailSet::add(const Element& e, const Guardrail& g, const Vec3& point, const Vec3& v_point,
                       Accum& acc) const {
  if (e.penetration <= 0.0 || e.weight <= 0.0) return;
  const double fade = std::clamp((e.top - point.z()) / kTopRamp, 0.0, 1.0);
  const double rate = -v_point.head<2>().dot(e.dir);  // Delta'
  // Eq. 11 with the damping growing with the crush (Hunt-Crossley): h + lambda*Delta. The lambda part starts at
  // zero force on first touch and dissipates more the faster the impact (docs/guardrails.md, restitution).
  const double fn =
      e.weight * fade * std::max(0.0, g.stiffness_N_per_m * e.penetration +
                                        (g.damping_Ns_per_m + g.crush_damping_Ns_per_m2 * e.penetration) * rate);
  if (fn <= 0.0) return;
  const Vec3 n(e.dir.x(), e.dir.y(), 0.0);
  const Vec3 vt = v_point - v_point.dot(n) * n;
  // Regularised Coulomb: smooth through stick, -mu*F_n*vt/|vt| when sliding.
  acc.force += fn * n - (g.friction * fn / std::sqrt(vt.squaredNorm() + kSlipSpeed * kSlipSpeed)) * vt;
  acc.normal += fn;
  acc.penetration = std::max(acc.penetration, e.penetration);
}

void GuardrailSet::push(const Vec3& point, const Accum& acc, ContactForces& out) {
  if (acc.normal <= 0.0) return;
  out.total_normal_force_N += acc.normal;
  out.max_penetration_m = std::max(out.max_penetration_m, acc.penetration);
  if (out.count < kMaxContacts) {
    out.f[out.count++] = PointForce{point, acc.force};
  } else {
    out.f[kMaxContacts - 1].force += acc.force;  // over capacity: keep the total force
  }
}

void GuardrailSet::corner_contacts(const Vec3& c, const Vec3& cg, const BodyTwist& twist,
                                   ContactForces& out) const {
  const Vec2 p = c.head<2>(), cg2 = cg.head<2>();
  const int cell = cell_of(p);
  if (cell < 0) return;
  const Vec3 v = twist.velocity + twist.angular_velocity.cross(c - cg);
  Accum acc;
  for (int k = seg_start_[cell], end = seg_start_[cell + 1]; k < end;) {
    // Items are sorted by rail: find this rail's nearest segment.
    const int rail = segs_[seg_items_[k]].rail;
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (; k < end && segs_[seg_items_[k]].rail == rail; ++k) {
      const Segment& s = segs_[seg_items_[k]];
      const double d = point_segment_distance(p, s.a, s.t, s.length);
      if (d < best_d) best_d = d, best = seg_items_[k];
    }
    const Guardrail& g = rails_[rail];
    if (best_d > reach_) continue;
    const Segment& s = segs_[best];
    bool done = false;
    // Inside a kink's blend zone the two segment lines share the load smoothly (no jump at the bisector).
    for (int ni : {s.node0, s.node0 + 1}) {
      const Node& nd = nodes_[ni];
      if (nd.blend <= 0.0) continue;
      const double tau = (p - nd.p).dot(nd.bisector);
      if (std::abs(tau) >= nd.blend) continue;
      const double w = smoothstep((tau + nd.blend) / (2.0 * nd.blend));
      const int after = ni - rail;  // rail r has one node more than segments: segment index = node index - r
      add(line(after - 1, p, cg2, 1.0 - w), g, c, v, acc);
      add(line(after, p, cg2, w), g, c, v, acc);
      done = true;
      break;
    }
    if (done) continue;
    const double along = (p - s.a).dot(s.t);
    const Node* cap = along < 0.0 && nodes_[s.node0].free_end ? &nodes_[s.node0]
                      : along > s.length && nodes_[s.node0 + 1].free_end ? &nodes_[s.node0 + 1]
                                                                          : nullptr;
    if (!cap) {
      add(line(best, p, cg2, 1.0), g, c, v, acc);
      continue;
    }
    // Past a free end the rail is a rounded cap: penetration is the distance to the end node.
    const Vec2 rel = p - cap->p;
    const double d = rel.norm();
    const Vec2 dir = d > 1e-12 ? Vec2(rel / d) : line(best, p, cg2, 1.0).dir;
    add(Element{dir, g.half_width_m - d, cap->z + g.height_m, 1.0}, g, c, v, acc);
  }
  push(c, acc, out);
}

void GuardrailSet::node_contacts(const Vec3* corners, int n, const Vec3& cg, const BodyTwist& twist,
                                 ContactForces& out) const {
  Vec2 lo = corners[0].head<2>(), hi = lo;
  for (int i = 1; i < n; ++i) lo = lo.cwiseMin(corners[i].head<2>()), hi = hi.cwiseMax(corners[i].head<2>());
  // Clamped in floating point first: a far-away body must not overflow the int conversion.
  const auto index = [&](double v, double o, int size) {
    return static_cast<int>(std::clamp(std::floor((v - o) / cell_), -1.0, static_cast<double>(size)));
  };
  const int x0 = std::max(0, index(lo.x() - reach_, origin_.x(), nx_));
  const int x1 = std::min(nx_ - 1, index(hi.x() + reach_, origin_.x(), nx_));
  const int y0 = std::max(0, index(lo.y() - reach_, origin_.y(), ny_));
  const int y1 = std::min(ny_ - 1, index(hi.y() + reach_, origin_.y(), ny_));
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix) {
      const int cell = iy * nx_ + ix;
      for (int k = node_start_[cell]; k < node_start_[cell + 1]; ++k) {
        const Node& nd = nodes_[node_items_[k]];
        const Guardrail& g = rails_[nd.rail];
        if (!nd.free_end) {
          // A kink pokes only from its convex side, the outside of the turn.
          const Vec2 left(-nd.bisector.y(), nd.bisector.x());
          const double side = (cg.head<2>() - nd.p).dot(left);
          if (nd.turn * side >= 0.0) continue;
        }
        // Nearest point of the outline to the node.
        int edge = 0;
        double u_best = 0.0, d_best = std::numeric_limits<double>::infinity();
        for (int i = 0; i < n; ++i) {
          const Vec2 a = corners[i].head<2>(), e = corners[(i + 1) % n].head<2>() - a;
          const double u = std::clamp((nd.p - a).dot(e) / std::max(e.squaredNorm(), 1e-18), 0.0, 1.0);
          const double d = (nd.p - (a + u * e)).norm();
          if (d < d_best) d_best = d, u_best = u, edge = i;
        }
        const bool inside = inside_polygon(corners, static_cast<std::size_t>(n), nd.p.x(), nd.p.y());
        const double signed_d = inside ? -d_best : d_best;
        if (g.half_width_m - signed_d <= 0.0) continue;
        const Vec3 q = corners[edge] + u_best * (corners[(edge + 1) % n] - corners[edge]);
        const Vec2 e = corners[(edge + 1) % n].head<2>() - corners[edge].head<2>();
        // Push the body so its outline moves away from the node: minus the outward normal at q.
        const Vec2 away = q.head<2>() - nd.p;
        const Vec2 dir =
            d_best > 1e-12 ? Vec2((inside ? -away : away) / d_best) : Vec2(Vec2(-e.y(), e.x()).normalized());
        const Vec3 v = twist.velocity + twist.angular_velocity.cross(q - cg);
        Accum acc;
        add(Element{dir, g.half_width_m - signed_d, nd.z + g.height_m, 1.0}, g, q, v, acc);
        push(q, acc, out);
      }
    }
}

void GuardrailSet::forces(const BodyPose& pose, const BodyTwist& twist, ContactForces& out) const {
  out.count = 0;
  out.max_penetration_m = 0.0;
  out.total_normal_force_N = 0.0;
  if (segs_.empty() || !pose.position.allFinite() || !pose.rotation.allFinite() || beyond_grid(pose)) return;
  std::array<Vec3, kMaxContour> corners;
  const int n = static_cast<int>(contour_.size());
  for (int i = 0; i < n; ++i) corners[i] = pose.position + pose.rotation * contour_[i];
  for (int i = 0; i < n; ++i) corner_contacts(corners[i], pose.position, twist, out);
  node_contacts(corners.data(), n, pose.position, twist, out);
}

}  // namespace crashsim
