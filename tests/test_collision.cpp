// Vehicle-vehicle collisions (issue 18): impulse model, impulses into the seven-mass model, soft contact, each
// against an independent number (closed forms, conservation laws, the vehicle model's own response).
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <random>

#include "case/parse_collision.h"
#include "case/reader.h"
#include "crashsim/case.h"
#include "crashsim/collision.h"
#include "crashsim/sim.h"
#include "crashsim/vehicle.h"
#include "presets.h"
#include "support.h"

using namespace crashsim;

namespace {

struct Plane : Terrain {
  SurfaceFriction f{0.9, 0.75, 0.9, 0.75, 0.17};
  bool sample(double, double, TerrainSample& out) const override {
    out = TerrainSample{};
    out.friction = f;
    return true;
  }
};

// A vehicle preset read once per name: loading a case is most of what building a Car costs (the suite runs under
// AddressSanitizer in CI).
const VehicleParams& preset(const std::string& name) {
  static std::map<std::string, VehicleParams> cache;
  const auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  return cache.emplace(name, test::vehicle_preset(name)).first->second;
}

struct Car {
  VehicleParams p;
  VehicleState s;
  VehicleModel m;
  VehicleScratch k;  // caches only: states copied from s may share it
};

Car car(const char* name, const Terrain& road, double x, double y, double heading_deg, double speed) {
  Car c{preset(name), {}, {}, {}};
  c.m = compile_vehicle(c.p);
  VehicleEnv env;
  env.terrain = &road;
  VehicleStart st;
  st.x_m = x, st.y_m = y, st.heading_rad = heading_deg * kPi / 180, st.speed_mps = speed;
  vehicle_init(c.m, env, st, c.s, c.k);
  return c;
}

// Linear momentum and angular momentum about the world origin of a set of rigid bodies.
struct Momenta {
  Vec3 P = Vec3::Zero(), L = Vec3::Zero();
};
Momenta momenta(const RigidBody& a, const RigidBody& b) {
  Momenta m;
  for (const RigidBody* r : {&a, &b}) {
    m.P += r->momentum();
    m.L += r->angular_momentum_Nms + r->cg_m.cross(r->momentum());
  }
  return m;
}

double kinetic(const RigidBody& b) {
  return 0.5 * b.mass_kg * b.velocity_mps.squaredNorm() + 0.5 * b.angular_velocity_radps.dot(b.angular_momentum_Nms);
}

Mat3 box_inertia(double m, double length, double width, double height) {
  return Vec3(m * (width * width + height * height) / 12, m * (length * length + height * height) / 12,
              m * (length * length + width * width) / 12)
      .asDiagonal();
}

}  // namespace

TEST_CASE("impulse: central collinear impact, delta-V and energy loss in closed form") {
  const double m1 = 1500, m2 = 1100, V10 = 15, V20 = 5;
  for (const double e : {0.0, 0.3, 0.7, 1.0}) {
    RigidBody b1 = rigid_body(m1, box_inertia(m1, 4.6, 1.8, 1.4), Vec3(0, 0, 0.5), Vec3(V10, 0, 0), Vec3::Zero(), 0);
    RigidBody b2 = rigid_body(m2, box_inertia(m2, 4.0, 1.7, 1.4), Vec3(4.5, 0, 0.5), Vec3(V20, 0, 0), Vec3::Zero(), 0);
    const double T0 = kinetic(b1) + kinetic(b2);
    CollisionParams cp;
    cp.restitution = e;
    const Collision c = rigid_collision(cp, b1, b2, Vec3(2.3, 0, 0.5), Vec3(1, 0, 0));
    const double dv1 = (V10 - V20) * (1 + e) / (1 + m1 / m2);
    const double m_star = m1 * m2 / (m1 + m2), lost = 0.5 * m_star * (1 - e * e) * (V10 - V20) * (V10 - V20);
    CHECK(V10 - b1.velocity_mps.x() == doctest::Approx(dv1).epsilon(1e-13));
    CHECK(c.delta_v_mps[0] == doctest::Approx(dv1).epsilon(1e-13));
    CHECK(c.delta_v_mps[1] == doctest::Approx(dv1 * m1 / m2).epsilon(1e-13));
    CHECK(c.energy_dissipated_J == doctest::Approx(lost).epsilon(1e-12).scale(1.0));
    CHECK(T0 - kinetic(b1) - kinetic(b2) == doctest::Approx(lost).epsilon(1e-10).scale(1.0));
    CHECK(c.restitution == doctest::Approx(e).epsilon(1e-12).scale(1.0));
    CHECK(c.closing_speed_mps == doctest::Approx(V10 - V20));
    CHECK(b1.angular_velocity_radps.norm() < 1e-14);
    // Frontal for the striking car (PDOF 0), from behind for the struck one (180 deg).
    CHECK(std::abs(c.pdof_rad[0]) < 1e-12);
    CHECK(std::abs(std::abs(c.pdof_rad[1]) - kPi) < 1e-12);
  }
}

TEST_CASE("impulse: rigid bodies, oblique off-centre: momentum, energy, full and sliding impact") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  int sliding = 0, full = 0;
  for (int k = 0; k < 200; ++k) {
    RigidBody b1 = rigid_body(1500, box_inertia(1500, 4.6, 1.8, 1.4), Vec3(0, 0, 0.55),
                              Vec3(12 + 3 * U(rng), 2 * U(rng), 0.1 * U(rng)), Vec3(0.2 * U(rng), 0.2 * U(rng), U(rng)), 0.3);
    RigidBody b2 = rigid_body(1100, box_inertia(1100, 4.0, 1.7, 1.4), Vec3(3.5, 2.0 * U(rng), 0.5),
                              Vec3(-3 * U(rng), 6 * U(rng), 0), Vec3(0, 0, U(rng)), 1.7);
    const Vec3 point(2.0 + 0.3 * U(rng), 1.0 * U(rng), 0.5 + 0.1 * U(rng));
    const Vec3 n = Vec3(1, 0.6 * U(rng), 0).normalized();
    CollisionParams cp;
    cp.restitution = 0.5 * (1 + U(rng));
    cp.contact_friction = 0.5 * (1 + U(rng));
    const Momenta m0 = momenta(b1, b2);
    const double T0 = kinetic(b1) + kinetic(b2);
    const Mat3 K = point_compliance(b1, point) + point_compliance(b2, point);
    const Vec3 u0 = point_velocity(b1, point) - point_velocity(b2, point);
    const ImpulseExchange ex = impulse_exchange(K, u0, n, cp.restitution, cp.contact_friction);
    const Collision c = rigid_collision(cp, b1, b2, point, n);
    if (!ex.happened) continue;
    const Momenta m1 = momenta(b1, b2);
    CHECK((m1.P - m0.P).norm() < 1e-11 * m0.P.norm());
    CHECK((m1.L - m0.L).norm() < 1e-11 * (m0.L.norm() + 1e4));
    // The dissipated energy equals the kinetic energy lost, and is never negative.
    CHECK(T0 - kinetic(b1) - kinetic(b2) == doctest::Approx(c.energy_dissipated_J).epsilon(1e-9).scale(T0));
    CHECK(c.energy_dissipated_J > -1e-9 * T0);
    CHECK(c.delta_v_mps[0] / c.delta_v_mps[1] == doctest::Approx(1100.0 / 1500.0).epsilon(1e-12));
    // At most (1 + e) times the points' relative speed (test "one collision: ...").
    CHECK(c.delta_v_mps[0] + c.delta_v_mps[1] <= (1 + cp.restitution) * u0.norm() * (1 + 1e-12));
    const Vec3 J = ex.impulse, Jt = J - J.dot(n) * n;
    if (ex.sliding) {
      ++sliding;
      CHECK(Jt.norm() == doctest::Approx(cp.contact_friction * J.dot(n)).epsilon(1e-12));
    } else {
      ++full;
      CHECK(Jt.norm() <= cp.contact_friction * J.dot(n) * (1 + 1e-12));
    }
  }
  MESSAGE("full " << full << " sliding " << sliding);
  CHECK(full > 20);
  CHECK(sliding > 20);
}

TEST_CASE("impulse: e = 0 with enough friction gives a common velocity at the impact point; little friction slides") {
  RigidBody b1 = rigid_body(1500, box_inertia(1500, 4.6, 1.8, 1.4), Vec3(0, 0, 0.55), Vec3(14, 1, 0),
                            Vec3(0, 0, 0.3), 0);
  RigidBody b2 = rigid_body(1100, box_inertia(1100, 4.0, 1.7, 1.4), Vec3(2.9, 2.6, 0.5), Vec3(0, -8, 0),
                            Vec3(0, 0, -0.2), -kPi / 2);
  const Vec3 point(2.0, 0.8, 0.5), n(0.2, 1, 0);
  {
    RigidBody a = b1, b = b2;
    CollisionParams cp;
    cp.restitution = 0, cp.contact_friction = 5;
    const Collision c = rigid_collision(cp, a, b, point, n);
    CHECK((point_velocity(a, point) - point_velocity(b, point)).norm() < 1e-12 * 15);
    CHECK(c.restitution == doctest::Approx(0).scale(1));
  }
  {
    RigidBody a = b1, b = b2;
    const Mat3 K = point_compliance(a, point) + point_compliance(b, point);
    const Vec3 u = point_velocity(a, point) - point_velocity(b, point);
    const ImpulseExchange ex = impulse_exchange(K, u, n.normalized(), 0.0, 0.05);
    REQUIRE(ex.sliding);
    const Vec3 nn = n.normalized(), J = ex.impulse, Jt = J - J.dot(nn) * nn;
    CHECK(Jt.norm() == doctest::Approx(0.05 * J.dot(nn)).epsilon(1e-12));
    CHECK(ex.separating_speed_mps == doctest::Approx(0).scale(15));  // e = 0: the normal approach stops
    CHECK((u - K * J - (u - K * J).dot(nn) * nn).norm() > 1.0);        // still sliding along the plane
  }
}

