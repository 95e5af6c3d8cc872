#include "editor/engine_link.h"

#include <exception>

#include "crashsim/case.h"
#include "crashsim/sim.h"
#include "scene/scene_input.h"

namespace crashsim::editor {
namespace {

class CrashsimEngine final : public EngineLink {
 public:
  explicit CrashsimEngine(std::string assets) : options_{std::move(assets)} {}

  std::string check(const std::string& case_path, SceneInput* road) override {
    try {
      const Model model = load_case(case_path, options_);
      if (road) *road = scene_input(model, Results{});
      return "";
    } catch (const std::exception& e) {
      return e.what();
    }
  }

  RunOutput run(const std::string& case_path, const std::function<void(double)>& progress) override {
    RunOutput out;
    try {
      const Model model = load_case(case_path, options_);
      out.results = simulate(model, progress);
      out.scene = scene_input(model, out.results);
      out.ok = true;
      if (out.results.end_reason == EndReason::diverged) out.error = "diverged: " + out.results.diagnostic;
    } catch (const std::exception& e) {
      out.error = e.what();
    }
    return out;
  }

 private:
  CaseOptions options_;
};

}  // namespace

std::unique_ptr<EngineLink> make_crashsim_engine(const std::string& assets_dir) {
  return std::make_unique<CrashsimEngine>(assets_dir);
}

}  // namespace crashsim::editor
