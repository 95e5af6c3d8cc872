// The editor drawn with Dear ImGui: panels, top view, charts. Needs an ImGui context, nothing else (no GLFW, no
// GL): tests run its frames and read the draw lists; the window hands them to the OpenGL 3 back end.
#pragma once
#include <string>

#include "crashsim/render_scene.h"
#include "editor/scene.h"
#include "editor/session.h"

namespace crashsim::editor {

// The road's scene for one view: rebuilt when the road or the view changes, not every frame.
struct RoadScene {
  std::shared_ptr<const SceneInput> road;
  View view;
  render::Scene scene;
};

struct UiState {
  View view;
  RoadScene road_scene;
  bool fitted = false;       // fit the view to the scene on the first frame
  int drag = -1;             // handle being dragged
  bool quit_requested = false, quit_confirmed = false;
  float panel_width_px = 470;
};

void draw_editor(Session& session, UiState& ui);

// Parts of draw_editor, in ui_view.cpp.
void draw_top_view(Session& session, UiState& ui, float height_px);
void draw_charts(const Session& session);
// The editor's view as the render room's: the same metres-to-pixels mapping, in screen pixels.
render::View render_view(const View& v);
// A run's paths, tyre marks, vehicles and impacts at its end, for the view: the top-view animation's last frame.
render::Scene run_scene(const View& v, const SceneInput& run);

}  // namespace crashsim::editor
