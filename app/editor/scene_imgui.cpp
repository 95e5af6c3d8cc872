#include "editor/scene_imgui.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace crashsim::editor {
namespace {

ImVec2 im(render::Px p) { return ImVec2(static_cast<float>(p.x), static_cast<float>(p.y)); }

void stroke(ImDrawList* dl, const render::Polyline& l, float alpha) {
  std::vector<ImVec2> pts;
  for (const render::Px& p : l.pts) pts.push_back(im(p));
  if (l.closed && !pts.empty()) pts.push_back(pts.front());
  const ImU32 c = im_colour(l.color, alpha);
  const auto w = static_cast<float>(l.width_px);
  if (l.dash_px <= 0 || l.gap_px <= 0) {
    dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), c, 0, w);
    return;
  }
  // Dashes: walk the line, drawing the "on" pieces of each dash_px + gap_px period.
  const double period = l.dash_px + l.gap_px;
  double along = 0;
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const ImVec2 a = pts[i], b = pts[i + 1];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    for (double s = 0; s < len;) {
      const double phase = std::fmod(along + s, period), left = phase < l.dash_px ? l.dash_px - phase : period - phase;
      const double e = std::min(len, s + left);
      if (phase < l.dash_px) {
        const auto at = [&](double t) { return ImVec2(static_cast<float>(a.x + (b.x - a.x) * t / len), static_cast<float>(a.y + (b.y - a.y) * t / len)); };
        dl->AddLine(at(s), at(e), c, w);
      }
      s = e;
    }
    along += len;
  }
}

// A mesh as fans: two consecutive elements of one colour sharing an edge (a mesh's quads) are one fan of four
// vertices from the shared edge, which draws exactly the two triangles with a third fewer vertices to build and
// upload every frame.
struct Fan {
  std::array<unsigned, 4> v;
  int n;
  std::size_t tri;  // the first element (its colour)
};

bool same(const render::Color& a, const render::Color& b) { return a.r == b.r && a.g == b.g && a.b == b.b && a.a == b.a; }

std::vector<Fan> fans(const render::Mesh& m) {
  std::vector<Fan> out;
  for (std::size_t i = 0; i < m.tris.size(); ++i) {
    const auto& t = m.tris[i];
    int shared = -1;
    unsigned other = 0;
    if (i + 1 < m.tris.size() && same(m.tri_color[i + 1], m.tri_color[i])) {
      // By position: the road's pieces carry their own copies of the node positions.
      const auto& u = m.tris[i + 1];
      const auto at = [&](unsigned a, unsigned b) { return m.verts[a].x == m.verts[b].x && m.verts[a].y == m.verts[b].y; };
      const auto in_u = [&](unsigned v) { return at(v, u[0]) || at(v, u[1]) || at(v, u[2]); };
      for (int k = 0; k < 3 && shared < 0; ++k)
        if (in_u(t[k]) && in_u(t[(k + 1) % 3])) shared = k;
      int outside = 0;
      for (unsigned v : u)
        if (!at(v, t[0]) && !at(v, t[1]) && !at(v, t[2])) other = v, ++outside;
      if (outside != 1) shared = -1;
    }
    if (shared < 0) {
      out.push_back({{t[0], t[1], t[2], 0}, 3, i});
      continue;
    }
    // Edge y -> x shared, apex p of the first; the fan from x: (x, other, y) and (x, y, p).
    const unsigned x = t[(shared + 1) % 3], y = t[shared], p = t[(shared + 2) % 3];
    out.push_back({{x, other, y, p}, 4, i});
    ++i;
  }
  return out;
}

void text(ImDrawList* dl, const render::Text& t, float alpha) {
  const float size = static_cast<float>(t.size_px * 0.86);  // ImGui sizes by em, the scene by line height
  const ImVec2 ext = ImGui::GetFont()->CalcTextSizeA(size, 1e9f, 0, t.utf8.c_str());
  float x = static_cast<float>(t.at.x), y = static_cast<float>(t.at.y);
  if (t.align == render::Align::center) x -= ext.x / 2;
  if (t.align == render::Align::right) x -= ext.x;
  if (t.valign == render::VAlign::middle) y -= ext.y / 2;
  if (t.valign == render::VAlign::baseline) y -= ext.y * 0.8f;
  if (t.valign == render::VAlign::bottom) y -= ext.y;
  dl->AddText(ImGui::GetFont(), size, ImVec2(x, y), im_colour(t.color, alpha), t.utf8.c_str());
}

}  // namespace

ImU32 im_colour(const render::Color& c, float alpha) {
  const auto b = [](float v) { return static_cast<int>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255)); };
  return IM_COL32(b(c.r), b(c.g), b(c.b), b(c.a * alpha));
}

void draw_scene(ImDrawList* dl, const render::Scene& scene, float alpha) {
  for (const render::Item& item : scene.items) {
    if (const auto* m = std::get_if<render::Mesh>(&item)) {
      // Without anti-aliased fringes: they would show every seam between elements and triple the vertices.
      const ImDrawListFlags flags = dl->Flags;
      dl->Flags &= ~ImDrawListFlags_AntiAliasedFill;
      for (const Fan& f : fans(*m)) {
        const ImU32 c = im_colour(m->tri_color[f.tri], alpha);
        if (f.n == 3) dl->AddTriangleFilled(im(m->verts[f.v[0]]), im(m->verts[f.v[1]]), im(m->verts[f.v[2]]), c);
        else dl->AddQuadFilled(im(m->verts[f.v[0]]), im(m->verts[f.v[1]]), im(m->verts[f.v[2]]), im(m->verts[f.v[3]]), c);
      }
      dl->Flags = flags;
    } else if (const auto* p = std::get_if<render::Polygon>(&item)) {
      const ImU32 c = im_colour(p->fill, alpha);
      for (const auto& t : render::triangulate(p->pts)) dl->AddTriangleFilled(im(p->pts[t[0]]), im(p->pts[t[1]]), im(p->pts[t[2]]), c);
    } else if (const auto* l = std::get_if<render::Polyline>(&item)) {
      stroke(dl, *l, alpha);
    } else if (const auto* t = std::get_if<render::Text>(&item)) {
      if (!t->vertical) text(dl, *t, alpha);  // the top view's scenes put vertical text only in picture margins
    }
  }
}

}  // namespace crashsim::editor
