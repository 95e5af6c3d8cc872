// The search: a quasi-random global batch, local polishes from its best points, then a profile per unknown.
// Every phase is a list of independent tasks run through parallel_for and combined in index order, so the
// result does not depend on the number of threads; NLopt's algorithms run sequentially inside a task.
#include "crashsim/reconstruct.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <nlopt.hpp>
#include <numeric>

#include "crashsim/parallel.h"
#include "crashsim/sim.h"

namespace crashsim {
namespace {

using Point = std::vector<double>;  // unknowns scaled to [0, 1] over [min, max]
constexpr double kDivergedObjective = 1e12;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMinResolution = 1e-4;  // of the search range: where refining an interval's end stops at the least

struct Trial {
  Point u;
  double f = kInf;
};

class Problem {
 public:
  Problem(const CaseSource& src, const StudySpec& spec, const ReconstructOptions& opt, std::vector<CaseValue> fixed)
      : src_(src), spec_(spec), opt_(opt), fixed_(std::move(fixed)) {}

  size_t dims() const { return spec_.unknowns.size(); }
  double to_value(size_t k, double u) const {
    const Unknown& q = spec_.unknowns[k];
    return q.min + std::clamp(u, 0.0, 1.0) * (q.max - q.min);
  }
  std::vector<CaseValue> values(const Point& u) const {
    std::vector<CaseValue> v = fixed_;
    for (size_t k = 0; k < dims(); ++k) v.push_back({spec_.unknowns[k].pointer, to_value(k, u[k])});
    return v;
  }
  // One run; thread-safe. A diverged run scores kDivergedObjective.
  double evaluate(const Point& u) {
    const Model m = load_case(src_, values(u));
    const Results r = simulate(m);
    const double f = r.end_reason == EndReason::diverged ? kDivergedObjective
                                                         : objective(residuals(spec_.evidence, m, r));
    if (r.end_reason == EndReason::diverged) ++diverged_;
    const long n = ++evaluations_;
    std::lock_guard<std::mutex> lock(mutex_);
    best_ = std::min(best_, f);
    if (opt_.progress) opt_.progress(n, best_);
    return f;
  }
  long evaluations() const { return evaluations_; }
  long diverged() const { return diverged_; }

 private:
  const CaseSource& src_;
  const StudySpec& spec_;
  const ReconstructOptions& opt_;
  std::vector<CaseValue> fixed_;
  std::atomic<long> evaluations_{0}, diverged_{0};
  std::mutex mutex_;
  double best_ = kInf;
};

// Radical inverse of i in base b: the Halton sequence's coordinate (low discrepancy, deterministic).
double radical_inverse(unsigned long i, unsigned b) {
  double f = 1.0, r = 0.0;
  for (; i > 0; i /= b) f /= b, r += f * double(i % b);
  return r;
}

std::vector<Trial> global_batch(Problem& p, int count, unsigned threads) {
  static const unsigned kPrimes[] = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53};
  std::vector<Trial> t(static_cast<size_t>(count));
  parallel_for(t.size(), threads, [&](size_t i) {
    t[i].u.resize(p.dims());
    for (size_t k = 0; k < p.dims(); ++k) t[i].u[k] = radical_inverse(i + 1, kPrimes[k]);
    t[i].f = p.evaluate(t[i].u);
  });
  return t;
}

// Minimises f over the free coordinates of `start` (the others stay) with a derivative-free NLopt method:
// BOBYQA from two free coordinates, Nelder-Mead with one. Returns the best point seen; `converged` says
// whether the method stopped by its tolerance rather than its budget.
Trial polish(const std::function<double(const Point&)>& f, const Point& start, const std::vector<size_t>& free,
             int budget, double step, bool* converged, std::vector<Trial>* seen) {
  Trial best{start, kInf};
  auto full = [&](const std::vector<double>& x) {
    Point u = start;
    for (size_t j = 0; j < free.size(); ++j) u[free[j]] = x[j];
    return u;
  };
  std::exception_ptr error;  // NLopt swallows exceptions: keep the first (a bad case value) and stop
  auto fn = [&](const std::vector<double>& x) {
    const Point u = full(x);
    double v = 0;
    try {
      v = f(u);
    } catch (...) {
      error = std::current_exception();
      throw nlopt::forced_stop();
    }
    if (seen) seen->push_back({u, v});
    if (v < best.f) best = {u, v};
    return v;
  };
  using Fn = decltype(fn);
  nlopt::opt o(free.size() >= 2 ? nlopt::LN_BOBYQA : nlopt::LN_NELDERMEAD, unsigned(free.size()));
  o.set_lower_bounds(0.0);
  o.set_upper_bounds(1.0);
  o.set_min_objective([](const std::vector<double>& x, std::vector<double>&, void* d) { return (*static_cast<Fn*>(d))(x); },
                      &fn);
  o.set_xtol_abs(1e-4);
  o.set_ftol_abs(1e-4);
  o.set_maxeval(std::max(budget, 2 * int(free.size()) + 2));
  o.set_initial_step(step);
  std::vector<double> x;
  for (size_t k : free) x.push_back(start[k]);
  double fx = 0;
  nlopt::result res = nlopt::FAILURE;
  try {
    res = o.optimize(x, fx);
  } catch (const nlopt::roundoff_limited&) {
    res = nlopt::XTOL_REACHED;  // the objective is flat to round-off there: as converged as it gets
  } catch (const std::runtime_error&) {
    if (error) std::rethrow_exception(error);
    res = nlopt::FAILURE;
  }
  if (converged) *converged = res == nlopt::XTOL_REACHED || res == nlopt::FTOL_REACHED || res == nlopt::SUCCESS;
  return best;
}

// The best `count` trials with distinct points, best first (ties by index).
std::vector<Trial> best_starts(const std::vector<Trial>& trials, size_t count) {
  std::vector<size_t> order(trials.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return trials[a].f < trials[b].f; });
  std::vector<Trial> out;
  for (size_t i : order) {
    if (out.size() == count) break;
    if (std::none_of(out.begin(), out.end(), [&](const Trial& t) { return t.u == trials[i].u; }))
      out.push_back(trials[i]);
  }
  return out;
}