namespace {
// A force held at a body point for one step: the vehicle model's own response to a short pulse.
struct Pulse : BodyContact {
  Vec3 r_body{0, 0, 0}, F{0, 0, 0};
  void forces(const BodyPose& pose, const BodyTwist&, ContactForces& out) const override {
    out = ContactForces{};
    out.count = 1;
    out.f[0].point = pose.position + pose.rotation * r_body;
    out.f[0].force = F;
  }
};
}  // namespace

TEST_CASE("apply_impulse: the seven-mass model's own response to a short force pulse") {
  const Plane road;
  Car c = car("mid_sedan", road, 0, 0, 20, 12);
  for (int i = 0; i < 200; ++i) {  // settle into a turn so roll, pitch and their rates are not zero
    VehicleEnv env;
    env.terrain = &road;
    VehicleInputs in;
    in.steering_wheel_rad = 0.6;
    VehicleOutputs out;
    REQUIRE(vehicle_step(c.m, env, in, 1e-3, 0.0, c.s, c.k, out) == StepStatus::ok);
  }
  const double dt = 2e-5;
  Pulse pulse;
  pulse.r_body = Vec3(2.0, 0.6, c.p.bumper_height_m - c.p.cg_height_m);
  pulse.F = Vec3(-2500, 1800, 300) / dt;
  VehicleEnv env;
  env.terrain = &road;
  VehicleInputs in;
  in.steering_wheel_rad = 0.6;
  VehicleOutputs out;
  VehicleState with_pulse = c.s, kicked = c.s, coast = c.s;
  env.contact = &pulse;
  REQUIRE(vehicle_step(c.m, env, in, dt, 0.0, with_pulse, c.k, out) == StepStatus::ok);
  env.contact = nullptr;
  REQUIRE(vehicle_step(c.m, env, in, dt, 0.0, coast, c.k, out) == StepStatus::ok);
  // The impulse applied at the point where the pulse acts at mid-step, then the same step without it.
  Pulse mid = pulse;
  VehicleState half = c.s;
  REQUIRE(vehicle_step(c.m, env, in, dt / 2, 0.0, half, c.k, out) == StepStatus::ok);
  const Vec3 point = half.x.segment<3>(vs::kX) + [&] {
    const double cr = std::cos(half.x[vs::kRoll]), sr = std::sin(half.x[vs::kRoll]);
    const double cp = std::cos(half.x[vs::kPitch]), sp = std::sin(half.x[vs::kPitch]);
    const double cy = std::cos(half.x[vs::kYaw]), sy = std::sin(half.x[vs::kYaw]);
    Mat3 R;
    R << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr, sy * cp, sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr, -sp, cp * sr, cp * cr;
    return Vec3(R * mid.r_body);
  }() - (half.x.segment<3>(vs::kX) - c.s.x.segment<3>(vs::kX));
  apply_impulse(c.m, kicked, point, pulse.F * dt);
  REQUIRE(vehicle_step(c.m, env, in, dt, 0.0, kicked, c.k, out) == StepStatus::ok);
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  const Vec6 d_model = with_pulse.x.segment<6>(vs::kU) - coast.x.segment<6>(vs::kU);
  const Vec6 d_kick = kicked.x.segment<6>(vs::kU) - coast.x.segment<6>(vs::kU);
  MESSAGE("model dv " << d_model.transpose() << "\nkick  dv " << d_kick.transpose());
  CHECK((d_kick.head<3>() - d_model.head<3>()).norm() < 2e-3 * d_model.head<3>().norm());
  CHECK((d_kick.tail<3>() - d_model.tail<3>()).norm() < 2e-3 * d_model.tail<3>().norm());
  // A plain rigid body of the total mass and the seven masses' inertia answers differently: the test can fail.
  RigidBody rb = rigid_body(c.m, c.s);
  const Vec3 w0 = rb.angular_velocity_radps;
  apply_impulse(rb, point, pulse.F * dt);
  CHECK((rb.angular_velocity_radps - w0 - d_model.tail<3>()).norm() > 2e-2 * d_model.tail<3>().norm());
  // The point's compliance predicts the kick's change of the point velocity.
  VehicleState s = c.s;
  const Vec3 J(-2500, 1800, 300);
  const Vec3 v0 = point_velocity(s, point);
  const Mat3 K = point_compliance(c.m, s, point);
  apply_impulse(c.m, s, point, J);
  CHECK((point_velocity(s, point) - v0 - K * J).norm() < 1e-12 * (K * J).norm());
}

TEST_CASE("impulse: two real vehicles, oblique off-centre: momentum conserved to round-off") {
  const Plane road;
  for (const double e : {0.0, 0.2, 0.6}) {
    Car a = car("mid_sedan", road, 0, 0, 0, 12);
    // The compact car comes from the left, its front 2 cm into the sedan's left side, slightly turned.
    Car b = car("compact_car", road, 0.8, 0.9 + 1.8 - 0.02, -80, 10);
    // Roll, pitch, their rates and the unsprung masses' vertical speeds all non-zero.
    a.s.x[vs::kRoll] = 0.02, a.s.x[vs::kPitch] = -0.01;
    a.s.x.segment<3>(vs::kU + 3) = Vec3(0.1, -0.05, 0.25);
    a.s.x[vs::kU + vs::kAxleZ[0]] = 0.05, a.s.x[vs::kU + vs::kNodeZ + 1] = -0.1;
    b.s.x.segment<3>(vs::kU + 3) = Vec3(-0.05, 0.02, -0.3);
    const ContourContact cc = contour_contact(a.p, a.s, b.p, b.s);
    REQUIRE(cc.touching);
    CHECK(cc.normal.y() == doctest::Approx(1).epsilon(1e-9));  // the sedan's struck side
    CollisionParams cp;
    cp.restitution = e;
    cp.contact_friction = 0.6;
    // Over a step the exchange is placed at first touch (the poses moved back by the time since, and on at the new
    // speeds): the moves turn the point masses' arms, so the pair's momentum then holds to 1e-5 (measured 2.4e-6 to
    // 6.7e-6 of it). The exchange itself, with no step time since the outlines met, conserves it to round-off.
    {
      Car a2 = a, b2 = b;
      PairState st;
      Collision rec;
      const Momenta m0 = momenta(rigid_body(a2.m, a2.s), rigid_body(b2.m, b2.s));
      CHECK_FALSE(collision_step(cp, a2.m, a2.s, b2.m, b2.s, 1.0, 5e-4, st, rec));
      const Momenta m1 = momenta(rigid_body(a2.m, a2.s), rigid_body(b2.m, b2.s));
      CHECK((m1.P - m0.P).norm() < 1e-5 * m0.P.norm());
    }
    PairState st;
    const Momenta m0 = momenta(rigid_body(a.m, a.s), rigid_body(b.m, b.s));
    Collision rec;
    CHECK_FALSE(collision_step(cp, a.m, a.s, b.m, b.s, 1.0, 0.0, st, rec));
    REQUIRE(st.active);
    const Momenta m1 = momenta(rigid_body(a.m, a.s), rigid_body(b.m, b.s));
    CHECK((m1.P - m0.P).norm() < 1e-12 * m0.P.norm());
    CHECK((m1.L - m0.L).norm() < 1e-12 * (m0.L.norm() + m0.P.norm()));
    CHECK((m1.P - m0.P).norm() < 1e-9);
    {
      // The next step, the outlines still overlapped by the impact's 2 cm: the pressing contact's force (with e = 0
      // the points stopped together, so the overlap's spring pushes) conserves momentum to round-off as well.
      const Vec3 v0 = a.s.x.segment<3>(vs::kU);
      CHECK_FALSE(collision_step(cp, a.m, a.s, b.m, b.s, 1.0 + 5e-4, 5e-4, st, rec));
      const Momenta m2 = momenta(rigid_body(a.m, a.s), rigid_body(b.m, b.s));
      CHECK((m2.P - m0.P).norm() < 1e-12 * m0.P.norm());
      CHECK((m2.L - m0.L).norm() < 1e-12 * (m0.L.norm() + m0.P.norm()));
      if (e == 0) CHECK((a.s.x.segment<3>(vs::kU) - v0).norm() > 1e-4);
    }
    REQUIRE(collision_finish(cp, st, rec));
    CHECK(rec.delta_v_mps[0] / rec.delta_v_mps[1] == doctest::Approx(b.p.total_mass_kg() / a.p.total_mass_kg()).epsilon(1e-12));
    CHECK(rec.restitution == doctest::Approx(e).epsilon(1e-9).scale(1));
    CHECK(rec.energy_dissipated_J > 0);
    // Struck on its left side while sliding forward past the other car: the sedan's force comes from the left and
    // ahead (between atan(1/mu) and 90 deg); the compact car is hit in front. Opposite forces in the world.
    CHECK(rec.pdof_rad[0] * 180 / kPi > std::atan2(1.0, 0.6) * 180 / kPi - 1);
    CHECK(rec.pdof_rad[0] * 180 / kPi < 90);
    CHECK(std::abs(rec.pdof_rad[1]) * 180 / kPi < 45);
    const double world_gap = std::remainder(rec.pdof_rad[0] - rec.pdof_rad[1] + 80 * kPi / 180, 2 * kPi);
    CHECK(std::abs(world_gap) == doctest::Approx(kPi).epsilon(1e-12));
  }
}

