// EN 1317-1 indices on sampled series. Equations and hand checks: docs/guardrails.md.
#include "crashsim/severity.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "crashsim/types.h"

namespace crashsim {

namespace {

int window_samples(double window_s, double dt) { return std::max(1, static_cast<int>(std::lround(window_s / dt))); }

// Mean of x over samples [i, i+n), samples outside the series counting as zero; prefix holds partial sums.
double window_mean(const std::vector<double>& prefix, int i, int n) {
  const int size = static_cast<int>(prefix.size()) - 1;
  const int lo = std::clamp(i, 0, size), hi = std::clamp(i + n, 0, size);
  return (prefix[hi] - prefix[lo]) / n;
}

std::vector<double> prefix_sum(const std::vector<double>& x) {
  std::vector<double> s(x.size() + 1, 0.0);
  for (size_t i = 0; i < x.size(); ++i) s[i + 1] = s[i] + x[i];
  return s;
}

struct HeadState {
  double psi = 0;
  Vec2 u{0, 0};  // change of vehicle velocity since the first sample, ground frame
  Vec2 d{0, 0};  // head minus CG, ground frame
};

// Head relative to the vehicle, vehicle frame.
Vec2 to_vehicle(double psi, const Vec2& g) {
  const double c = std::cos(psi), s = std::sin(psi);
  return {c * g.x() + s * g.y(), -s * g.x() + c * g.y()};
}

// d/dt of to_vehicle(psi, d): rotation of the frame plus the relative ground velocity -u.
Vec2 relative_velocity(const HeadState& h, double yaw_rate) {
  const double c = std::cos(h.psi), s = std::sin(h.psi);
  const Vec2 turn(-s * h.d.x() + c * h.d.y(), -c * h.d.x() - s * h.d.y());
  return to_vehicle(h.psi, -h.u) + yaw_rate * turn;
}

}  // namespace

double asi(const std::vector<double>& ax, const std::vector<double>& ay, const std::vector<double>& az, double dt) {
  const int n = window_samples(0.05, dt);
  const auto px = prefix_sum(ax), py = prefix_sum(ay), pz = prefix_sum(az);
  const int size = static_cast<int>(ax.size());
  double best = 0.0;
  for (int i = 1 - n; i < size; ++i) {
    const double x = window_mean(px, i, n) / (12.0 * kGravity);
    const double y = window_mean(py, i, n) / (9.0 * kGravity);
    const double z = window_mean(pz, i, n) / (10.0 * kGravity);
    best = std::max(best, std::sqrt(x * x + y * y + z * z));
  }
  return best;
}

ThivResult thiv(const std::vector<double>& ax, const std::vector<double>& ay, const std::vector<double>& yaw_rate,
                double dt, const ThivParams& p) {
  const Vec2 head0(p.head_x_m, p.head_y_m);
  // Distance past the flail-space boundary (>= 0: head contact).
  const auto outside = [&](const HeadState& h) {
    const Vec2 r = to_vehicle(h.psi, h.d) - head0;
    return std::max(r.x() - p.flail_forward_m, std::abs(r.y()) - p.flail_lateral_m);
  };
  HeadState h;
  h.d = head0;
  const int size = static_cast<int>(ax.size());
  for (int i = 0; i < size; ++i) {
    const double c = std::cos(h.psi), s = std::sin(h.psi);
    const Vec2 a(c * ax[i] - s * ay[i], s * ax[i] + c * ay[i]);
    const auto advance = [&](double tau) {
      HeadState g = h;
      g.psi += yaw_rate[i] * tau;
      g.u += a * tau;
      g.d -= h.u * tau + 0.5 * a * tau * tau;
      return g;
    };
    const HeadState next = advance(dt);
    if (outside(next) >= 0.0) {
      double lo = 0.0, hi = dt;  // bisect the crossing inside the step
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (outside(advance(mid)) >= 0.0 ? hi : lo) = mid;
      }
      return {relative_velocity(advance(hi), yaw_rate[i]).norm(), i * dt + hi, true};
    }
    h = next;
  }
  // Still inside: the vehicle moves uniformly from here, the head closes in a straight line.
  const Vec2 r = to_vehicle(h.psi, h.d) - head0, v = to_vehicle(h.psi, -h.u);
  double tau = std::numeric_limits<double>::infinity();
  if (v.x() > 0.0) tau = std::min(tau, (p.flail_forward_m - r.x()) / v.x());
  if (v.y() > 0.0) tau = std::min(tau, (p.flail_lateral_m - r.y()) / v.y());
  if (v.y() < 0.0) tau = std::min(tau, (-p.flail_lateral_m - r.y()) / v.y());
  if (!std::isfinite(tau)) return {0.0, size * dt, false};
  return {v.norm(), size * dt + tau, false};
}

double phd_mps2(const std::vector<double>& ax, const std::vector<double>& ay, double dt, double t_contact_s) {
  const int n = window_samples(0.01, dt);
  const auto px = prefix_sum(ax), py = prefix_sum(ay);
  const int size = static_cast<int>(ax.size());
  double best = 0.0;
  for (int i = std::max(0, static_cast<int>(std::ceil(t_contact_s / dt - 1e-9))); i < size; ++i)
    best = std::max(best, std::hypot(window_mean(px, i, n), window_mean(py, i, n)));
  return best;
}

std::string severity_class(double asi_value, double thiv_mps) {
  if (thiv_mps > 33.0 * kKmh) return "none";
  if (asi_value <= 1.0) return "A";
  if (asi_value <= 1.4) return "B";
  if (asi_value <= 1.9) return "C";
  return "none";
}

ExitBox exit_box(bool car) { return car ? ExitBox{2.2, 10.0} : ExitBox{4.4, 20.0}; }

double exit_box_width_m(const ExitBox& box, double vehicle_length_m, double vehicle_width_m) {
  return box.a_m + vehicle_width_m + 0.16 * vehicle_length_m;
}

}  // namespace crashsim
