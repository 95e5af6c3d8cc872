// Constitutive relations of the brake fluid, its containers and the calipers (docs/brakes.md, section 2), inline
// so that the sub-steps (brakes.cpp) inline them; crashsim/brakes.h's public functions (fluid.cpp) are these.
#pragma once
#include <algorithm>
#include <cmath>

#include "crashsim/brakes.h"

namespace crashsim::fluid {

// Column separation: the liquid cannot be pulled below (nearly) absolute vacuum.
inline double min_gauge(const BrakeFluid& f) { return -0.98 * f.atmosphere_Pa; }

// Volume strain of a container of fluid at gauge pressure p: liquid compression, isothermal compression of the
// entrained air (Boyle: V_air = alpha * pa / (pa + p)), and the container's own expansion c_w * p.
inline double strain(const BrakeFluid& f, double c_w, double p) {
  p = std::max(p, min_gauge(f));
  const double a = f.air_fraction;
  return (1.0 - a) * p / f.bulk_modulus_Pa + a * p / (f.atmosphere_Pa + p) + c_w * p;
}

// The liquid's and the wall's strain per pascal: what strain() is in p without air.
inline double liquid_compliance(const BrakeFluid& f, double c_w) {
  return (1.0 - f.air_fraction) / f.bulk_modulus_Pa + c_w;
}
// The air-free inverse of strain, for the liquid_compliance c.
inline double liquid_pressure(const BrakeFluid& f, double c, double e) { return std::max(e / c, min_gauge(f)); }

// Inverse of strain: c p^2 + (c pa + alpha - e) p - e pa = 0, the root above -pa, in a cancellation-free form.
inline double pressure(const BrakeFluid& f, double c_w, double e) {
  const double c = liquid_compliance(f, c_w);
  if (f.air_fraction <= 0.0) return liquid_pressure(f, c, e);
  const double pa = f.atmosphere_Pa;
  const double b = c * pa + f.air_fraction - e;
  const double disc = b * b + 4.0 * c * e * pa;
  if (disc <= 0.0) return min_gauge(f);
  const double r = std::sqrt(disc);
  const double p = b >= 0.0 ? 2.0 * e * pa / (b + r) : (r - b) / (2.0 * c);
  return std::max(p, min_gauge(f));
}

// 1 / (d strain / d p): Wood-type mixture modulus in series with the wall compliance (Korteweg).
inline double bulk_modulus(const BrakeFluid& f, double c_w, double p) {
  if (f.air_fraction == 0.0) return 1.0 / liquid_compliance(f, c_w);  // the air term below is exactly zero
  const double liquid = (1.0 - f.air_fraction) / f.bulk_modulus_Pa;
  p = std::max(p, min_gauge(f));
  const double pa = f.atmosphere_Pa, g = pa + p;
  return 1.0 / (liquid + f.air_fraction * pa / (g * g) + c_w);
}

// Piston stroke volume for a pressure: soft seal-limited stroke over the pad clearance, then the stiff pads/body.
inline double stroke_volume(const Caliper& c, double p) {
  const double clearance_volume = c.piston_area_m2 * c.pad_clearance_m;
  if (p < c.seal_pressure_Pa && clearance_volume > 0.0) return clearance_volume * p / c.seal_pressure_Pa;
  return clearance_volume + (p - c.seal_pressure_Pa) * c.compliance_m3_per_Pa;
}
inline double stroke_compliance(const Caliper& c, double p) {
  const double clearance_volume = c.piston_area_m2 * c.pad_clearance_m;
  if (p < c.seal_pressure_Pa && clearance_volume > 0.0) return clearance_volume / c.seal_pressure_Pa;
  return c.compliance_m3_per_Pa;
}

inline double caliper_compliance(const BrakeFluid& f, const Caliper& c, double p) {
  return stroke_compliance(c, p) + c.fluid_volume_m3 / bulk_modulus(f, 0.0, p);
}

// Air-free, uptake(p) is piecewise linear (clearance stroke, then pads and body), so it inverts in closed form;
// its constants once per caliper (BrakeModel::caliper_inverse).
inline CaliperInverse caliper_inverse(const BrakeFluid& f, const Caliper& c) {
  const double fluid = c.fluid_volume_m3 / f.bulk_modulus_Pa;  // d(V strain)/dp
  const double clearance_volume = c.piston_area_m2 * c.pad_clearance_m;
  CaliperInverse k;
  k.clearance = clearance_volume > 0.0;
  k.knee = clearance_volume + fluid * c.seal_pressure_Pa;
  k.soft = clearance_volume / c.seal_pressure_Pa + fluid;
  k.stiff = c.compliance_m3_per_Pa + fluid;
  k.inv_soft = 1.0 / k.soft, k.inv_stiff = 1.0 / k.stiff;
  return k;
}
inline double caliper_pressure_liquid(const BrakeFluid& f, const Caliper& c, const CaliperInverse& k, double uptake) {
  const double p = k.clearance && uptake < k.knee ? uptake / k.soft : c.seal_pressure_Pa + (uptake - k.knee) / k.stiff;
  return std::max(p, min_gauge(f));
}

// Uptake(p) is increasing with one kink; with air Newton from the last pressure converges in a few iterations.
inline double caliper_pressure(const BrakeFluid& f, const Caliper& c, const CaliperInverse& k, double uptake,
                               double p) {
  if (f.air_fraction <= 0.0) return fluid::caliper_pressure_liquid(f, c, k, uptake);
  p = std::max(p, min_gauge(f));
  for (int it = 0; it < 30; ++it) {
    const double r = stroke_volume(c, p) + c.fluid_volume_m3 * strain(f, 0.0, p) - uptake;
    const double step = r / fluid::caliper_compliance(f, c, p);
    p = std::max(p - step, 0.5 * (p + min_gauge(f)));  // never jump below vacuum
    if (std::abs(step) < 1e-3) break;  // 1 mPa
  }
  return p;
}

}  // namespace crashsim::fluid
