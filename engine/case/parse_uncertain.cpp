// The case key `uncertain`: inputs (a JSON pointer and a distribution), rank correlations, reported quantiles.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "case/reader.h"
#include "case/source.h"
#include "crashsim/uncertain.h"

namespace crashsim {
namespace {

// Values set through a pointer keep the unit of the key they replace; the parser of that key checks its range.
constexpr Range kAny{-1e12, 1e12};

std::vector<double> read_numbers(const Json& list, const std::string& file, const std::string& ptr, double lo) {
  std::vector<double> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Json& v = list[i];
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < lo || v.get<double>() > kAny.hi)
      fail(file, ptr + "/" + std::to_string(i), "expected a number" + std::string(lo > kAny.lo ? " > 0" : "") +
                                                    " (got " + describe(v) + ")");
    out.push_back(v.get<double>());
  }
  return out;
}

void read_truncation(ObjReader& r, Distribution& d) {
  d.min = r.number("min", kAny, d.min);
  d.max = r.number("max", kAny, d.max);
}

Distribution read_distribution(ObjReader& r, const std::string& ptr) {
  Distribution d;
  const std::string kind =
      r.choice("distribution", {"uniform", "normal", "triangular", "lognormal", "choice"}, nullptr);
  const auto bad = [&](const std::string& what) { fail(r.file(), ptr, what); };
  if (kind == "uniform") {
    d.kind = DistKind::uniform;
    d.min = r.number("min", kAny), d.max = r.number("max", kAny);
    if (!(d.min < d.max)) bad("expected min < max for a uniform distribution");
  } else if (kind == "normal" || kind == "lognormal") {
    d.kind = kind == "normal" ? DistKind::normal : DistKind::lognormal;
    d.mean = r.number("mean", kAny);  // one range for both kinds, so the schema stays true for normal
    if (kind == "lognormal" && d.mean <= 0) fail(r.file(), r.pointer("mean"), "expected a mean > 0 for a lognormal");
    d.sd = r.number("sd", Range{0, kAny.hi, true});
    read_truncation(r, d);
    if (!(d.min < d.max)) bad("expected min < max for the truncation");
    if (kind == "lognormal" && d.max <= 0) bad("expected max > 0 for a lognormal distribution");
  } else if (kind == "triangular") {
    d.kind = DistKind::triangular;
    d.min = r.number("min", kAny), d.mode = r.number("mode", kAny), d.max = r.number("max", kAny);
    if (!(d.min <= d.mode && d.mode <= d.max && d.min < d.max)) bad("expected min <= mode <= max and min < max");
  } else {
    d.kind = DistKind::choice;
    const Json* values = r.array("values", 1, 10000);
    if (!values) fail(r.file(), r.pointer("values"), "required list of numbers is missing");
    d.values = read_numbers(*values, r.file(), r.pointer("values"), kAny.lo);
    if (const Json* w = r.array("weights", 1, 10000)) {
      d.weights = read_numbers(*w, r.file(), r.pointer("weights"), 0.0);
      if (d.weights.size() != d.values.size())
        fail(r.file(), r.pointer("weights"), "expected as many weights as values (" +
                                                 std::to_string(d.values.size()) + ")");
      if (std::any_of(d.weights.begin(), d.weights.end(), [](double w) { return w <= 0; }))
        fail(r.file(), r.pointer("weights"), "expected every weight > 0");
    } else {
      d.weights.assign(d.values.size(), 1.0);
    }
  }
  return d;
}

std::size_t input_index(const UncertainSpec& s, const Json& p, const std::string& file, const std::string& ptr) {
  if (p.is_string())
    for (std::size_t i = 0; i < s.inputs.size(); ++i)
      if (s.inputs[i].pointer == p.get<std::string>()) return i;
  fail(file, ptr, "expected the pointer of an input listed in /uncertain/inputs (got " + describe(p) + ")");
}

void read_correlations(const Json& list, const std::string& file, UncertainSpec& s) {
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string p = "/uncertain/correlations/" + std::to_string(i);
    ObjReader r(list[i], file, p);
    const Json* between = r.array("between", 2, 2);
    if (!between) fail(file, p + "/between", "required list of two input pointers is missing");
    RankCorrelation c;
    c.a = input_index(s, (*between)[0], file, p + "/between/0");
    c.b = input_index(s, (*between)[1], file, p + "/between/1");
    if (c.a == c.b) fail(file, p + "/between", "expected two different inputs");
    c.spearman = r.number("spearman", Range{-0.99, 0.99});
    r.finish();
    for (const RankCorrelation& o : s.correlations)
      if ((o.a == c.a && o.b == c.b) || (o.a == c.b && o.b == c.a))
        fail(file, p + "/between", "expected each pair of inputs once");
    s.correlations.push_back(c);
  }
  try {
    check_correlations(s);
  } catch (const std::invalid_argument& e) {
    fail(file, "/uncertain/correlations", std::string("expected consistent targets: ") + e.what());
  }
}

}  // namespace

UncertainSpec read_uncertain_key(ObjReader& case_top, const std::string& file) {
  UncertainSpec s;
  auto section = case_top.optional_object("uncertain");
  if (!section) return s;
  ObjReader& top = *section;
  const Json* inputs = top.array("inputs", 1, 1000);
  if (!inputs) fail(file, "/uncertain/inputs", "required list of uncertain inputs is missing");
  for (std::size_t i = 0; i < inputs->size(); ++i) {
    const std::string p = "/uncertain/inputs/" + std::to_string(i);
    ObjReader r((*inputs)[i], file, p);
    UncertainInput in;
    in.pointer = r.string("pointer");
    if (in.pointer.empty() || in.pointer[0] != '/')
      fail(file, p + "/pointer", "expected a JSON pointer such as \"/initial/speed_kmh\" (got \"" + in.pointer + "\")");
    for (const UncertainInput& o : s.inputs)
      if (o.pointer == in.pointer) fail(file, p + "/pointer", "expected each pointer once (\"" + in.pointer + "\")");
    in.distribution = read_distribution(r, p);
    r.ignore("source");
    r.finish();
    s.inputs.push_back(std::move(in));
  }
  if (const Json* c = top.array("correlations", 1, 1000)) read_correlations(*c, file, s);
  s.quantiles = {0.05, 0.5, 0.95};
  if (const Json* q = top.array("quantiles", 1, 99)) {
    for (std::size_t i = 0; i < q->size(); ++i) {
      const Json& v = (*q)[i];
      if (!v.is_number() || !(v.get<double>() > 0 && v.get<double>() < 1))
        fail(file, "/uncertain/quantiles/" + std::to_string(i), "expected a probability in (0, 1) (got " +
                                                                    describe(v) + ")");
      s.quantiles.push_back(v.get<double>());
    }
  }
  std::sort(s.quantiles.begin(), s.quantiles.end());
  s.quantiles.erase(std::unique(s.quantiles.begin(), s.quantiles.end()), s.quantiles.end());
  s.distributed_lines = top.choice("brake_lines", {"lumped", "distributed"}, "lumped") == "distributed";
  top.finish();
  return s;
}

UncertainSpec read_uncertain(const CaseSource& source) {
  ObjReader top(source.json, source.path, "");
  for (auto it = source.json.begin(); it != source.json.end(); ++it)
    if (it.key() != "uncertain") top.ignore(it.key().c_str());
  UncertainSpec s = read_uncertain_key(top, source.path);
  top.finish();
  return s;
}

}  // namespace crashsim
