// How far a run is from each evidence item (docs/reconstruction.md lists the definitions).
#include <algorithm>
#include <cmath>
#include <limits>

#include "crashsim/reconstruct.h"

namespace crashsim {
namespace {

double wrap(double a) { return std::remainder(a, 2 * kPi); }

Vec2 nearest_on_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double len2 = d.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
  return a + t * d;
}

// The nearest point to p of a polyline broken into pieces (each a run of consecutive points).
Vec2 nearest_on(const std::vector<std::vector<Vec2>>& pieces, const Vec2& p) {
  Vec2 best = p;
  double best_d = std::numeric_limits<double>::infinity();
  for (const auto& piece : pieces)
    for (size_t i = 0; i < piece.size(); ++i) {
      const Vec2 q = nearest_on_segment(p, piece[i], piece[i + 1 < piece.size() ? i + 1 : i]);
      if ((q - p).norm() < best_d) best_d = (q - p).norm(), best = q;
    }
  return best;
}

// The first collision of vehicle k (with `other`, or with any vehicle when other < 0); null when none.
const Collision* first_collision(const Results& run, int k, int other) {
  for (const Collision& c : run.collisions) {
    const bool mine = c.vehicles[0] == k || c.vehicles[1] == k;
    const bool theirs = other < 0 || c.vehicles[0] == other || c.vehicles[1] == other;
    if (mine && theirs) return &c;  // time order
  }
  return nullptr;
}

// The time of a named event of vehicle k, or a negative value when the run has none. `impact` is the first
// impact of either sort: on a rail or with another vehicle.
double event_time(const Results& run, int k, const std::string& event) {
  const VehicleResults& r = run.vehicles[size_t(k)];
  if (event == "start") return 0.0;
  if (event == "brake_on") return r.totals.brake_on_t_s;
  // The case format's words (parse_study.cpp) for the events evidence may name.
  const EventKind kind = event == "first_lock" ? EventKind::first_lock
                         : event == "abs_start" ? EventKind::abs_start
                         : event == "rest"      ? EventKind::rest
                                                : EventKind::impact_start;  // "impact"
  double t = -1.0;
  for (const Event& e : r.events)
    if (e.kind == kind) {
      t = e.t_s;
      break;
    }
  if (event == "impact")
    if (const Collision* c = first_collision(run, k, -1)) t = t < 0 ? c->t_s : std::min(t, c->t_s);
  return t;
}

void penalise_missing(EvidenceResidual& out) {
  out.found = false;
  out.normalised = std::hypot(out.normalised, kMissingPenalty);
}

// The sample at `t_s` after the item's event; flags the item when the event or the time is missing.
Sample timed_sample(const Evidence& e, const Results& run, EvidenceResidual& out) {
  const VehicleResults& r = run.vehicles[size_t(e.vehicle_index)];
  const double t0 = event_time(run, e.vehicle_index, e.event);
  const double t = std::max(t0, 0.0) + e.t_s;
  if (t0 < 0 || t < 0 || t > r.samples.back().t_s + 1e-9  /* the run's end */) out.found = false;
  return interpolate(r.samples, t);
}

bool at_rest(const VehicleResults& r) {
  return std::any_of(r.events.begin(), r.events.end(), [](const Event& e) { return e.kind == EventKind::rest; });
}

void rest_residual(const Evidence& e, const VehicleResults& r, EvidenceResidual& out) {
  const Sample& s = r.samples.back();
  const Vec2 sim(s.x_m, s.y_m);
  out.simulated_m = {sim};
  out.simulated_heading_rad = s.yaw_rad;
  out.residual = (sim - e.point_m).norm();
  double n2 = std::pow(out.residual / e.tolerance_m, 2);
  if (e.has_heading) {
    out.heading_residual_rad = wrap(s.yaw_rad - e.heading_rad);
    n2 += std::pow(out.heading_residual_rad / e.tolerance_rad, 2);
  }
  out.normalised = std::sqrt(n2);
  if (!at_rest(r)) penalise_missing(out);
}

// The wheel's marks of this kind as pieces of its contact-point path, in time order.
std::vector<std::vector<Vec2>> mark_pieces(const VehicleResults& r, int wheel, MarkKind kind) {
  std::vector<std::vector<Vec2>> pieces;
  bool open = false;
  for (const Sample& s : r.samples) {
    const WheelSample& w = s.w[wheel];
    if (!lays_mark(w, kind)) {
      open = false;
      continue;
    }
    if (!open) pieces.emplace_back();
    pieces.back().emplace_back(w.x_m, w.y_m);
    open = true;
  }
  return pieces;
}

// The first and last points are the mark's ends (where it begins and stops), matched to the simulated mark's
// ends; points between lie on it anywhere. A missing mark: distance to the wheel's track plus the mark's length.
void mark_residual(const Evidence& e, const VehicleResults& r, EvidenceResidual& out) {
  const auto pieces = mark_pieces(r, e.wheel, e.mark);
  const size_t n = e.points_m.size();
  std::vector<Vec2> sim(n);
  if (pieces.empty()) {
    std::vector<std::vector<Vec2>> track(1);
    for (const Sample& s : r.samples) track[0].emplace_back(s.w[e.wheel].x_m, s.w[e.wheel].y_m);
    double length = 0;
    for (size_t i = 1; i < n; ++i) length += (e.points_m[i] - e.points_m[i - 1]).norm();
    double sum2 = 0;
    for (size_t i = 0; i < n; ++i) {
      sim[i] = nearest_on(track, e.points_m[i]);
      sum2 += std::pow((sim[i] - e.points_m[i]).norm() + length, 2);
    }
    out.simulated_m = sim;
    out.residual = std::sqrt(sum2 / double(n));
    out.normalised = std::sqrt(sum2) / e.tolerance_m;
    penalise_missing(out);
    return;
  }
  double sum2 = 0;
  for (size_t i = 0; i < n; ++i) {
    if (n >= 2 && i == 0) sim[i] = pieces.front().front();
    else if (n >= 2 && i + 1 == n) sim[i] = pieces.back().back();
    else sim[i] = nearest_on(pieces, e.points_m[i]);
    sum2 += (sim[i] - e.points_m[i]).squaredNorm();
  }
  out.simulated_m = sim;
  out.residual = std::sqrt(sum2 / double(n));
  out.normalised = std::sqrt(sum2) / e.tolerance_m;
}

void position_residual(const Evidence& e, const Results& r, EvidenceResidual& out) {
  const Sample s = timed_sample(e, r, out);
  out.simulated_m = {Vec2(s.x_m, s.y_m)};
  out.residual = (out.simulated_m[0] - e.point_m).norm();
  out.normalised = out.residual / e.tolerance_m;
  if (!out.found) penalise_missing(out);
}

void speed_residual(const Evidence& e, const Results& r, EvidenceResidual& out) {
  const Sample s = timed_sample(e, r, out);
  out.simulated_m = {Vec2(s.x_m, s.y_m)};
  out.simulated_speed_mps = s.speed_mps;
  out.residual = s.speed_mps - e.speed_mps;
  out.normalised = std::abs(out.residual) / e.tolerance_mps;
  if (!out.found) penalise_missing(out);
}

// Where the body first touched the rail: the contour vertex nearest the rail at the impact's start, projected
// onto the rail's line.
Vec2 impact_point(const Model& m, const VehicleParams& vehicle, const VehicleResults& r, const Impact& im) {
  const Sample s = interpolate(r.samples, im.t_start_s);
  const double c = std::cos(s.yaw_rad), sn = std::sin(s.yaw_rad);
  std::vector<std::vector<Vec2>> rail(1);
  for (const Vec3& p : m.guardrails[im.rail].nodes_m) rail[0].push_back(p.head<2>());
  Vec2 best(s.x_m, s.y_m);
  double best_d = std::numeric_limits<double>::infinity();
  for (const Vec2& b : vehicle.contour_m) {
    const Vec2 w(s.x_m + c * b.x() - sn * b.y(), s.y_m + sn * b.x() + c * b.y());
    const Vec2 q = nearest_on(rail, w);
    if ((q - w).norm() < best_d) best_d = (q - w).norm(), best = q;
  }
  return best;
}

// The struck thing's point: the rail contact point (a rail named, or a rail hit before any vehicle), else the
// collision's impulse-weighted point (another vehicle named, or the vehicle's first collision).
void impact_residual(const Evidence& e, const Model& m, const Results& run, EvidenceResidual& out) {
  const size_t k = size_t(e.vehicle_index);
  const VehicleResults& r = run.vehicles[k];
  const Impact* rail = nullptr;
  if (e.other_index < 0)
    for (const Impact& im : r.impacts)
      if (!rail && (e.guardrail < 0 || im.rail == e.guardrail)) rail = &im;
  const Collision* hit = e.guardrail >= 0 ? nullptr : first_collision(run, e.vehicle_index, e.other_index);
  if (rail && hit && e.other_index < 0 && hit->t_s < rail->t_start_s) rail = nullptr;  // the vehicle came first
  if (rail) {
    out.simulated_m = {impact_point(m, m.vehicles[k].vehicle_model.params, r, *rail)};
  } else if (hit) {
    out.simulated_m = {hit->point_m};
  } else {
    std::vector<std::vector<Vec2>> path(1);
    for (const Sample& s : r.samples) path[0].emplace_back(s.x_m, s.y_m);
    out.simulated_m = {nearest_on(path, e.point_m)};
  }
  out.residual = (out.simulated_m[0] - e.point_m).norm();
  out.normalised = out.residual / e.tolerance_m;
  if (!rail && !hit) penalise_missing(out);
}

}  // namespace

