// Vehicle room validation (issue 3): each check against an independent number.
#include <doctest/doctest.h>

#include <cmath>
#include <map>
#include <random>

#include <Eigen/Eigenvalues>

#include "case/reader.h"
#include "crashsim/vehicle.h"
#include "crashsim/tyre.h"
#include "vehicle/envelope.h"
#include "vehicle/sincos.h"

using namespace crashsim;

namespace {

SurfaceFriction dry() { return SurfaceFriction{0.9, 0.75, 0.9, 0.75, 0.17}; }
SurfaceFriction frictionless() { return SurfaceFriction{0, 0, 0, 0, 0.17}; }

struct Plane : Terrain {  // z = gx x + gy y
  double gx = 0, gy = 0;
  SurfaceFriction f = dry();
  bool sample(double x, double y, TerrainSample& out) const override {
    out.z = gx * x + gy * y;
    out.normal = Vec3(-gx, -gy, 1).normalized();
    out.friction = f;
    return true;
  }
};

struct Undulation : Terrain {  // z = A sin(2 pi x / L)
  double A = 0.01, L = 10;
  SurfaceFriction f = frictionless();
  bool sample(double x, double, TerrainSample& out) const override {
    const double k = 2 * kPi / L;
    out.z = A * std::sin(k * x);
    out.normal = Vec3(-A * k * std::cos(k * x), 0, 1).normalized();
    out.friction = f;
    return true;
  }
};

struct Sim {
  VehicleModel m;
  const VehicleParams& p = m.params;
  VehicleEnv env;
  VehicleInputs in;
  VehicleState s;
  VehicleScratch scratch;
  VehicleOutputs out;
  double dt = 5e-4;
  long steps = 0;
  Sim(const Terrain& t, VehicleStart st, const VehicleParams& params = VehicleParams{})
      : m(compile_vehicle(params)) {
    env.terrain = &t;
    vehicle_init(m, env, st, s, scratch);
    vehicle_outputs(m, env, in, dt, t_s(), s, out);
  }
  double t_s() const { return static_cast<double>(steps) * dt; }
  StepStatus step() {
    const StepStatus st = vehicle_step(m, env, in, dt, t_s(), s, scratch, out);
    ++steps;
    return st;
  }
  void run(double seconds) {
    const long n = std::lround(seconds / dt);
    for (long i = 0; i < n; ++i) REQUIRE(step() == StepStatus::ok);
  }
};

VehicleParams conservative(VehicleParams p) {
  p.damper_Ns_per_m = {0, 0};
  p.tyre_damping_Ns_per_m = 0;
  p.drag_area_m2 = 0;
  p.rolling_resistance = 0;
  return p;
}

}  // namespace

TEST_CASE("1 static equilibrium on flat ground: loads sum to m g and split by the CG") {
  Plane flat;
  Sim sim(flat, VehicleStart{});
  const VehicleParams& p = sim.p;
  const double g = kGravity, m = p.total_mass_kg();
  double sum = 0;
  for (const auto& w : sim.out.wheels) sum += w.fz_N;
  CHECK(sum == doctest::Approx(m * g).epsilon(1e-3));
  // Front axle share from moments about the rear axle: body at its CG, unsprung masses on their axles.
  const double L = p.cg_to_front_axle_m + p.cg_to_rear_axle_m;
  const double front = g * (p.body_mass_kg * p.cg_to_rear_axle_m / L + p.axle_mass_kg[0] + 2 * p.wheel_mass_kg);
  CHECK(sim.out.wheels[kFL].fz_N + sim.out.wheels[kFR].fz_N == doctest::Approx(front).epsilon(5e-3));
  CHECK(sim.out.wheels[kFL].fz_N == doctest::Approx(sim.out.wheels[kFR].fz_N).epsilon(1e-6));
  // Truly settled: nothing moves over 2 s.
  const Vec3 p0 = sim.out.position;
  sim.run(2.0);
  CHECK((sim.out.position - p0).norm() < 1e-5);
  CHECK(std::abs(sim.out.pitch_rad) < 1e-5);
  CHECK(sim.out.position.z() == doctest::Approx(p.cg_height_m).epsilon(1e-4));
}

TEST_CASE("1b static equilibrium at rest on a grade with crossfall: the settled pose holds still") {
  Plane slope;  // 4 % up the heading, 2.5 % crossfall, the car turned 30 deg off the grade's direction
  slope.gx = 0.04, slope.gy = 0.025;
  VehicleStart st;
  st.heading_rad = 30 * kDeg;
  Sim sim(slope, st);
  const VehicleParams& p = sim.p;
  // The tyres carry the weight's normal component and hold its tangential one (docs/vehicle.md, settling).
  const Vec3 n = Vec3(-slope.gx, -slope.gy, 1).normalized();
  double fz = 0;
  for (const auto& w : sim.out.wheels) fz += w.fz_N;
  CHECK(fz == doctest::Approx(p.total_mass_kg() * kGravity * n.z()).epsilon(1e-3));
  sim.in.brake_torque_capacity_Nm.fill(3000);  // the brakes held, as a parked car's
  const Vec3 p0 = sim.out.position;
  const double roll0 = sim.out.roll_rad, pitch0 = sim.out.pitch_rad;
  sim.run(1.0);
  // Newton's settling: 1e-11 m and rad; the damped relaxation it replaced left 2.3e-5 m and 3.5e-5 rad of pitch.
  CHECK((sim.out.position - p0).norm() < 1e-9);
  CHECK(std::abs(sim.out.roll_rad - roll0) < 1e-9);
  CHECK(std::abs(sim.out.pitch_rad - pitch0) < 1e-9);
}

