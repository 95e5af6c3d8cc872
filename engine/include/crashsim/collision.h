// Collisions between vehicles (issue 18): the whole vehicle as one rigid body, impulses into the seven-mass
// model, contact of two body contours, the impulse-momentum exchange after Kudlich and Slibar, and a soft
// crush contact with hysteresis. Owner: engine/collision. SI units, world frame, ISO 8855 (docs/collision.md).
#pragma once
#include <array>
#include <vector>

#include "crashsim/vehicle.h"

namespace crashsim {

enum class CollisionModel { impulse, soft };

// Vehicle zone a contact loads, from the contact normal in the vehicle's frame (within 45 deg of ahead: front).
enum class CrushZoneId { front = 0, side = 1, rear = 2 };

// CRASH3 crush coefficients of one zone, per unit crushed width: residual crush C under F/w = A + B C.
struct CrushZone {
  double A_N_per_m = 0;
  double B_N_per_m2 = 0;
};

// One vehicle's zones. Defaults: the mid_sedan class of assets/crush.json (sources there and in docs/collision.md).
struct CrushStiffness {
  CrushZone front{47500.0, 519000.0};
  CrushZone side{14800.0, 358000.0};
  CrushZone rear{36300.0, 303000.0};
  const CrushZone& zone(CrushZoneId z) const { return z == CrushZoneId::front ? front : z == CrushZoneId::side ? side : rear; }
};

// The model for one pair of vehicles.
struct CollisionParams {
  CollisionModel model = CollisionModel::impulse;
  double restitution = 0.1;       // impulse: restitution / compression normal impulse; soft: target restitution
  double contact_friction = 0.5;  // mu_c between the two bodies
  std::array<CrushStiffness, 2> crush{};  // the pair's two vehicles (soft forces; both models: shares of the energy)
};

// A case's collision settings (engine/case/parse_collision.cpp): the model for every pair, each vehicle's crush
// stiffness, and per-pair overrides.
struct CollisionSettings {
  CollisionParams defaults;             // its crush is unused: see vehicle_crush
  std::vector<CrushStiffness> vehicle_crush;  // per vehicle, in the case's order
  struct Pair {
    std::array<int, 2> vehicles{0, 1};
    CollisionParams params;             // its crush is unused: see vehicle_crush
  };
  std::vector<Pair> pairs;
  // The params of vehicles i and j (i < j), their crush stiffnesses filled in.
  CollisionParams for_pair(int i, int j) const;
};
// for_pair of every pair i < j of `vehicles`, in the order of the world's pairs (0,1), (0,2), ..., (1,2), ...:
// compiled once with the Model (Model::pair_collision), not looked up per step.
std::vector<CollisionParams> compile_pairs(const CollisionSettings&, int vehicles);

// The crush depth along the contact width at the deepest crush of one vehicle (soft contact).
constexpr int kCrushStations = 9;
struct CrushProfile {
  CrushZoneId zone = CrushZoneId::front;
  double width_m = 0;      // crushed width
  double max_depth_m = 0;  // this vehicle's share of the deepest mutual crush
  std::array<Vec2, kCrushStations> point_body_m{};  // stations across the width, the vehicle's body frame
  std::array<double, kCrushStations> depth_m{};     // this vehicle's dynamic crush at each station
  std::array<double, kCrushStations> residual_m{};  // what stays: dynamic crush less the elastic A/B (CRASH3)
};

// One collision between two vehicles (the whole contact, summary.json `collisions`).
struct Collision {
  double t_s = 0;                      // first contact
  std::array<int, 2> vehicles{0, 1};   // indices into the world's vehicles
  CollisionModel model = CollisionModel::impulse;
  Vec2 point_m{0, 0};                  // impact point, world (impulse-weighted over the contact)
  Vec2 normal{1, 0};                   // contact-plane normal, from vehicles[0] toward vehicles[1]
  double closing_speed_mps = 0;        // normal approach speed of the impact points at first contact
  std::array<double, 2> delta_v_mps{}, pdof_rad{}, ees_mps{};
  std::array<Vec2, 2> v_pre_mps{}, v_post_mps{};  // CG, world; post = pre + the contact's impulses / mass
  double energy_dissipated_J = 0, restitution = 0;  // restitution achieved: separating / closing normal speed
  std::array<CrushProfile, 2> crush{};  // soft model: each vehicle's crush profile (zero for the impulse model)
};

// The whole vehicle as one rigid body, from the seven masses (axles and wheel nodes at their body points,
// docs/collision.md). World frame.
struct RigidBody {
  double mass_kg = 0;
  Mat3 inertia_kgm2 = Mat3::Zero();         // about the CG, world axes
  Vec3 cg_m{0, 0, 0};
  Vec3 velocity_mps{0, 0, 0};               // of the CG: linear momentum / mass
  Vec3 angular_velocity_radps{0, 0, 0};     // the body's
  Vec3 angular_momentum_Nms{0, 0, 0};       // about the CG
  double yaw_rad = 0;                       // heading (PDOF, zones)
  Vec3 momentum() const { return mass_kg * velocity_mps; }
};

RigidBody rigid_body(const VehicleModel&, const VehicleState&);
// A plain rigid body (tests, staged-collision checks): angular momentum I w.
RigidBody rigid_body(double mass_kg, const Mat3& inertia_kgm2, const Vec3& cg_m, const Vec3& velocity_mps,
                     const Vec3& angular_velocity_radps, double yaw_rad);

// Velocity of the body point at `point_world` (CG velocity plus w x r), and the point's compliance K:
// an impulse J there changes that velocity by K J.
Vec3 point_velocity(const VehicleState&, const Vec3& point_world);
Vec3 point_velocity(const RigidBody&, const Vec3& point_world);
Mat3 point_compliance(const VehicleModel&, const VehicleState&, const Vec3& point_world);
Mat3 point_compliance(const RigidBody&, const Vec3& point_world);

// Changes the generalised speeds (the body's v and w) so that the vehicle's linear momentum changes by J and its
// angular momentum about any fixed point by r x J, r from that point to `point_world` (docs/collision.md).
void apply_impulse(const VehicleModel&, VehicleState&, const Vec3& point_world, const Vec3& impulse_world);
void apply_impulse(RigidBody&, const Vec3& point_world, const Vec3& impulse_world);

// Two body contours (VehicleParams::contour_m, at bumper height, convex hull taken) at their poses.
struct ContourContact {
  bool touching = false;
  Vec3 point{0, 0, 0};  // centroid of the overlap, at the mean contour height, world
  Vec2 normal{1, 0};    // unit, horizontal, out of vehicle 1's contour toward vehicle 2
  double depth_m = 0;   // overlap extent along the normal
  double width_m = 0;   // overlap extent along the contact plane
  double area_m2 = 0;
};
ContourContact contour_contact(const VehicleParams& p1, const VehicleState& s1, const VehicleParams& p2,
                               const VehicleState& s2);

// The Kudlich-Slibar exchange at one point: K = K1 + K2, u the velocity of body 1's point relative to body 2's,
// n the unit normal from 1 toward 2. Full impact when the impulse ratio needs at most mu, sliding otherwise.
struct ImpulseExchange {
  bool happened = false;   // false when the points do not approach (u . n <= 0)
  bool sliding = false;
  Vec3 impulse{0, 0, 0};   // on body 2 (body 1 receives -impulse)
  double closing_speed_mps = 0, separating_speed_mps = 0, energy_dissipated_J = 0;
};
ImpulseExchange impulse_exchange(const Mat3& K, const Vec3& u, const Vec3& n, double restitution, double friction);

// The impulse model on two rigid bodies at a given point and normal (from 1 toward 2); updates both.
Collision rigid_collision(const CollisionParams&, RigidBody& b1, RigidBody& b2, const Vec3& point, const Vec3& normal);

// Per pair of vehicles, kept in the world state from step to step.
struct PairState {
  std::array<int, 2> vehicles{0, 1};  // set by the world; copied into each Collision
  // The contact in progress (both models): what its record needs.
  bool active = false;
  // Impulse model: whether the outlines overlapped at the last step, and since when they are apart (a contact ends
  // kContactHold_s after they part).
  bool touching = false;
  double apart_s = 0;
  double t_start_s = 0, closing_speed_mps = 0, separating_speed_mps = 0, energy_dissipated_J = 0, weight = 0;
  std::array<RigidBody, 2> pre{};
  std::array<CrushZoneId, 2> zone{};
  Vec3 impulse_on_2{0, 0, 0};
  Vec2 point_sum{0, 0}, normal_sum{0, 0};  // weighted by |impulse|
  // Soft contact: the crushed structure, kept over the pair's later contacts on the same zones: deepest mutual crush,
  // its force, and the residual crush where the reloading line starts (docs/collision.md).
  double max_depth_m = 0, max_force_N = 0, set_depth_m = 0, last_depth_m = 0, last_force_N = 0;
  // The loading/unloading cycle of the contact in progress: its deepest crush and force, the work done loading it,
  // and where its unloading line reaches zero force.
  double cycle_peak_m = 0, cycle_force_N = 0, cycle_work_J = 0, cycle_set_m = 0;
  // The cycle's contact plane: its normal's direction relative to the pair's mean heading, set when the force
  // starts, so that it turns with the bodies but not with the crushed overlap's shape (docs/collision.md).
  double plane_rad = 0;
  std::array<CrushProfile, 2> crush{};
};

// Impulse model: a new impact in the step just taken, left to the caller: the outlines first touched tau before the
// step's end; `contact` is the one at its end.
struct DeferredImpact {
  double tau_s = 0;
  ContourContact contact;
};

// Once per world step, after every vehicle has stepped: the pair's contact for the model of `params` (an impulse
// exchange, or the soft contact's force over dt as equal and opposite impulses). Returns true and fills `out`
// when a contact ended this step. Allocates nothing. A new impulse impact within the step is exchanged at first touch
// with the poses alone moved back and forth by tau; given `deferred`, it is left to the caller instead (tau_s > 0 set,
// nothing changed), which steps the pair again to that instant and calls collision_impact there, so each vehicle's
// every state (its wheels' too) leaves the impact at the same time whatever the step.
bool collision_step(const CollisionParams&, const VehicleModel& m1, VehicleState& s1, const VehicleModel& m2,
                    VehicleState& s2, double t_s, double dt_s, PairState&, Collision& out,
                    DeferredImpact* deferred = nullptr);
// The impact with restitution between s1 and s2 at the instant of first touch, from the contact at the step's end.
void collision_impact(const CollisionParams&, const VehicleModel& m1, VehicleState& s1, const VehicleModel& m2,
                      VehicleState& s2, double t_s, const ContourContact& at_end, PairState&);
// At the end of a run: the record of a contact still in progress, if any.
bool collision_finish(const CollisionParams&, const PairState&, Collision& out);

}  // namespace crashsim
