#include "cli/commands.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>

#include "cli/options.h"
#include "cli/output_dir.h"
#include "cli/outputs.h"
#include "cli/progress.h"
#include "cli/render_outputs.h"
#include "cli/report.h"
#include "cli/sample_pool.h"
#include "cli/uncertainty.h"
#include "crashsim/case.h"
#include "crashsim/reconstruct.h"
#include "crashsim/sim.h"
#if CRASHSIM_HAVE_EDITOR
#include "editor/editor.h"
#endif

namespace crashsim::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kUsage = R"(crashsim - accident reconstruction: vehicle, road mesh, brake hydraulics, ABS, guardrails

usage:
  crashsim run CASE.json -o DIR [options]   simulate a case; write results (and pictures) into DIR
  crashsim validate CASE.json...            check case files; print "ok" or the first error of each
  crashsim check-step CASE.json [-o DIR]    run the case at its dt_s and at dt_s / 2 and compare stopping
                                            distance and final position (converged: both change < 0.5 %;
                                            if not, a run at dt_s / 4 tells converging from scattering);
                                            -o DIR also writes DIR/step-check.json
  crashsim reconstruct CASE.json -o DIR [--threads N] [options]
                                            fit the case's unknowns to its evidence; write
                                            DIR/reconstruction.json, DIR/best-case.json, DIR/best/ and pictures
                                            (docs/reconstruction.md); --threads 0 (default) uses all cores
  crashsim render DIR [options]             redraw the pictures of an earlier run without re-simulating
  crashsim report DIR [--pdf]               write DIR/report.html, the expert's report of the outputs in DIR
                                            (of run, reconstruct or uncertainty); --pdf also DIR/report.pdf
                                            through headless Chromium
  crashsim uncertainty CASE.json -o DIR [-n N] [--seed S] [--threads T] [--no-images] [options]
                                            Monte Carlo over the case's "uncertain" inputs (Latin hypercube,
                                            N samples, default 1000, seed default 1, T threads, 0 = all
                                            cores); writes samples.csv, uncertainty.json and pictures; an
                                            interrupted study resumes from its work directory beside DIR
                                            (.NAME.uncertainty-work); under mpirun/srun the samples are
                                            spread over the ranks
  crashsim edit CASE.json                   open the case editor (needs a display; --script FILE edits
                                            without one)
  crashsim --help | --version

options for run, reconstruct and render (render: not --no-images):
  --no-images          write only the numbers (summary.json, timeseries.csv)
  --video              also write animation.mp4 and animation.gif
  --camera fixed|follow|chase
                       the video's camera: fixed top view (default), top view following the car, 3-D chase
  --chase-still T      also write chase.png, a 3-D chase-camera view at time T seconds
  --size WxH           image size of the top view and the charts (default 1920x1080)
  --dpi N              image resolution for print (default 150)

options for run, reconstruct, check-step and uncertainty:
  --force              replace an earlier output in DIR (otherwise refused)

options for run, reconstruct and uncertainty:
  --report             also write DIR/report.html (as crashsim report DIR does)
  --pdf                also write DIR/report.html and DIR/report.pdf (needs the Debian package chromium)

A flag that its command does not take is refused (exit code 2), as is -o given twice.

exit codes: 0 done, 2 bad input (nothing written), 3 simulation failed (results up to then kept, marked incomplete),
            4 check-step: not converged at the case's dt_s, 5 the output could not be written (nothing left)
outputs and case format: see docs/outputs.md and docs/case-format.md
)";

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The chase still must show a moment of the run.
void check_chase_still(const PictureOptions& p, double t_end_s, const char* what) {
  if (p.chase_still_t_s > t_end_s)
    throw InputError("--chase-still: expected a time within the run, at most " + std::to_string(t_end_s) + " s " +
                     what + " (got " + std::to_string(p.chase_still_t_s) + ")");
}

void print_pictures(const OutputDir& out, const std::vector<std::string>& pictures) {
  for (const auto& p : pictures) std::printf("  picture: %s\n", out.final_path(p).c_str());
}

std::vector<std::string> with_pictures(std::vector<std::string> flags) {
  flags.insert(flags.end(), kPictureFlags.begin(), kPictureFlags.end());
  return flags;
}