namespace {
// Time between the first and last upward zero crossing of f(t) - f_end_mean, over n periods.
struct Crossings {
  double ref = 0, prev = 0, prev_t = 0, first = -1, last = -1;
  int count = 0;
  bool started = false;
  void add(double t, double v) {
    v -= ref;
    if (started && prev < 0 && v >= 0) {
      const double tc = prev_t + (t - prev_t) * (-prev) / (v - prev);
      if (first < 0) first = tc;
      last = tc;
      ++count;
    }
    prev = v;
    prev_t = t;
    started = true;
  }
  double frequency() const { return (count - 1) / (last - first); }
};

VehicleParams symmetric() {
  VehicleParams p = conservative(VehicleParams{});
  p.cg_to_front_axle_m = p.cg_to_rear_axle_m = 1.25;
  p.track_m = {1.45, 1.45};
  p.spring_N_per_m = {22000, 22000};
  p.axle_mass_kg = {45, 45};
  p.axle_roll_inertia_kgm2 = {20, 20};
  return p;
}

// Quarter car: sprung M on k_s, unsprung m on k_t. omega^2 roots and unsprung/sprung mode shape.
struct QuarterCar {
  double w2[2], shape[2];
  QuarterCar(double M, double m, double ks, double kt) {
    const double a = M * m, b = -(ks * m + (ks + kt) * M), c = ks * kt;
    const double disc = std::sqrt(b * b - 4 * a * c);
    w2[0] = (-b - disc) / (2 * a);
    w2[1] = (-b + disc) / (2 * a);
    for (int i = 0; i < 2; ++i) shape[i] = (ks - M * w2[i]) / ks;
  }
};
}  // namespace

TEST_CASE("2 body bounce and wheel hop frequencies match the two-mass model") {
  Plane flat;
  flat.f = frictionless();
  const VehicleParams p = symmetric();
  const QuarterCar qc(p.body_mass_kg / 4, p.axle_mass_kg[0] / 2, p.spring_N_per_m[0], p.tyre_stiffness_N_per_m);
  // Simple estimates as a sanity anchor: ride rate in series, hop on the parallel springs.
  const double ride = p.spring_N_per_m[0] * p.tyre_stiffness_N_per_m / (p.spring_N_per_m[0] + p.tyre_stiffness_N_per_m);
  CHECK(std::sqrt(qc.w2[0]) == doctest::Approx(std::sqrt(ride / (p.body_mass_kg / 4))).epsilon(0.05));
  CHECK(std::sqrt(qc.w2[1]) ==
        doctest::Approx(std::sqrt((p.spring_N_per_m[0] + p.tyre_stiffness_N_per_m) / (p.axle_mass_kg[0] / 2))).epsilon(0.05));
  for (int mode = 0; mode < 2; ++mode) {
    Sim sim(flat, VehicleStart{}, p);
    const double amp = mode == 0 ? 0.01 : 0.001 / std::abs(qc.shape[1]);
    const double z_eq = sim.s.x[vs::kZ], za_eq = sim.s.x[vs::kAxleZ[0]];
    sim.s.x[vs::kZ] += amp;
    for (int k = 0; k < 2; ++k) sim.s.x[vs::kAxleZ[k]] += amp * qc.shape[mode];
    Crossings c;
    c.ref = mode == 0 ? z_eq : za_eq;
    const double T = mode == 0 ? 4.0 : 0.6;
    for (int i = 0; i < std::lround(T / sim.dt); ++i) {
      REQUIRE(sim.step() == StepStatus::ok);
      c.add(sim.t_s(), mode == 0 ? sim.s.x[vs::kZ] : sim.s.x[vs::kAxleZ[0]]);
    }
    REQUIRE(c.count >= 4);
    MESSAGE("mode " << mode << ": " << c.frequency() << " Hz vs two-mass " << std::sqrt(qc.w2[mode]) / (2 * kPi));
    CHECK(c.frequency() == doctest::Approx(std::sqrt(qc.w2[mode]) / (2 * kPi)).epsilon(0.005));
  }
}

TEST_CASE("5a energy is conserved after a bounce, pitch and roll release (no damping, no friction)") {
  Plane flat;
  flat.f = frictionless();
  const VehicleParams p = conservative(VehicleParams{});
  Sim sim(flat, VehicleStart{}, p);
  const double e_static = sim.out.energy_J;
  sim.s.x[vs::kZ] += 0.01;
  sim.s.x[vs::kRoll] += 0.01;
  sim.s.x[vs::kPitch] += 0.005;
  vehicle_outputs(sim.m, sim.env, sim.in, sim.dt, sim.t_s(), sim.s, sim.out);
  const double e0 = sim.out.energy_J, pert = e0 - e_static;
  REQUIRE(pert > 5.0);
  double worst = 0;
  for (int i = 0; i < std::lround(10.0 / sim.dt); ++i) {
    REQUIRE(sim.step() == StepStatus::ok);
    worst = std::max(worst, std::abs(sim.out.energy_J - e0));
    for (const auto& w : sim.out.wheels) REQUIRE(w.in_contact);
  }
  MESSAGE("perturbation energy " << pert << " J, worst drift " << worst << " J");
  CHECK(worst < 1e-3 * e0);
  CHECK(worst < 1e-3 * pert);  // far stricter: 0.1 % of the oscillation energy itself
}

TEST_CASE("5b energy is conserved coasting over an undulating road (contact clamp does no work)") {
  Undulation road;
  const VehicleParams p = conservative(VehicleParams{});
  Sim sim(road, VehicleStart{0, 0, 0, 30 / 3.6, 0}, p);
  const double e0 = sim.out.energy_J, ke0 = 0.5 * p.total_mass_kg() * std::pow(30 / 3.6, 2);
  double worst = 0, vmin = 1e9, vmax = 0;
  for (int i = 0; i < std::lround(6.0 / sim.dt); ++i) {
    REQUIRE(sim.step() == StepStatus::ok);
    worst = std::max(worst, std::abs(sim.out.energy_J - e0));
    vmin = std::min(vmin, sim.out.speed_mps);
    vmax = std::max(vmax, sim.out.speed_mps);
    for (const auto& w : sim.out.wheels) REQUIRE(w.in_contact);
  }
  MESSAGE("worst drift " << worst << " J of " << ke0 << " J kinetic; speed " << vmin << ".." << vmax);
  CHECK(worst < 0.01 * ke0);
  CHECK(sim.out.position.x() > 40.0);
}

