// `crashsim edit`: argument handling, the headless modes, and the GLFW window loop.
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "backends/imgui_impl_glfw.h"
#include "backends/imgui_impl_opengl3.h"
#include "crashsim/errors.h"
#include "editor/editor.h"
#include "editor/script.h"
#include "editor/ui.h"

namespace crashsim::cli {
namespace {

using namespace crashsim::editor;

struct EditArgs {
  std::string case_path, script;
};

EditArgs parse(const std::vector<std::string>& args) {
  EditArgs a;
  for (size_t i = 1; i < args.size(); ++i) {
    const std::string& s = args[i];
    if (s == "--script" && i + 1 < args.size()) {
      a.script = args[++i];
    } else if (!s.empty() && s[0] != '-' && a.case_path.empty()) {
      a.case_path = s;
    } else {
      throw InputError("edit: unexpected argument \"" + s + "\" (usage: crashsim edit CASE.json [--script FILE])");
    }
  }
  if (a.case_path.empty()) throw InputError("edit: expected a case file (usage: crashsim edit CASE.json)");
  return a;
}

// OpenGL calls of the window go through GLFW's loader: the crashsim binary also links libOSMesa, whose gl*
// would otherwise be the ones called.
struct WindowGl {
  void (*viewport)(int, int, int, int);
  void (*clear_color)(float, float, float, float);
  void (*clear)(unsigned);
};

int window_loop(Session& session) {
  const char* display = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  glfwSetErrorCallback([](int, const char*) {});  // the one line below says it all
  const char* no_display = "edit: no display (set DISPLAY or use crashsim validate/run)";
  if (((!display || !*display) && (!wayland || !*wayland)) || !glfwInit()) throw InputError(no_display);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  GLFWwindow* window = glfwCreateWindow(1600, 900, ("crashsim edit " + session.path()).c_str(), nullptr, nullptr);
  if (!window) {
    glfwTerminate();
    throw InputError(no_display);
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(1);
  const WindowGl gl{reinterpret_cast<void (*)(int, int, int, int)>(glfwGetProcAddress("glViewport")),
                    reinterpret_cast<void (*)(float, float, float, float)>(glfwGetProcAddress("glClearColor")),
                    reinterpret_cast<void (*)(unsigned)>(glfwGetProcAddress("glClear"))};
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");
  // Debian's libimgui has 16-bit ImDrawIdx: a road of more than 65536 vertices needs draw commands at vertex
  // offsets, which the OpenGL 3 back end offers from OpenGL 3.2 on (the context above is 3.3 core).
  if (!(ImGui::GetIO().BackendFlags & ImGuiBackendFlags_RendererHasVtxOffset))
    throw std::runtime_error("edit: the OpenGL back end cannot draw at vertex offsets (needs OpenGL 3.2)");

  UiState ui;
  while (!ui.quit_confirmed) {
    glfwPollEvents();
    if (glfwWindowShouldClose(window)) {
      glfwSetWindowShouldClose(window, GLFW_FALSE);
      if (session.doc().modified()) ui.quit_requested = true;
      else ui.quit_confirmed = true;
    }
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    draw_editor(session, ui);
    ImGui::Render();
    int w = 0, h = 0;
    glfwGetFramebufferSize(window, &w, &h);
    gl.viewport(0, 0, w, h);
    gl.clear_color(0.1f, 0.1f, 0.12f, 1.0f);
    gl.clear(0x00004000);  // GL_COLOR_BUFFER_BIT
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    glfwSwapBuffers(window);
  }
  session.wait();  // a run still going finishes before the session goes away
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  return kExitOk;
}

}  // namespace

int run_editor(const std::vector<std::string>& args, const std::string& assets_dir) {
  const EditArgs a = parse(args);
  Catalogue catalogue;
  const std::string schema = assets_dir + "/schema/case.schema.json";
  if (!catalogue.merge_schema_file(schema)) throw InputError(schema + ": cannot read the case schema");
  catalogue.add_asset_names(assets_dir);
  const auto engine = make_crashsim_engine(assets_dir);
  Session session(*engine, std::move(catalogue));
  try {
    session.open(a.case_path);
  } catch (const std::exception& e) {
    throw InputError(e.what());
  }
  if (a.script.empty()) return window_loop(session);
  std::ifstream f(a.script);
  if (!f) throw InputError(a.script + ": cannot open the script");
  std::stringstream text;
  text << f.rdbuf();
  try {
    for (const auto& line : run_script(session, text.str())) std::printf("%s\n", line.c_str());
  } catch (const std::exception& e) {
    throw InputError(a.script + ": " + e.what());
  }
  return kExitOk;
}

}  // namespace crashsim::cli
