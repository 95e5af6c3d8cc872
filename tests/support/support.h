// Helpers shared by the test suites: paths, temporary case files, running the command.
#pragma once
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "crashsim/case.h"

namespace crashsim::test {

inline std::string source_path(const std::string& rel) { return std::string(CRASHSIM_SOURCE_DIR) + "/" + rel; }
inline std::string crashsim_binary() { return std::string(CRASHSIM_BINARY_DIR) + "/bin/crashsim"; }
inline CaseOptions case_options() { return CaseOptions{source_path("assets")}; }

// A fresh, empty directory under the build tree for one test.
inline std::string scratch_dir(const std::string& name) {
  const std::string d = std::string(CRASHSIM_BINARY_DIR) + "/test-scratch/" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline nlohmann::ordered_json read_json(const std::string& path) {
  std::ifstream f(path);
  return nlohmann::ordered_json::parse(f);
}

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
}

// Loads `text` as DIR/case.json in scratch_dir(dir); returns the InputError message, or "" when accepted.
inline std::string case_error(const std::string& text, const std::string& dir) {
  const std::string path = scratch_dir(dir) + "/case.json";
  write_text(path, text);
  try {
    load_case(path, CaseOptions{source_path("assets")});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout and stderr together
};

// Runs the crashsim binary with a shell argument string.
inline CommandResult run_crashsim(const std::string& arguments) {
  CommandResult r;
  const std::string cmd = crashsim_binary() + " " + arguments + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace crashsim::test
