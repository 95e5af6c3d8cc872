// `crashsim uncertainty CASE.json -o DIR`: the case's uncertain inputs drawn N times (Latin hypercube), each
// sample run, the outputs' distributions and sensitivities written to DIR (docs/uncertainty.md).
#include "cli/uncertainty.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>

#include "cli/commands.h"
#include "cli/options.h"
#include "cli/output_dir.h"
#include "cli/outputs.h"
#include "cli/progress.h"
#include "cli/report.h"
#include "cli/sample_pool.h"
#include "cli/uncertainty_files.h"
#include "cli/uncertainty_pictures.h"
#include "crashsim/case.h"
#include "crashsim/reconstruct.h"
#include "crashsim/sim.h"
#include "crashsim/study.h"

namespace crashsim::cli {
namespace {

namespace fs = std::filesystem;

// The case file and DIR, checked; the rest is the shared parser's (options.h).
Options parse_uncertainty_options(const std::vector<std::string>& args) {
  Options o = parse_options(args, {"-o", "--force", "-n", "--seed", "--threads", "--no-images", "--report", "--pdf"});
  if (o.positional.size() != 1) throw InputError("uncertainty: expected exactly one case file (see crashsim --help)");
  if (o.out_dir.empty()) throw InputError("uncertainty: expected -o DIR for the results");
  return o;
}

struct Study {
  std::shared_ptr<const CaseSource> source;
  std::string case_bytes;  // the file the study read, copied into DIR as case.json
  Model base;  // the case without draws
  bool inverse = false;  // the case has evidence and unknowns: each sample is reconstructed
  UncertainSpec spec;
  std::vector<double> inputs;  // the design, row-major
  std::vector<std::string> outputs;
  std::vector<SampleRow> rows;
  StudyReport report;
};

std::vector<CaseValue> values_of(const Study& s, std::size_t i) {
  const std::size_t d = s.spec.inputs.size();
  std::vector<CaseValue> v;
  for (std::size_t k = 0; k < d; ++k) v.push_back({s.spec.inputs[k].pointer, s.inputs[i * d + k]});
  return v;
}

// The samples' brake lines (the study key "brake_lines"): lumped unless the study asks for distributed ones.
BrakeLines lines_of(const UncertainSpec& spec) {
  return spec.distributed_lines ? BrakeLines::distributed : BrakeLines::lumped;
}

Model load_sample(const Study& s, const std::vector<CaseValue>& values) {
  return load_case(*s.source, values, lines_of(s.spec));
}

// One sample's search: every sample is one task of the study's pool, so the search itself is serial; the
// profile (each unknown's interval) is cut to its minimum, since the band across samples is what is asked.
ReconstructOptions inverse_options() {
  ReconstructOptions o;
  o.threads = 1;
  o.polish_starts = 2;
  o.polish_evaluations = 30;
  o.profile_points = 3;
  o.profile_inner_evaluations = 4;
  o.edge_rounds = 0;
  return o;
}

// Inverse mode's row: [end code of the fitted run, each unknown's fitted value, the objective].
SampleRow inverse_row(const Study& s, std::size_t i) {
  const std::vector<CaseValue> fixed = values_of(s, i);
  const Reconstruction rec = reconstruct(*s.source, read_study(*s.source, fixed), inverse_options(), fixed);
  SampleRow row{static_cast<double>(rec.best.end_reason)};
  for (const FittedUnknown& u : rec.unknowns) row.push_back(u.value);
  row.push_back(rec.objective);
  return row;
}

// A forward sample is compiled unsettled: its run settles the vehicle (once), and a draw it cannot settle is
// invalid as load_case's InputError would have made it.
SampleRow run_sample(const Study& s, std::size_t i) {
  try {
    if (s.inverse) return inverse_row(s, i);
    return forward_row(simulate(load_case_unsettled(*s.source, values_of(s, i), lines_of(s.spec))));
  } catch (const std::runtime_error&) {  // InputError, or vehicle_init's failure to settle
    SampleRow row(1 + s.outputs.size(), std::numeric_limits<double>::quiet_NaN());
    row[0] = kEndInvalid;
    return row;
  }
}

std::vector<CaseValue> medians(const UncertainSpec& spec) {
  std::vector<CaseValue> v;
  for (const UncertainInput& in : spec.inputs) v.push_back({in.pointer, inverse_cdf(in.distribution, 0.5)});
  return v;
}

// Every rank builds the same study from the same files; rank 0 alone writes.
Study prepare(const Options& o) {
  Study s;
  s.source = read_case(o.positional[0], CaseOptions{assets_dir()});
  s.case_bytes = read_file_bytes(o.positional[0]);
  if (sha256_hex(s.case_bytes) != case_sha256(*s.source))
    throw InputError(o.positional[0] + ": changed while it was read; run again");
  s.base = load_case(*s.source);  // the case without draws must be valid
  s.spec = read_uncertain(*s.source);
  if (s.spec.inputs.empty())
    throw InputError(o.positional[0] + ": /uncertain: expected uncertain inputs for `crashsim uncertainty`");
  load_case(*s.source, medians(s.spec), lines_of(s.spec));
  s.inputs = draw_inputs(s.spec, o.seed, o.samples);
  const StudySpec study = read_study(*s.source);
  s.inverse = !study.unknowns.empty() && !study.evidence.empty();
  s.outputs = forward_output_names();
  if (s.inverse) {
    s.outputs.clear();
    for (const Unknown& u : study.unknowns) s.outputs.push_back(u.pointer);
    s.outputs.push_back("objective");
  }
  s.rows.assign(o.samples, SampleRow());
  StudyReport& r = s.report;
  r.case_name = s.base.name;
  r.case_file = fs::path(o.positional[0]).filename().string();
  r.case_sha256 = case_sha256(*s.source);
  r.mode = s.inverse ? "inverse" : "forward";
  r.seed = o.seed, r.samples = o.samples;
  r.spec = &s.spec, r.inputs = &s.inputs, r.outputs = s.outputs, r.rows = &s.rows;
  return s;
}

// samples.csv grows as a prefix in index order (results arrive in any order): an interrupted study leaves rows
// 0..k-1 whole, which the next run with the same study key reuses.
class PrefixWriter {
 public:
  // `work`: the study's work directory, made if need be; its samples.csv is reused when its study key matches.
  PrefixWriter(Study& s, const std::string& work) : s_(s), done_(s.rows.size(), false) {
    const std::string header = samples_header(s.spec, s.outputs);
    const std::string path = work + "/samples.csv", key = work + "/study-key.json";
    std::error_code ec;
    fs::create_directories(work, ec);
    SamplesPrefix old;
    if (read_file_or_empty(key) == study_key_json(s.report))
      old = read_samples_prefix(path, header, s.spec, s.inputs, 1 + s.outputs.size());
    std::string text = header;
    for (std::size_t i = 0; i < old.rows.size(); ++i) text += old.lines[i], s.rows[i] = old.rows[i], done_[i] = true;
    next_ = resumed_ = old.rows.size();
    try {
      write_file_atomic(key, study_key_json(s.report));
      write_file_atomic(path, text);
    } catch (const std::runtime_error& e) {
      throw OutputError(std::string("cannot write the study's work: ") + e.what());
    }
    file_ = std::fopen(path.c_str(), "ab");
    if (!file_) throw OutputError("cannot append to " + path);
  }
  ~PrefixWriter() {
    if (file_) std::fclose(file_);
  }
  std::size_t resumed() const { return resumed_; }
  void put(std::size_t i, const SampleRow& row) {
    s_.rows[i] = row, done_[i] = true;
    const std::size_t d = s_.spec.inputs.size();
    for (; next_ < done_.size() && done_[next_]; ++next_) {
      const std::string line = samples_line(next_, &s_.inputs[next_ * d], s_.spec, s_.rows[next_]);
      if (std::fwrite(line.data(), 1, line.size(), file_) != line.size())
        throw OutputError("cannot append to the study's samples.csv (" + std::string(std::strerror(errno)) + ")");
    }
    if (std::fflush(file_) != 0)
      throw OutputError("cannot append to the study's samples.csv (" + std::string(std::strerror(errno)) + ")");
  }

