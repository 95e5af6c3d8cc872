// The public constitutive relations of crashsim/brakes.h (inline in brakes/fluid.h for the sub-steps) and the
// pedal side (docs/brakes.md, section 2).
#include "brakes/fluid.h"

#include "crashsim/brakes.h"

namespace crashsim {

double fluid_strain(const BrakeFluid& f, double c_w, double p) { return fluid::strain(f, c_w, p); }
double fluid_pressure(const BrakeFluid& f, double c_w, double e) { return fluid::pressure(f, c_w, e); }
double effective_bulk_modulus(const BrakeFluid& f, double c_w, double p) { return fluid::bulk_modulus(f, c_w, p); }
double caliper_compliance(const BrakeFluid& f, const Caliper& c, double p) { return fluid::caliper_compliance(f, c, p); }
double caliper_pressure(const BrakeFluid& f, const Caliper& c, double uptake, double p) {
  return fluid::caliper_pressure(f, c, fluid::caliper_inverse(f, c), uptake, p);
}

// Thin elastic tube, free ends (Korteweg): compliance D / (E e).
double korteweg_wall_compliance(const BrakeLine& l) { return l.tube_bore_m / (l.tube_modulus_Pa * l.tube_wall_m); }

// Vacuum booster: constant gain up to run-out, then only the driver's extra force passes.
double booster_output_N(const BrakeParams& bp, double in) {
  if (bp.booster_failed) return in;
  const double knee = bp.booster_saturation_N / bp.booster_gain;
  return in <= knee ? bp.booster_gain * in : bp.booster_saturation_N + (in - knee);
}

}  // namespace crashsim
