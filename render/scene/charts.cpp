// Charts: the paper's figures (Fig 10, 11, 13, 14, 15) and a few more, as abstract scenes.
#include <algorithm>
#include <cmath>
#include <functional>

#include "crashsim/units.h"
#include "scene/draw_util.h"
#include "text/font.h"

namespace crashsim::render {
namespace {

const Color kInk = rgba(0.10f, 0.10f, 0.12f);
// Wheel colours (Okabe-Ito palette, readable by colour-blind readers).
const Color kWheelColor[kWheels] = {rgba(0.0f, 0.45f, 0.70f), rgba(0.84f, 0.37f, 0.0f), rgba(0.0f, 0.62f, 0.45f),
                                    rgba(0.80f, 0.47f, 0.65f)};
const Color kRunColor[] = {rgba(0.0f, 0.45f, 0.70f), rgba(0.84f, 0.37f, 0.0f), rgba(0.0f, 0.62f, 0.45f),
                           rgba(0.80f, 0.47f, 0.65f), rgba(0.34f, 0.71f, 0.91f), rgba(0.90f, 0.62f, 0.0f)};
const double kRunDash[][2] = {{0, 0}, {10, 5}, {3, 4}, {14, 4}};

struct Series {
  std::string name;
  Color color;
  double dash = 0, gap = 0;
  std::vector<double> x, y;
};

struct Key {  // one legend entry
  std::string name;
  Color color;
  double dash = 0, gap = 0;
};

struct Marker {  // an event: a dashed vertical line where it happened on the x axis, with a short label
  double at;
  std::string label;
  Color color;
};

struct Panel {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
  std::vector<Key> legend;
  std::vector<Marker> markers;
};

struct Range {
  double lo = 1e300, hi = -1e300;
  void add(double v) {
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
};

// Axis range padded to whole ticks; a flat signal gets a symmetric band around it.
void nice_range(Range& r, double& step, int target_ticks) {
  if (r.lo > r.hi) r = {0, 1};
  if (r.hi - r.lo < 1e-12 * std::max(1.0, std::abs(r.hi))) {
    const double d = std::max(std::abs(r.hi) * 0.1, 1.0);
    r.lo -= d, r.hi += d;
  }
  const double head = 0.03 * (r.hi - r.lo);  // keeps curves off the frame
  if (r.lo != 0) r.lo -= head;  // a zero baseline stays on the axis
  r.hi += head;
  step = nice_step((r.hi - r.lo) / target_ticks);
  r.lo = std::floor(r.lo / step + 1e-9) * step;
  r.hi = std::ceil(r.hi / step - 1e-9) * step;
}

// Marker labels in rows counted from the top (or bottom) of the plot: each takes the first row where it clears
// the labels already there; a label that finds none within 40 % of the height is left out (its line stays).
struct LabelSlot {
  std::size_t marker;
  double x0, x1;
  int row;
};
std::vector<LabelSlot> stagger(const std::vector<Marker>& markers, const std::function<double(double)>& X, double lo,
                               double hi, double px0, double pw, double ph, double row_h, double fs, double s) {
  std::vector<LabelSlot> out;
  const int rows = std::max(1, static_cast<int>(0.4 * ph / row_h));
  for (std::size_t i = 0; i < markers.size(); ++i) {
    const Marker& m = markers[i];
    if (m.at < lo || m.at > hi) continue;
    const double w = text_width(m.label, fs, false) + 6 * s, at = X(m.at);
    // Right of the line; left of it where the plot ends.
    const double x0 = at + 2 * s + w <= px0 + pw ? at + 2 * s : at - 2 * s - w;
    for (int r = 0; r < rows; ++r)
      if (std::none_of(out.begin(), out.end(), [&](const LabelSlot& o) {
            return o.row == r && x0 < o.x1 + 4 * s && o.x0 < x0 + w + 4 * s;
          })) {
        out.push_back({i, x0, x0 + w, r});
        break;
      }
  }
  return out;
}

void add_marker_labels(Scene& sc, const Panel& p, const std::function<double(double)>& X,
                       const std::function<double(double)>& Y, const Range& rx, double px0, double py0, double pw,
                       double ph, double s) {
  const double fs = 12 * s, row_h = fs * 1.4;
  const auto slots = stagger(p.markers, X, rx.lo, rx.hi, px0, pw, ph, row_h, fs, s);
  // Stacked down from the top or up from the bottom, whichever hides less curve length.
  auto box = [&](const LabelSlot& l, bool top) {
    const double y0 = top ? py0 + 2 * s + l.row * row_h : py0 + ph - 2 * s - (l.row + 1) * row_h;
    return Box{l.x0, y0, l.x1, y0 + row_h - s};
  };
  auto hidden = [&](bool top) {
    double sum = 0;
    for (const Series& se : p.series)
      for (std::size_t i = 0; i + 1 < se.x.size() && i + 1 < se.y.size(); ++i) {
        const Px a{X(se.x[i]), Y(se.y[i])}, b{X(se.x[i + 1]), Y(se.y[i + 1])};
        if (std::isfinite(a.x + a.y + b.x + b.y))
          for (const LabelSlot& l : slots) sum += clipped_length(a, b, box(l, top));
      }
    return sum;
  };
  const bool top = slots.empty() || hidden(true) <= hidden(false);
  for (const LabelSlot& l : slots) {
    const Box b = box(l, top);
    const Marker& m = p.markers[l.marker];
    sc.add(rect(b.x0, b.y0, b.x1 - b.x0, b.y1 - b.y0, rgba(1, 1, 1, 0.85f)));
    sc.add(text(m.label, {b.x0 + 3 * s, 0.5 * (b.y0 + b.y1)}, fs, m.color, Align::left, VAlign::middle));
  }
}

void draw_panel(Scene& sc, const Panel& p, double x, double y, double w, double h, double s) {
  const double fs = 15 * s, left = 78 * s, bottom = 52 * s, top = 34 * s, right = 16 * s;
  const double px0 = x + left, py0 = y + top, pw = w - left - right, ph = h - top - bottom;
  Range rx, ry;
  for (const Series& se : p.series) {
    for (double v : se.x) rx.add(v);
    for (double v : se.y) ry.add(v);
  }
  double sx = 1, sy = 1;
  nice_range(rx, sx, std::max(3, static_cast<int>(pw / (110 * s))));
  nice_range(ry, sy, std::max(3, static_cast<int>(ph / (60 * s))));
  auto X = [&](double v) { return px0 + (v - rx.lo) / (rx.hi - rx.lo) * pw; };
  auto Y = [&](double v) { return py0 + ph - (v - ry.lo) / (ry.hi - ry.lo) * ph; };

  sc.add(text(p.title, {px0, y + top - 10 * s}, fs * 1.1, kInk, Align::left, VAlign::baseline, true));
  sc.add(rect(px0, py0, pw, ph, rgba(1, 1, 1)));
  const Color grid = rgba(0, 0, 0, 0.12f);
  for (double v = rx.lo; v <= rx.hi + sx * 1e-6; v += sx) {
    sc.add(Polyline{{{X(v), py0}, {X(v), py0 + ph}}, grid, 1.0});
    sc.add(Polyline{{{X(v), py0 + ph}, {X(v), py0 + ph + 5 * s}}, kInk, 1.0 * s});
    sc.add(text(tick_label(v, sx), {X(v), py0 + ph + 8 * s}, fs, kInk, Align::center, VAlign::top));
  }
  for (double v = ry.lo; v <= ry.hi + sy * 1e-6; v += sy) {
    sc.add(Polyline{{{px0, Y(v)}, {px0 + pw, Y(v)}}, grid, 1.0});
    sc.add(Polyline{{{px0 - 5 * s, Y(v)}, {px0, Y(v)}}, kInk, 1.0 * s});
    sc.add(text(tick_label(v, sy), {px0 - 8 * s, Y(v)}, fs, kInk, Align::right, VAlign::middle));
  }
  if (ry.lo < 0 && ry.hi > 0) sc.add(Polyline{{{px0, Y(0)}, {px0 + pw, Y(0)}}, rgba(0, 0, 0, 0.45f), 1.0 * s});
  // Event lines under the curves, their labels over them.
  for (const Marker& m : p.markers)
    if (m.at >= rx.lo && m.at <= rx.hi) {
      Polyline l{{{X(m.at), py0}, {X(m.at), py0 + ph}}, with_alpha(m.color, 0.85f), 1.0 * s};
      l.dash_px = 5 * s, l.gap_px = 4 * s;
      sc.add(std::move(l));
    }
  for (const Series& se : p.series) {
    Polyline l{{}, se.color, 2.0 * s};
    l.dash_px = se.dash * s, l.gap_px = se.gap * s;
    for (std::size_t i = 0; i < se.x.size() && i < se.y.size(); ++i)
      if (std::isfinite(se.x[i]) && std::isfinite(se.y[i])) l.pts.push_back({X(se.x[i]), Y(se.y[i])});
    sc.add(std::move(l));
  }
  add_marker_labels(sc, p, X, Y, rx, px0, py0, pw, ph, s);
  // Curves may overshoot a padded range only by rounding; the frame is drawn on top.
  sc.add(rect_outline(px0, py0, pw, ph, kInk, 1.2 * s));
  sc.add(text(p.xlabel, {px0 + pw / 2, py0 + ph + 30 * s}, fs, kInk, Align::center, VAlign::top));
  Text yl = text(p.ylabel, {x + 16 * s, py0 + ph / 2}, fs, kInk, Align::center, VAlign::middle);
  yl.vertical = true;
  sc.add(yl);

  // Legend on the title line, right-aligned, so it never hides a curve.
  const double lf = 13 * s, sym = 24 * s, gap = 6 * s, spacing = 16 * s, ly = y + top - 14 * s;
  double lx = px0 + pw;
  for (std::size_t i = p.legend.size(); i-- > 0;) {
    const Key& k = p.legend[i];
    lx -= text_width(k.name, lf, false);
    sc.add(text(k.name, {lx, ly}, lf, kInk, Align::left, VAlign::middle));
    lx -= gap + sym;
    Polyline l{{{lx, ly}, {lx + sym, ly}}, k.color, 2.0 * s};
    l.dash_px = k.dash * s, l.gap_px = k.gap * s;
    sc.add(std::move(l));
    lx -= spacing;
  }
}

Scene figure(const std::string& title, const std::vector<Panel>& panels, int cols, int w, int h,
             const std::vector<const SceneInput*>& runs) {
  const double s = h / 1080.0;
  Scene sc;
  sc.width_px = w, sc.height_px = h;
  sc.background = rgba(0.97f, 0.97f, 0.97f);
  sc.add(text(title, {40 * s, 48 * s}, 28 * s, kInk, Align::left, VAlign::baseline, true));
  std::string cases;
  for (const SceneInput* r : runs) cases += (cases.empty() ? "" : "   vs   ") + r->title;
  sc.add(text(cases, {40 * s, 78 * s}, 16 * s, rgba(0.3f, 0.3f, 0.32f)));
  const int rows = (static_cast<int>(panels.size()) + cols - 1) / cols;
  const double top = 95 * s, foot = 34 * s, cw = (w - 40 * s) / cols, ch = (h - top - foot) / rows;
  for (std::size_t i = 0; i < panels.size(); ++i)
    draw_panel(sc, panels[i], 20 * s + (i % cols) * cw, top + (i / cols) * ch, cw, ch, s);
  const SceneInput& r0 = *runs.front();
  sc.add(text(r0.tool_version + "   \u00b7   case sha256 " + r0.case_sha256, {40 * s, h - 12 * s}, 13 * s,
              rgba(0.35f, 0.35f, 0.38f)));
  return sc;
}

const char* const kTimeAxis = "time t (s)";
const char* const kRoadAxis = "road coordinate x of the wheel's contact point (m)";

using SampleGet = std::function<double(const Sample&)>;
using WheelGet = std::function<double(const WheelSample&)>;

// One vehicle of one run, as the charts draw it: its samples and events under its title in legends (the run's
// title for a single-vehicle run, else the vehicle's name, after the run's title when runs are overlaid).
// Per-run curves take the vehicle's colour when a run has several, as in the top view.
struct Curve {
  const SceneVehicle* veh;
  std::string title;
  Color color;
  const SceneInput* run;
};

std::vector<Curve> curves_of(const std::vector<const SceneInput*>& runs) {
  std::vector<Curve> out;
  for (const SceneInput* r : runs)
    for (const SceneVehicle& veh : r->vehicles) {
      std::string title = r->title;
      if (r->vehicles.size() > 1) title = runs.size() > 1 ? r->title + " \u00b7 " + veh.name : veh.name;
      const Color c = r->vehicles.size() > 1 ? rgba(veh.colour.r, veh.colour.g, veh.colour.b) : kRunColor[out.size() % 6];
      out.push_back({&veh, title, c, r});
    }
  return out;
}

Series series_of(const Curve& r, const std::string& name, Color c, const double* dash, const SampleGet& fx,
                 const SampleGet& fy) {
  Series s{name, c, dash[0], dash[1], {}, {}};
  for (const Sample& smp : r.veh->samples) s.x.push_back(fx(smp)), s.y.push_back(fy(smp));
  return s;
}

// Every run's events on the x axis: at their time, or along the road at the CG's x when it happened. With
// several runs, an event they all share (same name, same place) is one marker; the others name their run.
std::vector<Marker> event_markers(const std::vector<Curve>& runs, bool along_road) {
  struct Shared {
    Marker m;
    std::vector<std::string> runs;
  };
  std::vector<Shared> found;
  for (const Curve& r : runs)
    for (const SceneEvent& e : r.veh->events) {
      const Marker m{along_road ? e.x_m : e.t_s, e.label, event_color(e.kind)};
      const auto same = std::find_if(found.begin(), found.end(), [&](const Shared& f) {
        return f.m.label == m.label && std::abs(f.m.at - m.at) <= 1e-9 * std::max(1.0, std::abs(m.at));
      });
      if (same != found.end()) same->runs.push_back(r.title);
      else found.push_back({m, {r.title}});
    }
  std::vector<Marker> out;
  for (Shared& f : found) {
    if (f.runs.size() < runs.size())
      for (const std::string& t : f.runs) f.m.label += " \u00b7 " + t;
    out.push_back(f.m);
  }
  // Collisions between vehicles (a run's, not one vehicle's): at their time or their point's x, named as on the
  // top view; with several runs overlaid, after the run's title.
  std::vector<const SceneInput*> drawn;
  for (const Curve& r : runs)
    if (std::find(drawn.begin(), drawn.end(), r.run) == drawn.end()) drawn.push_back(r.run);
  for (const SceneInput* in : drawn)
    for (const SceneCollision& c : in->collisions) {
      std::string label = "impact " + in->vehicles[c.vehicles[0]].name + " \u00d7 " + in->vehicles[c.vehicles[1]].name;
      if (drawn.size() > 1) label += " \u00b7 " + in->title;
      out.push_back({along_road ? c.point_m.x() : c.t_s, label, event_color(SceneEventKind::impact_start)});
    }
  return out;
}

// One panel per quantity, four wheels each; with several runs, line style tells the runs apart.
// x is time, or along_road each wheel's own contact point on the road (Fig 10, 11).
Panel wheel_panel(const std::vector<Curve>& runs, const std::string& title, const std::string& ylabel,
                  const WheelGet& fy, bool along_road = false) {
  Panel p{title, along_road ? kRoadAxis : kTimeAxis, ylabel, {}, {}, event_markers(runs, along_road)};
  for (int w = 0; w < kWheels; ++w) {
    std::string n = kWheelNames[w];
    std::transform(n.begin(), n.end(), n.begin(), ::toupper);
    p.legend.push_back({n, kWheelColor[w]});
    const SampleGet fx = along_road ? SampleGet([w](const Sample& s) { return s.w[w].x_m; })
                                    : SampleGet([](const Sample& s) { return s.t_s; });
    for (std::size_t r = 0; r < runs.size(); ++r)
      p.series.push_back(series_of(runs[r], n, kWheelColor[w], kRunDash[r % 4], fx,
                                   [&fy, w](const Sample& s) { return fy(s.w[w]); }));
  }
  if (runs.size() > 1)
    for (std::size_t r = 0; r < runs.size(); ++r)
      p.legend.push_back({runs[r].title, kInk, kRunDash[r % 4][0], kRunDash[r % 4][1]});
  return p;
}

// One curve per run against time.
Panel run_panel(const std::vector<Curve>& runs, const std::string& title, const std::string& ylabel,
                const SampleGet& fy) {
  Panel p{title, kTimeAxis, ylabel, {}, {}, event_markers(runs, false)};
  const double solid[2] = {0, 0};
  for (std::size_t r = 0; r < runs.size(); ++r)
    p.series.push_back(series_of(runs[r], runs[r].title, runs[r].color, solid,
                                 [](const Sample& s) { return s.t_s; }, fy));
  if (runs.size() > 1)
    for (std::size_t r = 0; r < runs.size(); ++r) p.legend.push_back({runs[r].title, runs[r].color});
  return p;
}

}  // namespace

// Objective minus its minimum, capped so the region within a few units (what the interval is read from) fills
// the plot; the capped points are drawn at the cap.
Scene build_profile_chart(const SceneInput& in, const ProfileChart& c, int w, int h) {
  constexpr double kCap = 16.0;
  const Color fit = rgba(0.84f, 0.37f, 0.0f), band = rgba(0.0f, 0.62f, 0.45f), curve = rgba(0.0f, 0.45f, 0.70f);
  Panel p{c.determined ? "profile: the others re-fitted at each value" : "profile: NOT determined by the evidence",
          c.x_label, "objective − minimum (capped at 16)", {}, {}, {}};
  Series s{"profile", curve, 0, 0, {}, {}};
  for (std::size_t i = 0; i < c.values.size() && i < c.objectives.size(); ++i) {
    s.x.push_back(c.values[i]);
    s.y.push_back(std::min(c.objectives[i] - c.minimum, kCap));
  }
  p.series.push_back(s);
  if (!c.values.empty())
    p.series.push_back({"minimum + 1", band, 8, 5, {c.values.front(), c.values.back()}, {1.0, 1.0}});
  p.legend = {{"profile", curve}, {"minimum + 1", band, 8, 5}};
  p.markers = {{c.low, fmt("low %.4g", c.low), band}, {c.high, fmt("high %.4g", c.high), band},
               {c.fitted, fmt("fitted %.4g", c.fitted), fit}};
  return figure("Reconstruction profile of " + c.title, {p}, 1, w, h, {&in});
}

std::vector<Figure> build_charts(const std::vector<const SceneInput*>& runs, int w, int h) {
  std::vector<Figure> out;
  if (runs.empty()) return out;
  const std::vector<Curve> curves = curves_of(runs);
  out.push_back({"fig10_wheel_travel", figure("Fig 10 \u2014 vertical displacement of the wheel bottom node",
                                             {wheel_panel(curves, "Bottom node height z_c", "z_c (mm)",
                                                          [](const WheelSample& s) { return s.zc_m * 1e3; }, true)},
                                             1, w, h, runs)});
  out.push_back({"fig11_normal_reactions", figure("Fig 11 \u2014 normal reactions of the road on the wheels",
                                                 {wheel_panel(curves, "Normal reaction F_z", "F_z (kN)",
                                                              [](const WheelSample& s) { return s.fz_N * 1e-3; }, true)},
                                                 1, w, h, runs)});
  out.push_back({"fig13_probe_pressure_velocity",
                 figure("Fig 13 \u2014 brake fluid at the pipeline probe point (2, 1)",
                        {run_panel(curves, "Fluid pressure", "p (bar)", [](const Sample& s) { return s.probe_p_Pa * 1e-5; }),
                         run_panel(curves, "Fluid velocity", "v (m/s)", [](const Sample& s) { return s.probe_v_mps; })},
                        1, w, h, runs)});
  out.push_back({"fig14_braking_force", figure("Fig 14 \u2014 longitudinal (braking) force per wheel",
                                              {wheel_panel(curves, "Longitudinal tyre force F_x", "F_x (kN)",
                                                           [](const WheelSample& s) { return s.fx_N * 1e-3; })},
                                              1, w, h, runs)});
  out.push_back(
      {"fig15_braking_dynamics",
       figure("Fig 15 \u2014 speed, wheel angular velocity, slip and friction",
              {run_panel(curves, "Vehicle speed", "v (km/h)", [](const Sample& s) { return s.speed_mps * kKmhPerMps; }),
               wheel_panel(curves, "Wheel angular velocity", "\u03c9 (rad/s)",
                           [](const WheelSample& s) { return s.omega_radps; }),
               wheel_panel(curves, "Longitudinal slip", "slip (\u2013)", [](const WheelSample& s) { return s.slip; }),
               wheel_panel(curves, "Friction coefficient used", "\u03bc (\u2013)",
                           [](const WheelSample& s) { return s.mu; })},
              2, w, h, runs)});
  out.push_back({"wheel_pressures", figure("Brake pressure per wheel cylinder",
                                          {wheel_panel(curves, "Wheel cylinder pressure", "p (bar)",
                                                       [](const WheelSample& s) { return s.p_Pa * 1e-5; })},
                                          1, w, h, runs)});
  out.push_back({"accelerations",
                 figure("Accelerations of the centre of gravity (vehicle frame)",
                        {run_panel(curves, "Longitudinal a_x", "a_x (m/s\u00b2)", [](const Sample& s) { return s.ax_mps2; }),
                         run_panel(curves, "Lateral a_y", "a_y (m/s\u00b2)", [](const Sample& s) { return s.ay_mps2; }),
                         run_panel(curves, "Vertical a_z", "a_z (m/s\u00b2)", [](const Sample& s) { return s.az_mps2; })},
                        1, w, h, runs)});
  return out;
}

}  // namespace crashsim::render
