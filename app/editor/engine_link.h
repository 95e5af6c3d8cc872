// The editor's only door to the engine: check a case file, simulate it. Behind an interface so the editor's logic
// and UI build and test with a fake, and the real one (load_case + simulate) lives in engine_link.cpp.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "crashsim/render.h"
#include "crashsim/results.h"

namespace crashsim::editor {

struct RunOutput {
  bool ok = false;
  std::string error;            // the InputError line (or other failure) when !ok
  Results results;
  SceneInput scene;  // the road the engine compiled and the run, as the top-view pictures draw them
};

class EngineLink {
 public:
  virtual ~EngineLink() = default;
  // "" when the case file loads, and then `road` (if given) is its compiled road with no vehicles, as the
  // top-view pictures draw it; else the one-line InputError text.
  virtual std::string check(const std::string& case_path, SceneInput* road) = 0;
  // Loads and simulates. `progress` gets t / duration from the worker thread. Must not throw.
  virtual RunOutput run(const std::string& case_path, const std::function<void(double)>& progress) = 0;
};

// crashsim::load_case and crashsim::simulate with the given assets directory.
std::unique_ptr<EngineLink> make_crashsim_engine(const std::string& assets_dir);

}  // namespace crashsim::editor