namespace {
double locked_stop_distance(double dt, double* v_lock = nullptr) {
  Plane flat;
  VehicleParams p;
  p.drag_area_m2 = 0;
  p.rolling_resistance = 0;
  Sim sim(flat, VehicleStart{0, 0, 0, 60 / 3.6, 0}, p);
  sim.dt = dt;
  sim.in.brake_torque_capacity_Nm.fill(5000);
  double x_lock = 0;
  bool locked = false;
  for (int i = 0; i < std::lround(6.0 / dt); ++i) {
    REQUIRE(sim.step() == StepStatus::ok);
    if (!locked && sim.s.locked[0] && sim.s.locked[1] && sim.s.locked[2] && sim.s.locked[3]) {
      locked = true;
      x_lock = sim.out.position.x();
      if (v_lock) *v_lock = sim.out.speed_mps;
    }
  }
  REQUIRE(locked);
  CHECK(sim.out.speed_mps < 1e-3);
  return sim.out.position.x() - x_lock;
}
}  // namespace

TEST_CASE("3 locked-wheel stop distance is v^2 / (2 mu_slide g); halving dt changes it < 0.5 %") {
  double v = 0;
  const double s = locked_stop_distance(5e-4, &v);
  const double expect = v * v / (2 * 0.75 * kGravity);
  MESSAGE("distance " << s << " m, expected " << expect << " m from " << v << " m/s");
  CHECK(s == doctest::Approx(expect).epsilon(0.02));
  const double s2 = locked_stop_distance(2.5e-4);
  CHECK(std::abs(s2 - s) < 0.005 * s);
}

// Anti-dive and anti-lift (brake support angles eps_f, eps_r): in a steady locked-wheel slide (mu_slide, constant
// deceleration) the load transfer m a h / L is the same with and without them, but the linkages carry
// tan(eps) times the axle's braking force of it, so the springs carry that much less: 2 k_f (c_0 - c_eps) at the
// front and 2 k_r (c_eps - c_0) at the rear equal tan(eps) |F_x| of the axle, and the dive shrinks. To second
// order the smaller dive also moves the suspension tops, which turn with the body about its CG, by (h - R) per
// radian relative to the CG: m_b g (h - R) / L of load per radian less goes to the front.
TEST_CASE("8 anti-dive and anti-lift: in a steady slide the springs carry the load transfer less tan(eps) |F_x|") {
  Plane flat;
  const auto slide = [&flat](double eps_f, double eps_r) {
    VehicleParams p;
    p.brake_support_angle_rad = {eps_f, eps_r};
    Sim sim(flat, VehicleStart{0, 0, 0, 100 / 3.6, 0}, p);
    sim.in.brake_torque_capacity_Nm.fill(5000);
    sim.run(3.0);  // locked from about 0.1 s; the body modes settle in about 1 s (damping ratio 0.25 at 1.3 Hz)
    REQUIRE(sim.out.speed_mps > 2.0);
    return sim.out;
  };
  const double eps_f = 5 * kPi / 180, eps_r = 10 * kPi / 180;
  const VehicleOutputs plain = slide(0, 0), anti = slide(eps_f, eps_r);
  const VehicleParams p;
  const double L = p.cg_to_front_axle_m + p.cg_to_rear_axle_m;
  const double pitch_shift = p.body_mass_kg * kGravity * (p.cg_height_m - p.wheel_radius_m) / L *
                             (plain.pitch_rad - anti.pitch_rad);
  for (int k = 0; k < 2; ++k) {
    CAPTURE(k);
    const double fx = anti.wheels[2 * k].fx_N + anti.wheels[2 * k + 1].fx_N;
    const auto compression = [k](const VehicleOutputs& o) {
      return 0.5 * (o.wheels[2 * k].spring_compression_m + o.wheels[2 * k + 1].spring_compression_m);
    };
    const double relieved = (k == 0 ? 1 : -1) * 2 * p.spring_N_per_m[k] * (compression(plain) - compression(anti));
    MESSAGE(std::string(k == 0 ? "front" : "rear") << ": axle braking force " << fx << " N, springs relieved of " << relieved
                                        << " N against tan(eps) |F_x| " << std::tan(k == 0 ? eps_f : eps_r) * -fx
                                        << " N and the tops' shift " << pitch_shift << " N");
    REQUIRE(fx < -1500);
    CHECK(relieved == doctest::Approx(std::tan(k == 0 ? eps_f : eps_r) * -fx + pitch_shift).epsilon(0.005));
  }
  MESSAGE("pitch " << plain.pitch_rad << " rad without, " << anti.pitch_rad << " rad with");
  CHECK(anti.pitch_rad < 0.8 * plain.pitch_rad);
}

TEST_CASE("6 held on a 5 % slope (along and across) and after a locked stop: drift < 1 mm in 10 s") {
  for (double dt : {5e-4, 2e-3}) {
    for (double heading : {0.0, kPi / 2}) {
      CAPTURE(dt);
      CAPTURE(heading);
      Plane slope;
      slope.gx = 0.05;
      Sim sim(slope, VehicleStart{0, 0, heading, 0, 0});
      sim.dt = dt;
      sim.in.brake_torque_capacity_Nm.fill(2000);
      const Vec3 p0 = sim.out.position;
      double worst = 0;
      for (int i = 0; i < std::lround(10.0 / dt); ++i) {
        REQUIRE(sim.step() == StepStatus::ok);
        worst = std::max(worst, (sim.out.position - p0).head<2>().norm());
        for (int w = 0; w < kWheels; ++w) REQUIRE(sim.s.locked[w]);  // no chatter: never released
      }
      MESSAGE("slope drift " << worst << " m");
      CHECK(worst < 1e-3);
    }
  }
  // Brakes released on the same slope: the car must roll down (the hold is the brakes', not an artefact).
  Plane slope;
  slope.gx = 0.05;
  VehicleParams p;
  p.rolling_resistance = 0;
  p.drag_area_m2 = 0;
  Sim free_roll(slope, VehicleStart{}, p);
  free_roll.run(2.0);
  // Rolling down: a = g sin(theta) m / (m + 4 I / R^2), x = a t^2 / 2 along the slope.
  const double m = p.total_mass_kg(), a = kGravity * 0.05 / std::sqrt(1.0025) * m /
                                          (m + 4 * p.wheel_spin_inertia_kgm2 / std::pow(p.wheel_radius_m, 2));
  CHECK(free_roll.out.position.x() == doctest::Approx(-0.5 * a * 4.0).epsilon(0.03));

  for (double dt : {5e-4, 2e-3}) {
    CAPTURE(dt);
    Plane flat;
    Sim sim(flat, VehicleStart{0, 0, 0, 50 / 3.6, 0});
    sim.dt = dt;
    sim.in.brake_torque_capacity_Nm.fill(3000);
    sim.run(5.0);
    const Vec3 p0 = sim.out.position;
    double worst = 0;
    for (int i = 0; i < std::lround(10.0 / sim.dt); ++i) {
      REQUIRE(sim.step() == StepStatus::ok);
      worst = std::max(worst, (sim.out.position - p0).head<2>().norm());
    }
    MESSAGE("drift after a locked stop " << worst << " m");
    CHECK(worst < 1e-3);
  }
}