int cmd_run(const std::vector<std::string>& args) {
  const auto t0 = Clock::now();
  const Options o = parse_options(args, with_pictures({"-o", "--force", "--report", "--pdf"}));
  if (o.positional.size() != 1) throw InputError("run: expected exactly one case file (see crashsim --help)");
  if (o.out_dir.empty()) throw InputError("run: expected -o DIR for the results");
  const std::string& case_path = o.positional[0];
  const std::string case_bytes = read_file_bytes(case_path);
  const Model model = load_case_text(case_bytes, case_path, CaseOptions{assets_dir()});
  check_chase_still(o.pictures, model.sim.duration_s, "(the case's duration_s)");
  if (o.pdf) require_chromium("--pdf");  // before anything is written

  OutputDir out(o.out_dir, OutputDir::Mode::create, o.force);
  const auto t_sim = Clock::now();
  Results results;
  {
    Progress bar("simulating");
    results = simulate(model, [&](double f) { bar.update(f); });
  }
  check_chase_still(o.pictures, results.t_end_s, "(the run ended there)");
  RunInfo info;
  info.sim_wall_s = seconds_since(t_sim);
  info.case_path = fs::absolute(case_path).string();
  info.case_sha256 = model.case_sha256;
  info.command = command_line(args);
  info.wall_s = seconds_since(t0);
  const std::vector<std::string> pictures = write_run(model, results, case_bytes, out, "", o.pictures, info);
  // The report reads the staged outputs, so it lands in DIR with them (and in the manifest), or not at all.
  const std::vector<std::string> reports =
      o.report ? write_report(out.staging(), ReportOptions{o.pdf, info.command}) : std::vector<std::string>{};
  out.commit(model.case_sha256);

  std::printf("crashsim: %s: %s after %.3f s simulated (%ld steps)\n", model.name.c_str(),
              to_string(results.end_reason), results.t_end_s, results.steps);
  std::printf("  results: %s/summary.json, %s/timeseries.csv\n", o.out_dir.c_str(), o.out_dir.c_str());
  print_pictures(out, pictures);
  for (const auto& p : reports) std::printf("  report: %s\n", out.final_path(p).c_str());
  if (results.end_reason == EndReason::diverged) {
    error_line("simulation diverged: " + results.diagnostic + " (results up to then kept in " + o.out_dir +
               ", marked incomplete)");
    return kExitDiverged;
  }
  return kExitOk;
}

void print_reconstruction(const Reconstruction& rec, double wall_s) {
  std::printf("  objective %.4g after %ld evaluations in %.1f s%s\n", rec.objective, rec.evaluations, wall_s,
              rec.converged ? "" : " (not converged)");
  for (const FittedUnknown& f : rec.unknowns)
    std::printf("  %-40s %12.6g  in [%.6g, %.6g]%s\n", f.unknown.pointer.c_str(), f.value, f.low, f.high,
                f.determined ? "" : "  NOT determined by the evidence");
  for (const std::string& w : rec.warnings) std::printf("  warning: %s\n", w.c_str());
}

int cmd_reconstruct(const std::vector<std::string>& args) {
  const auto t0 = Clock::now();
  const Options o = parse_options(args, with_pictures({"-o", "--force", "--threads", "--report", "--pdf"}));
  if (o.positional.size() != 1) throw InputError("reconstruct: expected exactly one case file (see crashsim --help)");
  if (o.out_dir.empty()) throw InputError("reconstruct: expected -o DIR for the results");
  const auto source = read_case(o.positional[0], CaseOptions{assets_dir()});
  const Model original = load_case(*source);  // the whole case checked before any work
  const StudySpec spec = read_study(*source);
  if (o.pdf) require_chromium("--pdf");
  OutputDir out(o.out_dir, OutputDir::Mode::create, o.force);  // checked and locked before the search
  ReconstructOptions ro;
  ro.threads = o.threads;
  Reconstruction rec;
  {
    Progress bar("reconstructing");
    char line[96];
    ro.progress = [&](long n, double best) {
      std::snprintf(line, sizeof line, "%ld evaluations, best objective %.4g", n, best);
      bar.status(line);
    };
    rec = reconstruct(*source, spec, ro);
  }
  const std::string best_text = case_text(*source, rec.values);
  const std::string best_case = o.out_dir + "/best-case.json";
  const Model best = load_case_text(best_text, best_case, CaseOptions{assets_dir()});
  out.write("best-case.json", best_text);
  RunInfo info;
  info.case_path = fs::absolute(best_case).string();
  info.case_sha256 = best.case_sha256;
  info.command = command_line(args);
  info.wall_s = seconds_since(t0);
  print_pictures(out, write_run(best, rec.best, best_text, out, "best/", o.pictures, info));
  const std::vector<std::string> recon_pictures =
      write_reconstruction_pictures(best, rec.best, spec, rec, out.staging(), o.pictures);
  out.write("reconstruction.json", reconstruction_json(original, spec, rec));
  const std::vector<std::string> reports =
      o.report ? write_report(out.staging(), ReportOptions{o.pdf, info.command}) : std::vector<std::string>{};
  out.commit(original.case_sha256);
  std::printf("crashsim: %s: reconstruction\n", original.name.c_str());
  print_reconstruction(rec, seconds_since(t0));
  std::printf("  results: %s/reconstruction.json, %s, %s/best/\n", o.out_dir.c_str(), best_case.c_str(),
              o.out_dir.c_str());
  print_pictures(out, recon_pictures);
  for (const auto& p : reports) std::printf("  report: %s\n", out.final_path(p).c_str());
  return kExitOk;
}

