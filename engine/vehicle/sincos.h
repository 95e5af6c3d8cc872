// Sine and cosine of one angle together, in plain double arithmetic: the same bits on every x86-64 CPU (glibc
// picks FMA or non-FMA code paths at run time, so std::sin can differ between machines running one binary) in
// about a third of the library pair's instructions. Method of fdlibm (Sun, 1993): reduction by a three-part pi/2
// (Cody-Waite) for |x| < 2^19 pi/2, then minimax polynomials on [-pi/4, pi/4], within 1 ulp. Larger |x| (no
// vehicle turns that far) falls back to the library.
#pragma once
#include <cmath>

namespace crashsim {

struct SinCos {
  double s, c;
};

namespace sincos_detail {
// pi/2 = p1 + p2 + p3 + p3t; p1 and p2 have 33 significant bits, so n * p1 and n * p2 are exact for n < 2^20.
constexpr double kInvPio2 = 6.36619772367581382433e-01;
constexpr double kP1 = 1.57079632673412561417e+00, kP1t = 6.07710050650619224932e-11;
constexpr double kP2 = 6.07710050630396597660e-11, kP2t = 2.02226624879595063154e-21;
constexpr double kP3 = 2.02226624871116645580e-21, kP3t = 8.47842766036889956997e-32;

// sin(x + y) and cos(x + y) for |x| <= pi/4, |y| <= ulp(x) / 2.
inline double kernel_sin(double x, double y) {
  const double z = x * x, w = z * z, v = z * x;
  const double r = 8.33333333332248946124e-03 + z * (-1.98412698298579493134e-04 + z * 2.75573137070700676789e-06) +
                   z * w * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10);
  return x - ((z * (0.5 * y - v * r) - y) - v * -1.66666666666666324348e-01);
}
inline double kernel_cos(double x, double y) {
  const double z = x * x, w = z * z;
  const double r = z * (4.16666666666666019037e-02 + z * (-1.38888888888741095749e-03 + z * 2.48015872894767294178e-05)) +
                   w * w * (-2.75573143513906633035e-07 + z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11));
  const double hz = 0.5 * z, one_minus = 1.0 - hz;
  return one_minus + (((1.0 - one_minus) - hz) + (z * r - x * y));
}
}  // namespace sincos_detail

inline SinCos sin_cos(double x) {
  using namespace sincos_detail;
  if (std::abs(x) <= 0.7853981633974483) return {kernel_sin(x, 0.0), kernel_cos(x, 0.0)};
  if (!(std::abs(x) < 823549.6653753485)) return {std::sin(x), std::cos(x)};  // 2^19 pi/2; also NaN and inf
  const double fn = std::nearbyint(x * kInvPio2);
  const long n = static_cast<long>(fn);
  // x - n pi/2 as y0 + y1, adding terms of pi/2 while the subtraction cancels bits (fdlibm's medium range).
  double r = x - fn * kP1, w = fn * kP1t, y0 = r - w;
  const auto cancelled = [&](int bits) { return std::ilogb(x) - std::ilogb(y0) > bits; };
  const auto next_term = [&](double p, double p_tail) {
    const double t = r;
    w = fn * p;
    r = t - w;
    w = fn * p_tail - ((t - r) - w);
    y0 = r - w;
  };
  if (cancelled(16)) {
    next_term(kP2, kP2t);
    if (cancelled(49)) next_term(kP3, kP3t);
  }
  const double y1 = (r - y0) - w;
  const double s = kernel_sin(y0, y1), c = kernel_cos(y0, y1);
  switch (n & 3) {
    case 0: return {s, c};
    case 1: return {c, -s};
    case 2: return {-s, -c};
    default: return {-c, s};
  }
}

}  // namespace crashsim
