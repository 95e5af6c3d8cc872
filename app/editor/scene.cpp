#include "editor/scene.h"
#include "crashsim/units.h"

#include <algorithm>
#include <cmath>

namespace crashsim::editor {
namespace {

double round_to(double v, double step) { return std::round(v / step) * step; }

double road_extent(const std::vector<RoadSection>& sections) {
  double len = 0;
  for (const RoadSection& sec : sections) len += sec.length_m;
  return len;
}

// Points of a list of [x, y, ...] under tree[list][i][points], as handles; road coordinates mapped to the plan.
void add_points(const Json& tree, const char* list, const char* points, HandleKind kind,
                const std::vector<RoadSection>* road, std::vector<Handle>& out) {
  const Json::json_pointer lp(list);
  if (!tree.contains(lp) || !tree.at(lp).is_array()) return;
  const Json& items = tree.at(lp);
  for (size_t i = 0; i < items.size(); ++i) {
    if (!items[i].is_object() || !items[i].contains(points) || !items[i][points].is_array()) continue;
    const Json& pts = items[i][points];
    for (size_t k = 0; k < pts.size(); ++k)
      if (pts[k].is_array() && pts[k].size() >= 2 && pts[k][0].is_number() && pts[k][1].is_number()) {
        const P2 p{pts[k][0].get<double>(), pts[k][1].get<double>()};
        out.push_back({kind, std::string(list) + "/" + std::to_string(i) + "/" + points + "/" + std::to_string(k),
                       road ? plan_of(*road, p) : p});
      }
  }
}

}  // namespace

double number_or(const Json& j, const char* key, double fallback) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : fallback;
}
std::string text_or(const Json& j, const char* key, const std::string& fallback) {
  return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : fallback;
}

P2 View::to_screen(P2 w) const {
  return {ox_px + w_px / 2 + (w.x - cx_m) * px_per_m, oy_px + h_px / 2 - (w.y - cy_m) * px_per_m};
}
P2 View::to_world(P2 s) const {
  return {cx_m + (s.x - ox_px - w_px / 2) / px_per_m, cy_m - (s.y - oy_px - h_px / 2) / px_per_m};
}
void View::zoom_at(P2 screen, double factor) {
  const P2 before = to_world(screen);
  px_per_m = std::clamp(px_per_m * factor, 0.05, 2000.0);
  const P2 after = to_world(screen);
  cx_m += before.x - after.x;
  cy_m += before.y - after.y;
}
void View::pan_px(double dx, double dy) {
  cx_m -= dx / px_per_m;
  cy_m += dy / px_per_m;
}
void View::fit(P2 lo, P2 hi) {
  cx_m = (lo.x + hi.x) / 2, cy_m = (lo.y + hi.y) / 2;
  const double sx = w_px / std::max(hi.x - lo.x, 1.0), sy = h_px / std::max(hi.y - lo.y, 1.0);
  px_per_m = 0.9 * std::min(sx, sy);
}

std::vector<RoadSection> road_sections(const Json& tree) {
  if (!tree.contains("road") || !tree["road"].is_object()) return {};
  const Json& r = tree["road"];
  const std::string gen = text_or(r, "generator", "straight");
  std::vector<RoadSection> out;
  if (gen == "straight") {
    RoadSection sec;
    sec.length_m = number_or(r, "length_m", 0);
    out.push_back(sec);
  } else if (gen == "sections" && r.contains("sections") && r["sections"].is_array()) {
    for (const Json& j : r["sections"]) {
      RoadSection sec;
      sec.length_m = std::max(number_or(j, "length_m", 0), 0.0);
      if (text_or(j, "type", "straight") == "arc" && number_or(j, "radius_m", 0) > 0) {
        sec.kind = RoadSection::Kind::arc;
        sec.radius_m = number_or(j, "radius_m", 0);
        sec.turn_left = text_or(j, "direction", "left") == "left";
      }
      out.push_back(sec);
    }
  }
  return out;
}

namespace {
// A single straight section: road and plan coordinates are the same (exactly, beyond its ends too).
bool identity(const std::vector<RoadSection>& sections) {
  return sections.empty() || (sections.size() == 1 && sections[0].kind == RoadSection::Kind::straight);
}
}  // namespace

P2 plan_of(const std::vector<RoadSection>& sections, P2 road) {
  if (identity(sections)) return road;
  const Vec2 p = road_to_plan(sections, road.x, road.y);
  return {p.x(), p.y()};
}