struct Fit {
  Trial best;
  bool converged = false;
  std::vector<Trial> seen;  // every evaluation, in task order: points inside the interval widen it
};

Fit global_and_polish(Problem& p, const ReconstructOptions& opt) {
  const size_t n = p.dims();
  const int global = opt.global_points > 0 ? opt.global_points : 12 + 8 * int(n);
  Fit fit;
  fit.seen = global_batch(p, global, opt.threads);
  const std::vector<Trial> starts = best_starts(fit.seen, size_t(std::max(1, opt.polish_starts)));
  std::vector<Trial> polished(starts.size());
  std::vector<std::vector<Trial>> seen(starts.size());
  std::vector<char> converged(starts.size(), 0);
  std::vector<size_t> all(n);
  std::iota(all.begin(), all.end(), 0);
  const double step = 0.5 / std::pow(double(global), 1.0 / double(n));  // half the batch's spacing
  parallel_for(starts.size(), opt.threads, [&](size_t i) {
    bool c = false;
    polished[i] = polish([&](const Point& u) { return p.evaluate(u); }, starts[i].u, all, opt.polish_evaluations,
                         step, &c, &seen[i]);
    converged[i] = c;
  });
  fit.best = fit.seen.front();
  for (const Trial& t : fit.seen)
    if (t.f < fit.best.f) fit.best = t;
  for (size_t i = 0; i < starts.size(); ++i) {
    fit.seen.insert(fit.seen.end(), seen[i].begin(), seen[i].end());
    if (polished[i].f < fit.best.f) fit.best = polished[i], fit.converged = converged[i];
    else if (polished[i].f == fit.best.f) fit.converged = fit.converged || converged[i];
  }
  return fit;
}

// The objective with unknown k held at u_k and the others re-fitted from `from` (exact with one unknown).
Trial profile_at(Problem& p, const ReconstructOptions& opt, const Point& from, size_t k, double uk) {
  Point start = from;
  start[k] = uk;
  if (p.dims() == 1) return {start, p.evaluate(start)};
  std::vector<size_t> others;
  for (size_t j = 0; j < p.dims(); ++j)
    if (j != k) others.push_back(j);
  return polish([&](const Point& u) { return p.evaluate(u); }, start, others, opt.profile_inner_evaluations, 0.1,
                nullptr, nullptr);
}

struct Edge {
  double u = 0;      // the outer end: a point known to lie beyond one unit of the minimum, or the bound
  double inner = 0;  // the inner end of the last bracket: known within one unit
  bool at_bound = false;
  std::vector<Trial> trials;  // the refinement's profile points
};

// Where the profile crosses the threshold between `in` (within it) and `out` (beyond), assuming it is quadratic
// about the minimum f_min there: sqrt(f - f_min) is then linear in u, so the estimate is exact for a quadratic.
double crossing_estimate(double in, double f_in, double out, double f_out, double f_min, double threshold) {
  const double s_in = std::sqrt(std::max(f_in - f_min, 0.0)), s_out = std::sqrt(std::max(f_out - f_min, 0.0));
  const double s_cross = std::sqrt(threshold - f_min);
  const double t = s_out > s_in ? (s_cross - s_in) / (s_out - s_in) : 0.5;
  return in + std::clamp(t, 0.0, 1.0) * (out - in);
}

