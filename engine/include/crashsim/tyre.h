// Tyre horizontal force model (engine/tyre): Burckhardt friction-slip curve through the road's two points,
// combined slip by a friction ellipse, load-sensitive cornering stiffness (docs/vehicle.md). Transient slip
// (relaxation) lives in the vehicle state; this room turns transient slips into force per unit normal load.
#pragma once
#include <algorithm>

#include "crashsim/terrain.h"

namespace crashsim {

// Burckhardt friction-slip curve mu(s) = c1 (1 - exp(-c2 s)) - c3 s, written in normalised slip
// rho = s / slip_peak as mu_peak g(rho), g = (1 - e^(-a rho) - a e^(-a) rho) / (1 - (1 + a) e^(-a)):
// g(1) = 1 with zero slope (the peak), and the shape a is solved so that mu(rho_slide) = mu_slide
// (full slip, a locked wheel). Constant mu_slide beyond rho_slide.
struct FrictionCurve {
  double mu_peak = 0, mu_slide = 0, rho_slide = 1;
  double a = 1, e_a = 0, den = 1;  // shape, exp(-a), 1 - (1 + a) exp(-a)
  double scale = 0, slope0 = 0;     // mu_peak / den; d mu / d rho at 0
  double value(double rho) const;
  double initial_slope() const { return slope0; }  // d mu / d rho at rho = 0
  double slope(double rho) const;                   // d mu / d |rho|: 0 at the peak and beyond full slide
  double rising_inverse(double mu) const;  // rho in [0, 1] with value(rho) = mu, for 0 <= mu <= mu_peak
};
// Solves the shape. rho_slide >= 2 (slip_peak <= 0.5) always has one for 0 <= mu_slide <= mu_peak;
// mu_slide within 3e-5 of mu_peak is taken at the stiffest shape (a = 15), its locked friction 3e-5 low.
FrictionCurve friction_curve(double mu_peak, double mu_slide, double rho_slide);

// Both curves of one surface point (root finds inside).
struct TyreCurves {
  SurfaceFriction friction;
  FrictionCurve lon, lat;
  bool lat_is_lon = false;  // same friction both ways: one curve evaluation serves both
  double inv_mu_long_peak = 0, inv_mu_lat_peak = 0;  // 0 where the peak is 0
  // Normalised fore-aft and lateral slip on the rising branch where the force equals the sliding friction: the
  // most deflection a tyre that slid to a stop keeps (its patch slid at mu_slide).
  double lon_rho_slide_hold = 1, lat_rho_slide_hold = 1;
};
TyreCurves tyre_curves(const SurfaceFriction&);

// A wheel's last curves, recomputed only when the friction data under the wheel change (bitwise): results
// do not depend on whether it hits. A cache (VehicleScratch keeps one per wheel across steps).
// The hits are inline (the vehicle's derivative asks every wheel at every evaluation), the misses out of line.
// sqrt(k_x / g): the low-speed damping's fore-aft rate, k_x the standstill stiffness per unit load (1/m).
double standstill_stiffness_long(const TyreCurves& c, double relaxation_long_m, double gravity);

struct TyreCurveMemo {
  TyreCurves curves;
  bool valid = false;
  const TyreCurves& get(const SurfaceFriction& f) {
    const SurfaceFriction& k = curves.friction;
    if (!valid || f.mu_long_peak != k.mu_long_peak || f.mu_long_slide != k.mu_long_slide ||
        f.mu_lat_peak != k.mu_lat_peak || f.mu_lat_slide != k.mu_lat_slide || f.slip_peak != k.slip_peak)
      refresh(f);
    return curves;
  }
  // The tyre's per-load constants for the curves get() returned last, kept with them: recomputed only when they or
  // the tyre's constants change (square roots and divisions per wheel and derivative evaluation otherwise).
  struct Constants {
    double carcass_damping = 0;  // carcass_damping_per_load
    double standstill_long = 0;  // standstill_stiffness_long
  };
  const Constants& constants(double relaxation_long_m, double spin_mass_per_load, double gravity) {
    if (!constants_valid_ || relaxation_long_m != relaxation_ || spin_mass_per_load != spin_mass_ ||
        gravity != gravity_)
      refresh_constants(relaxation_long_m, spin_mass_per_load, gravity);
    return constants_;
  }

