#include "crashsim/driver.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace crashsim {
namespace {

// Below this demand the speed holder only lifts off (engine braking); the brake pedal takes the rest.
constexpr double kBrakeDeadband = 0.1;
// Below this speed the integral rests (yaw rate / speed is noise).
constexpr double kIntegralSpeed_mps = 2.0;
// Local search window around the last segment (path points are about 1 m apart; a step moves a few cm).
constexpr int kSearchBack = 20, kSearchAhead = 60;

struct Projection {
  int segment = 0;
  double s_m = 0;
};

Projection project(const DriverPath& path, const Vec2& p, int hint) {
  const int n = static_cast<int>(path.points_m.size()) - 1;
  const int lo = hint < 0 ? 0 : std::max(0, hint - kSearchBack);
  const int hi = hint < 0 ? n - 1 : std::min(n - 1, hint + kSearchAhead);
  Projection best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int i = lo; i <= hi; ++i) {
    const Vec2 a = path.points_m[i], d = path.points_m[i + 1] - a;
    const double len = path.s_m[i + 1] - path.s_m[i];
    const double u = std::clamp((p - a).dot(d) / (len * len), 0.0, 1.0);
    const double d2 = (a + u * d - p).squaredNorm();
    if (d2 < best_d2) best_d2 = d2, best = Projection{i, path.s_m[i] + u * len};
  }
  return best;
}

// The path point at arc length s, continued straight beyond either end.
Vec2 point_at(const DriverPath& path, double s, int from) {
  const int n = static_cast<int>(path.points_m.size()) - 1;
  int i = std::clamp(from, 0, n - 1);
  while (i < n - 1 && path.s_m[i + 1] < s) ++i;
  while (i > 0 && path.s_m[i] > s) --i;
  const Vec2 a = path.points_m[i], b = path.points_m[i + 1];
  return a + (b - a) * ((s - path.s_m[i]) / (path.s_m[i + 1] - path.s_m[i]));
}

// Below this speed the single-track model's 1/u terms are ill-conditioned: the driver plans as if at this speed.
constexpr double kModelSpeed_mps = 2.0;
// The preview's weight on each change of the road-wheel angle between its intervals: a change of 1 deg costs as much
// as a lateral deviation of 5.5 cm at one preview point (chosen on the ISO 3888-2 run and the 100 m curve,
// docs/driver.md: its square halved overdrives the saturating tyres, doubled lags the line).
constexpr double kSteeringWeight_m_per_rad = 3.16;
// The most the driver turns the front wheels beyond the front axle's direction of travel (its slip angle): more
// lock on sliding tyres gives no more force, and on an ice patch the plan and the integral would otherwise wind up
// 30 deg of lock that turns the car sharply when the tyres grip again (docs/driver.md). Not reached on dry roads
// in the driver tests.
constexpr double kMaxFrontSlip_rad = 8 * kPi / 180;

using Mat5 = Eigen::Matrix<double, 5, 5>;

// exp(M) by scaling and squaring of a Taylor series (fixed size: no allocation); M's norm is brought below 1/4,
// where 12 terms leave a truncation error below 1e-16 relative.
Mat5 expm(const Mat5& M) {
  const double norm = M.cwiseAbs().rowwise().sum().maxCoeff();
  const int squarings = norm > 0.25 ? static_cast<int>(std::ceil(std::log2(norm / 0.25))) : 0;
  const Mat5 X = M / std::ldexp(1.0, squarings);
  Mat5 term = Mat5::Identity(), sum = Mat5::Identity();
  for (int k = 1; k <= 12; ++k) term = term * X / k, sum += term;
  for (int k = 0; k < squarings; ++k) sum = sum * sum;
  return sum;
}

