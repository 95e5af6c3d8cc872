// Counting ABS control cycles in tests and benches.
#pragma once
#include "crashsim/abs.h"

namespace crashsim::test {

// ABS control cycles from a wheel's valve modes, seen at least once per controller tick: a cycle is a pressure
// release after the pressure was built up again (an apply) since the last one. Further releases of the same
// reduction (the steps of a stepped release on low friction, with holds between them) are not new cycles: the
// published rates (BMW ASC5: "approx. 5 to 12 control cycles per second") count whole cycles.
struct AbsCycleCounter {
  int cycles = 0, prev = kAbsApply;
  bool rebuilt = true;
  void add(int mode) {
    if (mode == kAbsApply) rebuilt = true;
    if (mode == kAbsRelease && prev != kAbsRelease && rebuilt) ++cycles, rebuilt = false;
    prev = mode;
  }
};

}  // namespace crashsim::test