bool lays_mark(const WheelSample& w, MarkKind kind) {
  if (!w.in_contact || w.fz_N <= 0) return false;
  const bool locked = std::abs(w.slip) > kLockedSlip;
  return kind == MarkKind::skid ? locked : !locked && std::abs(w.slip_angle_rad) > kYawMarkSlipAngle;
}

std::vector<EvidenceResidual> residuals(const std::vector<Evidence>& evidence, const Model& m, const Results& run) {
  std::vector<EvidenceResidual> out(evidence.size());
  for (size_t i = 0; i < evidence.size(); ++i) {
    const Evidence& e = evidence[i];
    const VehicleResults& r = run.vehicles.at(size_t(e.vehicle_index));  // the reader resolved the name
    if (r.samples.empty()) {
      penalise_missing(out[i]);
      continue;
    }
    switch (e.kind) {
      case EvidenceKind::rest: rest_residual(e, r, out[i]); break;
      case EvidenceKind::mark: mark_residual(e, r, out[i]); break;
      case EvidenceKind::position: position_residual(e, run, out[i]); break;
      case EvidenceKind::speed: speed_residual(e, run, out[i]); break;
      case EvidenceKind::impact: impact_residual(e, m, run, out[i]); break;
    }
  }
  return out;
}

double objective(const std::vector<EvidenceResidual>& res) {
  double sum = 0;
  for (const auto& r : res) sum += r.normalised * r.normalised;
  return sum;
}

}  // namespace crashsim