namespace {
// Linear bicycle model with the tyre's load-dependent cornering stiffness at static axle loads.
struct Bicycle {
  double L, K;  // wheelbase; understeer gradient, rad per m/s^2
  explicit Bicycle(const VehicleParams& p) {
    const double g = kGravity, m = p.total_mass_kg();
    L = p.cg_to_front_axle_m + p.cg_to_rear_axle_m;
    const double front = g * (p.body_mass_kg * p.cg_to_rear_axle_m / L + p.axle_mass_kg[0] + 2 * p.wheel_mass_kg);
    const double rear = m * g - front, nominal = m * g / 4;
    auto axle_stiffness = [&](double axle_load) {
      const double fz = axle_load / 2;
      return 2 * fz * p.cornering_stiffness_per_load * (1 - p.load_sensitivity * (fz / nominal - 1));
    };
    K = front / g / axle_stiffness(front) - rear / g / axle_stiffness(rear);
  }
  double yaw_rate(double v, double delta) const { return v * delta / (L + K * v * v); }
};
}  // namespace

TEST_CASE("4 steady cornering at low lateral acceleration matches the linear bicycle model") {
  Plane flat;
  VehicleParams p;
  p.drag_area_m2 = 0;
  p.rolling_resistance = 0;
  const Bicycle bike(p);
  CHECK(bike.K > 0);  // the default car understeers: front tyres carry more load per unit stiffness
  for (double v0 : {15.0, 25.0}) {
    CAPTURE(v0);
    Sim sim(flat, VehicleStart{0, 0, 0, v0, 0}, p);
    const double target_ay = 2.0;  // m/s^2, linear range
    const double delta = (bike.L + bike.K * v0 * v0) * target_ay / (v0 * v0);
    sim.in.steering_wheel_rad = delta * p.steering_ratio;
    sim.run(6.0);
    const auto st = ackermann_angles(p, sim.in.steering_wheel_rad);
    const double mean_delta = 0.5 * (st[0] + st[1]);
    const double v = sim.out.vx_mps, r = sim.out.yaw_rate_radps;
    MESSAGE("v " << v << " r " << r << " predicted " << bike.yaw_rate(v, mean_delta) << " ay " << sim.out.accel_body.y());
    CHECK(r == doctest::Approx(bike.yaw_rate(v, mean_delta)).epsilon(0.05));
    CHECK(sim.out.accel_body.y() == doctest::Approx(v * bike.yaw_rate(v, mean_delta)).epsilon(0.05));
    // Measured understeer gradient has the preset's sign.
    const double K_measured = (mean_delta - bike.L * r / v) / (v * r);
    CHECK(K_measured > 0);
  }
}

namespace {
// 60 km/h on dry asphalt, wheels locked by a large brake capacity on the chosen axles; a tiny
// disturbance (initial yaw rate). Returns the heading change at rest, rad.
double heading_change_locked(bool front, bool rear) {
  Plane flat;
  Sim sim(flat, VehicleStart{0, 0, 0, 60 / 3.6, 0.02});
  for (int w = 0; w < kWheels; ++w) sim.in.brake_torque_capacity_Nm[w] = (w < 2 ? front : rear) ? 5000 : 0;
  const double yaw0 = sim.out.yaw_rad;
  for (int i = 0; i < std::lround(10.0 / sim.dt) && sim.out.speed_mps > 0.05; ++i)
    REQUIRE(sim.step() == StepStatus::ok);
  return std::abs(sim.out.yaw_rad - yaw0);
}
}  // namespace

TEST_CASE("7 paper Fig 9: front-only lock stays straight, rear-only lock yaws away, all-wheel lock stays near") {
  const double front = heading_change_locked(true, false);
  const double rear = heading_change_locked(false, true);
  const double all = heading_change_locked(true, true);
  MESSAGE("heading change deg: front " << front * 180 / kPi << " rear " << rear * 180 / kPi << " all "
                                       << all * 180 / kPi);
  CHECK(front < 3.0 * kPi / 180);
  CHECK(rear > 45.0 * kPi / 180);
  CHECK(all < 5.0 * kPi / 180);
}