// One end of unknown k's interval, from `in` (within the threshold) towards `out` (beyond it): each round
// estimates the crossing (crossing_estimate) and evaluates the profile half the resolution either side of it,
// so a good estimate closes the bracket to `resolution` in one round; after a round whose points fell on one
// side only, the next one starts from the bracket's midpoint instead. The
// reported end is the bracket's outer point, so the interval never claims more precision than it has.
Edge refine_edge(Problem& p, const ReconstructOptions& opt, const Point& from, size_t k, Trial in, Trial out,
                 double f_min, double threshold, double resolution) {
  Edge e;
  bool bisect = false;  // the last round landed on one side only: the estimate is poor, halve the bracket instead
  for (int round = 0; round < opt.edge_rounds && std::abs(out.u[k] - in.u[k]) > resolution; ++round) {
    const double dir = out.u[k] > in.u[k] ? 1.0 : -1.0;
    const double guess = bisect ? 0.5 * (in.u[k] + out.u[k])
                                : crossing_estimate(in.u[k], in.f, out.u[k], out.f, f_min, threshold);
    int inside = 0, outside = 0;
    for (const double offset : {-0.5 * resolution, 0.5 * resolution}) {
      const double lo = std::min(in.u[k], out.u[k]), hi = std::max(in.u[k], out.u[k]);
      const double uk = guess + dir * offset;
      if (uk <= lo || uk >= hi) continue;  // outside the current bracket: nothing to learn
      Trial t = profile_at(p, opt, from, k, uk);
      t.u[k] = uk;
      (t.f <= threshold ? in : out) = t;
      ++(t.f <= threshold ? inside : outside);
      e.trials.push_back(t);
    }
    bisect = inside + outside > 0 && (inside == 0 || outside == 0);
  }
  e.u = out.u[k];
  e.inner = in.u[k];
  return e;
}

struct Profiles {
  std::vector<std::vector<Trial>> grid;  // per unknown, grid point j at u_k = j / (P - 1)
};

Profiles profile_grid(Problem& p, const ReconstructOptions& opt, const Point& best) {
  const size_t n = p.dims(), pts = size_t(std::max(3, opt.profile_points));
  Profiles pr;
  pr.grid.assign(n, std::vector<Trial>(pts));
  parallel_for(n * pts, opt.threads, [&](size_t i) {
    const size_t k = i / pts, j = i % pts;
    const double uk = double(j) / double(pts - 1);
    pr.grid[k][j] = profile_at(p, opt, best, k, uk);
    pr.grid[k][j].u[k] = uk;
  });
  return pr;
}

}  // namespace
}  // namespace crashsim

