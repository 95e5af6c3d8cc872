// The seven-mass vehicle of the paper (body, two axles, four wheel bottom nodes) plus wheel spin.
// Owner: engine/vehicle. The compiled VehicleModel is constant per run; VehicleState is all that changes.
#pragma once
#include <string>
#include <type_traits>
#include <vector>

#include "crashsim/contact.h"
#include "crashsim/powertrain.h"
#include "crashsim/terrain.h"
#include "crashsim/tyre.h"

namespace crashsim {

struct VehicleParams {
  std::string name = "vehicle";
  // Masses and inertias
  double body_mass_kg = 950.0;                 // sprung mass
  Vec3 body_inertia_kgm2{400.0, 1500.0, 1650.0};  // roll, pitch, yaw about the body CG
  std::array<double, 2> axle_mass_kg{45.0, 40.0};        // front, rear (unsprung, without wheel nodes)
  std::array<double, 2> axle_roll_inertia_kgm2{20.0, 18.0};
  double wheel_mass_kg = 10.0;          // mass of each wheel's bottom node
  double wheel_radius_m = 0.29;
  double wheel_spin_inertia_kgm2 = 0.9;
  // Geometry (static, at design ride height)
  double cg_to_front_axle_m = 1.0;
  double cg_to_rear_axle_m = 1.5;
  double cg_height_m = 0.55;                  // body CG above flat ground
  std::array<double, 2> track_m{1.45, 1.43};  // front, rear
  // Suspension per corner and anti-roll per axle
  std::array<double, 2> spring_N_per_m{22000.0, 20000.0};
  std::array<double, 2> damper_Ns_per_m{1800.0, 1600.0};
  std::array<double, 2> antiroll_Nm_per_rad{15000.0, 5000.0};
  // Side-view angle of the line from the contact patch to the suspension's instant centre (brake support angle):
  // a fore-aft tyre force F_x pushes the body up at the front and pulls it down at the rear by F_x tan(angle)
  // (anti-dive, anti-lift; docs/vehicle.md)
  std::array<double, 2> brake_support_angle_rad{0.0, 0.0};
  // Suspension end stops per axle (front, rear): wheel travel from static ride to the jounce bumper and to the
  // rebound stop; each stop's rate at first contact, rising progressively (docs/vehicle.md)
  std::array<double, 2> jounce_travel_m{0.07, 0.07};
  std::array<double, 2> rebound_travel_m{0.09, 0.10};
  double bump_stop_stiffness_N_per_m = 50000.0;
  double rebound_stop_stiffness_N_per_m = 100000.0;
  // Tyre
  double tyre_stiffness_N_per_m = 200000.0;
  double tyre_damping_Ns_per_m = 150.0;
  double rim_contact_deflection_m = 0.08;  // radial deflection at which the rim flange pinches the tyre (bottoming)
  double rim_stiffness_N_per_m = 2.0e6;     // bottomed tyre's rate at first rim contact, rising progressively
  double cornering_stiffness_per_load = 16.0;   // C_alpha / Fz at nominal load, 1/rad
  double load_sensitivity = 0.2;                // fractional loss of C_alpha/Fz per nominal load
  double relaxation_length_m = 0.35;       // lateral: C_alpha / lateral carcass stiffness
  double relaxation_length_long_m = 0.08;  // longitudinal: slip stiffness at 3 % slip / carcass stiffness
  // Resistances
  double drag_area_m2 = 0.65;   // Cd * A
  double rolling_resistance = 0.012;
  // Steering
  double steering_ratio = 16.0;
  double max_road_wheel_angle_rad = 0.6;
  PowertrainParams powertrain;  // used only by a driver with throttle or speed keys
  // Body outline at bumper height, body frame (x forward, y left, from the CG), m; counter-clockwise
  std::vector<Vec2> contour_m;
  double bumper_height_m = 0.5;  // above ground

