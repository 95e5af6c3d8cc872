#include "crashsim/tyre.h"

#include <algorithm>
#include <cmath>

namespace crashsim {

namespace {
// Below this contact speed a viscous term damps the tyre's standstill spring (the deflection state
// integrates slip velocity when the contact does not roll), so a stopped car settles instead of rocking.
constexpr double kLowSpeed_mps = 0.5;
constexpr double kLowSpeedDampingRatio = 0.7;
// Shape bounds: a -> 0 is the parabola 2 rho - rho^2, a -> infinity a step; 15 keeps the initial slope
// (about a mu_peak / slip_peak) within what the tyre-spin mode tolerates at the largest step.
constexpr double kShapeMin = 1e-3, kShapeMax = 15.0;
// Damping ratio of the wheel/tread torsional mode from the carcass alone (zero slip, standstill). The
// relaxation model's own damping of that mode, V / (2 sigma omega_n), vanishes as the car slows, so below
// 30 km/h the wheel rang at 50-60 Hz under the ABS (issue 15); a carcass damper keeps it.
constexpr double kCarcassDampingRatio = 0.2;

void set_shape(FrictionCurve& c, double a) {
  c.a = a;
  c.e_a = std::exp(-a);
  c.den = 1.0 - (1.0 + a) * c.e_a;
  c.scale = c.mu_peak / c.den;
  c.slope0 = c.mu_peak * a * (1.0 - c.e_a) / c.den;
}

// g(rho_slide) for shape a, and its derivative in a.
double slide_ratio(double a, double rs, double& dr_da) {
  const double e = std::exp(-a), es = std::exp(-a * rs);
  const double num = 1.0 - es - a * rs * e, den = 1.0 - (1.0 + a) * e;
  const double dnum = rs * (es + (a - 1.0) * e), dden = a * e;
  dr_da = (dnum * den - num * dden) / (den * den);
  return num / den;
}
// The carcass damper's force per unit load (c u', + braking) as the patch transmits it, at normalised fore-aft
// slip rx: through the rising branch of the curve, so c u' in the linear range (shifted by c u' / initial slope),
// less towards the peak, nothing at or past it, and never turning the force around. The patch carries the
// carcass's whole force, so the damper cannot push it beyond the friction there: a linear c u' exceeded mu on ice
// and held the sliding wheels locked as they should spin back up (issue 15).
double carcass_damper(const TyreCurves& c, double rx, double damper_force) {
  const double slope = c.lon.initial_slope();
  if (damper_force == 0 || !(slope > 0)) return 0.0;
  const double rho = std::clamp(rx, -1.0, 1.0);
  const double shifted = rx >= 0 ? std::clamp(rho + damper_force / slope, 0.0, 1.0)
                                 : std::clamp(rho + damper_force / slope, -1.0, 0.0);
  const auto signed_mu = [&c](double r) { return r >= 0 ? c.lon.value(r) : -c.lon.value(r); };
  return signed_mu(shifted) - signed_mu(rho);
}
}  // namespace

double FrictionCurve::value(double rho) const {
  rho = std::abs(rho);
  if (rho >= rho_slide) return mu_slide;
  return scale * (1.0 - std::exp(-a * rho) - a * e_a * rho);
}

double FrictionCurve::slope(double rho) const {
  rho = std::abs(rho);
  if (rho >= 1.0) return 0.0;  // past the peak the curve falls, then is flat
  return scale * a * (std::exp(-a * rho) - e_a);
}

double FrictionCurve::rising_inverse(double mu) const {
  double lo = 0, hi = 1;  // value() rises monotonically on [0, 1]
  for (int i = 0; i < 60; ++i) {
    const double m = 0.5 * (lo + hi);
    (value(m) < mu ? lo : hi) = m;
  }
  return 0.5 * (lo + hi);
}

FrictionCurve friction_curve(double mu_peak, double mu_slide, double rho_slide) {
  FrictionCurve c;
  c.mu_peak = mu_peak, c.mu_slide = mu_slide, c.rho_slide = rho_slide;
  const double target = mu_peak > 0 ? mu_slide / mu_peak : 1.0;
  double d = 0;
  if (slide_ratio(kShapeMax, rho_slide, d) <= target) {
    set_shape(c, kShapeMax);
    return c;
  }
  if (slide_ratio(kShapeMin, rho_slide, d) >= target) {
    set_shape(c, kShapeMin);
    return c;
  }
  // The ratio rises monotonically in a: Newton inside a shrinking bracket, bisecting when Newton leaves it.
  double lo = kShapeMin, hi = kShapeMax, a = 5.0;
  for (int i = 0; i < 100 && hi - lo > 1e-13 * hi; ++i) {
    const double f = slide_ratio(a, rho_slide, d) - target;
    if (f == 0) break;
    (f < 0 ? lo : hi) = a;
    const double next = a - f / d;
    a = (d > 0 && next > lo && next < hi) ? next : 0.5 * (lo + hi);
  }
  set_shape(c, a);
  return c;
}

TyreCurves tyre_curves(const SurfaceFriction& f) {
  TyreCurves c;
  c.friction = f;
  const double rho_slide = 1.0 / f.slip_peak;  // a locked wheel (slip 1) slides at mu_slide
  c.lon = friction_curve(f.mu_long_peak, f.mu_long_slide, rho_slide);
  c.lat_is_lon = f.mu_lat_peak == f.mu_long_peak && f.mu_lat_slide == f.mu_long_slide;
  c.lat = c.lat_is_lon ? c.lon : friction_curve(f.mu_lat_peak, f.mu_lat_slide, rho_slide);
  c.inv_mu_long_peak = f.mu_long_peak > 0 ? 1.0 / f.mu_long_peak : 0.0;
  c.inv_mu_lat_peak = f.mu_lat_peak > 0 ? 1.0 / f.mu_lat_peak : 0.0;
  c.lon_rho_slide_hold = c.lon.rising_inverse(f.mu_long_slide);
  c.lat_rho_slide_hold = c.lat_is_lon ? c.lon_rho_slide_hold : c.lat.rising_inverse(f.mu_lat_slide);
  return c;
}

void TyreCurveMemo::refresh(const SurfaceFriction& f) {
  curves = tyre_curves(f);
  valid = true;
  constants_valid_ = false;
}

void TyreCurveMemo::refresh_constants(double relaxation_long_m, double spin_mass_per_load, double gravity) {
  constants_.carcass_damping = carcass_damping_per_load(curves, relaxation_long_m, spin_mass_per_load);
  constants_.standstill_long = standstill_stiffness_long(curves, relaxation_long_m, gravity);
  relaxation_ = relaxation_long_m, spin_mass_ = spin_mass_per_load, gravity_ = gravity;
  constants_valid_ = true;
}

namespace {
// The carcass's fore-aft stiffness at standstill per unit load (1/m): the curve's initial slope over the relaxation
// length.
double standstill_stiffness_per_load(const TyreCurves& c, double relaxation_long_m) {
  return slip_stiffness_per_load(c) / relaxation_long_m;
}
}  // namespace

double standstill_stiffness_long(const TyreCurves& c, double relaxation_long_m, double gravity) {
  return std::sqrt(standstill_stiffness_per_load(c, relaxation_long_m) / gravity);
}

double carcass_damping_per_load(const TyreCurves& c, double relaxation_long_m, double spin_mass_per_load) {
  const double k = standstill_stiffness_per_load(c, relaxation_long_m);
  return 2.0 * kCarcassDampingRatio * std::sqrt(k * spin_mass_per_load);
}

TyreCoeffs tyre_coefficients(const TyreCurves& curves, const TyreSlip& s, double lat_peak, double relaxation_long_m,
                             double relaxation_lat_m, double gravity) {
  const SurfaceFriction& f = curves.friction;
  TyreCoeffs c;
  // Reciprocals first: the force is a long chain of dependent operations, and divisions are its slowest links.
  const double rho_slide = curves.lon.rho_slide;  // = 1 / slip_peak
  const double rx = s.slip_long * rho_slide, ry = s.tan_slip_angle / lat_peak;
  const double rho2 = rx * rx + ry * ry;
  if (rho2 > 1e-24) {
    const double rho = std::sqrt(rho2), inv_rho = 1.0 / rho;
    double dx = rx * inv_rho, dy = ry * inv_rho, rho_curve = rho;
    if (rho > 1.0) {
      // Full slide is where the sliding velocity reaches the contact speed (|physical slip| = 1, a locked
      // wheel) in every direction: beyond the peak, rho is stretched so that point lands on the curves'
      // rho_slide. The force direction blends from the normalised slip (right stiffnesses) at the peak to
      // the physical slip at full slide (a locked wheel's force opposes its sliding velocity).
      const double inv_phys = 1.0 / std::sqrt(s.slip_long * s.slip_long + s.tan_slip_angle * s.tan_slip_angle);
      const double inv_span = 1.0 / (rho * inv_phys - 1.0);  // 1 / (rho at full slide here - 1)
      const double t = std::min((rho - 1.0) * inv_span, 1.0);
      rho_curve = 1.0 + (rho - 1.0) * (rho_slide - 1.0) * inv_span;
      dx = (1 - t) * dx + t * s.slip_long * inv_phys;
      dy = (1 - t) * dy + t * s.tan_slip_angle * inv_phys;
      const double inv_dn = 1.0 / std::sqrt(dx * dx + dy * dy);
      dx *= inv_dn;
      dy *= inv_dn;
    }
    const double mu_lon = curves.lon.value(rho_curve);
    c.fx = -mu_lon * dx;
    c.fy = -(curves.lat_is_lon ? mu_lon : curves.lat.value(rho_curve)) * dy;
  }
  c.fx -= carcass_damper(curves, rx, s.carcass_damping * s.defl_rate_long);
  const double fade = std::max(0.0, 1.0 - s.ref_speed * (1.0 / kLowSpeed_mps));
  if (fade > 0) {
    // Critical-ish damping of the body mass (fz / g per unit load) on the tyre's standstill spring.
    const double rate_x = s.standstill_long >= 0 ? s.standstill_long
                                                 : standstill_stiffness_long(curves, relaxation_long_m, gravity);
    const double ky = curves.lat.initial_slope() / (lat_peak * relaxation_lat_m);
    c.fx -= fade * 2.0 * kLowSpeedDampingRatio * rate_x * s.slip_vel_long;
    c.fy -= fade * 2.0 * kLowSpeedDampingRatio * std::sqrt(ky / gravity) * s.slip_vel_lat;
  }
  // Never more than the peak-friction ellipse.
  if (f.mu_long_peak <= 0) c.fx = 0;
  if (f.mu_lat_peak <= 0) c.fy = 0;
  const double ex = c.fx * curves.inv_mu_long_peak, ey = c.fy * curves.inv_mu_lat_peak;
  const double e = ex * ex + ey * ey;
  if (e > 1.0) {
    const double k = 1.0 / std::sqrt(e);
    c.fx *= k;
    c.fy *= k;
  }
  return c;
}

TyreLongRates tyre_long_rates(const TyreCurves& curves, const TyreSlip& s, double lat_peak) {
  TyreLongRates r;
  const double rho_slide = curves.lon.rho_slide, slope0 = curves.lon.initial_slope();
  const double rx = s.slip_long * rho_slide, ry = s.tan_slip_angle / lat_peak;
  const double rho2 = rx * rx + ry * ry;
  if (rho2 >= 1.0 || s.ref_speed < kLowSpeed_mps || !(slope0 > 0) || curves.friction.mu_long_peak <= 0) return r;
  // f_x = -mu(rho) rx / rho below the peak: d f_x / d rx = -(mu' (rx/rho)^2 + mu / rho (ry/rho)^2).
  double d_rx = slope0;
  if (rho2 > 1e-24) {
    const double rho = std::sqrt(rho2), cx = rx * rx / rho2;
    d_rx = curves.lon.slope(rho) * cx + curves.lon.value(rho) / rho * (1.0 - cx);
  }
  r.per_slip = -d_rx * rho_slide;
  // The damper's share goes through the rising branch at the fore-aft slip: c u' mu'(rx) / mu'(0).
  r.per_defl_rate = -s.carcass_damping * curves.lon.slope(rx) / slope0;
  return r;
}

}  // namespace crashsim