namespace {

struct SoftRun {
  Collision rec, second;  // second: the re-contact (RearEnd::recontact_mps)
  bool ended = false, second_ended = false;
  Vec3 P0 = Vec3::Zero(), P1 = Vec3::Zero();
  double t_end = 0;
};

// One car's mass and yaw inertia set to a staged test's (the body carries the difference), for the soft contact.
struct TestMass {
  double mass_kg = 0, yaw_inertia_kgm2 = 0;
};
void set_mass(Car& c, const TestMass& t) {
  if (!(t.mass_kg > 0)) return;
  const double point_masses = c.p.axle_mass_kg[0] + c.p.axle_mass_kg[1] + 4 * c.p.wheel_mass_kg;
  const double scale = (t.mass_kg - point_masses) / c.p.body_mass_kg;
  c.p.body_mass_kg *= scale;
  c.p.body_inertia_kgm2 *= scale;
  c.p.body_inertia_kgm2.z() = t.yaw_inertia_kgm2 * (c.p.body_mass_kg / t.mass_kg);
}

// The set-up of a soft rear-end: lateral offset, the striking car's speed, optionally a staged test's masses and crush
// stiffnesses (striking car's front, struck car's rear), and a re-contact: once the first contact has ended, the
// striking car is sent back at the struck one with this approach speed.
struct RearEnd {
  double offset_m = 0, speed_mps = 15, recontact_mps = 0;
  std::array<TestMass, 2> masses{};
  CollisionParams crush{};
};

// Sedan into the back of a compact car at rest on a frictionless road (no tyre, drag or rolling forces: the pair's
// momentum is theirs alone), both vehicles stepped by vehicle_step, the contact once per step.
SoftRun soft_rear_end(double e, double dt, const RearEnd& set = {}) {
  Plane road;
  road.f = SurfaceFriction{0, 0, 0, 0, 0.17};
  Car a = car("mid_sedan", road, 0, 0, 0, set.speed_mps);
  Car b = car("compact_car", road, 2.0 + 2.2 + 0.05, set.offset_m, 0, 0);
  set_mass(a, set.masses[0]), set_mass(b, set.masses[1]);
  for (Car* c : {&a, &b}) c->p.drag_area_m2 = 0, c->p.rolling_resistance = 0, c->m = compile_vehicle(c->p);
  CollisionParams cp = set.crush;
  cp.model = CollisionModel::soft;
  cp.restitution = e;
  PairState st;
  SoftRun r;
  r.P0 = rigid_body(a.m, a.s).momentum() + rigid_body(b.m, b.s).momentum();
  VehicleEnv env;
  env.terrain = &road;
  VehicleInputs in;
  VehicleOutputs out;
  const long n = std::lround(1.0 / dt);
  const bool again = set.recontact_mps > 0;
  for (long k = 1; k <= n && !(again ? r.second_ended : r.ended); ++k) {
    REQUIRE(vehicle_step(a.m, env, in, dt, 0.0, a.s, a.k, out) == StepStatus::ok);
    REQUIRE(vehicle_step(b.m, env, in, dt, 0.0, b.s, b.k, out) == StepStatus::ok);
    if (!r.ended) {
      if (collision_step(cp, a.m, a.s, b.m, b.s, k * dt, dt, st, r.rec)) r.ended = true;
      // The striking car's CG speed set to the struck one's plus the re-contact's approach.
      if (r.ended && again) a.s.x[vs::kU] = b.s.x[vs::kU] + set.recontact_mps;
    } else {
      r.second_ended = collision_step(cp, a.m, a.s, b.m, b.s, k * dt, dt, st, r.second);
    }
    r.t_end = k * dt;
  }
  r.P1 = rigid_body(a.m, a.s).momentum() + rigid_body(b.m, b.s).momentum();
  return r;
}

}  // namespace

TEST_CASE("soft contact: rear-end, momentum, target restitution, delta-V converging with dt") {
  for (const double e : {0.1, 0.4}) {
    std::array<double, 3> dv{};
    const std::array<double, 3> dts = {1e-3, 5e-4, 2.5e-4};
    for (int i = 0; i < 3; ++i) {
      const SoftRun r = soft_rear_end(e, dts[i]);
      REQUIRE(r.ended);
      const Collision& c = r.rec;
      dv[i] = c.delta_v_mps[0];
      const double rel_pre = c.v_pre_mps[0].x() - c.v_pre_mps[1].x(), rel_post = c.v_post_mps[1].x() - c.v_post_mps[0].x();
      MESSAGE("e " << e << " dt " << dts[i] << ": dv " << c.delta_v_mps[0] << " " << c.delta_v_mps[1] << " restitution "
                   << c.restitution << " (CG " << rel_post / rel_pre << ") duration " << r.t_end - c.t_s << " crush "
                   << c.crush[0].max_depth_m << " " << c.crush[1].max_depth_m << " E " << c.energy_dissipated_J);
      // The road pushes up and down only (the pair pitches and bounces on its springs): horizontal momentum is the
      // pair's own.
      CHECK((r.P1 - r.P0).head<2>().norm() < 1e-9 * r.P0.norm());
      CHECK(c.restitution == doctest::Approx(e).epsilon(0).scale(1).epsilon(0.05));
      CHECK(std::abs(rel_post / rel_pre - e) < 0.05);
      CHECK(c.delta_v_mps[0] / c.delta_v_mps[1] == doctest::Approx(1100.0 / 1500.0).epsilon(1e-9));
      CHECK(c.crush[0].zone == CrushZoneId::front);
      CHECK(c.crush[1].zone == CrushZoneId::rear);
      CHECK(c.model == CollisionModel::soft);
    }
    // First order in dt (the kick after the step), down to the 1e-5 of the separation step's timing.
    CHECK(std::abs(dv[1] - dv[2]) < 0.6 * std::abs(dv[0] - dv[2]) + 2e-5 * dv[2]);
    CHECK(std::abs(dv[0] - dv[2]) < 2e-3 * dv[2]);
  }
}

