// EN 1317 severity indices against hand computations (issue 6, validation 3).
#include <doctest/doctest.h>

#include <cmath>

#include "crashsim/guardrail.h"
#include "crashsim/severity.h"
#include "crashsim/types.h"

using namespace crashsim;

namespace {
constexpr double g = kGravity;
std::vector<double> pulse(double value, double duration_s, double total_s, double dt) {
  std::vector<double> x(static_cast<size_t>(std::lround(total_s / dt)), 0.0);
  for (size_t i = 0; i < x.size() && (i + 0.5) * dt < duration_s; ++i) x[i] = value;
  return x;
}
}  // namespace

TEST_CASE("ASI of a constant pulse longer than the 50 ms window") {
  const double dt = 1e-4;
  // 100 ms of (-10 g, 5 g, 3 g): every full window averages the pulse itself.
  const auto ax = pulse(-10 * g, 0.1, 0.3, dt), ay = pulse(5 * g, 0.1, 0.3, dt), az = pulse(3 * g, 0.1, 0.3, dt);
  const double hand = std::sqrt(std::pow(10.0 / 12, 2) + std::pow(5.0 / 9, 2) + std::pow(3.0 / 10, 2));  // 1.0460
  CHECK(asi(ax, ay, az, dt) == doctest::Approx(hand).epsilon(0.01));
}

TEST_CASE("ASI of a 25 ms pulse: the 50 ms average halves it") {
  const double dt = 1e-4;
  const auto ax = pulse(-12 * g, 0.025, 0.3, dt), zero = pulse(0, 0, 0.3, dt);
  CHECK(asi(ax, zero, zero, dt) == doctest::Approx(0.5).epsilon(0.01));
}

TEST_CASE("THIV of a step deceleration: head reaches 0.6 m at t = sqrt(1.2/a)") {
  const double dt = 1e-4, a = 10 * g;
  const auto ax = pulse(-a, 1.0, 1.0, dt), zero = pulse(0, 0, 1.0, dt);
  const ThivResult r = thiv(ax, zero, zero, dt);
  CHECK(r.contact_in_series);
  CHECK(r.t_contact_s == doctest::Approx(std::sqrt(1.2 / a)).epsilon(0.01));  // 0.1106 s
  CHECK(r.thiv_mps == doctest::Approx(std::sqrt(1.2 * a)).epsilon(0.01));     // 10.85 m/s = 39.1 km/h
  // PHD: the deceleration goes on after head contact.
  CHECK(phd_mps2(ax, zero, dt, r.t_contact_s) / kGravity == doctest::Approx(10.0).epsilon(0.01));
}

TEST_CASE("THIV of a lateral step: 0.3 m at t = sqrt(0.6/a)") {
  const double dt = 1e-4, a = 8 * g;
  const auto ay = pulse(a, 1.0, 1.0, dt), zero = pulse(0, 0, 1.0, dt);
  const ThivResult r = thiv(zero, ay, zero, dt);
  CHECK(r.thiv_mps == doctest::Approx(std::sqrt(0.6 * a)).epsilon(0.01));
}

TEST_CASE("THIV when the pulse ends before head contact: the head keeps the full velocity change") {
  const double dt = 1e-4, a = 10 * g, tau = 0.05;  // a tau^2 / 2 = 0.12 m < 0.6 m
  const auto ax = pulse(-a, tau, 0.12, dt), zero = pulse(0, 0, 0.12, dt);  // contact at 0.148 s
  const ThivResult r = thiv(ax, zero, zero, dt);
  CHECK(r.thiv_mps == doctest::Approx(a * tau).epsilon(0.01));  // 4.90 m/s = 17.7 km/h
  // Contact at tau + (0.6 - a tau^2/2) / (a tau), after the series: extrapolated, PHD then 0.
  CHECK(r.t_contact_s == doctest::Approx(tau + (0.6 - a * tau * tau / 2) / (a * tau)).epsilon(0.01));
  CHECK_FALSE(r.contact_in_series);
  CHECK(phd_mps2(ax, zero, dt, r.t_contact_s) == 0.0);
}

