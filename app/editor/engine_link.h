// The editor's only door to the engine: check a case file, simulate it. Behind an interface so the editor's logic
// and UI build and test with a fake, and the real one (load_case + simulate) lives in engine_link.cpp.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "crashsim/render.h"
#include "crashsim/results.h"
#include "crashsim/road.h"

namespace crashsim::editor {

struct RunOutput {
  bool ok = false;
  std::string error;            // the InputError line (or other failure) when !ok
  Results results;
  SceneInput scene;  // the road the engine compiled and the run, as the top-view pictures draw them
};

// An accepted case's road as the engine compiled it (load_case's Model): what the top view draws and where
// the handles of road-coordinate points (patch vertices, bumps) sit.
struct CompiledRoad {
  SceneInput scene;                   // the road with no vehicles, as the top-view pictures draw it
  std::vector<RoadSection> sections;  // its reference line (Model::road_spec); empty for an imported road
};

class EngineLink {
 public:
  virtual ~EngineLink() = default;
  // "" when the case file loads, and then `road` (if given) is its compiled road; else the one-line InputError
  // text.
  virtual std::string check(const std::string& case_path, CompiledRoad* road) = 0;
  // Loads and simulates. `progress` gets t / duration from the worker thread. Must not throw.
  virtual RunOutput run(const std::string& case_path, const std::function<void(double)>& progress) = 0;
};

// crashsim::load_case and crashsim::simulate with the given assets directory.
std::unique_ptr<EngineLink> make_crashsim_engine(const std::string& assets_dir);

}  // namespace crashsim::editor