namespace {

CaseContext assets_context() {
  CaseContext ctx;
  ctx.case_file = "case.json";
  ctx.assets_dir = std::string(CRASHSIM_SOURCE_DIR) + "/assets";
  return ctx;
}

CollisionSettings settings(const char* text) {
  const Json j = Json::parse(text);
  ObjReader r(j, "case.json", "/collision");
  return parse_collision(&r, assets_context(), {"A", "B", "C"}, {"suv", "compact_car", "my_own_car"});
}

std::string settings_error(const char* text) {
  try {
    settings(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool same(const CrushStiffness& a, const CrushStiffness& b) {
  for (const CrushZoneId z : {CrushZoneId::front, CrushZoneId::side, CrushZoneId::rear})
    if (a.zone(z).A_N_per_m != b.zone(z).A_N_per_m || a.zone(z).B_N_per_m2 != b.zone(z).B_N_per_m2) return false;
  return true;
}

}  // namespace

TEST_CASE("parse_collision: defaults, classes by preset, overrides, per-pair values, errors") {
  const CollisionSettings d = parse_collision(nullptr, assets_context(), {"A", "B", "C"}, {"suv", "compact_car", "x"});
  CHECK(d.defaults.model == CollisionModel::impulse);
  CHECK(d.defaults.restitution == 0.1);
  CHECK(d.defaults.contact_friction == 0.5);
  REQUIRE(d.vehicle_crush.size() == 3);
  CHECK(d.vehicle_crush[0].front.B_N_per_m2 > d.vehicle_crush[1].front.B_N_per_m2);  // suv stiffer than compact
  CHECK(same(d.vehicle_crush[2], CrushStiffness{}));  // unknown preset: the default class, equal to the C++ default

  const CollisionSettings s = settings(R"({"model": "soft", "restitution": 0.3, "contact_friction": 0.4,
      "vehicle_crush": [{"vehicle": "B", "class": "suv", "front": {"B_N_per_m2": 500000}}],
      "pairs": [{"vehicles": ["C", "A"], "model": "impulse", "restitution": 0.2}]})");
  const CollisionParams ab = s.for_pair(0, 1), ac = s.for_pair(0, 2);
  CHECK(ab.model == CollisionModel::soft);
  CHECK(ab.restitution == 0.3);
  CHECK(ab.crush[1].front.B_N_per_m2 == 500000);
  CHECK(ab.crush[1].side.B_N_per_m2 == d.vehicle_crush[0].side.B_N_per_m2);  // the suv class's side
  CHECK(ac.model == CollisionModel::impulse);
  CHECK(ac.restitution == 0.2);
  CHECK(ac.contact_friction == 0.4);  // inherited from the case's model
  CHECK(same(ac.crush[0], d.vehicle_crush[0]));
  const CollisionSettings all = settings(R"({"crush": {"side": {"A_N_per_m": 1000, "B_N_per_m2": 2000}}})");
  for (const CrushStiffness& c : all.vehicle_crush) CHECK(c.side.B_N_per_m2 == 2000);
  CHECK(all.vehicle_crush[0].front.B_N_per_m2 == CrushStiffness{}.front.B_N_per_m2);

  CHECK(settings_error(R"({"modle": "soft"})").find("/collision/modle: unknown key") != std::string::npos);
  CHECK(settings_error(R"({"model": "elastic"})").find("/collision/model") != std::string::npos);
  CHECK(settings_error(R"({"restitution": 1.5})").find("/collision/restitution: expected a number in [0, 1]") !=
        std::string::npos);
  CHECK(settings_error(R"({"pairs": [{"vehicles": ["A", "D"]}]})").find("/collision/pairs/0/vehicles/1: expected the name of a vehicle") != std::string::npos);
  CHECK(settings_error(R"({"pairs": [{"vehicles": ["A", "A"]}]})").find("two different vehicles") != std::string::npos);
  CHECK(settings_error(R"({"pairs": [{"vehicles": ["A", "B"]}, {"vehicles": ["B", "A"]}]})").find("/collision/pairs/1/vehicles: expected each pair once") != std::string::npos);
  CHECK(settings_error(R"({"crush": {"class": "tank"}})").find("/collision/crush/class: expected a crush class (compact_car, mid_sedan, suv)") != std::string::npos);
  CHECK(settings_error(R"({"vehicle_crush": [{"vehicle": "A"}, {"vehicle": "A"}]})").find("/collision/vehicle_crush/1/vehicle: expected each vehicle once") != std::string::npos);
  CHECK(settings_error(R"({"crush": {"front": {"B_N_per_m2": 0}}})").find("/collision/crush/front/B_N_per_m2") != std::string::npos);
}

TEST_CASE("assets/crush.json: every class's A and B follow from its stated Campbell inputs") {
  const Json lib = Json::parse(std::ifstream(std::string(CRASHSIM_SOURCE_DIR) + "/assets/crush.json"));
  int zones = 0;
  for (const auto& [name, cls] : lib.at("classes").items()) {
    for (const char* z : {"front", "side", "rear"}) {
      const Json& zone = cls.at(z);
      const Json& c = zone.at("campbell");
      const double m = c.at("mass_kg"), w = c.at("width_m"), V = c.at("speed_kmh").get<double>() / 3.6;
      const double C = c.at("crush_m"), b0 = c.at("no_damage_kmh").get<double>() / 3.6, b1 = (V - b0) / C;
      CHECK(zone.at("A_N_per_m").get<double>() == doctest::Approx(m * b0 * b1 / w).epsilon(0.005));
      CHECK(zone.at("B_N_per_m2").get<double>() == doctest::Approx(m * b1 * b1 / w).epsilon(0.005));
      ++zones;
    }
  }
  CHECK(zones == 9);
}

namespace {

// A vehicle's contour in the world for a level body (roll and pitch zero): corners rotated by the yaw.
std::vector<Vec2> level_outline(const Car& c) {
  std::vector<Vec2> out;
  const double yaw = c.s.x[vs::kYaw], cy = std::cos(yaw), sy = std::sin(yaw);
  for (const Vec2& p : c.p.contour_m)
    out.push_back(Vec2(c.s.x[vs::kX] + cy * p.x() - sy * p.y(), c.s.x[vs::kY] + sy * p.x() + cy * p.y()));
  return out;
}

// Points where the two outlines cross.
std::vector<Vec2> crossings(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  std::vector<Vec2> out;
  const auto cross = [](const Vec2& u, const Vec2& v) { return u.x() * v.y() - u.y() * v.x(); };
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j) {
      const Vec2 p = a[i], r = a[(i + 1) % a.size()] - p, q = b[j], s = b[(j + 1) % b.size()] - q;
      const double d = cross(r, s);
      if (d == 0) continue;
      const double t = cross(q - p, s) / d, u = cross(q - p, r) / d;
      if (t >= 0 && t <= 1 && u >= 0 && u <= 1) out.push_back(p + t * r);
    }
  return out;
}

void level(Car& c) { c.s.x[vs::kRoll] = c.s.x[vs::kPitch] = 0; }

}  // namespace

TEST_CASE("contour contact: struck edge, common chord, depth, order of the pair") {
  const Plane road;
  // The compact car's front 3 cm into the sedan's rear, 0.2 m to the left: a thin overlap as deep as the push.
  Car a = car("mid_sedan", road, 0, 0, 0, 0);
  Car b = car("compact_car", road, -2.65 - 1.8 + 0.03, 0.2, 0, 0);
  level(a), level(b);
  ContourContact c = contour_contact(a.p, a.s, b.p, b.s);
  REQUIRE(c.touching);
  CHECK(c.normal.x() < -0.999);  // out of the sedan's rear, toward the compact car
  CHECK(c.depth_m == doctest::Approx(0.03).epsilon(1e-3));  // along the normal, tilted 1.6 deg by the chamfers
  // Across: from the compact car's lower chamfer (3 cm of it inside) to where the sedan's upper chamfer leaves it.
  CHECK(c.width_m == doctest::Approx(0.68 + 0.43).epsilon(2e-3));
  const ContourContact swapped = contour_contact(b.p, b.s, a.p, a.s);
  CHECK((swapped.normal + c.normal).norm() < 1e-9);  // the same plane, from the other side
  CHECK(swapped.area_m2 == doctest::Approx(c.area_m2).epsilon(1e-9));
  // Corner into corner: moved in along a diagonal until the outlines overlap; the normal is perpendicular to the
  // chord through the two points where the outlines cross.
  int found = 0;
  for (const double heading : {-110.0, -125.0, -150.0}) {
    const Vec2 dir(std::cos((heading + 180) * kPi / 180), std::sin((heading + 180) * kPi / 180));
    // Settled once; on the level plane moving it is setting its CG (vehicle_init at each place gave the same state).
    Car d = car("compact_car", road, 0, 0, heading, 0);
    level(d);
    for (double r = 4.0; r > 1.5; r -= 0.005) {
      d.s.x[vs::kX] = 1.9 + r * dir.x(), d.s.x[vs::kY] = 0.8 + r * dir.y();
      c = contour_contact(a.p, a.s, d.p, d.s);
      if (!c.touching || c.depth_m < 0.01) continue;
      const std::vector<Vec2> x = crossings(level_outline(a), level_outline(d));
      REQUIRE(x.size() == 2);
      const Vec2 chord = x[1] - x[0];
      CHECK(std::abs(c.normal.dot(chord)) < 1e-9 * chord.norm());
      CHECK(c.normal.dot(Vec2(d.s.x[vs::kX], d.s.x[vs::kY])) > 0);  // toward the compact car
      CHECK((contour_contact(d.p, d.s, a.p, a.s).normal + c.normal).norm() < 1e-9);
      Car placed = car("compact_car", road, d.s.x[vs::kX], d.s.x[vs::kY], heading, 0);  // what moving it stands for
      level(placed);
      CHECK(placed.s.x == d.s.x);
      ++found;
      break;
    }
  }
  CHECK(found == 3);
  Car far = car("compact_car", road, 8, 0, 0, 0);
  CHECK_FALSE(contour_contact(a.p, a.s, far.p, far.s).touching);
}

TEST_CASE("impulse model through the world step: rear-end on a frictionless road, one record per contact") {
  Plane road;
  road.f = SurfaceFriction{0, 0, 0, 0, 0.17};
  Car a = car("mid_sedan", road, 0, 0, 0, 15);
  Car b = car("compact_car", road, 2.0 + 2.2 + 0.05, 0, 0, 0);
  for (Car* c : {&a, &b}) c->p.drag_area_m2 = 0, c->p.rolling_resistance = 0, c->m = compile_vehicle(c->p);
  CollisionParams cp;
  cp.restitution = 0.2;
  PairState st;
  st.vehicles = {3, 5};
  VehicleEnv env;
  env.terrain = &road;
  VehicleInputs in;
  VehicleOutputs out;
  std::vector<Collision> records;
  const double dt = 5e-4;
  for (long k = 1; k <= 1200; ++k) {
    REQUIRE(vehicle_step(a.m, env, in, dt, 0.0, a.s, a.k, out) == StepStatus::ok);
    REQUIRE(vehicle_step(b.m, env, in, dt, 0.0, b.s, b.k, out) == StepStatus::ok);
    Collision rec;
    if (collision_step(cp, a.m, a.s, b.m, b.s, k * dt, dt, st, rec)) records.push_back(rec);
  }
  REQUIRE(records.size() == 1);
  const Collision& c = records[0];
  const double m1 = a.p.total_mass_kg(), m2 = b.p.total_mass_kg();
  const double point_mass = 15 * (1 + cp.restitution) * m2 / (m1 + m2);
  MESSAGE("dv " << c.delta_v_mps[0] << " (point masses " << point_mass << "), restitution " << c.restitution
                << ", t " << c.t_s << ", pdof " << c.pdof_rad[0] << " " << c.pdof_rad[1] << ", ees " << c.ees_mps[0]
                << " " << c.ees_mps[1]);
  CHECK(c.vehicles == std::array<int, 2>{3, 5});
  CHECK(c.delta_v_mps[0] / c.delta_v_mps[1] == doctest::Approx(m2 / m1).epsilon(1e-9));
  CHECK(c.restitution == doctest::Approx(0.2).epsilon(0.01));
  // The impulse acts at bumper height, off the CGs: it also pitches both bodies, which takes a little of the
  // point-mass delta-V.
  CHECK(c.delta_v_mps[0] < point_mass);
  CHECK(c.delta_v_mps[0] > 0.99 * point_mass);
  CHECK(c.t_s == doctest::Approx(0.05 / 15).epsilon(0.2));
}

TEST_CASE("soft contact: offset rear-end (corner loading), restitution and momentum") {
  for (const double e : {0.1, 0.4}) {
    const SoftRun r = soft_rear_end(e, 5e-4, RearEnd{0.9});
    REQUIRE(r.ended);
    const Collision& c = r.rec;
    MESSAGE("offset e " << e << ": dv " << c.delta_v_mps[0] << " " << c.delta_v_mps[1] << " restitution "
                        << c.restitution << " duration " << r.t_end - c.t_s << " crush " << c.crush[0].max_depth_m
                        << " " << c.crush[1].max_depth_m << " width " << c.crush[0].width_m);
    CHECK((r.P1 - r.P0).norm() < 1e-3 * r.P0.norm());
    CHECK(std::abs(c.restitution - e) < 0.05);
  }
}

TEST_CASE("soft contact: elastic (e = 1) ends by separation and keeps its crush profile") {
  const SoftRun r = soft_rear_end(1.0, 5e-4);
  REQUIRE(r.ended);
  CHECK(std::abs(r.rec.restitution - 1.0) < 0.05);
  CHECK(r.rec.crush[0].max_depth_m > 0.1);
  CHECK(r.rec.crush[1].max_depth_m > r.rec.crush[0].max_depth_m);  // the softer rear takes the larger share
  CHECK(r.rec.crush[0].width_m > 1.0);
}

namespace {

// RICSAC staged collisions (Calspan for NHTSA, 1978). Per vehicle, from Jones & Baum, DOT HS 805 040, as tabulated in
// J. Neades, PhD thesis, De Montfort University 2011, Appendix D: mass, yaw inertia, CG to front and rear end, width,
// damage offset D (centre of the damaged width from the CG line). Impact speeds: Vossou & Koulocheris, Mobility &
// Vehicle Mechanics 44(3) 2018, Table 1 (from the RICSAC reports). Measured delta-V (accelerometers transformed to the
// CG): Brach & Smith, SAE 2002-01-1181, and McHenry & McHenry, both as tabulated in Neades Table 5.3.
struct RicsacCar {
  double m, Izz, front, rear, width, D;
};
struct Ricsac {
  int test;
  char kind;  // 'r' front into the rear of a stopped car at 10 deg, 's' front into the side at 90, 'h' head-on at 10
  RicsacCar c1, c2;
  double v1, v2;                      // m/s, along each car's heading
  double dv1_bs, dv2_bs, dv1_mc, dv2_mc;  // measured, m/s (Brach & Smith; McHenry & McHenry)
};
const RicsacCar kTorino3{2244, 5413, 2.51, 2.90, 1.96, 0.56}, kPinto3{1415, 2692, 2.12, 2.33, 1.71, 0.13};
const std::array<Ricsac, 8> kRicsac = {{
    {3, 'r', kTorino3, kPinto3, 9.48, 0, 4.20, 6.88, 4.25, 7.06},
    {4, 'r', {2259, 5447, 2.51, 2.90, 1.96, 0.41}, {1447, 2752, 2.12, 2.33, 1.71, -0.23}, 17.30, 0, 8.31, 9.66, 8.36, 9.92},
    {5, 'r', {2086, 5031, 2.51, 2.90, 1.96, 0.52}, {1147, 1484, 1.93, 2.13, 1.54, -0.04}, 17.75, 0, 7.06, 11.13, 7.24, 11.40},
    {8, 's', {2031, 4899, 2.51, 2.90, 1.96, 0.0}, {2136, 5152, 2.51, 2.90, 1.96, 0.38}, 9.30, 9.30, 6.97, 4.78, 6.66, 4.92},
    {9, 's', {1023, 1323, 1.93, 2.13, 1.54, 0.04}, {2222, 5359, 2.51, 2.90, 1.96, 1.73}, 9.48, 9.48, 8.72, 3.84, 8.90, 3.67},
    {10, 's', {1046, 1352, 1.93, 2.13, 1.54, -0.07}, {2141, 5162, 2.51, 2.90, 1.96, 1.69}, 14.89, 14.89, 12.83, 5.86, 15.20, 5.59},
    {11, 'h', {1379, 2624, 2.12, 2.33, 1.71, -0.32}, {2200, 5305, 2.51, 2.90, 1.96, -0.33}, 9.12, 9.12, 11.18, 7.20, 10.95, 7.02},
    {12, 'h', {1420, 2700, 2.12, 2.33, 1.71, 0.07}, {2046, 4935, 2.51, 2.90, 1.96, -0.27}, 15.40, 14.08, 18.77, 11.26, 18.24, 11.93},
}};

Vec3 planar(double x, double y) { return Vec3(x, y, 0.5); }
Vec3 heading_vec(double deg) { return Vec3(std::cos(deg * kPi / 180), std::sin(deg * kPi / 180), 0); }

// The test's impact configuration as two rigid bodies: car 1 at the origin heading +x, its damage centre (front, offset
// D) the impact point; car 2 placed so that its damage centre (rear, side or front, offset D) is the same point.
// Returns the point and the contact normal (from 1 toward 2).
std::pair<Vec3, Vec3> ricsac_bodies(const Ricsac& t, RigidBody& b1, RigidBody& b2) {
  const Vec3 P = planar(t.c1.front, t.c1.D);
  double yaw2 = 0;
  Vec3 s2 = Vec3::Zero(), n = Vec3::UnitX();  // car 2's damage centre in its own frame; the normal
  if (t.kind == 'r') yaw2 = 10, s2 = Vec3(-t.c2.rear, t.c2.D, 0), n = heading_vec(yaw2);
  if (t.kind == 's') yaw2 = -90, s2 = Vec3(t.c2.D, -t.c2.width / 2, 0), n = Vec3(1, 0, 0);
  if (t.kind == 'h') yaw2 = 170, s2 = Vec3(t.c2.front, t.c2.D, 0), n = -heading_vec(yaw2);
  const double c = std::cos(yaw2 * kPi / 180), s = std::sin(yaw2 * kPi / 180);
  const Vec3 cg2 = P - Vec3(c * s2.x() - s * s2.y(), s * s2.x() + c * s2.y(), 0);
  const auto inertia = [](const RicsacCar& k) { return Mat3(Vec3(k.Izz, k.Izz, k.Izz).asDiagonal()); };
  b1 = rigid_body(t.c1.m, inertia(t.c1), planar(0, 0), Vec3(t.v1, 0, 0), Vec3::Zero(), 0);
  b2 = rigid_body(t.c2.m, inertia(t.c2), cg2, t.v2 * heading_vec(yaw2), Vec3::Zero(), yaw2 * kPi / 180);
  return {P, n};
}

}  // namespace

TEST_CASE("RICSAC staged collisions: impulse model delta-V against the measured values") {
  // The case defaults (restitution 0.1, contact friction 0.5): a prediction, nothing fitted to the tests.
  CollisionParams cp;
  double sum_rel = 0;
  int n = 0;
  for (const Ricsac& t : kRicsac) {
    RigidBody b1, b2;
    const auto [P, nrm] = ricsac_bodies(t, b1, b2);
    const Collision c = rigid_collision(cp, b1, b2, P, nrm);
    const std::array<double, 2> model = {c.delta_v_mps[0], c.delta_v_mps[1]};
    const std::array<double, 2> bs = {t.dv1_bs, t.dv2_bs}, mc = {t.dv1_mc, t.dv2_mc};
    for (int v = 0; v < 2; ++v) {
      const double rel = (model[v] - bs[v]) / bs[v];
      sum_rel += std::abs(rel), ++n;
      MESSAGE("RICSAC " << t.test << " car " << v + 1 << ": model " << model[v] << " m/s, measured " << bs[v] << " / "
                        << mc[v] << " (" << 100 * rel << " %)");
      CHECK(std::abs(rel) < 0.30);
    }
  }
  MESSAGE("mean |error| " << 100 * sum_rel / n << " %");
  CHECK(sum_rel / n < 0.15);
}

namespace {

// Rear-end test i of kRicsac (3, 4, 5) in soft contact: both cars as the presets' seven-mass models with the test's
// mass and yaw inertia, their published CRASH coefficients (Jones & Baum via Neades, Appendix D: striking car's
// front, struck car's rear; N/cm -> N/m, N/cm^2 -> N/m^2), the damage centres aligned laterally, collinear (the
// tests' 10 deg yaw left out), target restitution 0.1 (the default).
SoftRun ricsac_soft(int i) {
  const std::array<std::array<double, 4>, 3> AB = {{{62400, 230000, 68400, 280000},
                                                   {62400, 230000, 68400, 280000},
                                                   {62400, 230000, 64100, 260000}}};
  const Ricsac& t = kRicsac[i];
  CollisionParams cp;
  cp.crush[0].front = CrushZone{AB[i][0], AB[i][1]};
  cp.crush[1].rear = CrushZone{AB[i][2], AB[i][3]};
  RearEnd set;
  set.offset_m = t.c1.D - t.c2.D, set.speed_mps = t.v1, set.crush = cp;
  set.masses = {TestMass{t.c1.m, t.c1.Izz}, TestMass{t.c2.m, t.c2.Izz}};
  return soft_rear_end(0.1, 5e-4, set);
}

}  // namespace

TEST_CASE("RICSAC staged collisions: soft contact delta-V on the rear-end tests (3, 4, 5)") {
  for (int i = 0; i < 3; ++i) {
    const Ricsac& t = kRicsac[i];
    const SoftRun r = ricsac_soft(i);
    REQUIRE(r.ended);
    // The contact runs until the target restitution is reached: the striking car's delta-V is the central impact's
    // with the achieved restitution, (1 + e) v / (1 + m1/m2), less what the 0.1-0.6 m offset lets the bodies turn
    // (an eccentric impulse meets a smaller effective mass). Before the contact plane was kept, test 4's outlines'
    // normal turned 52 deg and the contact ended at 0.82 of it.
    const double central = (1 + r.rec.restitution) * t.v1 / (1 + t.c1.m / t.c2.m);
    MESSAGE("RICSAC " << t.test << ": central impact " << central << " m/s");
    CHECK(r.rec.delta_v_mps[0] < central);
    CHECK(r.rec.delta_v_mps[0] > 0.97 * central);
    const std::array<double, 2> bs = {t.dv1_bs, t.dv2_bs};
    for (int v = 0; v < 2; ++v) {
      const double rel = (r.rec.delta_v_mps[v] - bs[v]) / bs[v];
      MESSAGE("RICSAC " << t.test << " car " << v + 1 << ": soft " << r.rec.delta_v_mps[v] << " m/s, measured " << bs[v]
                        << " (" << 100 * rel << " %), restitution " << r.rec.restitution << ", crush "
                        << r.rec.crush[v].max_depth_m << " m");
      // Measured: within 18 % (test 4's struck car; the measured delta-V of test 4 do not conserve momentum by 40 %,
      // the model's do). The impulse model's bound was 30 %.
      CHECK(std::abs(rel) < 0.20);
    }
  }
}

TEST_CASE("RICSAC 3 rest positions: one run-out drag for both cars, fitted on the Torino, places the Pinto") {
  // Published run-outs from impact to rest (pycrash RICSACtestMatrix.xlsx, row VC3, after Day, SAE 2004-01-1207):
  // Torino 111.4 ft, Pinto 181.5 ft. The post-impact wheel states are not published where this project can reach
  // them, so the cars' run-out drag f is not known; taking one f for both (same pavement, both rolling with damage)
  // and fitting it on the Torino leaves the Pinto's run-out as a prediction: d2 = d1 (u2 / u1)^2 for straight
  // run-outs at constant deceleration from the post-impact speeds u.
  const double d1 = 111.4 * 0.3048, d2 = 181.5 * 0.3048;
  const Ricsac& t = kRicsac[0];
  const auto pinto_runout = [&](double u1, double u2) { return d1 * (u2 / u1) * (u2 / u1); };
  // The assumption checked on the measured delta-V (both cars in line, the Pinto at rest): 57.6 m, +4 %.
  const double measured = pinto_runout(t.v1 - t.dv1_bs, t.dv2_bs);
  MESSAGE("measured delta-V: Pinto run-out " << measured << " m against " << d2 << " m");
  CHECK(std::abs(measured - d2) / d2 < 0.06);
  // The drag this implies (0.041 g) is 3x what the presets' free rolling gives (0.013 g): damage and partial braking.
  const double f = (t.v1 - t.dv1_bs) * (t.v1 - t.dv1_bs) / (2 * 9.80665 * d1);
  CHECK(f > 0.035);
  CHECK(f < 0.05);
  // The models' post-impact speeds: a Pinto delta-V 9 % (impulse) and 8 % (soft) below the measured one becomes a
  // run-out 20 % and 17 % short (the run-out goes with the square). Bound: twice the delta-V bound of the soft model.
  RigidBody b1, b2;
  const auto [P, nrm] = ricsac_bodies(t, b1, b2);
  rigid_collision(CollisionParams{}, b1, b2, P, nrm);
  const double impulse = pinto_runout(b1.velocity_mps.norm(), b2.velocity_mps.norm());
  const SoftRun r = ricsac_soft(0);
  REQUIRE(r.ended);
  const double soft = pinto_runout(t.v1 - r.rec.delta_v_mps[0], r.rec.delta_v_mps[1]);
  MESSAGE("Pinto run-out: impulse " << impulse << " m, soft " << soft << " m, published " << d2 << " m");
  CHECK(impulse < d2);  // both under-predict the struck car's delta-V, hence its run-out
  CHECK(soft < d2);
  CHECK(std::abs(impulse - d2) / d2 < 0.40);
  CHECK(std::abs(soft - d2) / d2 < 0.40);
}

TEST_CASE("soft contact: a re-contact at walking pace loads the crushed structure, with the target restitution") {
  // After the 54 km/h rear-end the striking car comes back at 1.4 m/s (5 km/h, as the shipped rear-end case's
  // re-contacts). The structure keeps its residual crush: the re-contact starts only when the outlines overlap by
  // about it and unloads with the target restitution (it used to reload elastically: restitution 0.98).
  for (const double e : {0.1, 0.4}) {
    RearEnd set;
    set.recontact_mps = 1.4;
    const SoftRun r = soft_rear_end(e, 2.5e-4, set);
    REQUIRE(r.ended);
    REQUIRE(r.second_ended);
    const Collision& c = r.second;
    MESSAGE("e " << e << ": re-contact closing " << c.closing_speed_mps << " m/s, restitution " << c.restitution
                 << ", dv " << c.delta_v_mps[0] << " " << c.delta_v_mps[1] << ", E " << c.energy_dissipated_J);
    CHECK(c.closing_speed_mps == doctest::Approx(1.4).epsilon(0.05));
    CHECK(std::abs(c.restitution - e) < 0.05);
    // The kinetic energy of the approach less what the restitution returns: (1 - e^2) m* v^2 / 2.
    const double m_star = 1500.0 * 1100.0 / 2600.0;
    CHECK(c.energy_dissipated_J == doctest::Approx(0.5 * m_star * (1 - e * e) * 1.4 * 1.4).epsilon(0.1));
    CHECK(c.delta_v_mps[0] / c.delta_v_mps[1] == doctest::Approx(1100.0 / 1500.0).epsilon(1e-6));
  }
}

namespace {

// One impact on a frictionless road (no tyre, drag or rolling forces), both cars stepped by vehicle_step and the
// contact once per step, until the first contact's record.
struct OneImpact {
  Collision rec;
  bool ended = false;
  std::array<Vec3, 2> pose{};                      // x, y, yaw of each car at the run's end
  double approach_mps = 0;                         // |u|, the contact points' relative speed at first contact
  double energy_before_J = 0, energy_after_J = 0;  // both cars' kinetic, potential and elastic energy
};

double mechanical_energy(const Car& c, const VehicleEnv& env) {
  VehicleOutputs out;
  REQUIRE(vehicle_outputs(c.m, env, VehicleInputs{}, 1e-3, 0.0, c.s, out) == StepStatus::ok);
  return out.energy_J;
}

// Until the record, or until `until_s` when given.
OneImpact impact(Car a, Car b, const CollisionParams& cp, double dt, double until_s = 0) {
  Plane road;
  road.f = SurfaceFriction{0, 0, 0, 0, 0.17};
  for (Car* c : {&a, &b}) c->p.drag_area_m2 = 0, c->p.rolling_resistance = 0, c->m = compile_vehicle(c->p);
  VehicleEnv env;
  env.terrain = &road;
  VehicleInputs in;
  VehicleOutputs out;
  PairState st;
  OneImpact r;
  bool touched = false;
  for (long k = 1; k <= std::lround((until_s > 0 ? until_s : 2.0) / dt) && (until_s > 0 || !r.ended); ++k) {
    REQUIRE(vehicle_step(a.m, env, in, dt, 0.0, a.s, a.k, out) == StepStatus::ok);
    REQUIRE(vehicle_step(b.m, env, in, dt, 0.0, b.s, b.k, out) == StepStatus::ok);
    // Until the first contact: the energy and approach this step's contact would start from.
    double before = 0, approach = 0;
    if (!touched) {
      before = mechanical_energy(a, env) + mechanical_energy(b, env);
      const ContourContact cc = contour_contact(a.p, a.s, b.p, b.s);
      approach = (point_velocity(a.s, cc.point) - point_velocity(b.s, cc.point)).norm();
    }
    if (collision_step(cp, a.m, a.s, b.m, b.s, k * dt, dt, st, r.rec)) r.ended = true;
    if (!touched && st.active) {
      touched = true;
      r.energy_before_J = before;
      r.approach_mps = approach;
    }
  }
  if (!r.ended) r.ended = collision_finish(cp, st, r.rec);
  r.energy_after_J = mechanical_energy(a, env) + mechanical_energy(b, env);
  for (int i = 0; i < 2; ++i) {
    const StateVector& x = (i == 0 ? a : b).s.x;
    r.pose[i] = Vec3(x[vs::kX], x[vs::kY], x[vs::kYaw]);
  }
  return r;
}

}  // namespace

// The physics of one collision (one contact): the contact impulse J changes the centres of mass by J / m1 and J / m2,
// so delta-V1 / delta-V2 = m2 / m1, and delta-V1 + delta-V2 = |J| / m*. An instantaneous impulse along the normal
// brings the points' normal approach u_n to -e u_n: |J| = (1 + e) u_n / (n K n) <= (1 + e) m* u_n (n K n >= 1 / m*,
// equal for a central impact, less off-centre). Friction adds a tangential impulse: then the bound is the contact
// points' whole relative speed, (1 + e) |u|. The kinetic energy the contact removes is the recorded dissipation: the
// cars' mechanical energy after is at most what it was before less that (the suspension dissipates the rest), to the
// RK4 step's energy error (below 1e-6 of the energy; measured slack 0.4 J to 360 J of 71 to 188 kJ).
TEST_CASE("one collision: delta-V within (1 + e) of the approach, energy less the dissipation, both models") {
  const Plane road;
  struct Config {
    const char* name;
    double sedan_mps, compact_x, compact_y, compact_heading_deg, compact_mps, friction;
    bool normal_bound;  // against (1 + e) u_n (else (1 + e) |u|)
  };
  const Config configs[] = {
      // Central: the sedan's front into the back of the compact car at rest, collinear.
      {"central rear-end", 15, 2.0 + 2.2 + 0.05, 0, 0, 0, 0.5, true},
      // Eccentric: the compact car's front into the side of the sedan at rest, 0.8 m ahead of its CG.
      {"eccentric side, no friction", 0, 0.8, 0.9 + 1.8 + 0.05, -90, 10, 0.0, true},
      {"eccentric side, friction 0.5", 0, 0.8, 0.9 + 1.8 + 0.05, -90, 10, 0.5, true},
      // The sedan driving past at 12 m/s: the points slide, the friction's impulse adds to the normal one.
      {"eccentric sliding side, friction 0.5", 12, 0.8, 0.9 + 1.8 + 0.05, -90, 10, 0.5, false},
  };
  for (const CollisionModel model : {CollisionModel::impulse, CollisionModel::soft})
    for (const Config& g : configs)
      for (const double e : {0.1, 0.4}) {
        CollisionParams cp;
        cp.model = model;
        cp.restitution = e;
        cp.contact_friction = g.friction;
        const Car a = car("mid_sedan", road, 0, 0, 0, g.sedan_mps);
        const Car b = car("compact_car", road, g.compact_x, g.compact_y, g.compact_heading_deg, g.compact_mps);
        const OneImpact r = impact(a, b, cp, 5e-4);
        REQUIRE(r.ended);
        const Collision& c = r.rec;
        const double sum = c.delta_v_mps[0] + c.delta_v_mps[1];
        const double bound = (1 + e) * (g.normal_bound ? c.closing_speed_mps : r.approach_mps);
        const double slack = r.energy_before_J - c.energy_dissipated_J - r.energy_after_J;
        MESSAGE((std::string(model == CollisionModel::soft ? "soft " : "impulse ") + g.name) << ", e " << e << ": dv "
                << c.delta_v_mps[0] << " + " << c.delta_v_mps[1] << " = " << sum / bound << " of the bound, restitution "
                << c.restitution << ", dissipated " << c.energy_dissipated_J << " J, energy slack " << slack << " J");
        CHECK(sum <= bound * (1 + 1e-9));
        CHECK(c.delta_v_mps[0] / c.delta_v_mps[1] == doctest::Approx(b.p.total_mass_kg() / a.p.total_mass_kg()).epsilon(1e-9));
        CHECK(c.energy_dissipated_J > 0);
        CHECK(slack >= -1e-6 * r.energy_before_J);
      }
}

// The impulse model places the impact at first touch, not at the end of the step in which the outlines first overlap
// (up to a step late, by then overlapped by up to u_n dt): the time since, tau = depth / u_n, moves the poses back,
// the exchange acts there at the outlines' point and normal at 2 cm of approach (kImpactDepth_m), and the poses move
// on by tau at the new speeds. The compact car's front into the side of the sedan 0.8 m ahead of its CG (e 0.4, contact friction 0.5), the
// sedan at rest or driving past at 12 m/s (the points slide), first touch 5.37 ms after the start, between steps;
// frictionless road, so that after the impact the bodies move freely; the cars' poses 0.25 s later at dt 1, 0.5,
// 0.25 and 0.125 ms. Before, each halving moved the poses by 3.6, 0, 0.91 mm (at rest; 2.0, 0, 0.51 mm sliding: the
// 0.5 and 0.25 ms runs both met the outlines at 5.5 ms), the yaw by up to 3.5e-3 rad and delta-V by up to 6.9e-3 m/s;
// now by at most 0.034 mm, 4.4e-6 rad and 3e-14 m/s (branch coll12's zero-depth extrapolation: 0.034 mm, 5.5e-6 rad,
// 1.3e-6 m/s). On dry asphalt the tyres' forces over tau are not moved to the
// new speeds and the changes stay of first order, 1.6 to 5 times smaller (at rest 0.98, 0.02, 0.24 mm against 3.5,
// 0.02, 0.87; sliding 1.07, 0.03, 0.27 mm against 1.76, 0.03, 0.43, the yaw 6.2e-4 rad against 3.3e-3).
TEST_CASE("impulse model: an impact's outcome does not depend on where in the step the outlines meet") {
  const Plane road;
  CollisionParams cp;
  cp.restitution = 0.4;
  cp.contact_friction = 0.5;
  for (const double sedan_mps : {0.0, 12.0}) {
    const Car a = car("mid_sedan", road, 0, 0, 0, sedan_mps);
    const Car b = car("compact_car", road, 0.8, 0.9 + 1.8 + 0.0537, -90, 10);
    std::vector<OneImpact> runs;
    for (const double dt : {1e-3, 5e-4, 2.5e-4, 1.25e-4}) runs.push_back(impact(a, b, cp, dt, 0.25));
    for (size_t k = 0; k + 1 < runs.size(); ++k) {
      double p = 0, w = 0;
      for (int i = 0; i < 2; ++i) {
        p = std::max(p, (runs[k].pose[i].head<2>() - runs[k + 1].pose[i].head<2>()).norm());
        w = std::max(w, std::abs(runs[k].pose[i].z() - runs[k + 1].pose[i].z()));
      }
      const double dv = std::abs(runs[k].rec.delta_v_mps[0] - runs[k + 1].rec.delta_v_mps[0]);
      MESSAGE("sedan " << sedan_mps << " m/s, dt " << 1e-3 / (1 << k) << " s to half: poses " << p * 1e3 << " mm, yaw "
                       << w << " rad, dv1 " << dv << " m/s (dv1 " << runs[k].rec.delta_v_mps[0] << " m/s, first touch "
                       << runs[k].rec.t_s << " s)");
      REQUIRE(runs[k].ended);
      CHECK(runs[k].rec.t_s == doctest::Approx(5.37e-3).epsilon(1e-3));
      CHECK(p < 1e-4);
      CHECK(w < 2e-5);
      CHECK(dv < 1e-5);
    }
  }
}

// After the impact the contact is a spring on the outlines' overlap with the critical damper of the points' normal
// mass m_n = 1 / (n K n): a linear oscillator x'' + 2 w x' + w^2 x = 0 from x = 0, x' = v0 has x = v0 t exp(-w t), its
// force m_n w v0 exp(-w t) (2 - w t) falls to zero at w t = 2, and the points part at v0 exp(-2) = 0.135 v0 (98 % of
// the approach's energy dissipated): nearly plastic, with no restitution parameter. Two sedans in line on a
// frictionless road, no contact friction, a contact in progress (its impact some time before), the striking car
// approaching again at 0.3 m/s from 1 cm: with the cars' momentum velocities (the whole car's linear momentum over its
// mass, which only the contact changes here) it leaves at 0.1349 of it (dt 0.25 ms; e^-2 = 0.1353).
TEST_CASE("impulse model: a re-approach within the contact leaves at exp(-2) of its speed") {
  Plane road;
  road.f = SurfaceFriction{0, 0, 0, 0, 0.17};
  CollisionParams cp;
  cp.restitution = 0.1;
  cp.contact_friction = 0;
  Car a = car("mid_sedan", road, 0, 0, 0, 0.3), b = car("mid_sedan", road, 0, 0, 0, 0);
  for (Car* c : {&a, &b}) c->p.drag_area_m2 = 0, c->p.rolling_resistance = 0, c->m = compile_vehicle(c->p);
  // Both at the origin: the struck car moved ahead by the outline's length and 1 cm.
  double lo = 0, hi = 0;
  for (const Vec2& q : b.p.contour_m) lo = std::min(lo, q.x()), hi = std::max(hi, q.x());
  b.s.x[vs::kX] += hi - lo + 0.01;
  REQUIRE_FALSE(contour_contact(a.p, a.s, b.p, b.s).touching);
  VehicleEnv env;
  env.terrain = &road;
  VehicleInputs in;
  VehicleOutputs out;
  PairState st;
  st.active = true;  // within a contact: its impact came earlier
  Collision rec;
  const auto closing = [&] { return rigid_body(a.m, a.s).velocity_mps.x() - rigid_body(b.m, b.s).velocity_mps.x(); };
  const double approach = closing(), dt = 2.5e-4;
  bool touched = false, parted = false;
  for (long k = 1; k <= std::lround(1.0 / dt) && !parted; ++k) {
    REQUIRE(vehicle_step(a.m, env, in, dt, 0.0, a.s, a.k, out) == StepStatus::ok);
    REQUIRE(vehicle_step(b.m, env, in, dt, 0.0, b.s, b.k, out) == StepStatus::ok);
    CHECK_FALSE(collision_step(cp, a.m, a.s, b.m, b.s, k * dt, dt, st, rec));
    const bool now = contour_contact(a.p, a.s, b.p, b.s).touching;
    parted = touched && !now;
    touched = touched || now;
  }
  REQUIRE(parted);
  CHECK(st.active);  // the same contact: no record
  MESSAGE("approach " << approach << " m/s, leaving at " << -closing() << " m/s: " << -closing() / approach);
  CHECK(-closing() / approach == doctest::Approx(std::exp(-2.0)).epsilon(0.02));
}

namespace {

// One car's front corner sweeping along the other's side: the sedan at rest, the compact car coming from behind on
// its left at 10 m/s turned 15 deg toward it, on dry asphalt, free rolling (test below).
struct Sweep {
  std::array<Vec3, 2> pose{}, yaw_rate{};  // at the end: x, y, yaw; the body's angular velocity
  double first_touch_s = -1, touching_s = 0;
  int records = 0;
};

Sweep sweep(const CollisionParams& cp, double dt, double until_s) {
  const Plane road;
  Car a = car("mid_sedan", road, 0, 0, 0, 0);
  Car b = car("compact_car", road, -2.52, 2.21, -15, 10);
  VehicleEnv env;
  env.terrain = &road;
  VehicleInputs in;
  VehicleOutputs out;
  PairState st;
  Collision rec;
  Sweep r;
  for (long k = 1; k <= std::lround(until_s / dt); ++k) {
    REQUIRE(vehicle_step(a.m, env, in, dt, 0.0, a.s, a.k, out) == StepStatus::ok);
    REQUIRE(vehicle_step(b.m, env, in, dt, 0.0, b.s, b.k, out) == StepStatus::ok);
    const bool was_active = st.active;
    if (contour_contact(a.p, a.s, b.p, b.s).touching) r.touching_s += dt;
    if (collision_step(cp, a.m, a.s, b.m, b.s, k * dt, dt, st, rec)) ++r.records;
    if (!was_active && st.active && r.first_touch_s < 0) r.first_touch_s = st.t_start_s;
  }
  if (collision_finish(cp, st, rec)) ++r.records;
  for (int i = 0; i < 2; ++i) {
    const StateVector& x = (i == 0 ? a : b).s.x;
    r.pose[i] = Vec3(x[vs::kX], x[vs::kY], x[vs::kYaw]);
    r.yaw_rate[i] = x.segment<3>(vs::kU + 3);
  }
  return r;
}

}  // namespace

// The compact car's front right corner strikes the sedan's left side at 15 deg (first touch 34 ms) and its tyres,
// turned against its deflected path, press it on along the side: the corner sweeps along it for 0.22 s of the 0.3 s.
// Against no reference but the step itself: a scheme consistent to first order changes the outcome per halving of dt
// by half as much each time. The cars' poses and angular velocities 0.3 s after the start over dt 2, 1, 0.5, 0.25,
// 0.125 ms: changed per halving by 0.344 / 0.155 / 0.088 / 0.039 mm and 7.2e-4 / 3.2e-4 / 1.8e-4 / 8.0e-5 rad/s
// (ratios 0.45, 0.57, 0.44), one record, touching 0.22 s. Before (plastic exchanges at the step ends, a new impact
// with restitution each time the outlines parted and met again): 17 / 26 / 37 / 57 records, touching 0.136 / 0.088 /
// 0.059 / 0.035 s, the angular velocities changed by 3.8e-4 / 2.2e-3 / 1.1e-2 / 1.0e-2 rad/s: no convergence.
TEST_CASE("impulse model: a contact sweeping along a side converges with the step") {
  CollisionParams cp;
  cp.restitution = 0.1;
  cp.contact_friction = 0.5;
  std::vector<Sweep> runs;
  for (const double dt : {2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4}) runs.push_back(sweep(cp, dt, 0.3));
  double p_last = 0, w_last = 0;
  for (size_t k = 0; k + 1 < runs.size(); ++k) {
    CHECK(runs[k].records == 1);
    CHECK(runs[k].touching_s > 0.2);
    CHECK(runs[k].first_touch_s == doctest::Approx(runs.back().first_touch_s).epsilon(1e-6));
    double p = 0, w = 0;
    for (int i = 0; i < 2; ++i) {
      p = std::max(p, (runs[k].pose[i].head<2>() - runs[k + 1].pose[i].head<2>()).norm());
      w = std::max(w, (runs[k].yaw_rate[i] - runs[k + 1].yaw_rate[i]).norm());
    }
    MESSAGE("dt " << 2e-3 / (1 << k) << " s to half: poses " << p * 1e3 << " mm, angular velocity " << w
                  << " rad/s; first touch " << runs[k].first_touch_s << " s, touching " << runs[k].touching_s
                  << " s, records " << runs[k].records << ", yaw rates " << runs[k].yaw_rate[0].z() << " / "
                  << runs[k].yaw_rate[1].z() << " rad/s");
    // First order: each halving changes the outcome by about half the previous change (0.6 allows the measured
    // 0.57, the step's higher-order terms).
    if (k > 0) {
      CHECK(p < 0.6 * p_last);
      CHECK(w < 0.6 * w_last);
    }
    p_last = p, w_last = w;
  }
}

namespace {

// The junction case (cases/reconstruction/junction_two_speeds.json at its own 45 and 45 km/h): the sedan's front
// strikes the compact car's left side at a right angle, both drivers braking. With the impulse model the two stay
// pressed together for 3 s after the impact, the sedan pushing the compact car across the road.
struct JunctionRun {
  std::vector<Collision> records;
  std::vector<double> ends_s;  // when each record's contact ended
  std::array<double, 2> mass{};
  double restitution = 0;
};

JunctionRun junction_run(const char* model) {
  const std::string path = test::source_path("cases/reconstruction/junction_two_speeds.json");
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(read_file_bytes(path));
  j["collision"]["model"] = model;
  const Model m = load_case_text(j.dump(), path, test::case_options());
  State s;
  Scratch k(m);
  init_state(m, s, k);
  JunctionRun r;
  for (int v = 0; v < 2; ++v) r.mass[v] = m.vehicles[v].params().total_mass_kg();
  r.restitution = m.pair_collision[0].restitution;
  while (s.t_s < m.sim.duration_s) {
    REQUIRE(step(m, s, k) == StepStatus::ok);
    if (s.pair_ended[0]) r.records.push_back(s.ended[0]), r.ends_s.push_back(s.t_s);
  }
  Collision last;
  if (collision_finish(m.pair_collision[0], s.pairs[0], last)) r.records.push_back(last), r.ends_s.push_back(s.t_s);
  return r;
}

double translational_energy(const std::array<Vec2, 2>& v, const std::array<double, 2>& mass) {
  return 0.5 * (mass[0] * v[0].squaredNorm() + mass[1] * v[1].squaredNorm());
}

}  // namespace

// Found in session 11, fixed in session 12: the impulse model exchanged an impulse with restitution on every step while the outlines
// stayed overlapped (1533 of them over 3 s) and the record summed them: delta-V 45.4 / 61.8 km/h for a closing speed
// of 40.2 km/h and e = 0.1, the momentum diagram's compact car leaving at 55 km/h (it arrived at 40). The record is
// now the impact's (17.6 / 24.1 km/h); the later exchanges only stop the approach.
TEST_CASE("junction case: two cars pressed together after a right-angle impact, one collision each contact") {
  for (const char* model : {"impulse", "soft"}) {
    const JunctionRun r = junction_run(model);
    REQUIRE(!r.records.empty());
    REQUIRE(r.restitution == 0.1);
    const Collision& c = r.records[0];
    const std::array<double, 2>& mass = r.mass;
    const double e = r.restitution, sum = c.delta_v_mps[0] + c.delta_v_mps[1];
    const double before = translational_energy(c.v_pre_mps, mass), after = translational_energy(c.v_post_mps, mass);
    MESSAGE((std::string(model) + ": ") << r.records.size() << " records; the impact at " << c.t_s << " s, contact until "
                  << r.ends_s[0] << " s: closing " << c.closing_speed_mps * 3.6 << " km/h, dv " << c.delta_v_mps[0] * 3.6
                  << " / " << c.delta_v_mps[1] * 3.6 << " km/h, speeds " << c.v_pre_mps[0].norm() * 3.6 << " -> "
                  << c.v_post_mps[0].norm() * 3.6 << ", " << c.v_pre_mps[1].norm() * 3.6 << " -> "
                  << c.v_post_mps[1].norm() * 3.6 << " km/h, translational energy " << before << " -> " << after
                  << " J, dissipated " << c.energy_dissipated_J << " J");
    // The impulse model's normal is the outlines' at 2 cm of mutual approach, the soft contact's the first step's
    // overlap: both tilted up to about 1 deg from the sedan's heading by the outlines' corners, which adds up to
    // sin(1 deg) of the compact car's speed to the sedan's (40.18 and 39.79 km/h on 39.52 at the case's 1 ms).
    const double tilt = 1.5 * kPi / 180;
    CHECK(c.closing_speed_mps > c.v_pre_mps[0].norm() * std::cos(tilt));
    CHECK(c.closing_speed_mps < c.v_pre_mps[0].norm() + c.v_pre_mps[1].norm() * std::sin(tilt));
    CHECK(c.delta_v_mps[0] / c.delta_v_mps[1] == doctest::Approx(mass[1] / mass[0]).epsilon(1e-9));
    if (std::string(model) == "impulse") {
      // Pressed together: one contact from the impact to the end of the run (4 s; the cars at rest pressed by their
      // tyres against the pressing contact's spring), one collision.
      CHECK(r.records.size() == 1);
      CHECK(r.ends_s[0] - c.t_s > 2.0);
      // The sliding impact at first contact: its friction adds less than its eccentricity takes (41.7 of 44.2 km/h).
      CHECK(sum <= (1 + e) * c.closing_speed_mps * (1 + 1e-9));
      CHECK(c.restitution == doctest::Approx(e).epsilon(1e-9));
    }
    // Neither car leaves faster than it came; the motion the impulses give cannot hold more energy than they left
    // (the bodies hardly turn before the impact, and the impact makes them spin).
    CHECK(c.v_post_mps[1].norm() < c.v_pre_mps[1].norm());
    CHECK(c.v_post_mps[0].norm() < c.v_pre_mps[0].norm());
    CHECK(after <= before - c.energy_dissipated_J);
    for (const Collision& q : r.records) CHECK(q.delta_v_mps[0] / q.delta_v_mps[1] == doctest::Approx(mass[1] / mass[0]).epsilon(1e-9));
  }
}