int cmd_validate(const std::vector<std::string>& args) {
  const Options o = parse_options(args, {});
  if (o.positional.empty()) throw InputError("validate: expected one or more case files");
  int rc = kExitOk;
  for (const auto& path : o.positional) {
    try {
      load_case(path, CaseOptions{assets_dir()});
      check_uncertain_inputs(path);
      std::printf("%s: ok\n", path.c_str());
    } catch (const InputError& e) {
      error_line(e.what());
      rc = kExitBadInput;
    }
  }
  return rc;
}

int cmd_check_step(const std::vector<std::string>& args) {
  const Options o = parse_options(args, {"-o", "--force"});
  if (o.positional.size() != 1) throw InputError("check-step: expected exactly one case file (see crashsim --help)");
  const Model model = load_case(o.positional[0], CaseOptions{assets_dir()});
  std::optional<OutputDir> out;  // checked before the two runs, not after
  if (!o.out_dir.empty()) out.emplace(o.out_dir, OutputDir::Mode::create, o.force);
  const StepCheck c = check_step(model);
  if (out) {
    out->write("step-check.json", step_check_json(model, c));
    out->commit(model.case_sha256);
  }
  const auto stop = [](const StepVehicle& v) {
    char b[32] = "-";
    if (v.stop_distance_m) std::snprintf(b, sizeof b, "%.3f m", *v.stop_distance_m);
    return std::string(b);
  };
  const double deg = kDegPerRad;
  std::printf("crashsim: %s: step check\n", model.name.c_str());
  // Columns: each run, and after each run but the first its change against the one before.
  std::vector<const StepRun*> runs{&c.coarse, &c.fine};
  if (c.finest) runs.push_back(&*c.finest);
  const std::vector<StepChange>* changes[] = {&c.vehicles, &c.finer_vehicles};
  const char* heads[] = {"dt", "dt / 2", "dt / 4"};
  std::printf("  %-16s", "");
  for (size_t r = 0; r < runs.size(); ++r) std::printf(r ? " %22s %10s" : " %22s", heads[r], "change");
  std::printf("\n  %-16s", "step");
  for (size_t r = 0; r < runs.size(); ++r) std::printf(r ? " %20.6f s %10s" : " %20.6f s", runs[r]->dt_s, "");
  std::printf("\n  %-16s", "end");
  for (size_t r = 0; r < runs.size(); ++r) std::printf(r ? " %22s %10s" : " %22s", to_string(runs[r]->end), "");
  std::printf("\n");
  for (size_t k = 0; k < c.vehicles.size(); ++k) {
    const StepChange& d = c.vehicles[k];
    if (c.vehicles.size() > 1) std::printf("  vehicle %s%s\n", model.vehicles[k].name.c_str(), d.converged ? "" : ": NOT converged");
    std::printf("  %-16s", "stop distance");
    for (size_t r = 0; r < runs.size(); ++r) {
      std::printf(" %22s", stop(runs[r]->vehicles[k]).c_str());
      const std::optional<double> ch = r ? (*changes[r - 1])[k].stop_change : std::nullopt;
      if (ch) std::printf(" %8.3f %%", 100 * *ch);
      else if (r) std::printf(" %10s", "");
    }
    std::printf("\n  %-16s", "final position");
    for (size_t r = 0; r < runs.size(); ++r) {
      std::printf(" %9.3f, %8.3f m", runs[r]->vehicles[k].final_x_m, runs[r]->vehicles[k].final_y_m);
      if (r) std::printf(" %8.3f %%", 100 * (*changes[r - 1])[k].position_change);
    }
    std::printf("  of the %.1f m path\n  %-16s", runs.back()->vehicles[k].path_m, "final heading");
    for (size_t r = 0; r < runs.size(); ++r) {
      std::printf(" %18.2f deg", runs[r]->vehicles[k].final_heading_rad * deg);
      if (r) std::printf(" %6.2f deg", (*changes[r - 1])[k].heading_change_rad * deg);
    }
    std::printf("\n");
  }
  const double pct = 100 * c.tolerance;
  const double dt = c.coarse.dt_s;
  switch (c.verdict) {
    case StepVerdict::converged:
      std::printf("  converged at dt_s = %g s: halving it changes every vehicle's stopping distance and final position "
                  "by less than %.1f %%\n", dt, pct);
      break;
    case StepVerdict::converged_at_half_step:
      std::printf("  NOT converged at dt_s = %g s, converged at %g s: halving that changes every vehicle's stopping "
                  "distance and final position by less than %.1f %%; use dt_s = %g s\n", dt, 0.5 * dt, pct, 0.5 * dt);
      break;
    case StepVerdict::converging:
      std::printf("  NOT converged at dt_s = %g s: halving it changes a vehicle's stopping distance or final position "
                  "by %.1f %% or more, halving it again by about half as much (a discretisation error); try dt_s = "
                  "%g s\n", dt, pct, 0.25 * dt);
      break;
    case StepVerdict::scatters:
      std::printf("  NOT converged at dt_s = %g s, and it scatters: halving the step twice changes a vehicle's stopping "
                  "distance or final position by %.1f %% or more and not less the second time, as any small "
                  "difference would (threshold decisions such as the ABS's, contacts); a finer step will not settle "
                  "it: judge its spread with crashsim uncertainty\n", dt, pct);
      break;
    default:
      std::printf("  NOT converged at dt_s = %g s: a run at a finer step diverged\n", dt);
  }
  return c.converged ? kExitOk : kExitNotConverged;
}

