// The momentum diagram of a collision, as reconstruction experts draw it: each vehicle's momentum m v before the
// impact and after it, to one scale, added head to tail so that the two sums (the total momentum before and after)
// can be compared; for an impulse exchange between the two alone they coincide.
#include <algorithm>
#include <cmath>

#include "scene/draw_util.h"
#include "text/font.h"

namespace crashsim::render {
namespace {

const Color kInk = rgba(0.10f, 0.10f, 0.12f);
const Color kGrey = rgba(0.3f, 0.3f, 0.32f);

// Arrow a -> b; dashed shafts for the after-impact vectors.
void arrow(Scene& sc, Px a, Px b, Color c, double width, double head, bool dashed) {
  const double dx = b.x - a.x, dy = b.y - a.y, len = std::hypot(dx, dy);
  if (len < 1e-9) return;
  head = std::min(head, 0.6 * len);
  const double ux = dx / len, uy = dy / len;
  const Px base{b.x - ux * head, b.y - uy * head};
  Polyline shaft{{a, base}, c, width};
  if (dashed) shaft.dash_px = 4 * width, shaft.gap_px = 2.5 * width;
  sc.add(std::move(shaft));
  sc.add(Polygon{{b, {base.x - uy * head * 0.4, base.y + ux * head * 0.4}, {base.x + uy * head * 0.4, base.y - ux * head * 0.4}},
                 c});
}

// "27.8 kN·s at 12°": a momentum's size and its direction from the x axis, counter-clockwise.
std::string magnitude_text(const Vec2& p) {
  // Rounded first and + 0.0, so that a direction just below the x axis reads "0", not "-0".
  return fmt("%.1f kN\u00b7s", p.norm() * 1e-3) +
         fmt(" at %.0f\u00b0", std::round(std::atan2(p.y(), p.x()) * 180 / kPi) + 0.0);
}

Color colour(const SceneVehicle& veh) { return rgba(veh.colour.r, veh.colour.g, veh.colour.b); }

struct Box {  // a label's extent, pixels
  double x0, y0, x1, y1;
  bool overlaps(const Box& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
};

// A vector's name beside its middle: before-impact names on the upper side of the vector (the left of a vertical
// one), after-impact names on the lower (right) side, so that collinear vectors (a rear-end, a head-on) keep their
// names apart; a name that would still cover one placed before moves further out until it is clear.
void place_label(Scene& sc, std::vector<Box>& placed, Px a, Px b, const std::string& name, Color col, double fs,
                 double s, bool after) {
  const double dx = b.x - a.x, dy = b.y - a.y, len = std::hypot(dx, dy);
  if (len < 1e-9) return;
  double nx = dy / len, ny = -dx / len;  // a unit normal in pixels
  if (ny > 1e-9 || (std::abs(ny) <= 1e-9 && nx > 0)) nx = -nx, ny = -ny;  // now up (or left)
  if (after) nx = -nx, ny = -ny;
  const double w = text_width(name, fs, true), h = fs;
  // Clear of the shaft: the box's half extent along the normal plus a gap.
  double off = 8 * s + 0.5 * (std::abs(nx) * w + std::abs(ny) * h);
  Box box{};
  Px mid{};
  for (int tries = 0; tries < 8; ++tries, off += h) {
    mid = {0.5 * (a.x + b.x) + nx * off, 0.5 * (a.y + b.y) + ny * off};
    box = {mid.x - 0.5 * w, mid.y - 0.5 * h, mid.x + 0.5 * w, mid.y + 0.5 * h};
    if (std::none_of(placed.begin(), placed.end(), [&](const Box& q) { return q.overlaps(box); })) break;
  }
  placed.push_back(box);
  sc.add(text(name, mid, fs, col, Align::center, VAlign::middle, true));
}

struct Vectors {  // kg m/s, world frame
  std::array<Vec2, 2> pre, post;
  Vec2 sum_pre() const { return pre[0] + pre[1]; }
  Vec2 sum_post() const { return post[0] + post[1]; }
};

void draw_panel(Scene& sc, const SceneInput& in, const SceneCollision& c, double x, double y, double w, double h,
                double s) {
  const SceneVehicle* veh[2];
  Vectors m;
  for (int k = 0; k < 2; ++k) {
    veh[k] = &in.vehicles[static_cast<std::size_t>(c.vehicles[k])];
    m.pre[k] = veh[k]->mass_kg * c.v_pre_mps[k];
    m.post[k] = veh[k]->mass_kg * c.v_post_mps[k];
  }
  const double fs = 15 * s, title_h = 40 * s, notes_h = 4 * fs * 1.5 + 10 * s;
  sc.add(text("Impact " + veh[0]->name + " \u00d7 " + veh[1]->name + fmt(" at t = %.2f s", c.t_s),
              {x + 10 * s, y + 28 * s}, 20 * s, kInk, Align::left, VAlign::baseline, true));

  // Plot area: one scale on both axes, framing the origin and every vector tip.
  const Vec2 origin{0, 0};
  std::vector<Vec2> pts = {origin, m.pre[0], m.sum_pre(), m.post[0], m.sum_post()};
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  for (const Vec2& p : pts) x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x()), y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
  const double span = std::max({x1 - x0, y1 - y0, 1.0});
  const double pad = 0.08 * span;
  View v;
  v.vx_px = x + 60 * s, v.vy_px = y + title_h, v.vw_px = w - 80 * s, v.vh_px = h - title_h - notes_h - 30 * s;
  v.px_per_m = std::min(v.vw_px / (x1 - x0 + 2 * pad), v.vh_px / (y1 - y0 + 2 * pad));  // "metres" = kg m/s here
  v.cx_m = 0.5 * (x0 + x1), v.cy_m = 0.5 * (y0 + y1);
  sc.add(rect(v.vx_px, v.vy_px, v.vw_px, v.vh_px, rgba(1, 1, 1)));
  // Grid in kN·s with labelled ticks, so the vectors can be measured off the picture.
  const double step = nice_step(110 * s / v.px_per_m);
  const Vec2 lo = v.to_world({v.vx_px, v.vy_px + v.vh_px}), hi = v.to_world({v.vx_px + v.vw_px, v.vy_px});
  for (double gx = std::ceil(lo.x() / step) * step; gx <= hi.x(); gx += step) {
    const double px = v.to_px({gx, 0}).x;
    sc.add(Polyline{{{px, v.vy_px}, {px, v.vy_px + v.vh_px}}, rgba(0, 0, 0, std::abs(gx) < step * 1e-6 ? 0.45f : 0.12f), 1.0 * s});
    sc.add(text(tick_label(gx * 1e-3, step * 1e-3), {px, v.vy_px + v.vh_px + 4 * s}, 13 * s, kInk, Align::center, VAlign::top));
  }
  for (double gy = std::ceil(lo.y() / step) * step; gy <= hi.y(); gy += step) {
    const double py = v.to_px({0, gy}).y;
    sc.add(Polyline{{{v.vx_px, py}, {v.vx_px + v.vw_px, py}}, rgba(0, 0, 0, std::abs(gy) < step * 1e-6 ? 0.45f : 0.12f), 1.0 * s});
    sc.add(text(tick_label(gy * 1e-3, step * 1e-3), {v.vx_px - 6 * s, py}, 13 * s, kInk, Align::right, VAlign::middle));
  }
  sc.add(text("p_x (kN\u00b7s, world x)", {v.vx_px + v.vw_px, v.vy_px + v.vh_px + 22 * s}, 13 * s, kGrey, Align::right,
              VAlign::top));
  Text yl = text("p_y (kN\u00b7s, world y)", {x + 14 * s, v.vy_px + v.vh_px / 2}, 13 * s, kGrey, Align::center,
                 VAlign::middle);
  yl.vertical = true;
  sc.add(yl);