namespace crashsim {
namespace {

// The interval of unknown k: every point known within `threshold` (grid, searched points, the best) spans its
// inside; each end is bracketed by the nearest grid point beyond it and refined (refine_edge) to a resolution
// of opt.edge_resolution of the interval's width estimated from the brackets.
std::pair<Edge, Edge> interval_edges(Problem& p, const ReconstructOptions& opt, const Fit& fit,
                                     const std::vector<Trial>& grid, size_t k, double threshold) {
  Trial lo = fit.best, hi = fit.best;
  auto widen = [&](const Trial& t) {
    if (t.f > threshold) return;
    if (t.u[k] < lo.u[k]) lo = t;
    if (t.u[k] > hi.u[k]) hi = t;
  };
  for (const Trial& t : grid) widen(t);
  for (const Trial& t : fit.seen) widen(t);
  // The nearest grid points beyond (the grid is sorted by u_k); a bound stands in when none is beyond.
  const Trial* below = nullptr;
  const Trial* above = nullptr;
  for (const Trial& t : grid) {
    if (t.u[k] < lo.u[k] && t.f > threshold) below = &t;
    if (t.u[k] > hi.u[k] && t.f > threshold && !above) above = &t;
  }
  const double f_min = fit.best.f;
  const double est_lo = below ? crossing_estimate(lo.u[k], lo.f, below->u[k], below->f, f_min, threshold) : 0.0;
  const double est_hi = above ? crossing_estimate(hi.u[k], hi.f, above->u[k], above->f, f_min, threshold) : 1.0;
  const double resolution = std::max(opt.edge_resolution * (est_hi - est_lo), kMinResolution);
  auto end = [&](const Trial& inside, const Trial* outside, int dir) {
    if (!outside) return Edge{dir < 0 ? 0.0 : 1.0, inside.u[k], true, {}};
    return refine_edge(p, opt, fit.best.u, k, inside, *outside, f_min, threshold, resolution);
  };
  return {end(lo, below, -1), end(hi, above, +1)};
}

std::string fmt_value(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

void fill_unknowns(Problem& p, const StudySpec& spec, const ReconstructOptions& opt, const Fit& fit,
                   const Profiles& pr, Reconstruction& out) {
  const size_t n = p.dims();
  const double threshold = fit.best.f + 1.0;
  std::vector<Edge> edges(2 * n);
  parallel_for(2 * n, opt.threads, [&](size_t i) {
    const auto e = interval_edges(p, opt, fit, pr.grid[i / 2], i / 2, threshold);
    edges[i] = i % 2 == 0 ? e.first : e.second;
  });
  for (size_t k = 0; k < n; ++k) {
    FittedUnknown f;
    f.unknown = spec.unknowns[k];
    f.value = p.to_value(k, fit.best.u[k]);
    f.low = p.to_value(k, edges[2 * k].u);
    f.high = p.to_value(k, edges[2 * k + 1].u);
    f.low_inner = p.to_value(k, edges[2 * k].inner);
    f.high_inner = p.to_value(k, edges[2 * k + 1].inner);
    f.determined = !(edges[2 * k].at_bound && edges[2 * k + 1].at_bound);
    std::vector<Trial> pts = pr.grid[k];
    pts.insert(pts.end(), edges[2 * k].trials.begin(), edges[2 * k].trials.end());
    pts.insert(pts.end(), edges[2 * k + 1].trials.begin(), edges[2 * k + 1].trials.end());
    pts.push_back(fit.best);
    std::stable_sort(pts.begin(), pts.end(), [&](const Trial& a, const Trial& b) { return a.u[k] < b.u[k]; });
    for (const Trial& t : pts) f.profile.push_back({p.to_value(k, t.u[k]), t.f});
    const std::string& ptr = f.unknown.pointer;
    if (!f.determined)
      out.warnings.push_back(ptr + ": not determined by the evidence (the objective stays within one unit of its "
                                   "minimum across [" + fmt_value(f.unknown.min) + ", " + fmt_value(f.unknown.max) + "])");
    else if (edges[2 * k].at_bound || edges[2 * k + 1].at_bound)
      out.warnings.push_back(ptr + ": the interval reaches the search range's " +
                             (edges[2 * k].at_bound ? "min (" + fmt_value(f.unknown.min) : "max (" + fmt_value(f.unknown.max)) +
                             "); widen the range to see where it ends");
    out.unknowns.push_back(std::move(f));
  }
}

void evidence_warnings(const StudySpec& spec, Reconstruction& out) {
  for (size_t i = 0; i < spec.evidence.size(); ++i) {
    const std::string item = "evidence " + std::to_string(i) + " (" + to_string(spec.evidence[i].kind) + ")";
    if (!out.residuals[i].found)
      out.warnings.push_back(item + ": the fitted run lacks what it refers to (its event, mark, impact or rest)");
    else if (out.residuals[i].normalised > 3.0)
      out.warnings.push_back(item + ": missed by " + fmt_value(out.residuals[i].normalised) +
                             " tolerances; the evidence and the case disagree");
  }
}

}  // namespace

Reconstruction reconstruct(const CaseSource& source, const StudySpec& spec, const ReconstructOptions& options,
                           const std::vector<CaseValue>& fixed) {
  if (spec.unknowns.empty())
    throw InputError(case_path(source) + ": /unknowns: expected at least one case value to reconstruct");
  if (spec.evidence.empty())
    throw InputError(case_path(source) + ": /evidence: expected at least one evidence item to fit");
  Problem p(source, spec, options, fixed);
  Fit fit = global_and_polish(p, options);
  const Profiles pr = profile_grid(p, options, fit.best.u);
  Reconstruction out;
  for (const auto& g : pr.grid)
    for (const Trial& t : g)
      if (t.f < fit.best.f - 1e-9) {
        fit.best = t;
        out.warnings.push_back("a profile point fitted better than the local polish; the fit is taken from it");
      }
  fill_unknowns(p, spec, options, fit, pr, out);
  out.values = p.values(fit.best.u);
  const Model m = load_case(source, out.values);
  out.best = simulate(m);
  out.residuals = residuals(spec.evidence, m, out.best);
  out.objective = objective(out.residuals);
  out.evaluations = p.evaluations();
  out.converged = fit.converged;
  if (!fit.converged)
    out.warnings.push_back("no local polish reached its tolerance within " +
                           std::to_string(options.polish_evaluations) + " evaluations; the fit may not be the minimum");
  if (p.diverged() > 0)
    out.warnings.push_back(std::to_string(p.diverged()) + " evaluations diverged (scored as not matching)");
  evidence_warnings(spec, out);
  return out;
}

}  // namespace crashsim
