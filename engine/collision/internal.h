// Shared inside engine/collision: the body rotation and the overlap polygon of two contours.
#pragma once
#include <array>

#include "crashsim/collision.h"

namespace crashsim {

Mat3 body_rotation(const StateVector& x);  // body -> world, ZYX angles of the state (as engine/vehicle)

constexpr int kMaxHull = 33;             // contour corners (32) plus the closing one
constexpr int kMaxOverlap = 2 * kMaxHull;

// A convex polygon, counter-clockwise, in the horizontal plane.
struct Polygon {
  int n = 0;
  std::array<Vec2, kMaxOverlap> p{};
};

// Both contours in the world and their overlap.
struct Overlap {
  Polygon a, b, common;  // vehicle 1's hull, vehicle 2's hull, their intersection
  ContourContact contact;
};

// Fills `o` for the two vehicles; o.contact.touching is false when the hulls do not overlap.
void overlap(const VehicleParams& p1, const VehicleState& s1, const VehicleParams& p2, const VehicleState& s2,
             Overlap& o);

// The contact's normal, depth and width for the overlap `o.common` along a given unit normal (overlap() uses the
// outlines' own; the soft contact keeps the plane of its first contact).
void measure_along(Overlap& o, const Vec2& normal);

// Extent of a convex polygon along direction `n` on the line {q : t . q = s}, t = n rotated +90 deg:
// false when the line misses it.
bool chord(const Polygon& poly, const Vec2& n, double s, double& lo, double& hi);

// The contact record, built over a contact's steps (impulse.cpp).
CrushZoneId zone_of(const Vec3& outward_normal, double yaw);
void begin_contact(PairState& st, double t, const RigidBody& b1, const RigidBody& b2, const Vec3& n,
                   double closing_speed);
void add_to_contact(PairState& st, const Vec3& point, const Vec3& n, const Vec3& J, double energy_J,
                    double separating_speed);
void finish_contact(const CollisionParams& params, const PairState& st, Collision& out);

// The soft contact's force on vehicle 2 for this step's overlap; updates the crush state (soft.cpp).
// pose: each vehicle's CG x, y and yaw.
Vec3 soft_force(const CollisionParams& params, const Overlap& o, const Vec3& u, const std::array<Vec3, 2>& pose,
                PairState& st);
// The soft contact's crush state: a cycle ends with a contact (the crushed structure stays, its set the residual
// crush), a new one starts with an impact; all of it is reset when a contact meets other zones.
void end_cycle(PairState& st);
// A soft contact arriving slower than this (0.7 km/h) is the tyres pressing the crushed parts together, not an impact:
// its forces act, but it makes no record (as the impulse model's pressing contact after its impact).
constexpr double kImpactSpeed = 0.2;  // m/s
// The impulse model's contact ends when the outlines have been apart this long: the impulse parts the rigid outlines
// at once (at e u_n), while a real crash pulse lasts about 0.1 s (the soft contact's 80-130 ms); touches before then
// are the same collision, pressed or swept together by the tyres (docs/collision.md).
constexpr double kContactHold_s = 0.1;
// The pressing contact's stiffness is the zones' crush stiffness per width (B, N/m^2, in series) over this much of the
// face (docs/collision.md).
constexpr double kPressWidth_m = 1.0;
// The impulse model takes its impact's point and normal where the outlines overlap by this much (step.cpp).
constexpr double kImpactDepth_m = 0.02;
void start_cycle(PairState& st);
void reset_crush(PairState& st);

}  // namespace crashsim
