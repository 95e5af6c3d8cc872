// Reconstruction: the case values (unknowns) that make a run reproduce the evidence measured at a scene,
// and how well the evidence fixes each (docs/reconstruction.md).
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "crashsim/case.h"
#include "crashsim/model.h"
#include "crashsim/results.h"
#include "crashsim/study.h"

namespace crashsim {

// Whether a wheel sample lays the mark `kind` (skid: locked, |slip| > kLockedSlip; yaw: in contact, not locked,
// |slip angle| > kYawMarkSlipAngle).
bool lays_mark(const WheelSample& w, MarkKind kind);

// How far a run is from one evidence item.
struct EvidenceResidual {
  double residual = 0;          // m (rest, mark: root mean square over its points, position, impact); m/s (speed)
  double heading_residual_rad = 0;  // rest with a heading: simulated minus measured, wrapped to [-pi, pi]
  double normalised = 0;        // sqrt of the item's share of the objective (dimensionless)
  bool found = true;            // the run has what the item refers to (its event, the mark, the impact, rest)
  std::vector<Vec2> simulated_m;  // the simulated counterpart of each measured point (residual arrows)
  double simulated_heading_rad = 0, simulated_speed_mps = 0;
};

// Added in quadrature to an item whose event, mark or impact the run lacks: as bad as missing by ten
// tolerances, so the search prefers runs that have it.
constexpr double kMissingPenalty = 10.0;

std::vector<EvidenceResidual> residuals(const std::vector<Evidence>& evidence, const Model& m, const Results& r);
double objective(const std::vector<EvidenceResidual>& res);  // sum of the squared normalised residuals

struct ReconstructOptions {
  unsigned threads = 0;        // 0: all cores; the result does not depend on it
  int global_points = 0;       // first phase: quasi-random (Halton) points; 0: 12 + 8 per unknown
  int polish_starts = 2;       // local polishes from the best distinct global points, run in parallel (one per core)
  int polish_evaluations = 40; // per polish (NLopt BOBYQA, Nelder-Mead with one unknown)
  int profile_points = 7;      // grid of each unknown's profile across [min, max]
  int profile_inner_evaluations = 8;   // per profile point with two or more unknowns: the others re-fitted
  // Each interval end is refined between its grid points until the crossing is bracketed to this fraction of
  // the interval's width (at least 1e-4 of the search range), in at most edge_rounds rounds of two profile points.
  double edge_resolution = 0.02;
  int edge_rounds = 4;
  // Called after each batch of evaluations with the count so far and the best objective (under a lock).
  std::function<void(long evaluations, double best_objective)> progress;
};

struct ProfilePoint {
  double value = 0, objective = 0;  // the unknown fixed at value (file units), the others re-fitted
};

struct FittedUnknown {
  Unknown unknown;
  double value = 0;         // file units
  double low = 0, high = 0;  // where the profile stays within one unit of the minimum (outer, conservative)
  double low_inner = 0, high_inner = 0;  // known within one unit: the crossing lies in [low, low_inner] etc.
  bool determined = true;   // false: the profile stays within one unit across [min, max]
  std::vector<ProfilePoint> profile;  // sorted by value
};

struct Reconstruction {
  std::vector<FittedUnknown> unknowns;  // in case order
  std::vector<CaseValue> values;        // the fitted values (after the caller's fixed values)
  std::vector<EvidenceResidual> residuals;
  double objective = 0;
  long evaluations = 0;
  bool converged = false;  // a local polish ended by its tolerance, not its budget
  std::vector<std::string> warnings;
  Results best;  // the run with the fitted values
};

// Fits spec.unknowns to spec.evidence, with `fixed` values set first (uncertain inputs of a Monte Carlo
// sample). Throws InputError when a case with some value cannot be read.
Reconstruction reconstruct(const CaseSource& source, const StudySpec& spec, const ReconstructOptions& options,
                           const std::vector<CaseValue>& fixed = {});

}  // namespace crashsim