TEST_CASE("THIV with the vehicle yawing and not decelerating: the frame turns under the head") {
  // Pure yaw at rate w about the CG, head at the CG: in the vehicle frame the head stays at the CG,
  // so it never reaches the flail-space boundary.
  const double dt = 1e-4;
  const auto zero = pulse(0, 0, 0.5, dt), w = pulse(2.0, 0.5, 0.5, dt);
  CHECK(thiv(zero, zero, w, dt).thiv_mps == 0.0);
  // Head 0.5 m ahead of the CG: it flies straight while the vehicle turns; relative speed w*0.5 at first.
  ThivParams p;
  p.head_x_m = 0.5;
  const ThivResult r = thiv(zero, zero, w, dt, p);
  // In the vehicle frame the head lags on a circle: x = 0.5 cos(wt), y = -0.5 sin(wt). |y| = 0.3 when
  // sin(wt) = 0.6; its speed relative to the vehicle is 0.5 w throughout.
  CHECK(r.t_contact_s == doctest::Approx(std::asin(0.6) / 2.0).epsilon(0.01));
  CHECK(r.thiv_mps == doctest::Approx(0.5 * 2.0).epsilon(0.01));
}

TEST_CASE("severity classes and exit box of EN 1317-2") {
  CHECK(severity_class(0.9, 30 * kKmh) == "A");
  CHECK(severity_class(1.0, 33 * kKmh) == "A");
  CHECK(severity_class(1.2, 20 * kKmh) == "B");
  CHECK(severity_class(1.9, 20 * kKmh) == "C");
  CHECK(severity_class(1.95, 20 * kKmh) == "none");
  CHECK(severity_class(0.5, 34 * kKmh) == "none");
  CHECK(exit_box_width_m(exit_box(true), 4.0, 1.6) == doctest::Approx(2.2 + 1.6 + 0.64));
  CHECK(exit_box(false).b_m == 20.0);
}

TEST_CASE("impact monitor on a synthetic record: times, force, and the pulse's ASI") {
  const Guardrail rail{"r", {{0, 5, 0}, {100, 5, 0}}, 0.8, 1e6, 0, 0.3, 0.2};
  ImpactMonitor m({rail}, 4.0, 1.7);
  const double dt = 1e-3, v = 20;
  for (int i = 0; i < 2000; ++i) {
    const double t = i * dt;
    const bool contact = t >= 0.5 && t < 0.6;  // 100 ms of contact, -6 g lateral
    m.record(t, Vec3(v * t, 3, 0.55), Vec3(v * std::cos(0.2), v * std::sin(0.2), 0), 0.2,
             Vec3(0, contact ? -6 * g : 0, 0), 0, contact ? 5e4 : 0, contact ? 0.05 : 0);
  }
  const auto im = m.finish();
  REQUIRE(im.size() == 1);
  CHECK(im[0].t_start_s == doctest::Approx(0.5));
  CHECK(im[0].t_end_s == doctest::Approx(0.599));
  CHECK(im[0].max_force_N == doctest::Approx(5e4));
  CHECK(im[0].max_penetration_m == doctest::Approx(0.05));
  CHECK(im[0].speed_mps == doctest::Approx(20));
  CHECK(im[0].angle_rad == doctest::Approx(0.2));
  CHECK(im[0].asi == doctest::Approx(6.0 / 9.0).epsilon(0.01));
  // Lateral step of 6 g for 0.1 s: head reaches 0.3 m at sqrt(0.6/a) = 0.101 s > 0.1 s, so it carries
  // the whole 5.88 m/s velocity change: THIV = 21.2 km/h.
  CHECK(im[0].thiv_mps == doctest::Approx(6 * g * 0.1).epsilon(0.01));
  CHECK(im[0].severity_class == "A");
}

TEST_CASE("impact monitor: a secondary impact after a gap is a second impact, a short gap is the same one") {
  const Guardrail rail{"r", {{0, 5, 0}, {100, 5, 0}}, 0.8, 1e6, 0, 0.3, 0.2};
  for (double gap : {0.1, 0.5}) {
    CAPTURE(gap);
    ImpactMonitor m({rail}, 4.0, 1.7);
    const double dt = 1e-3;
    for (int i = 0; i < 3000; ++i) {
      const double t = i * dt;
      const bool contact = (t >= 0.5 && t < 0.6) || (t >= 0.6 + gap && t < 0.65 + gap);
      m.record(t, Vec3(20 * t, 3, 0.55), Vec3(20, 0.5, 0), 0, Vec3(0, contact ? -3 * g : 0, 0), 0,
               contact ? 1e4 : 0, contact ? 0.01 : 0);
    }
    CHECK(m.finish().size() == (gap < ImpactMonitor::kMergeGap ? 1u : 2u));
  }
}