int cmd_render(const std::vector<std::string>& args) {
  const Options o = parse_options(args, {"--video", "--camera", "--chase-still", "--size", "--dpi"});
  if (o.positional.size() != 1) throw InputError("render: expected exactly one results directory");
  const std::string& dir = o.positional[0];
  check_complete(dir, {"case.json", "summary.json", "timeseries.csv", "run-info.json"});
  const RecordedRun run = read_run(dir);
  Model model = load_case_text(run.case_text, run.case_path, CaseOptions{assets_dir()});
  model.case_path = run.case_name;  // pictures name the original file, not its copy
  check_chase_still(o.pictures, run.results.t_end_s, "(the run ended there)");
  OutputDir out(dir, OutputDir::Mode::update, true);
  print_pictures(out, write_pictures(model, run.results, out.staging(), o.pictures));
  out.commit(model.case_sha256);
  return kExitOk;
}

int cmd_report(const std::vector<std::string>& args) {
  const Options o = parse_options(args, {"--pdf"});
  if (o.positional.size() != 1) throw InputError("report: expected exactly one results directory");
  if (o.pdf) require_chromium("--pdf");  // before anything is staged
  // DIR stays a complete output: the report, read from DIR, is staged beside a copy of its files and lands in
  // DIR's manifest with them.
  OutputDir out(o.positional[0], OutputDir::Mode::update, true);
  const std::vector<std::string> written =
      write_report(o.positional[0], ReportOptions{o.pdf, command_line(args), out.staging()});
  out.commit(out.recorded_case_sha256());
  for (const auto& p : written) std::printf("  report: %s\n", out.final_path(p).c_str());
  return kExitOk;
}

}  // namespace

std::string command_line(const std::vector<std::string>& args) {
  std::vector<std::string> all = {"crashsim"};
  all.insert(all.end(), args.begin(), args.end());
  return shell_command(all);
}

void error_line(const std::string& what) { std::fprintf(stderr, "crashsim: error: %s\n", what.c_str()); }

std::string assets_dir() {
  if (const char* env = std::getenv("CRASHSIM_ASSETS")) return env;
  return CRASHSIM_ASSETS_DIR;
}

int main(const std::vector<std::string>& args) {
  try {
    if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
      std::fputs(kUsage, args.empty() ? stderr : stdout);
      return args.empty() ? kExitBadInput : kExitOk;
    }
    if (args[0] == "--version") {
      std::printf("crashsim %s (%s)\n", CRASHSIM_VERSION, pool_build_info().c_str());
      return kExitOk;
    }
    if (args[0] == "run") return cmd_run(args);
    if (args[0] == "validate") return cmd_validate(args);
    if (args[0] == "reconstruct") return cmd_reconstruct(args);
    if (args[0] == "check-step") return cmd_check_step(args);
    if (args[0] == "render") return cmd_render(args);
    if (args[0] == "report") return cmd_report(args);
    if (args[0] == "uncertainty") return cmd_uncertainty(args);
#if CRASHSIM_HAVE_EDITOR
    if (args[0] == "edit") return run_editor(args, assets_dir());
#else
    if (args[0] == "edit") throw InputError("edit: this crashsim was built without the editor (CRASHSIM_EDITOR=OFF)");
#endif
    throw InputError(args[0] + ": unknown command (see crashsim --help)");
  } catch (const InputError& e) {
    error_line(e.what());
    return kExitBadInput;
  } catch (const OutputError& e) {
    error_line(e.what());
    return kExitOutput;
  } catch (const std::exception& e) {
    error_line(e.what());
    return 1;
  }
}

}  // namespace crashsim::cli
