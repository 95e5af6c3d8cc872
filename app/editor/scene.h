// The top view's geometry, without drawing: world <-> screen, zoom and pan, and the draggable handles of a case
// (patch vertices, bumps, guardrail nodes, start position and heading) with what dragging one does to the document.
#pragma once
#include <string>
#include <vector>

#include "crashsim/road.h"
#include "editor/document.h"

namespace crashsim::editor {

struct P2 {
  double x = 0, y = 0;
};

// World: road frame, x along the road, y left (ISO 8855 seen from above). Screen: pixels, y down.
struct View {
  double cx_m = 0, cy_m = 0;   // world point at the canvas centre
  double px_per_m = 5;
  double ox_px = 0, oy_px = 0, w_px = 800, h_px = 400;  // the canvas on screen

  P2 to_screen(P2 w) const;
  P2 to_world(P2 s) const;
  void zoom_at(P2 screen, double factor);  // the world point under `screen` stays put
  void pan_px(double dx, double dy);
  void fit(P2 lo, P2 hi);                   // the box fills the canvas, with a margin
};

enum class HandleKind { patch_vertex, bump, rail_node, start, heading };

struct Handle {
  HandleKind kind;
  std::string pointer;  // the point's array ([x, y] or [x, y, z]), the bump object, or /initial
  P2 pos;               // world
};

// j[key] when j is an object holding a number (or a string) there, else the fallback: drawing must survive any
// document, including one a script has just made invalid.
double number_or(const Json& j, const char* key, double fallback);
std::string text_or(const Json& j, const char* key, const std::string& fallback);

constexpr double kHeadingArm_m = 5.0;  // the heading handle sits this far ahead of the start position

// Patches and bumps are placed in road coordinates (s along the reference line, t to its left; docs/road.md);
// the rest (start, guardrails, results) in plan coordinates. For a straight road the two are the same.
// The reference line of a generated road: `straight` is one section, `sections` its list; empty for an import.
std::vector<RoadSection> road_sections(const Json& tree);
P2 plan_of(const std::vector<RoadSection>& sections, P2 road);
P2 road_of(const std::vector<RoadSection>& sections, P2 plan);  // through the nearest reference-line point

std::vector<Handle> scene_handles(const Json& tree);
// Index of the handle nearest to `screen` within radius_px, or -1.
int hit_test(const std::vector<Handle>& handles, const View& view, P2 screen, double radius_px);
// Puts the handle at `world` (rounded to 1 cm, headings to 0.1 deg); one undo step per `group`.
void move_handle(Document& doc, const Handle& handle, P2 world, const std::string& group);
// Box around the road's nodes (the compiled road, as drawn) and every handle.
void scene_bounds(const Json& tree, const std::vector<RoadNode>& road_nodes, P2& lo, P2& hi);

}  // namespace crashsim::editor
