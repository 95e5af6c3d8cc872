// Report pictures from a finished run: top view PNG, charts, MP4/GIF animation, headless via OSMesa.
// Render never reads engine internals and never parses JSON: the app fills a SceneInput.
#pragma once
#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "crashsim/guardrail.h"
#include "crashsim/results.h"
#include "crashsim/road.h"
#include "crashsim/types.h"

namespace crashsim {

// One evidence item measured at a scene, drawn over the run by the top view (reconstruction): its measured
// points, each paired with the simulated counterpart the residual is measured to (an arrow between them).
struct EvidenceOverlay {
  enum class Kind { rest, mark, position, speed, impact } kind = Kind::rest;
  std::vector<Vec2> measured_m, simulated_m;  // world; same length (simulated may be empty)
  bool has_heading = false;                   // rest: the measured outline's heading
  double heading_rad = 0;
  std::string label;
  int vehicle = 0;  // index into SceneInput::vehicles: whose outline a rest item draws
};

// A colour in pictures, linear 0..1.
struct Rgb {
  float r = 0, g = 0, b = 0;
};
// Colour of vehicle k in every picture: the Okabe-Ito palette (told apart by colour-blind readers), in a fixed
// order, repeating after eight.
Rgb vehicle_colour(int k);

// An event of a vehicle as the pictures show it, named by the app (app/scene): `kind` as summary.json has it
// ("brake_on"; its colour), `label` the words drawn ("first lock fl").
struct SceneEvent {
  double t_s = 0;
  std::string kind, label;
  double x_m = 0, y_m = 0, yaw_rad = 0;
};

// One vehicle of a run as the pictures need it: its shape, mass and what it did.
struct SceneVehicle {
  std::string name;                     // "A"; legends and labels name the vehicle by it
  std::vector<Vec2> contour_m;          // body frame (x fwd, y left), from the CG, counter-clockwise
  PerWheel<Vec2> wheel_pos_m{};         // wheel centres, body frame
  double wheel_radius_m = 0.3, wheel_width_m = 0.2;
  double mass_kg = 0;                   // for the momentum diagram
  std::vector<Sample> samples;          // its time series; tyre marks are drawn where its wheels slide
  std::vector<SceneEvent> events;
  Rgb colour = vehicle_colour(0);       // of its outlines and path when several vehicles are drawn
};

// A collision between two vehicles: where and when, and their CG velocities (world frame) just before and after.
struct SceneCollision {
  double t_s = 0;
  Vec2 point_m{0, 0};
  std::array<int, 2> vehicles{0, 1};  // indices into SceneInput::vehicles
  std::array<Vec2, 2> v_pre_mps{Vec2{0, 0}, Vec2{0, 0}}, v_post_mps{Vec2{0, 0}, Vec2{0, 0}};
};

struct SceneInput {
  std::string title;          // e.g. "Straight braking, dry asphalt, 60 km/h"
  std::string case_name;      // file stem or case path shown under the title
  std::string tool_version;   // "crashsim 0.1.0"
  std::string case_sha256;    // of the case file's bytes

  // Every vehicle of the run (one for a single-vehicle case; none for a picture of the road alone), and the
  // collisions between them in time order.
  std::vector<SceneVehicle> vehicles;
  std::vector<SceneCollision> collisions;
  std::optional<EndReason> end_reason;  // why the run ended; empty when no run is shown

  std::vector<RoadNode> road_nodes;          // world metres; node.surface indexes surface_names
  std::vector<RoadTriangle> road_triangles;
  std::vector<std::string> surface_names;
  std::vector<RoadMarking> markings;
  std::vector<std::vector<Vec2>> bump_outlines_m;  // closed polygons, world
  std::vector<Guardrail> guardrails;
  int off_road_surface = -1;  // index into surface_names of the ground beyond the mesh; -1: none
  std::vector<EvidenceOverlay> evidence;  // empty except for a reconstruction's best run
};

struct ImageOptions {
  int width_px = 1920, height_px = 1080;
  int dpi = 150;           // written into the PNG (pHYs) and used for the stated print scale
  bool fit_road = false;   // false: frame the trajectory (with margin); true: frame the whole road
  int msaa_samples = 4;
};

// Top view of the whole run: road, markings, bumps, guardrails, CG path, wheel tracks, tyre marks,
// vehicle outlines at regular intervals and at events, grid, scale bar, legend, title and footer.
void render_top_view_png(const SceneInput& in, const ImageOptions& opt, const std::string& png_path);

// 3-D view at time t from a chase camera (8 m behind, 3 m up), lit, with the car body mesh from
// assets/models/car.obj loaded through assimp, and the clock/speed/event caption.
void render_chase_view_png(const SceneInput& in, const ImageOptions& opt, double t_s, const std::string& png_path);

// The paper's Fig 10, 11, 13, 14, 15 plus pressure per wheel and accelerations, as PNG and SVG
// files in charts_dir (created if missing). Several runs are overlaid (e.g. dry vs wet).
// Returns the written file names (without directory), in a fixed order.
std::vector<std::string> render_charts(const std::vector<const SceneInput*>& runs,
                                       const std::string& charts_dir, const ImageOptions& opt);

// The momentum diagram of each collision (one panel per collision, at most four): both vehicles' momentum
// vectors m v before the impact (solid) and after it (dashed), to one scale, each pair added head to tail with
// their sum, as an expert draws it to check conservation. PNG, and SVG beside it (png_path with .svg).
// Throws when the input has no collision.
void render_momentum_png(const SceneInput& in, const ImageOptions& opt, const std::string& png_path);

// The objective's profile over one unknown of a reconstruction: the unknown fixed at each value, the others
// re-fitted; with the fitted value, the interval where the profile stays within one unit of its minimum.
struct ProfileChart {
  std::string title;   // e.g. "/initial/speed_kmh"
  std::string x_label;
  std::vector<double> values, objectives;  // sorted by value
  double fitted = 0, low = 0, high = 0, minimum = 0;
  bool determined = true;
};

// The profile as PNG and SVG (png_path with .svg); `in` gives the title line and the provenance footer.
void render_profile_png(const SceneInput& in, const ProfileChart& chart, const ImageOptions& opt,
                        const std::string& png_path);

struct VideoOptions {
  int width_px = 1280, height_px = 720, fps = 30;
  bool follow = false;       // camera follows the vehicle at a fixed scale
  bool perspective = false;  // 3-D chase camera with the car mesh (overrides follow)
  int gif_width_px = 640;    // GIF is written at this width (height keeps the aspect), gif_fps fps
  int gif_fps = 20;          // must divide 100: GIF delays are whole centiseconds
  int msaa_samples = 4;        // top view
  // 3-D chase view: 0 draws without multisampling and antialiases the edges in one post-process pass (4x MSAA on
  // llvmpipe costs about three times as much per frame; docs/render.md)
  int chase_msaa_samples = 0;
  std::function<void(double fraction)> progress;  // called after each frame, 0..1
};

// Either path may be empty to skip that file. Frame k shows t = k / fps, k = 0 .. floor(t_end * fps).
void render_video(const SceneInput& in, const VideoOptions& opt, const std::string& mp4_path,
                  const std::string& gif_path);
// The frame render_video draws at time t_s, as a PNG (the video's poster frame in a report).
void render_video_frame_png(const SceneInput& in, const VideoOptions& opt, double t_s, int dpi,
                            const std::string& png_path);

}  // namespace crashsim
