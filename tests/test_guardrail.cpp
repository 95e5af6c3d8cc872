// Guardrail contact (issue 6, validation 1, 2, 4) on a rigid planar box integrated by RK4 here,
// plus the guardrails case section and the EN 1317-2 table.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <new>
#include <string>

#include "case/en1317.h"
#include "case/reader.h"
#include "crashsim/guardrail.h"
#include "crashsim/sim.h"
#include "alloc_counter.h"
#include "support.h"

using namespace crashsim;
using crashsim::test::case_options;
using crashsim::test::source_path;

using crashsim::test::g_allocations;

namespace {

constexpr double kLength = 4.2, kWidth = 1.7, kCgHeight = 0.55, kBumper = 0.5;

std::vector<Vec2> box_contour() {
  const double a = kLength / 2, b = kWidth / 2;
  return {{a, -b}, {a, b}, {-a, b}, {-a, -b}};
}

Guardrail rail(std::vector<Vec3> nodes, double k, double h, double mu, double lambda = 0.0) {
  Guardrail g;
  g.crush_damping_Ns_per_m2 = lambda;
  g.type = "test";
  g.nodes_m = std::move(nodes);
  g.stiffness_N_per_m = k;
  g.damping_Ns_per_m = h;
  g.friction = mu;
  g.half_width_m = 0.2;
  g.height_m = 0.8;
  return g;
}

// Rigid box moving in the plane: x, y, yaw and their rates; only the guardrail acts on it.
struct Planar {
  double x = 0, y = 0, psi = 0, vx = 0, vy = 0, w = 0;
};
Planar operator+(const Planar& a, const Planar& b) {
  return {a.x + b.x, a.y + b.y, a.psi + b.psi, a.vx + b.vx, a.vy + b.vy, a.w + b.w};
}
Planar operator*(double s, const Planar& a) { return {s * a.x, s * a.y, s * a.psi, s * a.vx, s * a.vy, s * a.w}; }

struct Body {
  double mass = 1300.0;
  double inertia = 1300.0 * (kLength * kLength + kWidth * kWidth) / 12.0;
};

BodyPose pose_of(const Planar& s) {
  BodyPose p;
  p.position = Vec3(s.x, s.y, kCgHeight);
  p.rotation = Eigen::AngleAxisd(s.psi, Vec3::UnitZ()).toRotationMatrix();
  return p;
}
BodyTwist twist_of(const Planar& s) {
  BodyTwist t;
  t.velocity = Vec3(s.vx, s.vy, 0);
  t.angular_velocity = Vec3(0, 0, s.w);
  return t;
}

struct Load {
  Vec3 force{0, 0, 0};
  double torque = 0, normal = 0;
};
Load load(const GuardrailSet& set, const Planar& s) {
  ContactForces cf;
  const BodyPose p = pose_of(s);
  set.forces(p, twist_of(s), cf);
  Load l;
  for (int i = 0; i < cf.count; ++i) {
    l.force += cf.f[i].force;
    l.torque += (cf.f[i].point - p.position).cross(cf.f[i].force).z();
  }
  l.normal = cf.total_normal_force_N;
  return l;
}

Planar deriv(const GuardrailSet& set, const Body& b, const Planar& s) {
  const Load l = load(set, s);
  return {s.vx, s.vy, s.w, l.force.x() / b.mass, l.force.y() / b.mass, l.torque / b.inertia};
}

Planar rk4(const GuardrailSet& set, const Body& b, const Planar& s, double dt) {
  const Planar k1 = deriv(set, b, s), k2 = deriv(set, b, s + (0.5 * dt) * k1);
  const Planar k3 = deriv(set, b, s + (0.5 * dt) * k2), k4 = deriv(set, b, s + dt * k3);
  return s + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

double kinetic(const Body& b, const Planar& s) {
  return 0.5 * b.mass * (s.vx * s.vx + s.vy * s.vy) + 0.5 * b.inertia * s.w * s.w;
}

// Closed-form restitution of m x'' + h x' + k x = 0 from x = 0, x' = v0, ended when k x + h x' = 0.
double kv_restitution(double k, double h, double m) {
  const double zeta = h / (2.0 * std::sqrt(k * m));
  return std::exp(-zeta / std::sqrt(1 - zeta * zeta) * (kPi - 2.0 * std::asin(zeta)));
}

// Closed-form restitution of m x'' + k x + lambda x x' = 0 from x = 0, x' = v0 (Hunt and Crossley 1975):
// with a = lambda v0 / k, e solves a - ln(1 + a) = -a e - ln(1 - a e); bisection (left side rises with e).
double hc_restitution(double k, double lambda, double v0) {
  const double a = lambda * v0 / k, target = a - std::log1p(a);
  double lo = 0.0, hi = std::min(1.0, 1.0 / a);
  for (int i = 0; i < 200; ++i) {
    const double e = 0.5 * (lo + hi);
    (-a * e - std::log1p(-a * e) < target ? lo : hi) = e;
  }
  return 0.5 * (lo + hi);
}

// Largest change of the total force over a kinematic sweep of the box along x (no velocity: pure stiffness).
double sweep_max_jump(const GuardrailSet& set, Planar s, double x_end, double ds, double* final_force = nullptr) {
  double worst = 0;
  Vec3 last = load(set, s).force;
  for (; s.x < x_end; s.x += ds) {
    const Vec3 f = load(set, s).force;
    worst = std::max(worst, (f - last).norm());
    last = f;
  }
  if (final_force) *final_force = last.norm();
  return worst;
}

CaseContext context() {
  CaseContext ctx;
  ctx.case_file = "case.json";
  ctx.assets_dir = std::string(CRASHSIM_SOURCE_DIR) + "/assets";
  return ctx;
}

}  // namespace

TEST_CASE("validation 1: frictionless undamped oblique impact conserves kinetic energy") {
  const GuardrailSet set({rail({{-50, 5, 0}, {200, 5, 0}}, 1.0e6, 0.0, 0.0)}, box_contour(), kBumper, kCgHeight);
  const Body b;
  const double v = 60 / 3.6, angle = 20 * kPi / 180;
  Planar s{0, 2.0, angle, v * std::cos(angle), v * std::sin(angle), 0};
  const double e0 = kinetic(b, s);
  double peak = 0, last = 0;
  for (int i = 0; i < 25000; ++i) {
    s = rk4(set, b, s, 1e-4);
    last = load(set, s).normal;
    peak = std::max(peak, last);
  }
  CHECK(peak > 1e4);    // it did hit
  CHECK(last == 0.0);   // and left
  CHECK(s.vy < 0.0);    // redirected away from the rail
  const double rot = 0.5 * b.inertia * s.w * s.w;
  CHECK(rot > 0.01 * e0);  // the impact spun it: energy moved between translation and rotation
  CHECK(kinetic(b, s) == doctest::Approx(e0).epsilon(0.01));
}

TEST_CASE("validation 2: head-on flat impact restitution equals the Kelvin-Voigt closed form") {
  const Body b;
  for (double h : {1.0e4, 2.0e4, 4.5e4}) {
    CAPTURE(h);
    const double k = 1.0e6;
    const GuardrailSet set({rail({{3, -30, 0}, {3, 30, 0}}, k, h, 0.3)}, box_contour(), kBumper, kCgHeight);
    Planar s{0, 0, 0, 3.0, 0, 0};
    for (int i = 0; i < 10000; ++i) s = rk4(set, b, s, 1e-4);
    REQUIRE(load(set, s).normal == 0.0);
    // Both front corners engage at once: two elements in parallel, 2k and 2h.
    const double expected = kv_restitution(2 * k, 2 * h, b.mass);
    const double zeta = 2 * h / (2 * std::sqrt(2 * k * b.mass));
    const double textbook = std::exp(-zeta * kPi / std::sqrt(1 - zeta * zeta));
    CHECK(std::abs(expected - textbook) > 0.03 * expected);  // the test tells the two models apart
    CHECK(-s.vx / 3.0 == doctest::Approx(expected).epsilon(0.03));
    CHECK(std::abs(s.w) < 1e-9);
  }
}

TEST_CASE("validation 2b: crush-proportional damping: restitution equals Hunt-Crossley's, falls with speed") {
  // k = 4e5, lambda = 5e4 per element: the concrete parapet's values (assets/guardrails.json). Two front corners
  // in parallel double k and lambda, so a = lambda v0 / k and e are those of one element.
  const double k = 4.0e5, lambda = 5.0e4, dt = 1e-5;
  const Body b;
  double last_e = 1.0;
  for (double v0 : {1.0, 3.0, 9.5}) {
    CAPTURE(v0);
    const GuardrailSet set({rail({{3, -30, 0}, {3, 30, 0}}, k, 0.0, 0.3, lambda)}, box_contour(), kBumper,
                           kCgHeight);
    Planar s{0.0, 0, 0, v0, 0, 0};
    // Start 1 mm before the face: the first force is k * (penetration) with no damping jump (eq. 11's h*v0).
    s.x = 3 - 0.2 - kLength / 2 - 1e-3;
    double first = 0;
    for (int i = 0; i < 400000 && (first == 0 || load(set, s).normal > 0 || s.vx > 0); ++i) {
      s = rk4(set, b, s, dt);
      if (first == 0) first = load(set, s).normal;
    }
    REQUIRE(load(set, s).normal == 0.0);
    const double e = -s.vx / v0;
    CHECK(e == doctest::Approx(hc_restitution(k, lambda, v0)).epsilon(0.01));
    CHECK(e < last_e);  // restitution falls with impact speed, as measured on cars (Monson and Germane 1999)
    last_e = e;
    // Onset: at most the spring force of the penetration reached in one step at v0, times the lambda term.
    CHECK(first < 2 * (2 * k * v0 * dt) * (1 + lambda * v0 / k));
    CHECK(first < 0.01 * 2 * 1.5e4 * v0);  // the former h = 1.5e4 jumped to 2 h v0 on the first step
  }
  // The values the parapet's contact gives (docs/guardrails.md): a corner struck at 9.5 m/s (TB11) rebounds
  // at about half its speed, one at 13.9 m/s (a head-on 50 km/h hit) at 0.45.
  CHECK(hc_restitution(k, lambda, 9.5) == doctest::Approx(0.55).epsilon(0.01));
  CHECK(hc_restitution(k, lambda, 13.9) == doctest::Approx(0.45).epsilon(0.01));
}

TEST_CASE("validation 4: a car running parallel to a rail never touches it") {
  const GuardrailSet set({rail({{-50, 5, 0}, {500, 5, 0}}, 1.0e6, 3e4, 0.3)}, box_contour(), kBumper, kCgHeight);
  const Body b;
  Planar s{0, 3.9, 0, 25.0, 0, 0};  // side 5 cm off the face
  double peak = 0;
  for (int i = 0; i < 3000; ++i) {
    s = rk4(set, b, s, 1e-3);
    peak = std::max(peak, load(set, s).normal);
  }
  CHECK(peak == 0.0);
  CHECK(s.y == 3.9);
  CHECK(s.psi == 0.0);
}

TEST_CASE("validation 4: no force jumps past a rail end or a kink") {
  const double k = 1.0e6, ds = 1e-4, pen = 0.03;
  // Left side of the box 3 cm into the face of a rail at y = 5 (face at 4.8).
  const Planar start{-8.0, 4.8 - kWidth / 2 + pen, 0, 0, 0, 0};
  const double lipschitz = 10 * k * ds;  // a jump would be of order k * pen = 300 * lipschitz

  SUBCASE("rail end") {
    const GuardrailSet set({rail({{0, 5, 0}, {100, 5, 0}}, k, 3e4, 0.3)}, box_contour(), kBumper, kCgHeight);
    double final_force = 0;
    const double jump = sweep_max_jump(set, start, 5.0, ds, &final_force);
    CHECK(jump < lipschitz);
    CHECK(sweep_max_jump(set, start, 5.0, ds / 2) < 0.7 * jump);  // halves with the step: continuous
    CHECK(final_force == doctest::Approx(2 * k * pen).epsilon(1e-6));  // two corners on the straight part
  }
  for (double kink_deg : {-6.0, 15.0}) {  // - bends toward the car (concave), + away (convex, exposed node)
    CAPTURE(kink_deg);
    const double t = std::tan(kink_deg * kPi / 180);
    const GuardrailSet set({rail({{-100, 5, 0}, {0, 5, 0}, {100, 5 + 100 * t, 0}}, k, 3e4, 0.3)}, box_contour(),
                           kBumper, kCgHeight);
    const double jump = sweep_max_jump(set, start, kink_deg < 0 ? -1.0 : 3.0, ds);
    CHECK(jump < lipschitz);
    CHECK(sweep_max_jump(set, start, kink_deg < 0 ? -1.0 : 3.0, ds / 2) < 0.7 * jump);
  }
}

TEST_CASE("a rail end hit head-on pushes the front edge back (rail node against contour edge)") {
  // The rail runs along x from its end at x = 5; the car drives at it along the rail line.
  const GuardrailSet set({rail({{5, 0, 0}, {100, 0, 0}}, 1.0e6, 0.0, 0.0)}, box_contour(), kBumper, kCgHeight);
  const Planar s{5 - 0.2 - kLength / 2 + 0.02, 0.1, 0, 0, 0, 0};  // front edge 2 cm into the end
  ContactForces cf;
  set.forces(pose_of(s), twist_of(s), cf);
  REQUIRE(cf.count == 1);
  CHECK(cf.f[0].force.x() == doctest::Approx(-1.0e6 * 0.02));
  CHECK(cf.f[0].force.y() == doctest::Approx(0.0));
  CHECK(cf.f[0].point.x() == doctest::Approx(s.x + kLength / 2));
  CHECK(cf.f[0].point.y() == doctest::Approx(0.0));
  CHECK(cf.f[0].point.z() == doctest::Approx(kBumper));  // at bumper height: pitches the body
  CHECK(cf.max_penetration_m == doctest::Approx(0.02));
}

TEST_CASE("rails on both sides push inward; a bumper above the rail top is not touched") {
  const double pen = 0.02;
  const double face = kWidth / 2 - pen;  // both sides 2 cm in
  const Guardrail left = rail({{-50, face + 0.2, 0}, {50, face + 0.2, 0}}, 1e6, 0, 0);
  const Guardrail right = rail({{-50, -face - 0.2, 0}, {50, -face - 0.2, 0}}, 1e6, 0, 0);
  const GuardrailSet set({left, right}, box_contour(), kBumper, kCgHeight);
  ContactForces cf;
  set.forces(pose_of({}), twist_of({}), cf);
  CHECK(cf.count == 4);
  CHECK(cf.total_normal_force_N == doctest::Approx(4 * 1e6 * pen));
  for (int i = 0; i < cf.count; ++i) CHECK(cf.f[i].force.y() * cf.f[i].point.y() < 0);
  Guardrail low = left;
  low.height_m = 0.3;  // top 0.3 m, bumper 0.5 m
  const GuardrailSet over({low}, box_contour(), kBumper, kCgHeight);
  over.forces(pose_of({}), twist_of({}), cf);
  CHECK(cf.count == 0);
}

TEST_CASE("sliding along the rail: friction opposes the slip with mu times the normal force") {
  const GuardrailSet set({rail({{-50, 5, 0}, {50, 5, 0}}, 1e6, 0, 0.3)}, box_contour(), kBumper, kCgHeight);
  const Planar s{0, 4.8 - kWidth / 2 + 0.01, 0, 20.0, 0, 0};
  ContactForces cf;
  set.forces(pose_of(s), twist_of(s), cf);
  Vec3 f{0, 0, 0};
  for (int i = 0; i < cf.count; ++i) f += cf.f[i].force;
  CHECK(f.y() == doctest::Approx(-2 * 1e4));
  // Regularised: 20 m/s is far above the 0.05 m/s stick band.
  CHECK(f.x() == doctest::Approx(-0.3 * 2 * 1e4).epsilon(1e-4));
}

TEST_CASE("impact monitor on a redirected box: one impact, its speed and angle") {
  const Guardrail g = rail({{-50, 5, 0}, {300, 5, 0}}, 1.0e6, 3e4, 0.3);
  const GuardrailSet set({g}, box_contour(), kBumper, kCgHeight);
  ImpactMonitor monitor({g}, kLength, kWidth);
  const Body b;
  const double v = 60 / 3.6, angle = 10 * kPi / 180, dt = 1e-4;
  Planar s{0, 2.5, angle, v * std::cos(angle), v * std::sin(angle), 0};
  for (int i = 0; i < 30000; ++i) {
    const Planar d = deriv(set, b, s);
    ContactForces cf;
    set.forces(pose_of(s), twist_of(s), cf);
    // Vehicle-frame CG acceleration from the world one.
    const double c = std::cos(s.psi), sn = std::sin(s.psi);
    const Vec3 acc(c * d.vx + sn * d.vy, -sn * d.vx + c * d.vy, 0);
    monitor.record(i * dt, Vec3(s.x, s.y, kCgHeight), Vec3(s.vx, s.vy, 0), s.psi, acc, s.w,
                   cf.total_normal_force_N, cf.max_penetration_m);
    s = rk4(set, b, s, dt);
  }
  const auto impacts = monitor.finish();
  REQUIRE(impacts.size() == 1);
  const Impact& im = impacts[0];
  CHECK(im.speed_mps == doctest::Approx(60.0 / 3.6).epsilon(0.01));
  CHECK(im.angle_rad == doctest::Approx(10.0 * kPi / 180).epsilon(0.01));
  CHECK(im.exit_angle_rad > 0.0);
  CHECK(im.exit_speed_mps < im.speed_mps);
  CHECK(im.t_end_s > im.t_start_s);
  CHECK(im.max_penetration_m > 0.0);
  CHECK(im.max_penetration_m < 0.2);
  CHECK(im.asi > 0.0);
  CHECK(im.in_exit_box);
}

TEST_CASE("guardrails case section: library type, overrides, bad input") {
  const CaseContext ctx = context();
  std::vector<Guardrail> out;
  parse_guardrails(Json::parse(R"([{"type": "concrete_parapet", "nodes_m": [[0,4.0,0],[150,4.0,0]]},
      {"type": "steel_w_beam", "nodes_m": [[0,-4,0],[50,-4,0.5],[100,-5,1]], "stiffness_N_per_m": 2e5,
       "friction": 0.4}])"),
                   "/guardrails", ctx, out);
  REQUIRE(out.size() == 2);
  CHECK(out[0].type == "concrete_parapet");
  CHECK(out[0].height_m == 0.81);
  CHECK(out[0].nodes_m.size() == 2);
  CHECK(out[1].stiffness_N_per_m == 2e5);
  CHECK(out[1].friction == 0.4);
  CHECK(out[1].half_width_m == 0.15);
  CHECK(out[1].nodes_m[2].z() == 1.0);

