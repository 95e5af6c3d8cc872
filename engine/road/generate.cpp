// Generated roads: chained straight/arc sections meshed as rows of nodes across the road, each row with its
// own stations along it so that patch edges, bump kinks and section joints are node lines.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "crashsim/errors.h"
#include "crashsim/road.h"
#include "road/detail.h"

namespace crashsim {

namespace {

[[noreturn]] void bad(const std::string& what) { throw InputError("road: " + what); }

// A candidate grid line; special lines (prio > 0) displace nearby uniform ones, ends (prio 2) stay.
struct Line {
  double v;
  int prio;
};

std::vector<double> merge_lines(std::vector<Line> lines, double snap, double same) {
  std::sort(lines.begin(), lines.end(), [](const Line& a, const Line& b) { return a.v != b.v ? a.v < b.v : a.prio > b.prio; });
  std::vector<Line> out;
  for (const Line& l : lines) {
    if (out.empty()) { out.push_back(l); continue; }
    Line& back = out.back();
    const double gap = l.v - back.v;
    if (gap < same || (gap < snap && (l.prio == 0 || back.prio == 0))) {
      if (l.prio > back.prio) back = l;
      continue;
    }
    out.push_back(l);
  }
  std::vector<double> v(out.size());
  for (size_t i = 0; i < out.size(); ++i) v[i] = out[i].v;
  return v;
}

void add_uniform(std::vector<Line>& lines, double lo, double hi, double h) {
  const int n = std::max(1, static_cast<int>(std::ceil((hi - lo) / h - 1e-9)));
  for (int i = 0; i <= n; ++i) lines.push_back({lo + (hi - lo) * i / n, (i == 0 || i == n) ? 2 : 0});
}

// Cross slope (fraction, + falls towards +t) along the road, with linear runoff centred on each joint.
struct CrossSlope {
  std::vector<double> start, value, half_runoff;  // per section
  double at(double s) const {
    size_t k = std::upper_bound(start.begin(), start.end(), s) - start.begin();
    k = k == 0 ? 0 : k - 1;
    double c = value[k];
    if (k > 0 && s < start[k] + half_runoff[k])  // second half of the runoff into section k
      c = lerp(value[k - 1], value[k], 0.5 + 0.5 * (s - start[k]) / std::max(half_runoff[k], 1e-12));
    if (k + 1 < start.size() && s > start[k + 1] - half_runoff[k + 1])  // first half of the runoff out of it
      c = lerp(value[k], value[k + 1], 0.5 - 0.5 * (start[k + 1] - s) / std::max(half_runoff[k + 1], 1e-12));
    return c;
  }
  static double lerp(double a, double b, double w) { return a + (b - a) * w; }
};

CrossSlope cross_slope(const RoadSpec& spec) {
  CrossSlope cs;
  double s = 0;
  for (size_t k = 0; k < spec.sections.size(); ++k) {
    const RoadSection& sec = spec.sections[k];
    double c = spec.crossfall_pct / 100;
    if (sec.kind == RoadSection::Kind::arc && sec.superelevation_pct)
      c = (sec.turn_left ? 1.0 : -1.0) * *sec.superelevation_pct / 100;  // banked down towards the centre
    cs.start.push_back(s);
    cs.value.push_back(c);
    const double prev = k == 0 ? 0.0 : spec.sections[k - 1].length_m;
    cs.half_runoff.push_back(k == 0 ? 0.0 : 0.5 * std::min({spec.superelevation_runoff_m, prev, sec.length_m}));
    s += sec.length_m;
  }
  return cs;
}

// Two independent ISO 8608 profiles along s; the surface at lateral t blends them as cos(a) p1 + sin(a) p2
// with a = pi t / (4 m), which keeps the PSD of every longitudinal line equal to the class's.
class RoughnessField {
 public:
  RoughnessField(const Roughness& r, double length, double spacing) {
    if (!r.iso_class) return;
    const double gd0 = iso8608_gd0(r.iso_class);
    dn_ = 1.0 / length;  // harmonics periodic over the road: exact bins for a DFT over its length
    const double n_lo = 0.011, n_hi = std::min(2.83, 0.25 / spacing);  // ISO band, well below mesh Nyquist
    std::mt19937_64 gen(r.seed);
    const auto phase = [&gen] { return 2 * kPi * static_cast<double>(gen() >> 11) * 0x1.0p-53; };
    for (int k = std::max(1, static_cast<int>(std::ceil(n_lo / dn_))); k * dn_ <= n_hi; ++k) {
      const double n = k * dn_;
      const double gd = gd0 * std::pow(n / 0.1, -2.0);
      amp_.push_back(std::sqrt(2 * gd * dn_));  // one-sided PSD: variance Gd dn per band = A^2 / 2
      freq_.push_back(2 * kPi * n);
    }
    for (auto* ph : {&ph1_, &ph2_})
      for (size_t k = 0; k < amp_.size(); ++k) ph->push_back(phase());
  }
  bool active() const { return !amp_.empty(); }
  std::pair<double, double> profiles(double s) const {
    double p1 = 0, p2 = 0;
    for (size_t k = 0; k < amp_.size(); ++k) {
      p1 += amp_[k] * std::cos(freq_[k] * s + ph1_[k]);
      p2 += amp_[k] * std::cos(freq_[k] * s + ph2_[k]);
    }
    return {p1, p2};
  }
  static double blend(std::pair<double, double> p, double t) {
    const double a = kPi * t / 4.0;
    return std::cos(a) * p.first + std::sin(a) * p.second;
  }

