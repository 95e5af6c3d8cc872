// `crashsim edit CASE.json`: the Dear ImGui case editor (issue 9).
#pragma once
#include <string>
#include <vector>

namespace crashsim::cli {
// args[0] == "edit", args[1] the case path; option --script FILE (headless edits, no window). Returns the
// process exit code; bad input and a missing display throw InputError (exit 2 with its one line).
int run_editor(const std::vector<std::string>& args, const std::string& assets_dir);
}  // namespace crashsim::cli
