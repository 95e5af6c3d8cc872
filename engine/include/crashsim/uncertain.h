// Uncertain inputs (the case key `uncertain`), the sampling design and the statistics of a Monte Carlo study.
// Pure functions: the same spec, seed and sample count give the same numbers on any machine, thread or rank.
#pragma once
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace crashsim {

enum class DistKind { uniform, normal, triangular, lognormal, choice };
const char* to_string(DistKind k);

// One input's distribution, in the unit of the case key it sets (as written in the case file).
struct Distribution {
  DistKind kind = DistKind::uniform;
  // uniform, triangular: the support; normal, lognormal: optional truncation (infinite: none).
  double min = -std::numeric_limits<double>::infinity(), max = std::numeric_limits<double>::infinity();
  double mode = 0;            // triangular
  double mean = 0, sd = 0;    // normal; lognormal: mean and sd of the value itself (not of its logarithm)
  std::vector<double> values, weights;  // choice: weights as given (> 0), not necessarily summing to one
};

// The value at cumulative probability u in (0, 1): a uniform u gives a draw of the distribution.
double inverse_cdf(const Distribution& d, double u);

struct UncertainInput {
  std::string pointer;  // RFC 6901 pointer into the case file
  Distribution distribution;
};
struct RankCorrelation {
  std::size_t a = 0, b = 0;  // indices into UncertainSpec::inputs, a != b
  double spearman = 0;       // target Spearman rank correlation in (-1, 1)
};
struct UncertainSpec {
  std::vector<UncertainInput> inputs;
  std::vector<RankCorrelation> correlations;
  std::vector<double> quantiles;  // reported probabilities, sorted, always holding 0.05, 0.5 and 0.95
  // "brake_lines": the samples' brake lines, "lumped" (the default: within about 1 % of the stop, ~10x faster)
  // or "distributed"; either is set on every vehicle over what the case says (docs/uncertainty.md).
  bool distributed_lines = false;
};

class CaseSource;
// The case's `uncertain` section (no inputs when absent), read by engine/case. Throws InputError.
UncertainSpec read_uncertain(const CaseSource& source);

// ---- counter-based random numbers: a pure function of (seed, stream, counter), never a shared stream ----
std::uint64_t counter_hash(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter);
double counter_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter);  // in (0, 1)
// An index in [0, n): floor(n * counter_uniform), unbiased to 2^-53 relative.
std::size_t counter_index(std::uint64_t seed, std::uint64_t stream, std::uint64_t counter, std::size_t n);

// Inverse standard normal CDF (Acklam's rational approximation plus one Halley step: ~1e-15 relative).
double normal_quantile(double p);
double normal_cdf(double x);

// Latin hypercube of n rows and spec.inputs.size() columns of uniforms in (0, 1): column k holds one point in
// each of the n strata [j/n, (j+1)/n), placed by a permutation and a jitter that depend only on (seed, n, k);
// then, if the spec asks for rank correlations, the columns are reordered by Iman-Conover (1982) so that their
// Spearman correlations approach the targets while every column keeps its n values. Row i is therefore a pure
// function of (spec, seed, n, i), whatever computes it. Row-major: u[i * d + k].
std::vector<double> latin_hypercube(const UncertainSpec& spec, std::uint64_t seed, std::size_t n);
// The drawn input values: inverse_cdf of each column's distribution at the design's uniforms. Row-major.
std::vector<double> draw_inputs(const UncertainSpec& spec, std::uint64_t seed, std::size_t n);

// Throws std::invalid_argument when the targets admit no positive-definite correlation matrix.
void check_correlations(const UncertainSpec& spec);

// ---- statistics of one output over the samples where it exists ----
// Quantile of sorted values by linear interpolation between order statistics at h = (n - 1) p (Hyndman and Fan
// 1996, definition 7; R's and NumPy's default).
double quantile_sorted(const std::vector<double>& sorted, double p);

struct QuantileEstimate {
  double p = 0, value = 0, ci_low = 0, ci_high = 0;  // percentile bootstrap interval
};
struct OutputStats {
  std::size_t count = 0;
  double mean = 0, sd = 0;  // sd with n - 1
  double min = 0, max = 0;
  std::vector<QuantileEstimate> quantiles;
};
struct BootstrapOptions {
  int resamples = 1000;
  double level = 0.95;
  std::uint64_t seed = 0;
};
// Bootstrap resample b draws indices counter_hash(seed, b, j): deterministic, the same for every output of the
// same length. values: finite numbers in any order.
OutputStats output_stats(std::vector<double> values, const std::vector<double>& ps, const BootstrapOptions& boot);

// Ranks 1..n, ties averaged.
std::vector<double> ranks(const std::vector<double>& v);
double spearman(const std::vector<double>& x, const std::vector<double>& y);
// First-order variance-based index Var(E[Y | X]) / Var(Y) from the same samples: the correlation ratio with X
// cut into equal-count bins (about sqrt(n), at most 50), or one bin per value when X takes few values. The
// within-bin spread of E[Y | X] makes it low by about 1/bins^2 of a linear effect; noise makes it high by
// about (bins - 1) / n of the unexplained variance.
double first_order_index(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace crashsim
