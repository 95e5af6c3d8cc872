// The abstract scene: what a picture contains, in pixels (origin top-left, y down), without GL.
// Builders turn a SceneInput into a Scene; the GL layer and the SVG writer draw a Scene.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <variant>
#include <vector>

#include "crashsim/render.h"

namespace crashsim::render {

struct Color {
  float r = 0, g = 0, b = 0, a = 1;
};
struct Px {
  double x = 0, y = 0;
};

struct Polygon {  // filled simple polygon (any winding), optional outline
  std::vector<Px> pts;
  Color fill;
};
struct Polyline {
  std::vector<Px> pts;
  Color color;
  double width_px = 1;
  bool closed = false;
  double dash_px = 0, gap_px = 0;  // dash_px 0: solid
};
struct Mesh {  // triangle list with one colour per triangle (road elements)
  std::vector<Px> verts;
  std::vector<std::array<unsigned, 3>> tris;
  std::vector<Color> tri_color;
};
enum class Align { left, center, right };
enum class VAlign { top, middle, baseline, bottom };
struct Text {
  std::string utf8;
  Px at;
  double size_px = 16;  // em height
  Color color;
  Align align = Align::left;
  VAlign valign = VAlign::baseline;
  bool bold = false;
  bool vertical = false;  // rotated 90 degrees counter-clockwise (y-axis titles)
};
using Item = std::variant<Mesh, Polygon, Polyline, Text>;

struct Scene {
  int width_px = 0, height_px = 0;
  Color background{1, 1, 1, 1};
  std::vector<Item> items;  // drawn in order
  void add(Item it) { items.push_back(std::move(it)); }
};

// World metres -> pixels for a top view: x right, y up (ISO 8855 seen from above), uniform scale.
struct View {
  double px_per_m = 10, cx_m = 0, cy_m = 0;  // world point at the viewport centre
  double vx_px = 0, vy_px = 0, vw_px = 0, vh_px = 0;  // viewport rectangle inside the image
  Px to_px(const Vec2& w) const {
    return {vx_px + vw_px / 2 + (w.x() - cx_m) * px_per_m, vy_px + vh_px / 2 - (w.y() - cy_m) * px_per_m};
  }
  Vec2 to_world(Px p) const {
    return {cx_m + (p.x - vx_px - vw_px / 2) / px_per_m, cy_m - (p.y - vy_px - vh_px / 2) / px_per_m};
  }
};

// Pixel rectangle, y down.
struct Box {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool overlaps(const Box& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
};
// Length of the segment a-b inside the box (Liang-Barsky clipping); 0 when it misses.
double clipped_length(Px a, Px b, const Box& box);

// Layout of a still top view: the map (trajectory or whole road plus margins) and its legend box. The legend
// takes the map corner whose box crosses the least length of the road mesh outline, the rails, the bump outlines
// and the CG path (widened by the vehicle's footprint radius, so outlines and tyre marks count); when every corner
// crosses something, it goes beside the map, which narrows to make room (unless it would keep less than half the
// image width: then the least-crossed corner).
// The still top view's pixel layout at 1080 px image height (every length scales with height / 1080): one place
// for the margins, sizes and offsets the layout and the drawing share.
struct TopViewStyle {
  double margin_left_px = 70, margin_right_px = 25, margin_top_px = 95, margin_bottom_px = 80;  // around the map
  double legend_inset_px = 12;      // legend box from the map's edge (and from the map when beside it)
  double grid_target_px = 110;      // grid spacing: the 1-2-5 step nearest above this
  double title_px = 30, title_baseline_px = 42;
  double subtitle_px = 16, subtitle_baseline_px = 72;
  double footer_px = 13, footer_from_bottom_px = 14;
  double tick_px = 14, tick_gap_px = 5, ytick_gap_px = 6, axis_title_gap_px = 24, ylabel_x_px = 18;
  double event_label_px = 14, time_label_px = 12;
  double impact_mark_px = 9;        // radius of the impact ring
  double scale_bar_inset_px = 22;   // scale bar from the map's bottom-left corner
  double axes_from_right_px = 90, axes_from_bottom_px = 25;
};
inline constexpr TopViewStyle kTopViewStyle{};

struct TopViewLayout {
  enum class Legend { top_right, top_left, bottom_right, bottom_left, beside };
  View map;
  Box legend;
  Legend where = Legend::top_right;
};
TopViewLayout top_view_layout(const SceneInput& in, int width_px, int height_px, bool fit_road);

// Complete still top view.
Scene build_top_view(const SceneInput& in, const ImageOptions& opt);

// Animation view at time t: fixed (whole trajectory) or following the vehicle at a fixed scale.
View video_view(const SceneInput& in, int width_px, int height_px, bool follow, double t_s);
// Animation: the static part once, the moving part per frame. `view` fixes where the world goes.
// The background covers exactly the given pixel size under `view` (road, markings, rails, grid).
// The scale bar and axis arrows (screen_keys) belong to the background when the camera is fixed and
// to the frame when it follows.
Scene build_video_background(const SceneInput& in, const View& view, int width_px, int height_px, bool screen_keys);
// Background view for a following camera: the trajectory plus a margin at px_per_m, sides <= max_px.
View follow_background_view(const SceneInput& in, double px_per_m, int max_px, int& width_px, int& height_px);
Scene build_video_frame(const SceneInput& in, const View& view, double t_s, int width_px, int height_px,
                        bool screen_keys, bool caption = true);

// ---- 3-D chase view ----
struct Vertex3 {
  float x, y, z, nx, ny, nz, r, g, b;
};
struct Scene3D {
  std::vector<Vertex3> tris;  // world metres, triangle list, flat normals
  Vec3 eye{0, 0, 0}, target{1, 0, 0};
  double fov_y_deg = 40;
  Color sky{0.80f, 0.86f, 0.92f, 1};
};
// Car body mesh in its model frame (x forward, y left, z up, origin on the ground), from an OBJ
// through assimp; colours from the materials' diffuse colour.
std::vector<Vertex3> load_car_model(const std::string& path);
// World at time t seen from a chase camera 8 m behind and 3 m above the first vehicle, looking 3 m ahead
// of it; every vehicle's body is scaled to its contour's length and width and posed by yaw, pitch and roll
// (with several vehicles, the paint takes each vehicle's colour).
Scene3D build_chase_scene(const SceneInput& in, const std::vector<Vertex3>& car, double t_s);
// Clock, speed and event caption box (top left), shared by the top-view and chase animations.
void add_caption(Scene& sc, const SceneInput& in, double t_s, int height_px);

// Charts: one Scene per figure; names are file stems ("fig10_zc_vs_x", ...).
struct Figure {
  std::string name;
  Scene scene;
};
std::vector<Figure> build_charts(const std::vector<const SceneInput*>& runs, int width_px, int height_px);
// The momentum diagram of the input's collisions (up to four panels); empty panels when there are none.
Scene build_momentum_diagram(const SceneInput& in, int width_px, int height_px);
// A reconstruction's objective profile over one unknown.
Scene build_profile_chart(const SceneInput& in, const ProfileChart& chart, int width_px, int height_px);

// Pieces of a road element by surface: the element itself when its nodes agree, else split at its
// edge midpoints (each corner takes its node's surface, the middle the majority), so boundaries run
// half-way between nodes. emit(corners[3], surface id) is called once per piece.
void road_pieces(const SceneInput& in, const RoadTriangle& t,
                 const std::function<void(const Vec3* corners, std::uint16_t surface)>& emit);

// Colour of an event kind in every picture (top-view outlines and labels, captions, chart markers).
Color event_color(const std::string& kind);
// An event's name in pictures: its label, else its kind in words ("First lock").
std::string event_name(const SceneEvent& e);

// Colour used for a surface in pictures and legend (by well-known name, else a fixed palette).
Color surface_color(const std::string& name, int index);

// SVG text of a scene (same geometry as the raster); a non-empty `provenance` (which program and case made it)
// goes into a <metadata> element.
std::string to_svg(const Scene& scene, const std::string& provenance = {});

// Ear-clipping triangulation of a simple polygon; indices into pts.
std::vector<std::array<unsigned, 3>> triangulate(const std::vector<Px>& pts);

}  // namespace crashsim::render