  // Head to tail: vehicle 0 from the origin, vehicle 1 from its tip, the sum from the origin to the end.
  const double lw = 3 * s, head = 16 * s;
  std::vector<Box> labels;
  for (int after = 0; after < 2; ++after) {
    const auto& p = after ? m.post : m.pre;
    const Vec2 tip0 = p[0], tip1 = p[0] + p[1];
    arrow(sc, v.to_px(origin), v.to_px(tip0), colour(*veh[0]), lw, head, after);
    arrow(sc, v.to_px(tip0), v.to_px(tip1), colour(*veh[1]), lw, head, after);
    arrow(sc, v.to_px(origin), v.to_px(tip1), kInk, 1.5 * lw, 1.2 * head, after);
    const std::string mark = after ? "'" : "";
    place_label(sc, labels, v.to_px(origin), v.to_px(tip0), "p" + veh[0]->name + mark, colour(*veh[0]), fs, s, after);
    place_label(sc, labels, v.to_px(tip0), v.to_px(tip1), "p" + veh[1]->name + mark, colour(*veh[1]), fs, s, after);
  }
  sc.add(rect_outline(v.vx_px, v.vy_px, v.vw_px, v.vh_px, kInk, 1.2 * s));

  // The numbers under the plot: each vehicle's momentum before and after, the sums and how far they differ.
  double ny = v.vy_px + v.vh_px + 46 * s;
  for (int k = 0; k < 2; ++k, ny += fs * 1.5)
    sc.add(text(veh[k]->name + fmt(" (%.0f kg): ", veh[k]->mass_kg) + "before " + magnitude_text(m.pre[k]) +
                    ",  after " + magnitude_text(m.post[k]),
                {x + 10 * s, ny}, fs, kInk));
  sc.add(text("sum: before " + magnitude_text(m.sum_pre()) + ",  after " + magnitude_text(m.sum_post()), {x + 10 * s, ny},
              fs, kInk, Align::left, VAlign::baseline, true));
  ny += fs * 1.5;
  const double diff = (m.sum_post() - m.sum_pre()).norm(), ref = std::max(m.sum_pre().norm(), 1e-9);
  sc.add(text(fmt("|sum after \u2212 sum before| = %.2f kN\u00b7s", diff * 1e-3) + fmt(" (%.2f %% of the sum before)", 100 * diff / ref),
              {x + 10 * s, ny}, fs, kGrey));
}

}  // namespace

Scene build_momentum_diagram(const SceneInput& in, int w, int h) {
  const double s = h / 1080.0;
  Scene sc;
  sc.width_px = w, sc.height_px = h;
  sc.background = rgba(0.97f, 0.97f, 0.97f);
  sc.add(text("Momentum diagram", {40 * s, 48 * s}, 28 * s, kInk, Align::left, VAlign::baseline, true));
  sc.add(text(in.title + "   \u00b7   solid: before the impact, dashed: after it ('); black: the sum, to one scale",
              {40 * s, 78 * s}, 16 * s, kGrey));
  std::vector<const SceneCollision*> shown;
  for (const SceneCollision& c : in.collisions) {
    const bool valid = std::all_of(c.vehicles.begin(), c.vehicles.end(),
                                   [&](int k) { return k >= 0 && k < static_cast<int>(in.vehicles.size()); });
    if (valid && shown.size() < 4) shown.push_back(&c);
  }
  const int n = static_cast<int>(shown.size()), cols = n > 1 ? 2 : 1, rows = (n + cols - 1) / cols;
  const double top = 95 * s, foot = 34 * s, cw = (w - 40 * s) / cols, ch = (h - top - foot) / std::max(rows, 1);
  for (int i = 0; i < n; ++i)
    draw_panel(sc, in, *shown[static_cast<std::size_t>(i)], 20 * s + (i % cols) * cw, top + (i / cols) * ch, cw, ch, s);
  sc.add(text(in.tool_version + "   \u00b7   case sha256 " + in.case_sha256, {40 * s, h - 12 * s}, 13 * s,
              rgba(0.35f, 0.35f, 0.38f)));
  return sc;
}

}  // namespace crashsim::render