namespace {
VehicleParams parse(const char* text) {
  const Json j = Json::parse(text);
  CaseContext ctx;
  ctx.case_file = "case.json";
  ctx.assets_dir = std::string(CRASHSIM_SOURCE_DIR) + "/assets";
  ObjReader r(j, "case.json", "/vehicle");
  VehicleParams p;
  parse_vehicle(r, ctx, p);
  return p;
}
std::string parse_error(const char* text) {
  try {
    parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("parse_vehicle: presets, overrides, total mass scaling, errors") {
  const VehicleParams c = parse(R"({"preset": "compact_car"})");
  CHECK(c.name == "compact_car");
  CHECK(c.total_mass_kg() == doctest::Approx(1100));
  CHECK(c.max_road_wheel_angle_rad == doctest::Approx(35 * kPi / 180));
  CHECK(c.contour_m.size() == 8);
  // Issue 2's example: total 1300 kg; the body takes the extra 200 kg, its inertias scale with it.
  const VehicleParams h = parse(R"({"preset": "compact_car", "mass_kg": 1300, "drag_area_m2": 0.7, "rolling_resistance": 0.0})");
  CHECK(h.total_mass_kg() == doctest::Approx(1300));
  CHECK(h.body_mass_kg == doctest::Approx(1170));
  CHECK(h.body_inertia_kgm2.z() == doctest::Approx(c.body_inertia_kgm2.z() * 1170.0 / 970.0));
  CHECK(h.drag_area_m2 == 0.7);
  CHECK(h.rolling_resistance == 0.0);
  CHECK(h.spring_N_per_m[0] == c.spring_N_per_m[0]);
  for (const char* name : {"mid_sedan", "suv"}) {
    const VehicleParams p = parse((std::string(R"({"preset": ")") + name + "\"}").c_str());
    CHECK(p.total_mass_kg() == doctest::Approx(std::string(name) == "suv" ? 2000 : 1500));
  }
  CHECK(parse_error(R"({"preset": "compact_car", "mass_kgg": 1})").find("/vehicle/mass_kgg: unknown key; did you mean \"mass_kg\"") != std::string::npos);
  CHECK(parse_error(R"({"preset": "compact_car", "mass_kg": -5})").find("/vehicle/mass_kg: expected a number in [100, 60000]") != std::string::npos);
  CHECK(parse_error(R"({"preset": "compact_car", "mass_kg": 120})").find("more than the unsprung mass") != std::string::npos);
  CHECK(parse_error(R"({"preset": "no_such_car"})").find("/vehicle/preset: expected a preset of") != std::string::npos);
  CHECK(parse_error(R"({"preset": "compact_car", "cg_height_m": 0.25})").find("/vehicle/cg_height_m") != std::string::npos);
}

namespace {
// The damped quarter car's body mode (the slower pair of roots of [z_body, z_axle] on k_s, c_s, k_t, c_t):
// natural frequency |lambda| / 2 pi and damping ratio -Re(lambda) / |lambda|.
struct BodyMode {
  double f_Hz = 0, zeta = 0;
};
BodyMode body_mode(double M, double m, double ks, double cs, double kt, double ct) {
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  A(0, 2) = A(1, 3) = 1;
  A.row(2) << -ks / M, ks / M, -cs / M, cs / M;
  A.row(3) << ks / m, -(ks + kt) / m, cs / m, -(cs + ct) / m;
  const Eigen::Vector4cd l = Eigen::EigenSolver<Eigen::Matrix4d>(A).eigenvalues();
  int slow = 0;
  for (int i = 1; i < 4; ++i)
    if (std::abs(l[i]) < std::abs(l[slow])) slow = i;
  return {std::abs(l[slow]) / (2 * kPi), -l[slow].real() / std::abs(l[slow])};
}
}  // namespace

// Each preset's description states its ride frequencies (front, rear) and a damping ratio of 0.3: of the body
// mode on the spring in series with the tyre. Until session 14 the dampers were sized for the spring alone,
// 2 zeta sqrt(k_s m), which gives that mode 0.25-0.27 (the tyre in series takes part of the motion from them).
TEST_CASE("presets: static loads, ride frequencies and damping as described, understeer") {
  const std::map<std::string, std::array<double, 2>> ride_Hz = {
      {"compact_car", {1.3, 1.5}}, {"mid_sedan", {1.2, 1.4}}, {"suv", {1.2, 1.35}}};
  for (const auto& [name, f_ride] : ride_Hz) {
    CAPTURE(name);
    const VehicleParams p = parse((std::string(R"({"preset": ")") + name + "\"}").c_str());
    Plane flat;
    Sim sim(flat, VehicleStart{}, p);
    double sum = 0;
    for (const auto& w : sim.out.wheels) sum += w.fz_N;
    CHECK(sum == doctest::Approx(p.total_mass_kg() * kGravity).epsilon(1e-3));
    const double L = p.cg_to_front_axle_m + p.cg_to_rear_axle_m;
    for (int k = 0; k < 2; ++k) {
      const double corner = p.body_mass_kg * (k == 0 ? p.cg_to_rear_axle_m : p.cg_to_front_axle_m) / (2 * L);
      const QuarterCar qc(corner, p.axle_mass_kg[k] / 2, p.spring_N_per_m[k], p.tyre_stiffness_N_per_m);
      const double f_body = std::sqrt(qc.w2[0]) / (2 * kPi), f_hop = std::sqrt(qc.w2[1]) / (2 * kPi);
      CHECK(f_body > 1.0);
      CHECK(f_body < 1.6);
      CHECK(f_hop > 9.0);
      CHECK(f_hop < 20.0);
      const BodyMode bm = body_mode(corner, p.axle_mass_kg[k] / 2, p.spring_N_per_m[k], p.damper_Ns_per_m[k],
                                    p.tyre_stiffness_N_per_m, p.tyre_damping_Ns_per_m);
      CHECK(bm.f_Hz == doctest::Approx(f_ride[k]).epsilon(0.025));
      CHECK(bm.zeta == doctest::Approx(0.3).epsilon(0.01));
    }
    CHECK(Bicycle(p).K > 0);
  }
}

TEST_CASE("tyre: Burckhardt curve through (slip_peak, mu_peak) and (1, mu_slide); locked wheel opposes its sliding velocity") {
  // Burckhardt's published surfaces (c1, c2, c3; Burckhardt 1993 as tabulated by Kiencke and Nielsen,
  // Automotive Control Systems, 2000): the curve built from each one's peak and locked values alone must be
  // that whole curve.
  struct B { double c1, c2, c3; };
  for (const B b : {B{1.2801, 23.99, 0.52}, B{0.857, 33.822, 0.347}, B{1.1973, 25.168, 0.5373},
                    B{1.3713, 6.4565, 0.6691}, B{0.4004, 33.708, 0.1204}, B{0.1946, 94.129, 0.0646}}) {
    const auto mu = [&](double s) { return b.c1 * (1 - std::exp(-b.c2 * s)) - b.c3 * s; };
    const double s_peak = std::log(b.c1 * b.c2 / b.c3) / b.c2;  // d mu / ds = 0
    const FrictionCurve c = friction_curve(mu(s_peak), mu(1.0), 1.0 / s_peak);
    CAPTURE(b.c1);
    CHECK(c.a == doctest::Approx(b.c2 * s_peak).epsilon(1e-9));
    for (double s : {0.01, 0.05, 0.1, 0.2, 0.5, 0.8, 1.0})
      CHECK(c.value(s / s_peak) == doctest::Approx(mu(s)).epsilon(1e-9));
    CHECK(c.initial_slope() / s_peak == doctest::Approx(b.c1 * b.c2 - b.c3).epsilon(1e-9));  // d mu / ds at 0
    CHECK(c.rising_inverse(mu(0.3 * s_peak)) == doctest::Approx(0.3).epsilon(1e-9));
  }
  // Every surface the project ships: exact at both road points, the peak a maximum.
  const SurfaceFriction f = dry();
  const double rs = 1 / f.slip_peak;
  for (double ratio : {0.3, 0.6, 0.8333, 0.95, 0.999}) {
    const FrictionCurve c = friction_curve(0.9, 0.9 * ratio, rs);
    CAPTURE(ratio);
    CHECK(c.value(1.0) == doctest::Approx(0.9).epsilon(1e-12));
    CHECK(c.value(rs) == doctest::Approx(0.9 * ratio).epsilon(1e-10));
    CHECK(c.value(0.99) < 0.9);
    CHECK(c.value(1.01) < 0.9);
    CHECK(c.value(2 * rs) == 0.9 * ratio);
  }
  // Locked wheel sliding at 30 degrees to its heading, at speed: force opposes the velocity, |f| = mu_slide.
  const TyreCurves curves = tyre_curves(f);
  const double lat_peak = lateral_peak_slip(curves, 14.0);  // C_alpha / Fz = 14 per rad
  for (double beta_deg : {0.0, 30.0, 80.0}) {
    const double b = beta_deg * kPi / 180;
    TyreSlip s;
    s.slip_long = 1.0 * std::cos(b);  // steady deflections sigma * s / V for a wheel that does not turn
    s.tan_slip_angle = std::sin(b);
    s.ref_speed = 10;
    const TyreCoeffs c = tyre_coefficients(curves, s, lat_peak, 0.35, 0.35, kGravity);
    CHECK(std::hypot(c.fx, c.fy) == doctest::Approx(0.75).epsilon(1e-9));
    CHECK(std::atan2(-c.fy, -c.fx) == doctest::Approx(b).epsilon(1e-9));
  }
  // Small slip angle: lateral force per load = C_alpha/Fz * tan(alpha).
  TyreSlip s;
  s.tan_slip_angle = 1e-7;
  s.ref_speed = 10;
  CHECK(tyre_coefficients(curves, s, lat_peak, 0.35, 0.35, kGravity).fy ==
        doctest::Approx(-14.0 * 1e-7).epsilon(1e-5));
}

namespace {
struct BumpRoad : Terrain {  // circular-ish (cosine) bump across the road at x0, flat elsewhere
  double x0 = 10, len = 0.9, height = 0.075;
  bool sample(double x, double, TerrainSample& out) const override {
    const double u = (x - x0) / len;
    out.friction = dry();
    out.normal = Vec3(0, 0, 1);
    out.z = 0;
    if (u > 0 && u < 1) {
      out.z = 0.5 * height * (1 - std::cos(2 * kPi * u));
      out.normal = Vec3(-0.5 * height * 2 * kPi / len * std::sin(2 * kPi * u), 0, 1).normalized();
    }
    return true;
  }
};
struct Nowhere : Terrain {
  bool sample(double x, double, TerrainSample& out) const override {
    out = TerrainSample{};
    return x < 5.0;
  }
};
}  // namespace

TEST_CASE("bump: nodes ride the footprint mean of the road, wheels hop at speed and land, loads return to static") {
  BumpRoad bump;
  const VehicleParams p;
  // Half the footprint: the tyre circle's chord at the static deflection (front axle).
  const double L = p.cg_to_front_axle_m + p.cg_to_rear_axle_m;
  const double load = p.body_mass_kg * kGravity * p.cg_to_rear_axle_m / (2 * L) + 0.5 * p.axle_mass_kg[0] * kGravity;
  const double dz = load / p.tyre_stiffness_N_per_m, a = std::sqrt(2 * p.wheel_radius_m * dz - dz * dz);
  // The mean of the cosine bump over [-a, a] about its crest: H (1 + sin(2 pi a / len) / (2 pi a / len)) / 2.
  const double k = 2 * kPi * a / bump.len, crest = 0.5 * bump.height * (1 + std::sin(k) / k);
  for (double kmh : {10.0, 50.0}) {
    CAPTURE(kmh);
    Sim sim(bump, VehicleStart{0, 0, 0, kmh / 3.6, 0});
    const double fz_static = sim.out.wheels[kFL].fz_N;
    double max_node = 0, airborne_time = 0, max_fz = 0;
    for (int i = 0; i < std::lround(30.0 / kmh * 3.6 / sim.dt) ; ++i) {
      REQUIRE(sim.step() == StepStatus::ok);
      const auto& w = sim.out.wheels[kFL];
      TerrainSample g;
      REQUIRE(footprint_ground(bump, w.x_m, w.y_m, 1, 0, a, 10, 4, g));
      REQUIRE(w.zc_m >= g.z - 1e-12);  // eq. (4) on the effective road
      max_node = std::max(max_node, w.zc_m);
      max_fz = std::max(max_fz, w.fz_N);
      if (!w.in_contact) airborne_time += sim.dt;
    }
    MESSAGE("max node height " << max_node << " airborne " << airborne_time << " s, peak load " << max_fz / fz_static);
    if (kmh < 30) CHECK(max_node == doctest::Approx(crest).epsilon(1e-3));  // follows the effective crest
    CHECK(max_node >= crest - 1e-4);
    CHECK(max_fz > 1.2 * fz_static);
    if (kmh > 30) CHECK(airborne_time > 0.005);  // a 7.5 cm bump at 50 km/h throws the wheel
    CHECK(sim.out.wheels[kFL].fz_N == doctest::Approx(fz_static).epsilon(0.05));
  }
}

namespace {
// The caches' bit-identity tests run twice, each a SUBCASE: at 0.5 ms over the bump (a wheel leaves the road and
// lands), and at 10 ms on flat ground, where the wheel modes are integrated exponentially (WheelModeStep) until the
// brakes take the wheels; both with steering and brakes ramping to lock.
struct CacheRuns {
  BumpRoad bump;
  Plane flat;
  const Terrain* road = &bump;
  double dt = 5e-4;
  VehicleStart start{0, 0, 0, 50 / 3.6, 0};
  CacheRuns() {
    SUBCASE("0.5 ms over the bump") {}
    SUBCASE("10 ms on flat ground") { road = &flat, dt = 1e-2; }
  }
};
}  // namespace

TEST_CASE("first same as last: reusing the end-of-step derivative changes no bit of the run") {
  // The same run with the reuse disabled before every step must give the same state at every step (CacheRuns).
  const CacheRuns runs;
  const double dt = runs.dt;
  Sim a(*runs.road, runs.start), b(*runs.road, runs.start);
  a.dt = b.dt = dt;
  long reused = 0, steps = 0, differing = 0;
  for (long i = 0; i < std::lround(4.0 / dt); ++i) {
    const double t = i * a.dt;
    for (Sim* sim : {&a, &b}) {
      sim->in.steering_wheel_rad = t < 0.5 ? 0.0 : (t < 1.0 ? 0.2 : 0.1);
      sim->in.brake_torque_capacity_Nm.fill(t < 1.5 ? 0.0 : std::min(3000.0, 4000.0 * (t - 1.5)));
    }
    reused += a.scratch.first_stage.valid;
    b.scratch.first_stage.valid = false;
    REQUIRE(a.step() == StepStatus::ok);
    REQUIRE(b.step() == StepStatus::ok);
    ++steps;
    differing += !(a.s.x == b.s.x) || a.s.locked != b.s.locked;
  }
  MESSAGE(reused << " of " << steps << " steps reused the derivative");
  CHECK(differing == 0);
  CHECK(reused > steps / 2);
  CHECK(a.s.locked == PerWheel<bool>{true, true, true, true});  // the run did reach the lock logic
}

TEST_CASE("a copy of VehicleState is a checkpoint: resumed with a fresh scratch, the run changes no bit") {
  // The caches all in use (CacheRuns; at 10 ms the wheel modes' linearisation comes from the first-stage cache):
  // run on, and resume a copy taken at 1 s in a second vehicle whose caches start empty.
  const CacheRuns runs;
  const double dt = runs.dt;
  Sim a(*runs.road, runs.start), b(*runs.road, runs.start);
  a.dt = b.dt = dt;
  const auto inputs = [](Sim& sim) {
    const double t = sim.t_s();
    sim.in.steering_wheel_rad = t < 0.5 ? 0.0 : (t < 1.0 ? 0.2 : 0.1);
    sim.in.brake_torque_capacity_Nm.fill(t < 1.5 ? 0.0 : std::min(3000.0, 4000.0 * (t - 1.5)));
  };
  while (a.t_s() < 1.0) {
    inputs(a);
    REQUIRE(a.step() == StepStatus::ok);
  }
  REQUIRE(a.scratch.first_stage.valid);  // the resumed run cannot take the first stage from its cache
  b.s = a.s;
  b.steps = a.steps;
  long differing = 0;
  for (long i = 0; i < std::lround(3.0 / dt); ++i) {
    inputs(a);
    inputs(b);
    REQUIRE(a.step() == StepStatus::ok);
    REQUIRE(b.step() == StepStatus::ok);
    differing += !(a.s.x == b.s.x) || a.s.locked != b.s.locked || a.s.in_contact != b.s.in_contact;
  }
  CHECK(differing == 0);
  CHECK(a.s.locked == PerWheel<bool>{true, true, true, true});
}

TEST_CASE("step status: no ground and divergence are reported with a diagnostic") {
  Nowhere edge;
  Sim sim(edge, VehicleStart{0, 0, 0, 20, 0});
  StepStatus st = StepStatus::ok;
  for (int i = 0; i < 10000 && st == StepStatus::ok; ++i) st = sim.step();
  CHECK(st == StepStatus::no_ground);
  CHECK(std::string(sim.out.diagnostic.data()).find("no ground under wheel fl") != std::string::npos);
  Plane flat;
  Sim fast(flat, VehicleStart{0, 0, 0, 20, 0});
  fast.s.x[vs::kU] = 600 / 3.6;
  CHECK(fast.step() == StepStatus::diverged);
  CHECK(std::string(fast.out.diagnostic.data()).find("above 500 km/h") != std::string::npos);
}

namespace {
struct PushAtCg : BodyContact {  // a constant lateral push at the CG, as a guardrail would report it
  void forces(const BodyPose& pose, const BodyTwist&, ContactForces& out) const override {
    out = ContactForces{};
    out.count = 1;
    out.f[0].point = pose.position;
    out.f[0].force = Vec3(0, 1000, 0);
    out.total_normal_force_N = 1000;
  }
};
}  // namespace

TEST_CASE("guardrail contact forces act on the body: a push at the CG accelerates the whole car at F / m") {
  Plane ice;
  ice.f = frictionless();
  VehicleParams p = conservative(VehicleParams{});
  Sim sim(ice, VehicleStart{}, p);
  const PushAtCg push;
  sim.env.contact = &push;
  sim.run(1.0);
  CHECK(sim.out.contact_force_N == 1000);
  // v = F t / m_total for the whole car; the body sways in roll on its springs, so its own CG velocity
  // differs a little from the whole car's (2 %).
  CHECK(sim.out.velocity_world.y() == doctest::Approx(1000.0 / p.total_mass_kg() * 1.0).epsilon(0.02));
}

TEST_CASE("sin_cos agrees with the C library to 1 ulp, near multiples of pi/2 too") {
  const auto ulps = [](double got, double want) {
    if (got == want) return 0.0;
    return std::abs(got - want) / (std::nextafter(std::abs(want), INFINITY) - std::abs(want));
  };
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1, 1);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    double x = 0;
    switch (i % 4) {
      case 0: x = unit(rng); break;                    // roll and pitch: no reduction
      case 1: x = 200 * unit(rng); break;              // yaw of a car that spun many turns
      case 2: x = std::ldexp(unit(rng), -(i % 60)); break;  // tiny angles
      default: x = (i % 4001 - 2000) * (kPi / 2) + std::ldexp(unit(rng), -(i % 40));  // cancellation
    }
    const SinCos r = sin_cos(x);
    worst = std::max({worst, ulps(r.s, std::sin(x)), ulps(r.c, std::cos(x))});
  }
  CHECK(worst <= 1.0);
  CHECK(sin_cos(0.0).s == 0.0);
  CHECK(sin_cos(0.0).c == 1.0);
  CHECK(std::isnan(sin_cos(NAN).s));
}

TEST_CASE("tyre: the fore-aft force's local rates are its derivatives (tyre_long_rates against differences)") {
  // Below the peak, with and without a slip angle, at zero deflection rate (steady rolling, where the wheel mode is
  // linearised): d f_x / d slip_long and d f_x / d defl_rate_long of tyre_coefficients by central differences (not
  // at zero slip: there the carcass damper's share switches, see docs/vehicle.md "Numerics"); zero at the peak and
  // below the low-speed fade's 0.5 m/s.
  const TyreCurves curves = tyre_curves(dry());
  const double lat_peak = lateral_peak_slip(curves, 14.0);
  for (double slip : {0.02, -0.05, 0.1})
    for (double tan_alpha : {0.0, 0.03}) {
      TyreSlip s;
      s.slip_long = slip, s.tan_slip_angle = tan_alpha, s.ref_speed = 15, s.carcass_damping = 0.05;
      const auto fx = [&](double dl, double dr) {
        TyreSlip t = s;
        t.slip_long += dl, t.defl_rate_long += dr;
        return tyre_coefficients(curves, t, lat_peak, 0.08, 0.35, kGravity).fx;
      };
      const double h = 1e-6;
      const TyreLongRates r = tyre_long_rates(curves, s, lat_peak);
      CAPTURE(slip);
      CAPTURE(tan_alpha);
      CHECK(r.per_slip == doctest::Approx((fx(h, 0) - fx(-h, 0)) / (2 * h)).epsilon(1e-6));
      CHECK(r.per_defl_rate == doctest::Approx((fx(0, h) - fx(0, -h)) / (2 * h)).epsilon(1e-6));
    }
  TyreSlip peak;
  peak.slip_long = dry().slip_peak, peak.ref_speed = 15;
  CHECK(tyre_long_rates(curves, peak, lat_peak).per_slip == 0);
  TyreSlip slow;
  slow.ref_speed = 0.4;
  CHECK(tyre_long_rates(curves, slow, lat_peak).per_slip == 0);
}

TEST_CASE("wheel/tread mode at a 10 ms step: a kicked wheel's spin follows the isolated mode's analytic solution") {
  // Free rolling at 60 km/h on flat dry ground, drag and rolling resistance off. The front-left wheel's spin is
  // kicked by 1 rad/s; the difference from the same run without the kick is that wheel's mode:
  // u' = (-R dOmega - V u / sigma) / D, I dOmega' = R N (C_k u / sigma + c u'), D = 1 + c V / C_k (docs/vehicle.md
  // "Transient slip", "Carcass damping"), here about -155 +- 305i 1/s, |lambda| dt 3.4: RK4 would amplify it
  // 1.6-fold per step. Left out of the analytic mode: the body's share of the tyre force (its mass 100 times the
  // wheel's I / R^2: the kick ends as a 1.2 % offset shared with the car) and the carcass damper's switch at zero
  // slip (its share never reverses the force, engine/tyre): the dt-converged run (0.25 ms) is 2.5 % of the kick off
  // the analytic one at 10 ms. Measured: 2.1 % against the analytic mode, 2.7 % against the 0.25 ms run.
  VehicleParams p;
  p.drag_area_m2 = 0, p.rolling_resistance = 0;
  Plane flat;
  const VehicleStart start{0, 0, 0, 60 / 3.6, 0};
  Sim a(flat, start, p), b(flat, start, p), fine(flat, start, p);
  a.dt = b.dt = 1e-2;
  fine.dt = 2.5e-4;
  a.run(0.2), b.run(0.2), fine.run(0.2);
  const double N = a.out.wheels[0].fz_N, V = a.out.speed_mps, R = p.wheel_radius_m, I = p.wheel_spin_inertia_kgm2;
  const double sigma = p.relaxation_length_long_m;
  const TyreCurves curves = tyre_curves(dry());
  const double Ck = curves.lon.initial_slope() / dry().slip_peak;
  const double c = carcass_damping_per_load(curves, sigma, I / (R * R * p.total_mass_kg() * kGravity / 4));
  const double D = 1 + c * V / Ck;
  Eigen::Matrix2d A;  // rows: dOmega, u
  A(1, 0) = -R / D, A(1, 1) = -V / (sigma * D);
  A(0, 0) = R * N * c * A(1, 0) / I, A(0, 1) = R * N * (Ck / sigma + c * A(1, 1)) / I;
  const Eigen::EigenSolver<Eigen::Matrix2d> modes(A);
  MESSAGE("mode " << modes.eigenvalues()(0) << " 1/s");
  const auto analytic = [&](double t) {  // dOmega(t) from (1, 0)
    const Eigen::Matrix2cd V_ = modes.eigenvectors(), E = (modes.eigenvalues() * t).array().exp().matrix().asDiagonal();
    return (V_ * E * V_.inverse() * Eigen::Vector2cd(1, 0))(0).real();
  };
  const double kick = 1.0;
  state_view(a.s.x).wheel[0].spin += kick;
  a.scratch.first_stage.valid = false;
  Sim fine_kicked(flat, start, p);
  fine_kicked.dt = fine.dt;
  fine_kicked.run(0.2);
  state_view(fine_kicked.s.x).wheel[0].spin += kick;
  fine_kicked.scratch.first_stage.valid = false;
  double worst = 0, worst_fine = 0;
  for (int i = 1; i <= 10; ++i) {
    REQUIRE(a.step() == StepStatus::ok);
    REQUIRE(b.step() == StepStatus::ok);
    fine.run(1e-2), fine_kicked.run(1e-2);
    const double got = (a.s.x[vs::kSpinRate] - b.s.x[vs::kSpinRate]) / kick;
    const double ref = (fine_kicked.s.x[vs::kSpinRate] - fine.s.x[vs::kSpinRate]) / kick;
    worst = std::max(worst, std::abs(got - analytic(i * 1e-2)));
    worst_fine = std::max(worst_fine, std::abs(got - ref));
  }
  MESSAGE("10 ms step against the analytic mode: " << worst << ", against 0.25 ms steps: " << worst_fine
                                                   << " (per unit kick)");
  CHECK(worst < 0.03);
  CHECK(worst_fine < 0.03);
}