P2 road_of(const std::vector<RoadSection>& sections, P2 plan) {
  if (identity(sections)) return plan;
  const Vec2 q(plan.x, plan.y);
  auto dist2 = [&](double s) { return (road_to_plan(sections, s, 0) - q).squaredNorm(); };
  // Coarse scan along the reference line (1 m), then golden-section refinement around the best sample.
  const double len = road_extent(sections);
  double best = -kLeadIn_m;
  for (double s = -kLeadIn_m; s <= len + 50; s += 1.0)  // the last section runs on beyond its end
    if (dist2(s) < dist2(best)) best = s;
  double a = best - 1, b = best + 1;
  const double g = 0.6180339887498949;
  for (int i = 0; i < 60; ++i) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    if (dist2(c) < dist2(d)) b = d;
    else a = c;
  }
  const double s = (a + b) / 2;
  const Vec2 c = road_to_plan(sections, s, 0), left = road_to_plan(sections, s, 1) - c;
  return {s, (q - c).dot(left)};
}

std::vector<Handle> scene_handles(const Json& tree) {
  std::vector<Handle> out;
  const std::vector<RoadSection> road = road_sections(tree);
  add_points(tree, "/road/patches", "polygon_m", HandleKind::patch_vertex, &road, out);
  const Json::json_pointer bumps("/road/bumps");
  if (tree.contains(bumps) && tree.at(bumps).is_array())
    for (size_t i = 0; i < tree.at(bumps).size(); ++i)
      out.push_back({HandleKind::bump, "/road/bumps/" + std::to_string(i),
                     plan_of(road, {number_or(tree.at(bumps)[i], "x_m", 0), 0})});
  add_points(tree, "/guardrails", "nodes_m", HandleKind::rail_node, nullptr, out);
  if (tree.contains("initial") && tree["initial"].is_object()) {
    const Json& ini = tree["initial"];
    const P2 p{number_or(ini, "x_m", 0), number_or(ini, "y_m", 0)};
    const double h = number_or(ini, "heading_deg", 0) / kDegPerRad;
    out.push_back({HandleKind::start, "/initial", p});
    out.push_back({HandleKind::heading, "/initial",
                   {p.x + kHeadingArm_m * std::cos(h), p.y + kHeadingArm_m * std::sin(h)}});
  }
  return out;
}

int hit_test(const std::vector<Handle>& handles, const View& view, P2 screen, double radius_px) {
  int best = -1;
  double best_d2 = radius_px * radius_px;
  for (size_t i = 0; i < handles.size(); ++i) {
    const P2 s = view.to_screen(handles[i].pos);
    const double d2 = (s.x - screen.x) * (s.x - screen.x) + (s.y - screen.y) * (s.y - screen.y);
    if (d2 <= best_d2) best = static_cast<int>(i), best_d2 = d2;
  }
  return best;
}

void move_handle(Document& doc, const Handle& h, P2 world, const std::string& group) {
  // Patch vertices and bumps live in road coordinates.
  const bool on_road = h.kind == HandleKind::patch_vertex || h.kind == HandleKind::bump;
  const P2 at = on_road ? road_of(road_sections(doc.tree()), world) : world;
  const double x = round_to(at.x, 0.01), y = round_to(at.y, 0.01);
  switch (h.kind) {
    case HandleKind::patch_vertex:
    case HandleKind::rail_node: {
      Json point = *doc.find(h.pointer);  // keeps z of guardrail nodes
      point[0] = x, point[1] = y;
      doc.set(h.pointer, point, group);
      break;
    }
    case HandleKind::bump:  // bumps span the road: only x moves
      doc.set(h.pointer + "/x_m", x, group);
      break;
    case HandleKind::start: {
      Json ini = *doc.find("/initial");
      ini["x_m"] = x, ini["y_m"] = y;
      doc.set("/initial", ini, group);
      break;
    }
    case HandleKind::heading: {
      const Json& ini = *doc.find("/initial");
      const double deg = std::atan2(world.y - number_or(ini, "y_m", 0), world.x - number_or(ini, "x_m", 0)) * kDegPerRad;
      doc.set("/initial/heading_deg", round_to(deg, 0.1), group);
      break;
    }
  }
}

void scene_bounds(const Json& tree, const std::vector<RoadNode>& road_nodes, P2& lo, P2& hi) {
  lo = {1e300, 1e300}, hi = {-1e300, -1e300};
  auto grow = [&](P2 p) {
    lo.x = std::min(lo.x, p.x), lo.y = std::min(lo.y, p.y);
    hi.x = std::max(hi.x, p.x), hi.y = std::max(hi.y, p.y);
  };
  for (const RoadNode& n : road_nodes) grow({n.x, n.y});
  for (const Handle& h : scene_handles(tree)) grow(h.pos);
  if (lo.x > hi.x) lo = {-10, -10}, hi = {10, 10};
}

}  // namespace crashsim::editor