 private:
  double dn_ = 0;
  std::vector<double> amp_, freq_, ph1_, ph2_;
};

double bump_spacing(const Bump& b, double h) {
  // Linear interpolation error is max|z''| d^2 / 8; keep it under a quarter millimetre.
  constexpr double tol = 2.5e-4;
  double curv = 0;
  if (b.profile == Bump::Profile::circular) {
    const double half = 0.5 * b.length_m, r = (half * half + b.height_m * b.height_m) / (2 * b.height_m);
    curv = r * r / std::pow(r - b.height_m, 3);
  } else if (b.profile == Bump::Profile::sinusoidal) {
    curv = 2 * b.height_m * kPi * kPi / (b.length_m * b.length_m);
  }
  // Not below h/50: near-vertical ends (H close to L/2) would otherwise ask for unbounded refinement.
  return curv > 0 ? std::clamp(std::sqrt(8 * tol / curv), h / 50, h) : h;
}

void check_spec(const RoadSpec& spec, const SurfaceTable& surfaces, double half_width) {
  if (spec.sections.empty()) bad("no sections");
  if (!(spec.node_spacing_m >= 0.05 && spec.node_spacing_m <= 5)) bad("node spacing must be in [0.05, 5] m");
  if (!(spec.width_m > 0)) bad("carriageway width must be positive");
  const auto known = [&](int s) { return s >= 0 && s < static_cast<int>(surfaces.size()); };
  if (!known(spec.surface)) bad("unknown carriageway surface");
  if (spec.shoulders.width_m > 0 && spec.shoulders.surface >= 0 && !known(spec.shoulders.surface))
    bad("unknown shoulder surface");
  for (const RoadSection& s : spec.sections) {
    if (!(s.length_m > 0)) bad("section length must be positive");
    if (s.kind == RoadSection::Kind::arc && !(s.radius_m > half_width))
      bad("arc radius " + std::to_string(s.radius_m) + " m must exceed the road's half width " +
          std::to_string(half_width) + " m");
  }
  for (const Patch& p : spec.patches)
    if (p.polygon_m.size() < 3 || !known(p.surface)) bad("a patch needs 3 or more points and a known surface");
  for (const Bump& b : spec.bumps)
    if (!(b.length_m > 0 && b.height_m >= 0 && b.plateau_m >= 0 && b.plateau_m < b.length_m && b.y_min_m < b.y_max_m))
      bad("a bump needs length > 0, height >= 0, 0 <= plateau < length and y_min < y_max");
    else if (b.profile == Bump::Profile::circular && b.height_m > 0.5 * b.length_m)
      bad("a circular bump cannot be higher than half its length");
  const double l = road_length(spec.sections), h = spec.node_spacing_m;
  if ((l / h + 2) * (2 * half_width / h + 2) > 2.0e7) bad("more than 20 million nodes: increase node_spacing_m");
}

}  // namespace

void set_node_friction(RoadNode& n, const SurfaceFriction& f) {
  n.mu_long_peak = static_cast<float>(f.mu_long_peak), n.mu_long_slide = static_cast<float>(f.mu_long_slide);
  n.mu_lat_peak = static_cast<float>(f.mu_lat_peak), n.mu_lat_slide = static_cast<float>(f.mu_lat_slide);
  n.slip_peak = static_cast<float>(f.slip_peak);
}

RoadNode make_node(double x, double y, double z, int surface, const SurfaceTable& surfaces) {
  RoadNode n{x, y, z, 0, 0, 0, 0, 0, static_cast<std::uint16_t>(surface)};
  set_node_friction(n, surfaces[surface].friction);
  return n;
}

std::vector<std::string> surface_names(const SurfaceTable& surfaces) {
  std::vector<std::string> names;
  for (const Surface& s : surfaces) names.push_back(s.name);
  return names;
}

namespace {

// The generated grid's dimensions: half widths of carriageway and road, the stations' range, and the widths of
// the friction steps and of the merging of close lines.
struct GridFrame {
  double h, hw, half, s0, length, step, snap, same;
};

GridFrame grid_frame(const RoadSpec& spec, const SurfaceTable& surfaces) {
  GridFrame f;
  f.h = spec.node_spacing_m, f.hw = 0.5 * spec.width_m;
  f.half = f.hw + std::max(0.0, spec.shoulders.width_m);
  check_spec(spec, surfaces, f.half);
  f.length = road_length(spec.sections);
  // The carriageway continues kLeadIn_m behind station 0 with the first section's cross-section, so
  // that a car may start with its CG at x = 0 (its rear wheels are then behind the start).
  f.s0 = -kLeadIn_m;
  f.step = f.h / 20;  // width of a friction step: nodes at +-step/2 around every patch edge
  f.snap = f.h / 4, f.same = f.step / 8;
  return f;
}

// Rows across the road: uniform, plus both sides of the carriageway edges, patch corners and bump sides.
std::vector<double> cross_rows(const RoadSpec& spec, const GridFrame& f) {
  std::vector<Line> tl;
  add_uniform(tl, -f.half, f.half, f.h);
  const auto special_t = [&](double t) {
    if (t > -f.half && t < f.half) tl.push_back({t, 1});
  };
  if (f.half > f.hw)
    for (double e : {-f.hw, f.hw}) special_t(e - f.step / 2), special_t(e + f.step / 2);
  for (const Patch& p : spec.patches) {
    for (const Vec2& v : p.polygon_m) special_t(v.y() - f.step / 2), special_t(v.y() + f.step / 2);
    // Rows at half spacing over the patch: between two rows an oblique edge is resolved to half a strip.
    double lo = 1e300, hi = -1e300;
    for (const Vec2& v : p.polygon_m) lo = std::min(lo, v.y()), hi = std::max(hi, v.y());
    for (double t = lo - f.h; t < hi + f.h; t += f.h / 2)
      if (t > -f.half && t < f.half) tl.push_back({t, 0});
  }
  for (const Bump& b : spec.bumps) special_t(b.y_min_m), special_t(b.y_max_m);
  return merge_lines(tl, f.snap, f.same);
}

// Stations along the road shared by all rows: uniform, plus cross-slope run-offs and bump profiles.
std::vector<Line> shared_stations(const RoadSpec& spec, const GridFrame& f, const CrossSlope& cs) {
  std::vector<Line> sl;
  add_uniform(sl, f.s0, f.length, f.h);
  const auto special_s = [&](double s) {
    if (s > f.s0 && s < f.length) sl.push_back({s, 1});
  };
  for (size_t k = 1; k < cs.start.size(); ++k)
    for (double d : {-cs.half_runoff[k], 0.0, cs.half_runoff[k]}) special_s(cs.start[k] + d);
  for (const Bump& b : spec.bumps) {
    const double a = b.x_m - 0.5 * b.length_m, d = bump_spacing(b, f.h);
    const int n = static_cast<int>(std::ceil(b.length_m / d));
    for (int i = 0; i <= n; ++i) special_s(a + b.length_m * i / n);
    if (b.profile == Bump::Profile::flat_top)
      for (double e : {-0.5, 0.5}) special_s(b.x_m + e * b.plateau_m);
  }
  return sl;
}

// A row's stations: the shared ones plus, where it crosses a patch edge, one node either side.
std::vector<double> row_stations(const RoadSpec& spec, const GridFrame& f, const std::vector<Line>& sl, double t) {
  std::vector<Line> own = sl;
  for (const Patch& p : spec.patches)
    for (size_t i = 0, j = p.polygon_m.size() - 1; i < p.polygon_m.size(); j = i++) {
      const Vec2 &a = p.polygon_m[i], &b = p.polygon_m[j];
      if ((a.y() > t) == (b.y() > t)) continue;
      const double s = a.x() + (t - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      for (double d : {-f.step / 2, f.step / 2})
        if (s + d > f.s0 && s + d < f.length) own.push_back({s + d, 1});
    }
  return merge_lines(std::move(own), f.snap, f.same);
}

// The nodes row by row, with the station of each node and where each row starts (one past the last at the end).
struct GridNodes {
  std::vector<RoadNode> nodes;
  std::vector<double> s_of;
  std::vector<std::uint32_t> row_start;
};

GridNodes grid_nodes(const RoadSpec& spec, const SurfaceTable& surfaces, const GridFrame& f,
                     const std::vector<double>& rows, const std::vector<Line>& sl, const CrossSlope& cs) {
  const int shoulder_surface = spec.shoulders.surface >= 0 ? spec.shoulders.surface : spec.surface;
  const RoughnessField rough(spec.roughness, f.length, f.h);
  const std::vector<double> shared = merge_lines(sl, f.snap, f.same);
  std::vector<std::pair<double, double>> shared_rough;  // profiles at the shared stations, computed once
  if (rough.active())
    for (double s : shared) shared_rough.push_back(rough.profiles(s));
  const auto roughness_at = [&](double s, double t) {
    const auto it = std::lower_bound(shared.begin(), shared.end(), s);
    const bool hit = it != shared.end() && *it == s;
    return RoughnessField::blend(hit ? shared_rough[it - shared.begin()] : rough.profiles(s), t);
  };
  GridNodes g;
  for (double t : rows) {
    g.row_start.push_back(static_cast<std::uint32_t>(g.nodes.size()));
    for (double s : row_stations(spec, f, sl, t)) {
      int surface = std::abs(t) <= f.hw ? spec.surface : shoulder_surface;
      for (const Patch& p : spec.patches)
        if (inside_polygon(p.polygon_m, s, t)) surface = p.surface;
      double z = spec.grade_pct / 100 * s - cs.at(s) * t;
      for (const Bump& b : spec.bumps)
        if (t >= b.y_min_m && t <= b.y_max_m) z += bump_height(b, s - b.x_m);
      if (rough.active()) z += roughness_at(s, t);
      const Vec2 p = road_to_plan(spec.sections, s, t);
      g.nodes.push_back(make_node(p.x(), p.y(), z, surface, surfaces));
      g.s_of.push_back(s);
    }
  }
  g.row_start.push_back(static_cast<std::uint32_t>(g.nodes.size()));
  return g;
}

// Zips neighbouring rows into triangles, always advancing on the row whose next station comes first.
std::vector<RoadTriangle> zip_rows(const GridNodes& g) {
  std::vector<RoadTriangle> tris;
  tris.reserve(2 * g.nodes.size());
  for (size_t r = 0; r + 2 < g.row_start.size(); ++r) {
    std::uint32_t i = g.row_start[r], j = g.row_start[r + 1];
    const std::uint32_t ie = g.row_start[r + 1] - 1, je = g.row_start[r + 2] - 1;
    while (i < ie || j < je) {
      if (i < ie && (j == je || g.s_of[i + 1] <= g.s_of[j + 1])) {
        tris.push_back({{i, i + 1, j}});
        ++i;
      } else {
        tris.push_back({{i, j + 1, j}});
        ++j;
      }
    }
  }
  return tris;
}

// Drawing aids: edge and lane lines as polylines, bump footprints.
void add_drawing(const RoadSpec& spec, const GridFrame& f, RoadMesh& mesh) {
  std::vector<RoadMarking> marks;
  const int n_pts = std::max(2, static_cast<int>(std::ceil((f.length - f.s0) / 2.0)) + 1);
  const auto line_at = [&](double t, RoadMarking::Kind kind, bool dashed) {
    RoadMarking m;
    m.kind = kind, m.dashed = dashed;
    for (int i = 0; i < n_pts; ++i)
      m.points_m.push_back(road_to_plan(spec.sections, f.s0 + (f.length - f.s0) * i / (n_pts - 1), t));
    marks.push_back(std::move(m));
  };
  line_at(-f.hw, RoadMarking::Kind::edge, false);
  line_at(f.hw, RoadMarking::Kind::edge, false);
  for (int k = 1; k < spec.lanes; ++k)
    line_at(-f.hw + spec.width_m * k / spec.lanes,
            2 * k == spec.lanes ? RoadMarking::Kind::centre : RoadMarking::Kind::lane, true);
  std::vector<std::vector<Vec2>> outlines;
  for (const Bump& b : spec.bumps) {
    const double s0 = b.x_m - 0.5 * b.length_m, s1 = b.x_m + 0.5 * b.length_m;
    const double t0 = std::max(b.y_min_m, -f.half), t1 = std::min(b.y_max_m, f.half);
    outlines.push_back({road_to_plan(spec.sections, s0, t0), road_to_plan(spec.sections, s1, t0),
                        road_to_plan(spec.sections, s1, t1), road_to_plan(spec.sections, s0, t1)});
  }
  mesh.set_drawing(std::move(marks), std::move(outlines));
}

}  // namespace

RoadMesh build_generated(const RoadSpec& spec, const SurfaceTable& surfaces) {
  const GridFrame f = grid_frame(spec, surfaces);
  const CrossSlope cs = cross_slope(spec);
  const std::vector<double> rows = cross_rows(spec, f);
  GridNodes g = grid_nodes(spec, surfaces, f, rows, shared_stations(spec, f, cs), cs);
  std::vector<RoadTriangle> tris = zip_rows(g);
  SurfaceFriction off;
  if (spec.off_road_surface >= 0) off = surfaces.at(spec.off_road_surface).friction;
  RoadMesh mesh(std::move(g.nodes), std::move(tris), surface_names(surfaces), spec.off_road_surface, off);
  // Only arcs can bring the road back over itself (a spiral, a loop); its elements would then overlap in plan.
  if (std::any_of(spec.sections.begin(), spec.sections.end(),
                  [](const RoadSection& sec) { return sec.kind == RoadSection::Kind::arc; })) {
    try {
      mesh.check_no_overlap();
    } catch (const InputError& e) {
      bad(std::string("the sections overlap themselves in plan (") + e.what() + ")");
    }
  }
  add_drawing(spec, f, mesh);
  return mesh;
}

RoadMesh build_road(const RoadSpec& spec, const SurfaceTable& surfaces) {
  if (surfaces.empty() || surfaces.size() > 65535) bad("the surface table must hold 1 to 65535 surfaces");
  if (spec.off_road_surface >= static_cast<int>(surfaces.size())) bad("unknown off-road surface");
  return spec.imported ? build_imported(spec, surfaces) : build_generated(spec, surfaces);
}

}  // namespace crashsim