 private:
  void refresh(const SurfaceFriction& f);
  void refresh_constants(double relaxation_long_m, double spin_mass_per_load, double gravity);
  Constants constants_;
  double relaxation_ = 0, spin_mass_ = 0, gravity_ = 0;
  bool constants_valid_ = false;
};

struct TyreSlip {
  double slip_long = 0;      // transient longitudinal slip (deflection / relaxation length), + braking
  double tan_slip_angle = 0; // transient tan(slip angle), + when the contact slides to the wheel's left
  double slip_vel_long = 0;  // contact slip velocity V_x - omega R, m/s (low-speed damping)
  double slip_vel_lat = 0;   // V_y, m/s
  double ref_speed = 0;      // contact speed used for the low-speed damping fade, m/s
  double defl_rate_long = 0; // rate of the carcass's fore-aft deflection, m/s
  double carcass_damping = 0; // fore-aft carcass damping per unit load, s/m
  // sqrt(k_x / g), k_x the standstill fore-aft stiffness per unit load (TyreCurveMemo::constants); < 0:
  // tyre_coefficients computes it
  double standstill_long = -1;
};

// Force per unit normal load in the wheel frame (x along the wheel heading, y to its left).
struct TyreCoeffs { double fx = 0, fy = 0; };

// Cornering stiffness per unit load at vertical load fz (1/rad): c0 at the nominal load, falling by the fraction
// load_sensitivity per nominal load, never below 20 % of c0.
inline double cornering_stiffness_per_load(double c0, double load_sensitivity, double fz, double fz_nominal) {
  const double scale = 1.0 - load_sensitivity * (fz / fz_nominal - 1.0);
  return c0 * std::max(0.2, scale);
}

// tan(slip angle) at the lateral friction peak: makes the curve's initial slope the cornering stiffness
// (capped at 0.5 for very soft tyres on high friction).
inline double lateral_peak_slip(const TyreCurves& c, double c_alpha_per_load) {
  const double slope = c.lat.initial_slope();  // per unit normalised slip
  // At most 0.5, like slip_peak: the peak stays well before full slide (|physical slip| = 1).
  return (slope > 0 && c_alpha_per_load > 0) ? std::min(0.5, slope / c_alpha_per_load) : c.friction.slip_peak;
}

// Fore-aft carcass damping per unit load (s/m), in parallel with the carcass spring: gives the wheel/tread
// torsional mode (wheel spin inertia on the tyre's zero-slip fore-aft stiffness) a damping ratio that does not
// vanish with speed. spin_mass_per_load = I / (R^2 F_z) at nominal load, s^2/m.
double carcass_damping_per_load(const TyreCurves& c, double relaxation_long_m, double spin_mass_per_load);

// C_kappa, the zero-slip fore-aft slip stiffness per unit load: the curve's initial slope per unit physical slip.
inline double slip_stiffness_per_load(const TyreCurves& c) { return c.lon.initial_slope() * c.lon.rho_slide; }

// Rate of the fore-aft deflection u (m/s) of the carcass spring-damper in series with the contact patch:
// (V_sx - V u / sigma) / (1 + c V / C_kappa), C_kappa the zero-slip slip stiffness per unit load; at standstill
// the deflection follows the slip velocity, at speed it relaxes over sigma.
inline double deflection_rate_long(const TyreCurves& c, double slip_vel_long, double ref_speed, double slip_long,
                                   double carcass_damping) {
  const double c_kappa = slip_stiffness_per_load(c);
  if (!(c_kappa > 0)) return slip_vel_long - ref_speed * slip_long;
  return (slip_vel_long - ref_speed * slip_long) / (1.0 + carcass_damping * ref_speed / c_kappa);
}

// lat_peak: lateral_peak_slip() for the wheel's cornering stiffness.
TyreCoeffs tyre_coefficients(const TyreCurves& c, const TyreSlip& s, double lat_peak, double relaxation_long_m,
                             double relaxation_lat_m, double gravity);

// The fore-aft force's local rates per unit load below the peak, where the wheel/tread mode is a fast, lightly
// damped oscillation (the vehicle integrates it exactly over a step, docs/vehicle.md "Numerics"):
// d f_x / d slip_long and d f_x / d defl_rate_long (through the carcass damper). Zero at or past the combined peak
// and where the standstill damping fades in (the mode is then slow, or not an oscillation of the wheel).
struct TyreLongRates {
  double per_slip = 0, per_defl_rate = 0;
};
TyreLongRates tyre_long_rates(const TyreCurves& c, const TyreSlip& s, double lat_peak);

}  // namespace crashsim
