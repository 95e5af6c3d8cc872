// Dear ImGui back end of the render room's abstract scene: the editor's top view draws the same render::Scene as
// the top-view pictures (road by surface, markings, rails, grid, paths, tyre marks, vehicles), into a draw list.
#pragma once
#include <imgui.h>

#include "crashsim/render_scene.h"

namespace crashsim::editor {

ImU32 im_colour(const render::Color& c, float alpha = 1);
// Every item of `scene` in order, in the scene's pixels (they are screen pixels when the scene was built for the
// editor's view): meshes and polygons as filled triangles, polylines as strokes (dashes as pieces), text at its
// size in ImGui's font; every colour's opacity times `alpha`.
void draw_scene(ImDrawList* dl, const render::Scene& scene, float alpha = 1);

}  // namespace crashsim::editor
