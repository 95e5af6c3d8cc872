// What a run produces: samples at output_hz, events and impacts. Render and writers read only this.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "crashsim/abs.h"
#include "crashsim/collision.h"
#include "crashsim/types.h"

namespace crashsim {

// A wheel counts as locked (outputs, events, tyre marks) when its slip exceeds this.
constexpr double kLockedSlip = 0.95;
// A wheel slides sideways (yaw marks, pictures) beyond this slip angle: 11.5 deg, past the lateral friction peak
// of every library surface's curve (docs/reconstruction.md).
constexpr double kYawMarkSlipAngle = 0.2;

struct WheelSample {
  double omega_radps = 0, slip = 0, slip_angle_rad = 0, mu = 0;
  double fz_N = 0, fx_N = 0, fy_N = 0, zc_m = 0;
  double x_m = 0, y_m = 0;  // contact point, world
  double p_Pa = 0, brake_torque_Nm = 0;
  int abs_mode = 0;  // AbsMode
  bool in_contact = true;
};

struct Sample {
  double t_s = 0;
  double x_m = 0, y_m = 0, z_m = 0;
  double roll_rad = 0, pitch_rad = 0, yaw_rad = 0;
  double vx_mps = 0, vy_mps = 0, speed_mps = 0;  // vehicle frame
  double ax_mps2 = 0, ay_mps2 = 0, az_mps2 = 0;  // CG, vehicle frame
  double yaw_rate_radps = 0;
  double steer_rad = 0;  // mean front road-wheel angle
  double pedal_force_N = 0, p_master_Pa = 0;
  double probe_p_Pa = 0, probe_v_mps = 0;  // pipeline probe point (paper's point (2,1))
  double rail_force_N = 0;
  PerWheel<WheelSample> w;
};

enum class EndReason { rest, duration, left_road, diverged };
const char* to_string(EndReason r);

// The sample at time t, every field linear between its neighbours (angles the short way round), clamped to the
// ends: for pictures at exact frame times and event poses between output samples.
Sample interpolate(const std::vector<Sample>& samples, double t_s);

// What happened to a vehicle. The writers name it (summary.json's "kind" and "label", the pictures' labels:
// app/scene/event_text.h); the engine only tells the kinds apart.
enum class EventKind {
  brake_on, first_lock, abs_start, rim_contact, left_road, impact_start, impact_end, rest, reaction_start, action_start
};
constexpr int kEventKinds = 10;

struct Event {
  double t_s = 0;
  EventKind kind = EventKind::brake_on;
  int index = -1;  // the wheel (first_lock, rim_contact, left_road) or the guardrail impact (impact_*); else -1
  double x_m = 0, y_m = 0, yaw_rad = 0;
};

// A guardrail impact (engine/severity, EN 1317). Angles between the CG velocity and the rail's face, towards it on
// entry and away from it on exit.
struct Impact {
  double t_start_s = 0, t_end_s = 0;
  int rail = 0;
  double speed_mps = 0, angle_rad = 0, exit_speed_mps = 0, exit_angle_rad = 0;
  double max_force_N = 0, max_penetration_m = 0;
  double asi = 0, thiv_mps = 0, phd_mps2 = 0;  // acceleration severity index (dimensionless), THIV, PHD
  std::string severity_class;  // A, B, C or "none" when over the class C limit
  bool in_exit_box = true;
};

// Quantities accumulated at every simulation step (not only at output_hz).
struct RunTotals {
  double initial_speed_mps = 0;
  double path_length_m = 0;
  double brake_on_t_s = -1;        // first pedal force > 0; -1 if never
  double path_at_brake_m = 0;
  double stop_t_s = -1;            // came to rest (after braking); -1 if never
  double stop_path_m = 0;
  double max_decel_mps2 = 0;       // largest -ax of the CG, vehicle frame
  PerWheel<double> max_pressure_Pa{};
  PerWheel<double> locked_time_s{};
};

// Path length from brake-on to rest; empty when the run never braked or never came to rest.
std::optional<double> stop_distance_m(const RunTotals&);

// One vehicle's part of a run.
struct VehicleResults {
  std::string name;  // the case's name for it ("A"); the preset's own name is in its VehicleParams
  RunTotals totals;
  std::vector<Sample> samples;
  std::vector<Event> events;    // sorted by time
  std::vector<Impact> impacts;  // guardrail impacts
  std::optional<Vec2> left_road_at_m;  // where a wheel first left the mesh
  double left_road_t_s = -1;
};

struct Results {
  std::vector<VehicleResults> vehicles;  // in the case's order
  std::vector<Collision> collisions;     // between vehicles, in time order
  EndReason end_reason = EndReason::duration;
  std::string diagnostic;  // why a diverged run stopped
  long steps = 0;
  double t_end_s = 0;
};

}  // namespace crashsim
