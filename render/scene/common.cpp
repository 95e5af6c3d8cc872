// Scene helpers shared by the top view, the animation and the charts.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "crashsim/render_scene.h"

namespace crashsim {

Rgb vehicle_colour(int k) {
  // Okabe & Ito (2008), "Color Universal Design": blue, vermillion, bluish green, reddish purple, orange, sky blue,
  // yellow, black.
  static const Rgb palette[8] = {{0.00f, 0.45f, 0.70f}, {0.84f, 0.37f, 0.00f}, {0.00f, 0.62f, 0.45f},
                                 {0.80f, 0.47f, 0.65f}, {0.90f, 0.62f, 0.00f}, {0.34f, 0.71f, 0.91f},
                                 {0.94f, 0.89f, 0.26f}, {0.00f, 0.00f, 0.00f}};
  return palette[static_cast<unsigned>(k) % 8];
}

}  // namespace crashsim

namespace crashsim::render {

// DejaVu: units_per_em / (ascent - descent) = 2048 / 2384; SVG font-size is the em, ours the line height.
constexpr double kEmPerPixelHeight = 2048.0 / 2384.0;

double clipped_length(Px a, Px b, const Box& box) {
  // Parametric segment a + t (b - a), t in [0, 1], cut by the four half-planes of the box.
  const double dx = b.x - a.x, dy = b.y - a.y;
  double t0 = 0, t1 = 1;
  const double p[4] = {-dx, dx, -dy, dy}, q[4] = {a.x - box.x0, box.x1 - a.x, a.y - box.y0, box.y1 - a.y};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0) {
      if (q[k] < 0) return 0;  // parallel to this edge and outside it
      continue;
    }
    const double t = q[k] / p[k];
    if (p[k] < 0) t0 = std::max(t0, t);
    else t1 = std::min(t1, t);
  }
  return t1 > t0 ? (t1 - t0) * std::hypot(dx, dy) : 0;
}

void road_pieces(const SceneInput& in, const RoadTriangle& t,
                 const std::function<void(const Vec3* corners, std::uint16_t surface)>& emit) {
  Vec3 p[3];
  std::uint16_t s[3];
  for (int k = 0; k < 3; ++k) {
    const RoadNode& n = in.road_nodes[t.n[k]];
    p[k] = {n.x, n.y, n.z};
    s[k] = n.surface;
  }
  if (s[0] == s[1] && s[1] == s[2]) return emit(p, s[0]);
  const Vec3 m[3] = {0.5 * (p[0] + p[1]), 0.5 * (p[1] + p[2]), 0.5 * (p[2] + p[0])};
  for (int k = 0; k < 3; ++k) {
    const Vec3 corner[3] = {p[k], m[k], m[(k + 2) % 3]};
    emit(corner, s[k]);
  }
  emit(m, s[1] == s[2] ? s[1] : s[0]);
}

Color surface_color(const std::string& name, int index) {
  auto has = [&](const char* k) { return name.find(k) != std::string::npos; };
  // Wet variants are darker and bluer than their dry counterparts, as they look on site photos.
  if (has("ice")) return {0.78f, 0.90f, 0.97f, 1};
  if (has("snow")) return {0.93f, 0.94f, 0.96f, 1};
  if (has("gravel")) return {0.80f, 0.71f, 0.55f, 1};
  if (has("grass")) return {0.60f, 0.76f, 0.47f, 1};
  if (has("wet") && has("concrete")) return {0.62f, 0.66f, 0.72f, 1};
  if (has("concrete")) return {0.80f, 0.80f, 0.78f, 1};
  if (has("wet")) return {0.44f, 0.49f, 0.58f, 1};
  if (has("asphalt")) return {0.58f, 0.58f, 0.58f, 1};
  static const Color palette[] = {{0.85f, 0.65f, 0.55f, 1}, {0.65f, 0.55f, 0.80f, 1},
                                  {0.55f, 0.75f, 0.75f, 1}, {0.80f, 0.75f, 0.50f, 1}};
  return palette[static_cast<unsigned>(index) % 4];
}

Color event_color(const std::string& kind) {
  if (kind == "brake_on") return {0.90f, 0.50f, 0.05f, 1};
  if (kind == "first_lock") return {0.70f, 0.05f, 0.45f, 1};
  if (kind == "abs_start") return {0.45f, 0.20f, 0.75f, 1};
  if (kind == "impact_start") return {0.85f, 0.0f, 0.0f, 1};
  if (kind == "impact_end") return {0.55f, 0.0f, 0.0f, 1};
  if (kind == "rest") return {0.05f, 0.50f, 0.20f, 1};
  if (kind == "rim_contact") return {0.95f, 0.75f, 0.0f, 1};
  return {0.0f, 0.45f, 0.50f, 1};
}

std::string event_name(const SceneEvent& e) {
  std::string name = e.label;
  if (name.empty()) {
    name = e.kind;
    std::replace(name.begin(), name.end(), '_', ' ');
    if (!name.empty()) name[0] = static_cast<char>(std::toupper(name[0]));
  }
  return name;
}

static double cross(Px o, Px a, Px b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }

std::vector<std::array<unsigned, 3>> triangulate(const std::vector<Px>& pts) {
  std::vector<std::array<unsigned, 3>> tris;
  const std::size_t n = pts.size();
  if (n < 3) return tris;
  double area2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Px &a = pts[i], &b = pts[(i + 1) % n];
    area2 += a.x * b.y - b.x * a.y;
  }
  const double orient = area2 >= 0 ? 1.0 : -1.0;
  std::vector<unsigned> idx(n);
  for (unsigned i = 0; i < n; ++i) idx[i] = i;
  auto inside = [&](Px p, Px a, Px b, Px c) {
    return orient * cross(a, b, p) > 0 && orient * cross(b, c, p) > 0 && orient * cross(c, a, p) > 0;
  };
  std::size_t guard = 0;
  while (idx.size() > 3 && guard < n * n) {
    ++guard;
    bool clipped = false;
    for (std::size_t i = 0; i < idx.size(); ++i) {
      const unsigned ia = idx[(i + idx.size() - 1) % idx.size()], ib = idx[i], ic = idx[(i + 1) % idx.size()];
      if (orient * cross(pts[ia], pts[ib], pts[ic]) <= 0) continue;  // reflex or degenerate
      bool empty = true;
      for (unsigned j : idx)
        if (j != ia && j != ib && j != ic && inside(pts[j], pts[ia], pts[ib], pts[ic])) {
          empty = false;
          break;
        }
      if (!empty) continue;
      tris.push_back({ia, ib, ic});
      idx.erase(idx.begin() + static_cast<long>(i));
      clipped = true;
      break;
    }
    if (!clipped) break;  // self-intersecting input: fall back to a fan for the rest
  }
  for (std::size_t i = 1; i + 1 < idx.size(); ++i) tris.push_back({idx[0], idx[i], idx[i + 1]});
  return tris;
}

static std::string svg_color(const Color& c, const char* attr) {
  char buf[96];
  std::snprintf(buf, sizeof buf, " %s=\"#%02x%02x%02x\"", attr, static_cast<int>(std::lround(c.r * 255)),
                static_cast<int>(std::lround(c.g * 255)), static_cast<int>(std::lround(c.b * 255)));
  std::string s = buf;
  if (c.a < 1) {
    std::snprintf(buf, sizeof buf, " %s-opacity=\"%.3f\"", attr, c.a);
    s += buf;
  }
  return s;
}

static std::string xml_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '<') o += "&lt;";
    else if (ch == '>') o += "&gt;";
    else if (ch == '&') o += "&amp;";
    else if (ch == '"') o += "&quot;";
    else o += ch;
  }
  return o;
}

static std::string svg_points(const std::vector<Px>& pts) {
  std::string s;
  char buf[64];
  for (const Px& p : pts) {
    std::snprintf(buf, sizeof buf, "%.2f,%.2f ", p.x, p.y);
    s += buf;
  }
  return s;
}

std::string to_svg(const Scene& scene, const std::string& provenance) {
  std::string o;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" viewBox=\"0 0 %d %d\" "
                "font-family=\"DejaVu Sans, sans-serif\">\n",
                scene.width_px, scene.height_px, scene.width_px, scene.height_px);
  o += buf;
  if (!provenance.empty()) o += "<metadata>" + xml_escape(provenance) + "</metadata>\n";
  o += "<rect width=\"100%\" height=\"100%\"" + svg_color(scene.background, "fill") + "/>\n";
  for (const Item& item : scene.items) {
    if (const auto* m = std::get_if<Mesh>(&item)) {
      for (std::size_t i = 0; i < m->tris.size(); ++i) {
        const auto& t = m->tris[i];
        o += "<polygon points=\"" + svg_points({m->verts[t[0]], m->verts[t[1]], m->verts[t[2]]}) + "\"" +
             svg_color(m->tri_color[i], "fill") + svg_color(m->tri_color[i], "stroke") +
             " stroke-width=\"0.3\"/>\n";
      }
    } else if (const auto* p = std::get_if<Polygon>(&item)) {
      o += "<polygon points=\"" + svg_points(p->pts) + "\"" + svg_color(p->fill, "fill") + "/>\n";
    } else if (const auto* l = std::get_if<Polyline>(&item)) {
      o += std::string(l->closed ? "<polygon" : "<polyline") + " points=\"" + svg_points(l->pts) +
           "\" fill=\"none\"" + svg_color(l->color, "stroke");
      std::snprintf(buf, sizeof buf, " stroke-width=\"%.2f\" stroke-linejoin=\"round\"", l->width_px);
      o += buf;
      if (l->dash_px > 0) {
        std::snprintf(buf, sizeof buf, " stroke-dasharray=\"%.2f %.2f\"", l->dash_px, l->gap_px);
        o += buf;
      }
      o += "/>\n";
    } else if (const auto* t = std::get_if<Text>(&item)) {
      const char* anchor = t->align == Align::left ? "start" : t->align == Align::center ? "middle" : "end";
      const char* base = t->valign == VAlign::top      ? "hanging"
                         : t->valign == VAlign::middle ? "central"
                         : t->valign == VAlign::bottom ? "text-after-edge"
                                                       : "auto";
      std::snprintf(buf, sizeof buf,
                    "<text x=\"%.2f\" y=\"%.2f\" font-size=\"%.2f\" text-anchor=\"%s\" dominant-baseline=\"%s\"%s",
                    t->at.x, t->at.y, t->size_px * kEmPerPixelHeight, anchor, base, t->bold ? " font-weight=\"bold\"" : "");
      o += buf;
      if (t->vertical) {
        std::snprintf(buf, sizeof buf, " transform=\"rotate(-90 %.2f %.2f)\"", t->at.x, t->at.y);
        o += buf;
      }
      o += svg_color(t->color, "fill") + ">" + xml_escape(t->utf8) + "</text>\n";
    }
  }
  o += "</svg>\n";
  return o;
}

}  // namespace crashsim::render