// The model over one preview interval h at forward speed u: x(t + h) = Phi x(t) + Gamma delta, state (lateral
// position, heading, lateral velocity, yaw rate) in the vehicle's frame of now, small angles.
struct Discrete {
  Eigen::Matrix4d phi;
  Eigen::Vector4d gamma;
};
Discrete discretize(const SingleTrack& m, double u, double h) {
  const double cf = m.front_N_per_rad, cr = m.rear_N_per_rad, a = m.a_m, b = m.b_m;
  Mat5 M = Mat5::Zero();
  M(0, 1) = u, M(0, 2) = 1;
  M(1, 3) = 1;
  M(2, 2) = -(cf + cr) / (m.mass_kg * u), M(2, 3) = (b * cr - a * cf) / (m.mass_kg * u) - u, M(2, 4) = cf / m.mass_kg;
  M(3, 2) = (b * cr - a * cf) / (m.yaw_inertia_kgm2 * u);
  M(3, 3) = -(a * a * cf + b * b * cr) / (m.yaw_inertia_kgm2 * u), M(3, 4) = a * cf / m.yaw_inertia_kgm2;
  const Mat5 E = expm(M * h);
  return Discrete{E.topLeftCorner<4, 4>(), E.block<4, 1>(0, 4)};
}

double forward_speed(const DriverView& v) {
  return std::cos(v.yaw_rad) * v.velocity_mps.x() + std::sin(v.yaw_rad) * v.velocity_mps.y();
}

double follow_path(const PathFollowing& f, const VehicleModel& vm, const DriverView& v, double dt, DriverState& s,
                   DriverScratch& k) {
  const VehicleParams& p = vm.params;
  const SingleTrack model = single_track(vm);
  // The road-wheel angle the plan starts from: the last command less the integral's share.
  const double now = s.steering_wheel_rad / p.steering_ratio - s.curvature_integral_rad;
  const double steer = preview_steer(f, model, v, now, k);
  const double u = std::max(forward_speed(v), kModelSpeed_mps);
  // The front axle's direction of travel: the road-wheel angle stays within kMaxFrontSlip_rad of it.
  const double lateral = -std::sin(v.yaw_rad) * v.velocity_mps.x() + std::cos(v.yaw_rad) * v.velocity_mps.y();
  const double beta_f = (lateral + model.a_m * v.yaw_rate_radps) / u;
  const double lo = beta_f - kMaxFrontSlip_rad, hi = beta_f + kMaxFrontSlip_rad;
  if (v.speed_mps > kIntegralSpeed_mps) {
    // The steer the model needs for the yaw rate the car has: the integral closes the gap to what is asked of it.
    const double model_steer = (model.wheelbase_m() + model.understeer_s2_per_m() * u * u) * v.yaw_rate_radps / u;
    const double limit = p.max_road_wheel_angle_rad;
    const double gap = steer - model_steer, total = steer + s.curvature_integral_rad;
    // Frozen while the slip limit holds the angle in the gap's direction (no wind-up on sliding tyres).
    if (!((total >= hi && gap > 0) || (total <= lo && gap < 0)))
      s.curvature_integral_rad = std::clamp(s.curvature_integral_rad + gap * dt / f.integral_time_s, -limit, limit);
  }
  const double wanted = std::clamp(steer + s.curvature_integral_rad, lo, hi) * p.steering_ratio;
  const double step = f.max_steering_rate_radps * dt;
  return s.steering_wheel_rad + std::clamp(wanted - s.steering_wheel_rad, -step, step);
}

// PI speed holder: the demand u splits into throttle and brake pedal.
void hold_speed(const SpeedHolding& h, const DriverView& v, double dt, DriverState& s, DriverCommand& c) {
  const double e = h.speed_mps.at(v.t_s) - v.speed_mps;
  const double u = h.gain_per_mps * e + s.speed_integral;
  // Integrate only while the demand is not saturated in the error's direction (no wind-up).
  if ((u < 1 || e < 0) && (u > -1 || e > 0))
    s.speed_integral = std::clamp(s.speed_integral + h.integral_gain_per_m * e * dt, -1.0, 1.0);
  c.throttle = std::clamp(u, 0.0, 1.0);
  c.pedal_force_N = u < -kBrakeDeadband ? h.full_pedal_force_N * std::min(1.0, (-u - kBrakeDeadband) /
                                                                                   (1 - kBrakeDeadband))
                                        : 0.0;
}

// The time a quantity q, linear between the previous step start (q0 at t0) and this one (q1 at t1), met `at`; t1 if
// there was no previous start on the other side.
double crossing_time(double t0, double q0, double t1, double q1, double at, bool crossed) {
  return crossed ? t0 + (t1 - t0) * (at - q0) / (q1 - q0) : t1;
}

