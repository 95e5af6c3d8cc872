// Rigid guardrails (paper section 5) and EN 1317 impact severity. Owner: engine/contact, engine/severity.
#pragma once
#include <string>
#include <vector>

#include "crashsim/contact.h"
#include "crashsim/results.h"
#include "crashsim/units.h"
#include "crashsim/vehicle.h"

namespace crashsim {

struct Guardrail {
  std::string type;
  std::vector<Vec3> nodes_m;  // centre line of the rail, world, ground level
  double height_m = 0.81;     // top of the rail above its nodes
  double stiffness_N_per_m = 1.5e6;  // k of eq. 11, per contact element (assets/guardrails.json)
  double damping_Ns_per_m = 1.0e4;   // h of eq. 11, per contact element
  double crush_damping_Ns_per_m2 = 0.0;  // lambda: the damping grows with the crush, h + lambda*Delta (Hunt-Crossley)
  double friction = 0.3;             // sliding friction vehicle / rail face
  double half_width_m = 0.2;         // traffic face offset from the centre line at bumper height
};

// Contact of a vehicle body outline with a set of rails (docs/guardrails.md). Immutable after
// construction, so forces() is thread-safe; it allocates nothing.
class GuardrailSet : public BodyContact {
 public:
  // contour: body outline polygon in the body frame (x fwd, y left, from the CG), counter-clockwise, at bumper
  // height bumper_height_m above ground (cg_height_m above ground gives the body-frame z of the contact line).
  GuardrailSet(std::vector<Guardrail> rails, std::vector<Vec2> contour_m, double bumper_height_m, double cg_height_m);
  void forces(const BodyPose& pose, const BodyTwist& twist, ContactForces& out) const override;
  bool empty() const { return rails_.empty(); }

  static constexpr int kMaxContour = 32;        // corners of the outline
  static constexpr double kSlipSpeed = 0.05;    // m/s, regularised Coulomb: full friction above ~3x this
  static constexpr double kTopRamp = 0.05;      // m, contact fades out as the bumper rises over the rail top
  static constexpr double kBlendMax = 0.25;     // m, half-length of the blend of two segments at a kink
  static constexpr double kExposedKink = 10.0 * kDeg;  // convex kinks sharper than this poke edges

 private:
  struct Segment {
    Vec2 a, t, n;  // start, unit tangent, unit left normal
    double length, z0, z1;
    int rail, node0;  // node0: global index of the start node
  };
  struct Node {
    Vec2 p;
    double z = 0;
    int rail = 0;
    Vec2 bisector;      // unit mean tangent of the two segments (interior nodes)
    double blend = 0;   // half-length of the blend zone, 0 at free ends
    double turn = 0;    // signed turn angle, + to the left
    bool free_end = false;
  };
  // One Kelvin-Voigt element at a body point: push direction (unit, horizontal), penetration, rail top height.
  struct Element {
    Vec2 dir;
    double penetration, top, weight;
  };
  struct Accum {  // forces of all elements acting at one body point
    Vec3 force{0, 0, 0};
    double normal = 0, penetration = 0;
  };

  void corner_contacts(const Vec3& c, const Vec3& cg, const BodyTwist& twist, ContactForces& out) const;
  void node_contacts(const Vec3* corners, int n, const Vec3& cg, const BodyTwist& twist, ContactForces& out) const;
  void add(const Element& e, const Guardrail& g, const Vec3& point, const Vec3& v_point, Accum& acc) const;
  Element line(int seg, const Vec2& p, const Vec2& cg, double weight) const;
  static void push(const Vec3& point, const Accum& acc, ContactForces& out);
  int cell_of(const Vec2& p) const;  // -1 outside the grid
  bool beyond_grid(const BodyPose& pose) const;  // the outline, widened by the reach, misses every grid cell
  double add_rail(int r);  // rail r's segments and nodes; returns its largest corner blend
  void build_grid();

  std::vector<Guardrail> rails_;
  std::vector<Vec3> contour_;  // body frame, at bumper height
  std::vector<Segment> segs_;
  std::vector<Node> nodes_;  // every rail's nodes, rail after rail
  // Uniform grid: cell -> segments passing within reach, cell -> exposed nodes lying inside (CSR).
  Vec2 origin_{0, 0};
  double cell_ = 1.0;
  int nx_ = 0, ny_ = 0;
  double reach_ = 0;  // largest half-width plus blend
  double contour_extent_ = 0;  // the outline's largest body-frame coordinate (absolute), for beyond_grid
  std::vector<int> seg_start_, seg_items_, node_start_, node_items_;
};

// Start of a straight run into `rail` as in EN 1317-2 tests: travelling `run_up_m` at `angle_rad` to the rail,
// the CG arrives `cg_to_face_m` from the traffic face at the rail point `along_m` (arc length from its first
// node). side +1: the vehicle comes from the left of the rail's direction, -1 from the right.
VehicleStart approach_start(const Guardrail& rail, double along_m, int side, double speed_mps, double angle_rad,
                            double run_up_m, double cg_to_face_m);

// Watches the run step by step (uniform dt) and produces impacts[] at the end.
class ImpactMonitor {
 public:
  explicit ImpactMonitor(const std::vector<Guardrail>& rails, double vehicle_length_m, double vehicle_width_m);
  // Every simulation step: time, CG position and velocity (world), yaw, CG acceleration in the vehicle frame
  // (without gravity), yaw rate, the total guardrail normal force and the largest penetration this step.
  void record(double t, const Vec3& pos, const Vec3& vel, double yaw, const Vec3& accel_body, double yaw_rate,
              double contact_force_N, double penetration_m);
  std::vector<Impact> finish() const;

  static constexpr double kMergeGap = 0.2;   // s, contacts closer than this are one impact (rear slap)
  static constexpr double kAfterImpact = 1.0;  // s of data after the last contact used for ASI and THIV
  static constexpr double kKeep = 3.0;         // s kept after the last contact (exit box); the rest is dropped

 private:
  struct Step {
    double t, yaw, yaw_rate, force, penetration;
    Vec3 pos, vel, accel;
  };
  std::vector<Guardrail> rails_;
  double length_, width_;
  std::vector<Step> steps_;  // only steps in contact or within kKeep after one: memory bounded by impacts
  double dt_ = 0, last_t_ = 0, last_contact_t_ = -1e300;
  bool started_ = false;
};

}  // namespace crashsim
