// The one bridge from a compiled case and its run to the render room's input, shared by `crashsim run` (pictures)
// and the editor (its top view draws the same render::Scene through Dear ImGui).
#pragma once
#include "crashsim/model.h"
#include "crashsim/render.h"
#include "crashsim/results.h"

namespace crashsim {

// An engine event as the pictures show it: render's kind for its colour, the words of summary.json's label.
SceneEvent scene_event(const Event& e);

// The render room's view of a run (road, vehicles with their results, guardrails); a copy, independent of m and r.
SceneInput scene_input(const Model& m, const Results& r);

}  // namespace crashsim