  const auto error = [&](const char* json) {
    std::vector<Guardrail> o;
    try {
      parse_guardrails(Json::parse(json), "/guardrails", ctx, o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(error(R"([{"type": "concrete_parapet", "nodes_m": [[0,4,0]]}])") ==
        "case.json: /guardrails/0/nodes_m: expected a list of 2 to 100000 items (got [[0,4,0]])");
  CHECK(error(R"([{"type": "concrete_parapet", "nodes_m": [[0,4,0],[0,4,1]]}])") ==
        "case.json: /guardrails/0/nodes_m/1: expected a node at least 1 mm (in x, y) from the previous one "
        "(got [0,4,1])");
  CHECK(error(R"([{"type": "concrete_parapet", "nodes_m": [[0,4,0],[9,4,0]], "stiffness_N_per_m": -5}])") ==
        "case.json: /guardrails/0/stiffness_N_per_m: expected a number in (0, 1e+09] (got -5)");
  CHECK(error(R"([{"type": "concrete_parapet", "nodes_m": [[0,4,0],[9,4,0]], "frictoin": 0.2}])") ==
        "case.json: /guardrails/0/frictoin: unknown key; did you mean \"friction\"?");
  CHECK(error(R"([{"type": "wooden", "nodes_m": [[0,4,0],[9,4,0]]}])") ==
        "case.json: /guardrails/0/type: expected a guardrail type (concrete_parapet, steel_w_beam) (got \"wooden\")");
  CHECK(error(R"([{"type": "concrete_parapet", "nodes_m": [[0,4],[9,4,0]]}])") ==
        "case.json: /guardrails/0/nodes_m/0: expected [x, y, z] in metres, each in [-1e+06, 1e+06] (got [0,4])");
  CHECK(error(R"([{"type": "concrete_parapet"}])") ==
        "case.json: /guardrails/0/nodes_m: required list of at least 2 [x, y, z] nodes is missing");
  CHECK(error(R"({"type": "concrete_parapet"})") ==
        "case.json: /guardrails: expected a list of guardrails (got {\"type\":\"concrete_parapet\"})");
  CHECK(error(R"([{"type": "concrete_parapet", "nodes_m": [[0,4,0],[9,4,0]], "damping_Ns_per_m": -1}])") ==
        "case.json: /guardrails/0/damping_Ns_per_m: expected a number in [0, 1e+08] (got -1)");
}

TEST_CASE("EN 1317-2 test table") {
  const CaseContext ctx = context();
  const En1317Test tb11 = parse_en1317_test("TB11", "/test", ctx);
  CHECK(tb11.mass_kg == 900);
  CHECK(tb11.speed_mps == doctest::Approx(100 / 3.6));
  CHECK(tb11.angle_rad == doctest::Approx(20 * kPi / 180));
  CHECK(tb11.vehicle == "car");
  const En1317Test tb32 = parse_en1317_test("TB32", "/test", ctx);
  CHECK(tb32.mass_kg == 1500);
  CHECK(tb32.speed_mps == doctest::Approx(110 / 3.6));
  for (const char* code : {"TB21", "TB22", "TB31", "TB41", "TB42", "TB51", "TB61", "TB71", "TB81"})
    CHECK(parse_en1317_test(code, "/test", ctx).code == code);
  CHECK(parse_en1317_test("TB81", "/test", ctx).vehicle == "articulated_hgv");
  CHECK_THROWS_WITH_AS(parse_en1317_test("TB12", "/test", ctx),
                       doctest::Contains("case.json: /test: expected an EN 1317-2 test code (TB11,"), InputError);
}

TEST_CASE("validation 4: driving into a rail end or a kink, the force changes smoothly in time") {
  // Undamped so the Kelvin-Voigt onset step h*Delta' (part of eq. 11) does not mask segment switching.
  const double k = 1.0e6, dt = 1e-4, v = 15.0;
  const auto run = [&](const Guardrail& g, Planar s) {
    const GuardrailSet set({g}, box_contour(), kBumper, kCgHeight);
    const Body b;
    Vec3 last = load(set, s).force;
    double worst = 0, peak = 0;
    for (int i = 0; i < 15000; ++i) {
      s = rk4(set, b, s, dt);
      const Vec3 f = load(set, s).force;
      worst = std::max(worst, (f - last).norm());
      peak = std::max(peak, f.norm());
      last = f;
    }
    CHECK(peak > 2e4);
    // Bound: every element changes at most k * (speed of its point) * dt; a few elements, under 20 m/s.
    CHECK(worst < 4 * k * 20.0 * dt);
  };
  const double angle = 8 * kPi / 180;
  SUBCASE("rail end") {
    run(rail({{10, 3, 0}, {200, 3, 0}}, k, 0.0, 0.3), {0, 1.2, angle, v * std::cos(angle), v * std::sin(angle), 0});
  }
  SUBCASE("kink bending toward the car") {
    // Side 3 cm off the face: the front corner first touches 0.14 m past the node, inside the blend zone.
    const double t = std::tan(12 * kPi / 180);
    run(rail({{-10, 3, 0}, {20, 3, 0}, {200, 3 - 180 * t, 0}}, k, 0.0, 0.3), {0, 2.8 - 0.03 - kWidth / 2, 0, v, 0, 0});
  }
}

TEST_CASE("forces() allocates nothing") {
  const GuardrailSet set({rail({{0, 5, 0}, {50, 5, 0}, {100, 8, 0}}, 1e6, 3e4, 0.3)}, box_contour(), kBumper,
                         kCgHeight);
  const Planar s{49.0, 4.8 - kWidth / 2 + 0.05, 0.1, 20.0, 1.0, 0.2};
  const BodyPose p = pose_of(s);
  const BodyTwist t = twist_of(s);
  ContactForces cf;
  const long before = g_allocations;
  for (int i = 0; i < 100; ++i) set.forces(p, t, cf);
  CHECK(g_allocations == before);
  CHECK(cf.count > 0);
  const std::vector<int> probe(3);  // the counter does see allocations
  CHECK(g_allocations > before);
}

TEST_CASE("approach_start aims the CG at the rail point at the given angle") {
  const Guardrail g = rail({{0, 4, 0}, {50, 4, 0}, {100, 9, 0}}, 1e6, 0, 0);
  const double angle = 20 * kPi / 180;
  const VehicleStart s = approach_start(g, 30.0, -1, 100 / 3.6, angle, 10.0, 1.0);
  CHECK(s.heading_rad == doctest::Approx(angle));
  CHECK(s.speed_mps == doctest::Approx(100 / 3.6));
  // 10 m straight ahead ends 1.0 m + half width below the rail point (30, 4).
  CHECK(s.x_m + 10 * std::cos(angle) == doctest::Approx(30.0));
  CHECK(s.y_m + 10 * std::sin(angle) == doctest::Approx(4.0 - 1.2));
}

TEST_CASE("a sharp convex kink pokes the flat side of the outline") {
  const double k = 1e6, t = std::tan(30 * kPi / 180);
  const GuardrailSet set({rail({{-100, 5, 0}, {0, 5, 0}, {100, 5 + 100 * t, 0}}, k, 0, 0)}, box_contour(), kBumper,
                         kCgHeight);
  const Planar s{0, 5 - 0.17 - kWidth / 2, 0, 0, 0, 0};  // left side 17 mm inside the face at the kink node
  ContactForces cf;
  set.forces(pose_of(s), twist_of(s), cf);
  REQUIRE(cf.count == 2);  // rear-left corner on the first segment, the node on the side edge
  CHECK(cf.f[0].point.x() == doctest::Approx(-kLength / 2));
  CHECK(cf.f[0].force.y() == doctest::Approx(-k * 0.03));
  CHECK(cf.f[1].point.x() == doctest::Approx(0.0));
  CHECK(cf.f[1].point.y() == doctest::Approx(5 - 0.17));
  CHECK(cf.f[1].force.y() == doctest::Approx(-k * 0.03));
  CHECK(cf.f[1].force.x() == doctest::Approx(0.0));
}

namespace {

// The shipped EN 1317 case at its step (or a multiple of it), full seven-mass vehicle.
Impact first_impact(const std::string& file, double dt_factor) {
  Model m = load_case(source_path("cases/standards/" + file), case_options());
  m.sim.dt_s *= dt_factor;
  const Results r = simulate(m);
  REQUIRE(!r.vehicles[0].impacts.empty());
  return r.vehicles[0].impacts.front();
}

}  // namespace

TEST_CASE("issue 15: TB11 and TB32 on the concrete parapet exit at published angles, ASI converged with dt") {
  // Published for rigid concrete: TB11 on a slipform step barrier exits at 7 deg, ASI just inside class B (van de
  // Pol, SWOV R-95-66, 1995); exit angles of 4-10 deg, TB11 ASI 1.2-1.7 and THIV 25-33 km/h (issue 15 ranges).
  for (const char* file : {"tb11_concrete_parapet.json", "tb32_concrete_parapet.json"}) {
    CAPTURE(file);
    const Impact a = first_impact(file, 1.0), b = first_impact(file, 0.5);
    const double exit_deg = a.exit_angle_rad * 180 / kPi, thiv_kmh = a.thiv_mps * 3.6;
    MESSAGE(std::string(file) << ": exit " << exit_deg << " deg at " << a.exit_speed_mps * 3.6 << " km/h, ASI " << a.asi
                 << " (dt/2: " << b.asi << "), THIV " << thiv_kmh << " km/h, PHD " << a.phd_mps2 / kGravity << " g, contact "
                 << a.t_end_s - a.t_start_s << " s, crush " << a.max_penetration_m << " m");
    CHECK(exit_deg >= 4.0);
    CHECK(exit_deg <= 10.0);
    CHECK(a.t_end_s - a.t_start_s < 0.4);  // one redirection, not a run along the face
    CHECK(a.asi >= 1.2);
    CHECK(a.asi <= 1.7);
    CHECK(thiv_kmh >= 25.0);
    CHECK(thiv_kmh <= 33.0);
    CHECK(b.asi == doctest::Approx(a.asi).epsilon(0.01));
    CHECK(b.severity_class == a.severity_class);
    CHECK(b.exit_angle_rad == doctest::Approx(a.exit_angle_rad).epsilon(0.05));
    CHECK(a.in_exit_box);
  }
}

TEST_CASE("issue 15: Fig 12 coasting, wet asphalt leaves the rail wider than dry: the tyres are friction-limited") {
  // The paper's Fig 12 (60 km/h, 10 deg) shows the pavement changing the path after the impact. While the rail
  // yaws the car, the front tyres run at 10-17 deg slip and saturate: their force toward the rail is capped at
  // mu Fz, so on wet asphalt (peak 0.80 against 1.17, assets/surfaces.json) less of it pulls the car back and it
  // exits wider. Bound: the
  // tyres' lateral forces differ by at most (mu_dry - mu_wet) m g, so the exit lateral speeds differ by less
  // than (mu_dry - mu_wet) g T over the contact time T. Coasting (no brakes) isolates the tyres' side force.
  struct Coast {
    Impact impact;
    double peak_use = 0;   // largest |F_tyre| / F_z of any wheel during the impact
    double rebound_m = 0;  // widest CG excursion from the rail after the impact
    double exit_vy = 0;    // lateral speed away from the rail at the end of the impact
  };
  const auto coast = [](const char* file) {
    Model m = load_case(source_path(std::string("cases/paper/") + file), case_options());
    m.vehicles[0].driver.pedal_force_N = Schedule{{{0.0, 0.0}}};
    const Results r = simulate(m);
    REQUIRE(!r.vehicles[0].impacts.empty());
    Coast c{r.vehicles[0].impacts.front()};
    const Impact& im = c.impact;
    const Sample end = interpolate(r.vehicles[0].samples, im.t_end_s);
    const double y_end = end.y_m;
    c.exit_vy = im.exit_speed_mps * std::sin(im.exit_angle_rad);
    for (const Sample& s : r.vehicles[0].samples) {
      if (s.t_s >= im.t_start_s && s.t_s <= im.t_end_s)
        for (const WheelSample& w : s.w)
          if (w.fz_N > 100) c.peak_use = std::max(c.peak_use, std::hypot(w.fx_N, w.fy_N) / w.fz_N);
      if (s.t_s > im.t_end_s) c.rebound_m = std::max(c.rebound_m, y_end - s.y_m);  // the rail is at +y
    }
    return c;
  };
  const Coast dry = coast("fig12a_guardrail_dry.json"), wet = coast("fig12b_guardrail_wet.json");
  const auto surfaces = test::read_json(test::source_path("assets/surfaces.json"))["surfaces"];
  const double mu_dry = surfaces["dry_asphalt"]["mu_lat_peak"].get<double>();
  const double mu_wet = surfaces["wet_asphalt"]["mu_lat_peak"].get<double>();
  MESSAGE("coasting Fig 12: exit dry " << dry.impact.exit_angle_rad * 180 / kPi << " deg, wet " << wet.impact.exit_angle_rad * 180 / kPi
                                       << " deg; exit lateral speed " << dry.exit_vy << " / " << wet.exit_vy
                                       << " m/s; rebound " << dry.rebound_m << " / " << wet.rebound_m
                                       << " m; tyre use " << dry.peak_use << " / " << wet.peak_use);
  CHECK(dry.peak_use > 0.89 * mu_dry);     // dry: the tyres reach the dry peak
  CHECK(wet.peak_use < 1.033 * mu_wet);    // wet: capped at the wet peak ...
  CHECK(wet.peak_use > 0.917 * mu_wet);    // ... and reaching it: the force is friction-limited
  const double contact = dry.impact.t_end_s - dry.impact.t_start_s;
  CHECK(wet.exit_vy - dry.exit_vy > 0.02);  // wet exits wider
  CHECK(wet.exit_vy - dry.exit_vy < (mu_dry - mu_wet) * kGravity * contact);
  CHECK(wet.rebound_m > dry.rebound_m + 0.01);
}
