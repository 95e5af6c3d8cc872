// Groups the run's guardrail contacts into impacts and measures each by EN 1317 (docs/guardrails.md).
#include <algorithm>
#include <cmath>
#include <limits>

#include "crashsim/guardrail.h"
#include "crashsim/severity.h"

namespace crashsim {

namespace {

constexpr double kCarMaxLength = 6.0;  // m; longer vehicles get the EN 1317-2 exit box of buses and lorries

struct RailFrame {
  Vec2 point, tangent, normal;  // nearest rail point; unit tangent along travel; unit normal toward the vehicle
};

RailFrame nearest(const Guardrail& g, const Vec2& cg, const Vec2& vel) {
  RailFrame best{};
  double best_d = std::numeric_limits<double>::infinity();
  for (size_t j = 0; j + 1 < g.nodes_m.size(); ++j) {
    const Vec2 a = g.nodes_m[j].head<2>(), e = g.nodes_m[j + 1].head<2>() - a;
    const double u = std::clamp((cg - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
    const Vec2 q = a + u * e;
    const double d = (cg - q).norm();
    if (d < best_d) best_d = d, best = RailFrame{q, e.normalized(), Vec2(-e.y(), e.x()).normalized()};
  }
  if (best.tangent.dot(vel) < 0.0) best.tangent = -best.tangent;
  if (best.normal.dot(cg - best.point) < 0.0) best.normal = -best.normal;
  return best;
}

double rail_distance(const Guardrail& g, const Vec2& cg) {
  return (nearest(g, cg, Vec2(1, 0)).point - cg).norm();
}

}  // namespace

VehicleStart approach_start(const Guardrail& rail, double along_m, int side, double speed_mps, double angle_rad,
                            double run_up_m, double cg_to_face_m) {
  // Walk the polyline to the rail point and its tangent.
  Vec2 point = rail.nodes_m.front().head<2>(), tangent(1, 0);
  double left = along_m;
  for (size_t j = 0; j + 1 < rail.nodes_m.size(); ++j) {
    const Vec2 a = rail.nodes_m[j].head<2>(), e = rail.nodes_m[j + 1].head<2>() - a;
    tangent = e.normalized();
    point = a + std::min(left, e.norm()) * tangent;
    if (left <= e.norm()) break;
    left -= e.norm();
  }
  const Vec2 normal = side * Vec2(-tangent.y(), tangent.x());  // toward the vehicle's side
  const Vec2 heading = std::cos(angle_rad) * tangent - std::sin(angle_rad) * normal;
  const Vec2 arrive = point + (rail.half_width_m + cg_to_face_m) * normal;
  const Vec2 start = arrive - run_up_m * heading;
  VehicleStart s;
  s.x_m = start.x();
  s.y_m = start.y();
  s.heading_rad = std::atan2(heading.y(), heading.x());
  s.speed_mps = speed_mps;
  return s;
}

ImpactMonitor::ImpactMonitor(const std::vector<Guardrail>& rails, double vehicle_length_m, double vehicle_width_m)
    : rails_(rails), length_(vehicle_length_m), width_(vehicle_width_m) {}

void ImpactMonitor::record(double t, const Vec3& pos, const Vec3& vel, double yaw, const Vec3& accel_body,
                           double yaw_rate, double contact_force_N, double penetration_m) {
  if (started_ && dt_ == 0.0) dt_ = t - last_t_;
  started_ = true;
  last_t_ = t;
  if (contact_force_N > 0.0) last_contact_t_ = t;
  if (t - last_contact_t_ <= kKeep)
    steps_.push_back(Step{t, yaw, yaw_rate, contact_force_N, penetration_m, pos, vel, accel_body});
}

std::vector<Impact> ImpactMonitor::finish() const {
  std::vector<Impact> impacts;
  const int n = static_cast<int>(steps_.size());
  if (n == 0 || rails_.empty() || dt_ <= 0.0) return impacts;
  const double dt = dt_;

  // Contact episodes closer than kMergeGap form one impact: [first contact step, last contact step].
  std::vector<std::pair<int, int>> groups;
  for (int i = 0; i < n; ++i) {
    if (steps_[i].force <= 0.0) continue;
    if (groups.empty() || steps_[i].t - steps_[groups.back().second].t > kMergeGap)
      groups.emplace_back(i, i);
    else
      groups.back().second = i;
  }

  for (const auto& [i0, i1] : groups) {
    Impact im;
    const Step &s0 = steps_[i0], &s1 = steps_[i1];
    im.t_start_s = s0.t;
    im.t_end_s = s1.t;
    double best = std::numeric_limits<double>::infinity();
    for (int r = 0; r < static_cast<int>(rails_.size()); ++r) {
      const double d = rail_distance(rails_[r], s0.pos.head<2>());
      if (d < best) best = d, im.rail = r;
    }
    const Guardrail& g = rails_[im.rail];
    const Vec2 v0 = s0.vel.head<2>(), v1 = s1.vel.head<2>();
    const RailFrame in = nearest(g, s0.pos.head<2>(), v0), out = nearest(g, s1.pos.head<2>(), v1);
    im.speed_mps = v0.norm();
    im.angle_rad = std::atan2(-v0.dot(in.normal), v0.dot(in.tangent));
    im.exit_speed_mps = v1.norm();
    im.exit_angle_rad = std::atan2(v1.dot(out.normal), v1.dot(out.tangent));

    // Kept steps are contiguous from the first contact to kKeep > kAfterImpact after the last one.
    std::vector<double> ax, ay, az, yaw_rate;
    for (int i = i0; i < n && steps_[i].t <= s1.t + kAfterImpact + 0.5 * dt; ++i) {
      const Step& s = steps_[i];
      if (i <= i1) {
        im.max_force_N = std::max(im.max_force_N, s.force);
        im.max_penetration_m = std::max(im.max_penetration_m, s.penetration);
      }
      ax.push_back(s.accel.x());
      ay.push_back(s.accel.y());
      az.push_back(s.accel.z());
      yaw_rate.push_back(s.yaw_rate);
    }
    im.asi = asi(ax, ay, az, dt);
    const ThivResult head = thiv(ax, ay, yaw_rate, dt);
    im.thiv_mps = head.thiv_mps;
    im.phd_mps2 = phd_mps2(ax, ay, dt, head.t_contact_s);
    im.severity_class = severity_class(im.asi, im.thiv_mps);

    // Exit box: footprint corners (proxy for the wheel tracks) within the box for B along the rail.
    const ExitBox box = exit_box(length_ <= kCarMaxLength);
    const double limit = exit_box_width_m(box, length_, width_);
    for (int i = i1; i < n && steps_[i].t - s1.t <= kKeep; ++i) {
      const Step& s = steps_[i];
      if ((s.pos.head<2>() - out.point).dot(out.tangent) - 0.5 * length_ > box.b_m) break;
      const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
      for (double fx : {-0.5 * length_, 0.5 * length_})
        for (double fy : {-0.5 * width_, 0.5 * width_}) {
          const Vec2 corner = s.pos.head<2>() + Vec2(c * fx - sn * fy, sn * fx + c * fy);
          const Vec2 rel = corner - out.point;
          if (rel.dot(out.tangent) <= box.b_m && rel.dot(out.normal) - g.half_width_m > limit)
            im.in_exit_box = false;
        }
    }
    impacts.push_back(im);
  }
  return impacts;
}

}  // namespace crashsim