  double total_mass_kg() const {
    return body_mass_kg + axle_mass_kg[0] + axle_mass_kg[1] + kWheels * wheel_mass_kg;
  }
};

struct VehicleStart {
  double x_m = 0, y_m = 0, heading_rad = 0, speed_mps = 0, yaw_rate_radps = 0;
};

struct VehicleInputs {
  double steering_wheel_rad = 0.0;
  PerWheel<double> brake_torque_capacity_Nm{};  // friction torque available at each wheel, >= 0
  PerWheel<double> drive_torque_Nm{};
  PerWheel<double> drive_inertia_kgm2{};  // spin inertia the driveline adds to each wheel (closed clutch)
};

// Wheel w's spin inertia with what the closed clutch couples to it (the engine, through the gears).
inline double wheel_spin_inertia(const VehicleParams& p, const VehicleInputs& in, int w) {
  return p.wheel_spin_inertia_kgm2 + in.drive_inertia_kgm2[w];
}

struct VehicleEnv {
  const Terrain* terrain = nullptr;
  const BodyContact* contact = nullptr;  // guardrails; may be null
  double air_density_kg_m3 = 1.2;
  double gravity_mps2 = kGravity;  // the driver's estimates; the vehicle's own is compiled into VehicleModel
};

struct WheelOutputs {
  double omega_radps = 0, slip = 0, slip_angle_rad = 0, mu = 0;
  double fz_N = 0, fx_N = 0, fy_N = 0;  // normal reaction; longitudinal and lateral tyre force (wheel frame)
  double zc_m = 0;                      // height of the bottom node
  double x_m = 0, y_m = 0;              // contact point, world
  double steer_rad = 0, brake_torque_Nm = 0;
  double wheel_torque_Nm = 0;  // the tyre's and the drive's torque on the wheel (besides the brake)
  bool in_contact = true, on_mesh = true;
  bool rim_contact = false;      // the tyre is bottomed on the rim
  double tyre_deflection_m = 0;  // radial, compression positive
  double spring_compression_m = 0;  // suspension travel from static ride, jounce positive
};

struct VehicleOutputs {
  Vec3 position{0, 0, 0};  // body CG, world
  double roll_rad = 0, pitch_rad = 0, yaw_rad = 0;
  Vec3 velocity_world{0, 0, 0};
  double vx_mps = 0, vy_mps = 0, speed_mps = 0;  // vehicle (heading) frame
  Vec3 accel_body{0, 0, 0};                      // CG acceleration, vehicle frame, m/s^2
  double yaw_rate_radps = 0;
  double contact_force_N = 0;        // guardrail normal force, total
  double contact_penetration_m = 0;  // deepest guardrail penetration
  double energy_J = 0;         // kinetic + potential + elastic (for conservation tests)
  PerWheel<WheelOutputs> wheels;
  std::array<char, 200> diagnostic{};  // one line, NUL-terminated, set when a step fails
};

enum class StepStatus { ok, no_ground, diverged };

// Layout of the state vector. Generalized coordinates q (eq. 1, 14 of them), generalized speeds u
// (the body's angular velocity is used as a quasi-velocity instead of the Euler-angle rates), then
// the wheel spin, then the tyre transient deflections.
namespace vs {
constexpr int kX = 0, kY = 1, kZ = 2, kRoll = 3, kPitch = 4, kYaw = 5;  // body CG (world) and ZYX angles
constexpr int kAxleZ[2] = {6, 8};       // front, rear axle centre height, world, m
constexpr int kAxleRoll[2] = {7, 9};    // axle roll angle, rad (end heights z +- t/2 * angle)
constexpr int kNodeZ = 10;              // + wheel: height of the wheel's bottom node, world, m
constexpr int kQ = 14;
constexpr int kU = kQ;                  // u: vx vy vz (world), wx wy wz (world), then the rates of 6..13
constexpr int kSpinAngle = kU + 14;     // + wheel, rad
constexpr int kSpinRate = kSpinAngle + 4;   // + wheel, rad/s
constexpr int kDeflLong = kSpinRate + 4;    // + wheel, tyre longitudinal transient deflection, m
constexpr int kDeflLat = kDeflLong + 4;     // + wheel, lateral, m
constexpr int kSize = kDeflLat + 4;
}  // namespace vs

using StateVector = Eigen::Matrix<double, vs::kSize, 1>;

// Named views of a StateVector (docs/vehicle.md, "Coordinates"), for code that reads or writes it by meaning:
// `auto q = state_view(x); q.body.yaw, q.wheel[w].spin`. T is double, or const double for a const vector. On a
// derivative vector each name is the rate of its quantity (`state_view(dx).wheel[w].spin` is the spin
// acceleration). The `vs` indices stay the layout (collision impulses write through them).
template <class T>
struct BodyView {
  T &x, &y, &z, &roll, &pitch, &yaw;  // CG (world) and ZYX angles
  T &vx, &vy, &vz, &wx, &wy, &wz;     // CG velocity and angular velocity, both world
  using V3 = Eigen::Map<std::conditional_t<std::is_const_v<T>, const Vec3, Vec3>>;
  V3 position() const { return V3(&x); }
  V3 velocity() const { return V3(&vx); }
  V3 angular_velocity() const { return V3(&wx); }
};
template <class T>
struct AxleView {
  T &z, &roll, &z_rate, &roll_rate;  // centre height (world) and roll angle; end heights z +- t/2 * roll
};
template <class T>
struct WheelView {
  T &node_z, &node_rate;         // bottom node height (world) and vertical speed
  T &spin_angle, &spin;          // rad, rad/s
  T &defl_long, &defl_lat;       // tyre transient deflections, m
};
template <class T>
struct StateView {
  BodyView<T> body;
  std::array<AxleView<T>, 2> axle;  // front, rear
  PerWheel<WheelView<T>> wheel;
};

namespace vs_detail {
template <class T, class Vector>
StateView<T> view(Vector& x) {
  using namespace vs;
  T* d = x.data();
  const auto axle = [d](int k) {
    return AxleView<T>{d[kAxleZ[k]], d[kAxleRoll[k]], d[kU + kAxleZ[k]], d[kU + kAxleRoll[k]]};
  };
  const auto wheel = [d](int w) {
    return WheelView<T>{d[kNodeZ + w],    d[kU + kNodeZ + w], d[kSpinAngle + w],
                        d[kSpinRate + w], d[kDeflLong + w],   d[kDeflLat + w]};
  };
  return StateView<T>{{d[kX], d[kY], d[kZ], d[kRoll], d[kPitch], d[kYaw], d[kU], d[kU + 1], d[kU + 2],
                       d[kU + 3], d[kU + 4], d[kU + 5]},
                      {axle(0), axle(1)},
                      {wheel(0), wheel(1), wheel(2), wheel(3)}};
}
}  // namespace vs_detail
inline StateView<double> state_view(StateVector& x) { return vs_detail::view<double>(x); }
inline StateView<const double> state_view(const StateVector& x) { return vs_detail::view<const double>(x); }

// The ZYX Euler angles' rates (roll, pitch, yaw) from the world angular velocity w, given the cosine and sine of
// the yaw (cy, sy) and of the pitch (cp, sp): in the yaw frame w' = (roll' c_p, pitch', yaw' - roll' s_p).
inline Vec3 euler_rates(double cy, double sy, double cp, double sp, const Vec3& w) {
  const double roll = (cy * w.x() + sy * w.y()) / cp;
  return Vec3(roll, -sy * w.x() + cy * w.y(), w.z() + roll * sp);
}

// The derivative at the state left by the last step (first same as last): the next step starts from it
// when the state, the locks, the steering and the step are unchanged, redoing only the wheel-spin rows for
// the new brake and drive torques. Results are the same bit for bit whether it is used or not. It assumes
// the model and the environment stay those of the run (clear `valid` after changing them).
struct FirstStage {
  StateVector x = StateVector::Zero(), dx = StateVector::Zero();
  PerWheel<double> tyre_torque_Nm{};
  // Each free wheel's spin/fore-aft deflection mode linearised at x (docs/vehicle.md "Numerics"): the linear part
  // the next step integrates exactly where it resolves the mode coarsely (WheelModeStep).
  PerWheel<Eigen::Matrix2d> wheel_mode{};
  PerWheel<bool> locked{};
  double steering_wheel_rad = 0, dt_s = 0;
  bool valid = false;
};

// What evolves: a copy is a checkpoint. Time is not here (it is the caller's steps * dt).
struct VehicleState {
  StateVector x = StateVector::Zero();
  PerWheel<bool> locked{};      // wheel held at omega = 0 by static brake friction
  PerWheel<bool> in_contact{};  // bottom node on the road (eq. 4) at the end of the last step
};

// A wheel's last footprint ground and the query it answers (contact point, heading, half footprint; bits): the
// ground is a pure function of the query, so the same query is answered from here. The static settling asks the
// same ones thousands of times (the body's pose converges below the coordinates' last bit); a moving wheel never.
struct GroundMemo {
  std::array<double, 5> query{};
  const Terrain* terrain = nullptr;
  TerrainSample ground;
  bool valid = false;
  int front_element = -1;  // the footprint's front end's element: its next search hint
};

// Pure speed-up caches kept across steps: results are the same bit for bit with a fresh one at any step.
struct VehicleScratch {
  PerWheel<TyreCurveMemo> tyre_curves;
  FirstStage first_stage;
  PerWheel<int> ground_element{-1, -1, -1, -1};  // each wheel's last TerrainSample::element: a search hint
  PerWheel<GroundMemo> grounds;
};

// Constants that follow from the parameters, computed once by compile_vehicle.
struct VehicleDerived {
  double g = kGravity, L = 2.5;  // gravity, wheelbase
  std::array<double, 2> axle_x{}, half_track{}, spring_free_len{}, static_tyre_defl{};
  std::array<double, 2> half_footprint{};  // half the tyre's contact length at static load
  PerWheel<Vec3> s_node;  // body-frame vectors from the CG to the wheel nodes (suspension tops: + R z)
  std::array<Vec3, 2> s_axle;
  double fz_nominal = 1.0;
  double spin_mass_per_load = 0;  // I / (R^2 F_z0): the wheel's spin inertia seen at the contact, per unit load
  // The axles and wheel nodes move horizontally with fixed body points: their total mass, first moment and
  // second moment (sum m s s^T) about the CG in the body frame, rotated per evaluation.
  double m_h = 0;
  Vec3 m_s = Vec3::Zero();
  Mat3 J_s = Mat3::Zero();
  double ax = 1, az = 1;  // the body block's translational masses: horizontal (with the point masses), vertical
  // Reciprocals, so an evaluation multiplies where it would divide.
  double inv_sigma_x = 1, inv_sigma_y = 1, inv_wheel_mass = 1, inv_ax = 1, inv_az = 1;
  std::array<double, 2> inv_axle_mass{}, inv_axle_roll_inertia{};
  std::array<double, 2> jacking_per_fx{};  // the vertical force on the body per fore-aft tyre force, per axle
};

// The vehicle of a run, compiled once (cf. mjModel): constant while it runs.
struct VehicleModel {
  VehicleParams params;
  VehicleDerived derived;
};
VehicleModel compile_vehicle(const VehicleParams&, double gravity_mps2 = kGravity);

// The largest step at which the explicit Runge-Kutta integration (classic RK4, stable to |lambda dt| = 2.78 on the
// real axis and 2.83 on the imaginary; taken with a 10 % margin) stays stable on the vehicle's fastest linear
// mode: an axle's heave or roll on its springs, dampers and tyres. The body's modes are far slower. A wheel
// node's own mode acts only while the wheel is off the ground; a step too coarse for it ends the run as diverged.
struct StepLimit {
  double dt_s = 0;
  const char* mode = "";
};
StepLimit stable_step(const VehicleModel&);

// Places the vehicle at the start pose on the terrain in static equilibrium (settled springs, wheel
// nodes on the ground, wheels rolling at the start speed). At rest, the tyres are preloaded to hold
// the vehicle on a slope. Resets the scratch. Throws std::runtime_error when the terrain has no ground under a
// wheel.
void vehicle_init(const VehicleModel&, const VehicleEnv&, const VehicleStart&, VehicleState&, VehicleScratch&);

// One classical RK4 step of dt from time t_s (diagnostics only); applies the contact clamping of eq. (4)
// relative to the road surface and the brake stick logic; fills `out` for the END of the step. Never allocates;
// reentrant.
StepStatus vehicle_step(const VehicleModel&, const VehicleEnv&, const VehicleInputs&, double dt, double t_s,
                        VehicleState&, VehicleScratch&, VehicleOutputs&);

// Outputs for the current state at time t_s without advancing (used after init and by tests).
StepStatus vehicle_outputs(const VehicleModel&, const VehicleEnv&, const VehicleInputs&, double dt, double t_s,
                           const VehicleState&, VehicleOutputs&);

// Front road-wheel angles (left, right) with Ackermann geometry for a steering-wheel angle.
std::array<double, 2> ackermann_angles(const VehicleParams&, double steering_wheel_rad);


}  // namespace crashsim