// Sets the trigger and action times once the trigger fires; a position or a distance is met between two step starts,
// its time interpolated there.
void watch_trigger(const Reaction& r, const DriverView& v, DriverState& s) {
  if (s.trigger_t_s >= 0) return;
  const ReactionTrigger& tr = r.trigger;
  if (tr.kind == ReactionTrigger::Kind::time && v.t_s >= tr.t_s) {
    s.trigger_t_s = tr.t_s;
  } else if (tr.kind == ReactionTrigger::Kind::position && v.position_m.x() >= tr.x_m) {
    s.trigger_t_s = crossing_time(s.last_t_s, s.last_x_m, v.t_s, v.position_m.x(), tr.x_m, s.last_x_m < tr.x_m);
  } else if (tr.kind == ReactionTrigger::Kind::proximity && tr.vehicle < v.vehicles) {
    const double distance = (v.vehicle_positions_m[tr.vehicle] - v.position_m).norm();
    if (distance <= tr.within_m)
      s.trigger_t_s = crossing_time(s.last_t_s, s.last_distance_m, v.t_s, distance, tr.within_m,
                                    s.last_distance_m > tr.within_m);
    s.last_distance_m = distance;
  }
  if (s.trigger_t_s >= 0) s.action_t_s = s.trigger_t_s + r.reaction_time_s;
}

}  // namespace

DriverPath make_path(std::vector<Vec2> points) {
  DriverPath p;
  for (const Vec2& q : points)
    if (p.points_m.empty() || (q - p.points_m.back()).norm() > 1e-9) {
      p.s_m.push_back(p.points_m.empty() ? 0.0 : p.s_m.back() + (q - p.points_m.back()).norm());
      p.points_m.push_back(q);
    }
  return p;
}

double SingleTrack::understeer_s2_per_m() const {
  return mass_kg / wheelbase_m() * (b_m / front_N_per_rad - a_m / rear_N_per_rad);
}

SingleTrack single_track(const VehicleModel& vm) {
  const VehicleParams& p = vm.params;
  const VehicleDerived& d = vm.derived;
  SingleTrack m;
  m.mass_kg = p.total_mass_kg();
  // The axles and wheel nodes turn with the body: their second moment about the CG's vertical adds to the yaw inertia.
  m.yaw_inertia_kgm2 = p.body_inertia_kgm2.z() + d.J_s(0, 0) + d.J_s(1, 1);
  m.a_m = p.cg_to_front_axle_m, m.b_m = p.cg_to_rear_axle_m;
  const double L = m.wheelbase_m();
  // Two tyres per axle at the static load; the tyre model's cornering stiffness per load at that load.
  const auto axle = [&](double share) {
    const double fz = 0.5 * m.mass_kg * d.g * share;
    return 2 * fz * cornering_stiffness_per_load(p.cornering_stiffness_per_load, p.load_sensitivity, fz, d.fz_nominal);
  };
  m.front_N_per_rad = axle(m.b_m / L), m.rear_N_per_rad = axle(m.a_m / L);
  return m;
}

double preview_steer(const PathFollowing& f, const SingleTrack& model, const DriverView& v, double road_wheel_rad,
                     DriverScratch& k) {
  constexpr int N = kPreviewPoints;
  using VecN = Eigen::Matrix<double, N, 1>;
  using MatN = Eigen::Matrix<double, N, N>;
  const Projection pr = project(f.path, v.position_m, k.path_segment);
  k.path_segment = pr.segment;
  const double u = std::max(forward_speed(v), kModelSpeed_mps);
  const double h = f.preview_time_s / N;
  const Discrete sys = discretize(model, u, h);
  const double c = std::cos(v.yaw_rad), sn = std::sin(v.yaw_rad);
  // e: the path's lateral position at the preview points (vehicle frame of now) less the model's free response
  // (angle 0 from now); p[m]: lateral position m + 1 intervals after a unit angle held over one interval. The model is
  // time-invariant, so the response at point i to the angle of interval j is p[i - j] (lower-triangular Toeplitz G).
  Eigen::Vector4d free(0, 0, -sn * v.velocity_mps.x() + c * v.velocity_mps.y(), v.yaw_rate_radps), pulse = sys.gamma;
  VecN e, p;
  for (int i = 0; i < N; ++i) {
    free = sys.phi * free;
    const Vec2 d = point_at(f.path, pr.s_m + u * h * (i + 1), pr.segment) - v.position_m;
    e(i) = -sn * d.x() + c * d.y() - free(0);
    p(i) = pulse(0);
    pulse = sys.phi * pulse;
  }
  MatN G = MatN::Zero(), D = MatN::Identity();
  for (int i = 0; i < N; ++i)
    for (int j = 0; j <= i; ++j) G(i, j) = p(i - j);
  for (int j = 1; j < N; ++j) D(j, j - 1) = -1;  // angle changes, the first from the angle now
  // min |G delta - e|^2 + w^2 |D delta - delta_now e_0|^2 over the angles of the N intervals.
  const double w2 = kSteeringWeight_m_per_rad * kSteeringWeight_m_per_rad;
  VecN rhs = G.transpose() * e;
  rhs(0) += w2 * road_wheel_rad;
  const MatN H = G.transpose() * G + w2 * D.transpose() * D;
  return H.ldlt().solve(rhs)(0);
}

