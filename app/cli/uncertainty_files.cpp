#include "cli/uncertainty_files.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

namespace crashsim::cli {
namespace {

using Json = nlohmann::ordered_json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kSampler = "latin_hypercube";

Json number_or_null(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// "p05", "p50", "p97.5": the key of a quantile in uncertainty.json.
std::string quantile_key(double p) {
  const double pct = std::round(p * 1e6) / 1e4;  // 0.95 * 100 is not 95 in binary
  std::string s = format_number(pct);
  return "p" + (pct < 10 ? "0" + s : s);
}

Json distribution_json(const Distribution& d) {
  Json j;
  j["distribution"] = to_string(d.kind);
  switch (d.kind) {
    case DistKind::uniform: j["min"] = d.min, j["max"] = d.max; break;
    case DistKind::triangular: j["min"] = d.min, j["mode"] = d.mode, j["max"] = d.max; break;
    case DistKind::normal:
    case DistKind::lognormal:
      j["mean"] = d.mean, j["sd"] = d.sd;
      if (std::isfinite(d.min)) j["min"] = d.min;
      if (std::isfinite(d.max)) j["max"] = d.max;
      break;
    case DistKind::choice: j["values"] = d.values, j["weights"] = d.weights; break;
  }
  return j;
}

Json stats_json(const OutputStats& s) {
  Json j;
  j["count"] = s.count;
  if (s.count == 0) return j;  // the output never existed (no impact in any sample)
  j["mean"] = s.mean, j["sd"] = s.sd, j["min"] = s.min, j["max"] = s.max;
  for (const QuantileEstimate& q : s.quantiles) j[quantile_key(q.p)] = q.value;
  Json ci = Json::object();
  for (const QuantileEstimate& q : s.quantiles) ci[quantile_key(q.p)] = {q.ci_low, q.ci_high};
  j["ci95"] = ci;
  return j;
}

// A field of the first guardrail impact in the output's unit (`per_si` of it in one SI unit).
std::optional<double> first_impact(const VehicleResults& r, double Impact::*field, double per_si = 1.0) {
  if (r.impacts.empty()) return std::nullopt;
  return r.impacts.front().*field * per_si;
}

// "index,input,input,...": what a row of samples.csv starts with.
std::string inputs_prefix(std::size_t index, const double* inputs, const UncertainSpec& spec) {
  std::string s = std::to_string(index);
  for (std::size_t k = 0; k < spec.inputs.size(); ++k) s += "," + format_number(inputs[k]);
  return s;
}

}  // namespace

std::string end_reason_text(int code) {
  return code == kEndInvalid ? "invalid" : to_string(static_cast<EndReason>(code));
}
bool failed_end(int code) { return code == kEndInvalid || code == static_cast<int>(EndReason::diverged); }

const std::vector<std::string>& forward_output_names() {
  static const std::vector<std::string> names = {
      "stop_distance_m", "impact_speed_kmh", "asi", "thiv_kmh", "rest_x_m", "rest_y_m", "rest_heading_deg",
      "max_decel_mps2", "path_length_m", "t_end_s"};
  return names;
}

SampleRow forward_row(const Results& run) {
  const VehicleResults& r = run.vehicles.front();  // the study's outputs are the first vehicle's
  const Sample& last = r.samples.back();
  const auto opt = [](const std::optional<double>& v) { return v ? *v : kNaN; };
  return {static_cast<double>(run.end_reason),
          opt(stop_distance_m(r.totals)),
          opt(first_impact(r, &Impact::speed_mps, kKmhPerMps)),
          opt(first_impact(r, &Impact::asi)),
          opt(first_impact(r, &Impact::thiv_mps, kKmhPerMps)),
          last.x_m,
          last.y_m,
          last.yaw_rad * 180 / kPi,
          r.totals.max_decel_mps2,
          r.totals.path_length_m,
          run.t_end_s};
}

std::string format_number(double v) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::string samples_header(const UncertainSpec& spec, const std::vector<std::string>& outputs) {
  std::string h = "index";
  for (const UncertainInput& in : spec.inputs) h += "," + in.pointer;
  for (const std::string& o : outputs) h += "," + o;
  return h + ",end_reason\n";
}

std::string samples_line(std::size_t index, const double* inputs, const UncertainSpec& spec, const SampleRow& row) {
  std::string s = inputs_prefix(index, inputs, spec);
  for (std::size_t k = 1; k < row.size(); ++k) s += "," + format_number(row[k]);
  return s + "," + end_reason_text(static_cast<int>(row[0])) + "\n";
}

SamplesPrefix read_samples_prefix(const std::string& path, const std::string& header, const UncertainSpec& spec,
                                  const std::vector<double>& inputs, std::size_t row_size) {
  SamplesPrefix out;
  std::ifstream f(path, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (text.compare(0, header.size(), header) != 0) return out;
  const std::size_t d = spec.inputs.size(), n = d ? inputs.size() / d : 0;
  std::map<std::string, int> codes;
  for (int c = 0; c <= kEndInvalid; ++c) codes[end_reason_text(c)] = c;
  for (std::size_t at = header.size(), i = 0; i < n; ++i) {
    const std::size_t eol = text.find('\n', at);
    if (eol == std::string::npos) break;  // a line cut short by an interruption
    const std::string line = text.substr(at, eol + 1 - at);
    const std::string expect = inputs_prefix(i, &inputs[i * d], spec) + ",";
    if (line.compare(0, expect.size(), expect) != 0) break;
    // The rest: row_size - 1 outputs (empty: none) and the end reason.
    std::istringstream rest(line.substr(expect.size(), line.size() - expect.size() - 1));
    SampleRow row(row_size, kNaN);
    std::string field;
    std::size_t k = 1;
    bool ok = true;
    for (; k < row_size && std::getline(rest, field, ','); ++k)
      if (!field.empty() && std::from_chars(field.data(), field.data() + field.size(), row[k]).ec != std::errc())
        ok = false;
    if (!ok || k != row_size || !std::getline(rest, field) || !codes.count(field)) break;
    row[0] = codes[field];
    if (samples_line(i, &inputs[i * d], spec, row) != line) break;
    out.lines.push_back(line);
    out.rows.push_back(row);
    at = eol + 1;
  }
  return out;
}

void output_values(const StudyReport& r, std::size_t k, std::vector<double>& y, std::vector<std::vector<double>>& x) {
  const std::size_t d = r.spec->inputs.size();
  y.clear();
  x.assign(d, {});
  for (std::size_t i = 0; i < r.rows->size(); ++i) {
    const SampleRow& row = (*r.rows)[i];
    if (failed_end(static_cast<int>(row[0])) || !std::isfinite(row[1 + k])) continue;
    y.push_back(row[1 + k]);
    for (std::size_t j = 0; j < d; ++j) x[j].push_back((*r.inputs)[i * d + j]);
  }
}

std::string study_key_json(const StudyReport& r) {
  Json j;
  j["tool_version"] = CRASHSIM_VERSION;
  j["case_sha256"] = r.case_sha256;
  j["mode"] = r.mode;
  j["sampler"] = kSampler;
  j["seed"] = r.seed;
  j["samples"] = r.samples;
  return j.dump(2) + "\n";
}

std::string uncertainty_json(const StudyReport& r) {
  Json j;
  j["schema"] = "crashsim-uncertainty/1";
  j["provenance"] = {{"tool", "crashsim"}, {"version", CRASHSIM_VERSION},
                     {"case", {{"name", r.case_name}, {"file", r.case_file}, {"sha256", r.case_sha256}}},
                     {"seed", r.seed}, {"samples", r.samples}, {"sampler", kSampler},
                     {"quantile_definition", "hyndman_fan_7"},
                     {"bootstrap", {{"resamples", r.bootstrap_resamples}, {"level", 0.95}, {"method", "percentile"}}}};
  j["mode"] = r.mode;
  j["samples"] = r.samples;
  std::map<std::string, std::size_t> ends;
  std::size_t failed = 0;
  for (const SampleRow& row : *r.rows) {
    ++ends[end_reason_text(static_cast<int>(row[0]))];
    failed += failed_end(static_cast<int>(row[0]));
  }
  j["failed"] = failed;
  j["end_reasons"] = ends;
  Json inputs = Json::array();
  for (const UncertainInput& in : r.spec->inputs) {
    Json e = {{"pointer", in.pointer}};
    e.update(distribution_json(in.distribution));
    inputs.push_back(e);
  }
  j["inputs"] = inputs;
  Json outputs = Json::object(), sens = Json::object();
  for (std::size_t k = 0; k < r.outputs.size(); ++k) {
    std::vector<double> y;
    std::vector<std::vector<double>> x;
    output_values(r, k, y, x);
    outputs[r.outputs[k]] = stats_json(output_stats(y, r.spec->quantiles, {r.bootstrap_resamples, 0.95, r.seed}));
    Json per_input = Json::array();
    for (std::size_t i = 0; i < x.size(); ++i)
      per_input.push_back({{"pointer", r.spec->inputs[i].pointer},
                           {"spearman", number_or_null(y.size() > 2 ? spearman(x[i], y) : kNaN)},
                           {"first_order", number_or_null(y.size() > 3 ? first_order_index(x[i], y) : kNaN)}});
    sens[r.outputs[k]] = per_input;
  }
  j["outputs"] = outputs;
  j["sensitivities"] = sens;
  return j.dump(2) + "\n";
}

}  // namespace crashsim::cli
