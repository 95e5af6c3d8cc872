// Evidence measured at a scene and the case values to fit to it (reconstruction, docs/reconstruction.md).
// Read from the case keys `evidence` and `unknowns` by engine/case; SI and radians.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "crashsim/case.h"
#include "crashsim/types.h"

namespace crashsim {

enum class EvidenceKind { rest, mark, position, speed, impact };
enum class MarkKind { skid, yaw };  // docs/reconstruction.md defines when a simulated wheel leaves each
const char* to_string(EvidenceKind k);
const char* to_string(MarkKind k);

// One measured item. Which fields count depends on `kind`; tolerances are > 0.
struct Evidence {
  EvidenceKind kind = EvidenceKind::rest;
  std::string vehicle;   // the vehicle's name as the case gives it; empty: the case's only vehicle
  int vehicle_index = 0;  // `vehicle` resolved: index into the case's vehicles
  std::string label, source;  // free text for pictures and reports
  Vec2 point_m{0, 0};   // rest, position, impact: world x, y
  bool has_heading = false;  // rest: heading measured too
  double heading_rad = 0;
  double tolerance_m = 0, tolerance_rad = 0, tolerance_mps = 0;
  int wheel = 0;  // mark: kFL, kFR, kRL, kRR
  MarkKind mark = MarkKind::skid;
  std::vector<Vec2> points_m;  // mark: points the wheel's mark passes through
  double t_s = 0;              // position, speed: time after `event`
  std::string event = "start";  // start, brake_on, first_lock, abs_start, impact, rest
  double speed_mps = 0;        // speed
  int guardrail = -1;          // impact: index of the struck rail; -1: not a rail, or the first impact on anything
  std::string other_vehicle;   // impact: the other vehicle of a collision (its name); empty: not named
  int other_index = -1;        // `other_vehicle` resolved; -1: none named
};

// A case value to fit: a JSON pointer into the case file, searched in [min, max] (file units, e.g. km/h).
struct Unknown {
  std::string pointer;
  double min = 0, max = 0;
};

struct StudySpec {
  std::vector<Evidence> evidence;
  std::vector<Unknown> unknowns;
};

// The case's `evidence` and `unknowns` (empty lists when absent), with `values` set first (so uncertain
// evidence can be drawn). Throws InputError naming the file and pointer.
StudySpec read_study(const CaseSource& source, const std::vector<CaseValue>& values = {});

}  // namespace crashsim