double level_road_throttle(const VehicleParams& p, const VehicleEnv& env, double v, int gear) {
  const PowertrainParams& pt = p.powertrain;
  if (!pt.present() || gear < 1 || v <= 0) return 0.0;
  const double load_N = p.total_mass_kg() * env.gravity_mps2 * p.rolling_resistance +
                        0.5 * env.air_density_kg_m3 * p.drag_area_m2 * v * v;
  const double ratio = pt.gear_ratios[gear - 1] * pt.final_drive_ratio;
  const double w_e = std::max(pt.launch_radps, ratio * v / p.wheel_radius_m);
  const double t_e = load_N * p.wheel_radius_m / (ratio * pt.efficiency);
  // t_e = u T_full - (1 - u) T_friction
  const double full = pt.full_load_Nm(w_e), friction = pt.friction_Nm(w_e);
  return std::clamp((t_e + friction) / (full + friction), 0.0, 1.0);
}

void driver_init(const Driver& d, const DriverView& start, DriverState& s) {
  s = DriverState{};
  s.steering_wheel_rad = d.steering_wheel_rad.at(start.t_s);
  s.last_t_s = start.t_s, s.last_x_m = start.position_m.x();
}

DriverCommand driver_step(const Driver& d, const VehicleModel& vm, const DriverView& v, double dt, DriverState& s,
                          DriverScratch& k) {
  DriverCommand c;
  c.engaged = d.drives();
  if (d.reaction) watch_trigger(*d.reaction, v, s);
  auto acting_at = [&](double t) { return d.reaction && s.action_t_s >= 0 && t >= s.action_t_s; };
  const bool acting = acting_at(v.t_s);
  // A scheduled steer or throttle is held over the step at its value at mid-step (the step's start lagged it by
  // dt / 2, a first-order error; the midpoint's is second order); the path follower and the speed holder are
  // controllers sampling at the step's start.
  const double mid = v.t_s + 0.5 * dt;
  if (acting) {
    c.pedal_force_N = d.reaction->pedal_force_N.at(v.t_s - s.action_t_s);
  } else if (d.speed) {
    hold_speed(*d.speed, v, dt, s, c);
  } else {
    c.pedal_force_N = d.pedal_force_N.at(v.t_s);
    c.throttle = d.throttle.at(mid);
  }
  const double end = v.t_s + dt;
  const double pedal_end = acting_at(end) ? d.reaction->pedal_force_N.at(end - s.action_t_s)
                           : d.speed      ? c.pedal_force_N
                                          : d.pedal_force_N.at(end);
  c.pedal_rate_N_per_s = (pedal_end - c.pedal_force_N) / dt;
  if (acting_at(mid) && !d.reaction->steering_wheel_rad.points.empty())
    c.steering_wheel_rad = d.reaction->steering_wheel_rad.at(mid - s.action_t_s);
  else if (d.path)
    c.steering_wheel_rad = follow_path(*d.path, vm, v, dt, s, k);
  else
    c.steering_wheel_rad = d.steering_wheel_rad.at(mid);
  s.steering_wheel_rad = c.steering_wheel_rad;
  s.last_t_s = v.t_s, s.last_x_m = v.position_m.x();
  return c;
}

}  // namespace crashsim