 private:
  static std::string read_file_or_empty(const fs::path& p) {
    std::error_code ec;
    return fs::is_regular_file(p, ec) ? read_file_bytes(p.string()) : std::string();
  }
  Study& s_;
  std::vector<bool> done_;
  std::size_t next_ = 0, resumed_ = 0;
  FILE* file_ = nullptr;
};

void report_refused(const Study& s) {
  std::size_t refused = 0;
  for (const SampleRow& r : s.rows) refused += r[0] == kEndInvalid;
  if (refused == 0) return;
  for (std::size_t i = 0; i < s.rows.size(); ++i)
    if (s.rows[i][0] == kEndInvalid) {
      try {
        load_sample(s, values_of(s, i));
      } catch (const InputError& e) {
        std::fprintf(stderr, "crashsim: warning: %zu samples refused by the case reader (left out), e.g. sample %zu: "
                     "%s\n", refused, i, e.what());
      }
      return;
    }
}

}  // namespace

void check_uncertain_inputs(const std::string& case_path) {
  const auto source = read_case(case_path, CaseOptions{assets_dir()});
  const UncertainSpec spec = read_uncertain(*source);
  load_case(*source, medians(spec), lines_of(spec));
}

// The study's work, resumable: DIR's sibling `.<name>.uncertainty-work/` keeps samples.csv and study-key.json
// across an interruption (DIR itself appears whole or not at all, through OutputDir); once DIR is committed the
// work directory goes.
int cmd_uncertainty(const std::vector<std::string>& args) {
  const auto t0 = std::chrono::steady_clock::now();
  const Options o = parse_uncertainty_options(args);
  if (o.pdf) require_chromium("--pdf");  // before any sample runs
  Study s = prepare(o);
  const PoolWorld world = pool_world();
  PoolJob job;
  job.row_size = 1 + s.outputs.size();
  job.threads = o.threads_given || world.size == 1 ? o.threads : 1;
  job.run = [&](std::size_t i) { return run_sample(s, i); };
  std::optional<OutputDir> out;  // rank 0 alone writes
  std::string work;
  std::unique_ptr<PrefixWriter> writer;
  std::unique_ptr<Progress> bar;
  std::size_t done = 0;
  if (world.rank == 0) {
    out.emplace(o.out_dir, OutputDir::Mode::create, o.force);  // checked and locked before any sample runs
    work = out->sibling("uncertainty-work");
    writer = std::make_unique<PrefixWriter>(s, work);
    for (std::size_t i = writer->resumed(); i < o.samples; ++i) job.pending.push_back(i);
    bar = std::make_unique<Progress>("sampling");
    job.collect = [&](std::size_t i, const SampleRow& row) {
      writer->put(i, row);
      bar->update(++done, job.pending.size(), "samples");
    };
  }
  run_pool(job);
  if (world.rank != 0) {
    pool_finish();
    return kExitOk;
  }
  bar.reset();
  writer.reset();
  out->adopt("samples.csv", work + "/samples.csv");
  out->write("study-key.json", study_key_json(s.report));
  out->write("uncertainty.json", uncertainty_json(s.report));
  report_refused(s);
  std::vector<std::string> pictures;
  const auto rerun = [&](std::size_t i) {
    std::vector<CaseValue> v = values_of(s, i);
    for (std::size_t k = 0; s.inverse && k + 1 < s.outputs.size(); ++k) v.push_back({s.outputs[k], s.rows[i][1 + k]});
    return simulate(load_sample(s, v));
  };
  if (o.pictures.images) pictures = write_uncertainty_pictures(s.report, s.base, rerun, o.threads, out->staging());
  pool_finish();
  // The case and the study's provenance beside its results, as `run` keeps them: for the report and for
  // whoever reproduces the study.
  out->write("case.json", s.case_bytes);
  RunInfo info;
  info.case_path = fs::absolute(o.positional[0]).string();
  info.case_sha256 = s.report.case_sha256;
  info.command = command_line(args);
  info.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out->write("run-info.json", run_info_json(info));
  const std::vector<std::string> reports =
      o.report ? write_report(out->staging(), ReportOptions{o.pdf, info.command}) : std::vector<std::string>{};
  out->commit(s.report.case_sha256);
  std::error_code ec;
  fs::remove_all(work, ec);
  std::printf("crashsim: %s: %zu samples (%zu resumed), seed %llu\n", s.report.case_name.c_str(), o.samples,
              o.samples - job.pending.size(), static_cast<unsigned long long>(o.seed));
  std::printf("  results: %s/uncertainty.json, %s/samples.csv\n", o.out_dir.c_str(), o.out_dir.c_str());
  for (const auto& p : pictures) std::printf("  picture: %s\n", out->final_path(p).c_str());
  for (const auto& p : reports) std::printf("  report: %s\n", out->final_path(p).c_str());
  return kExitOk;
}

}  // namespace crashsim::cli
