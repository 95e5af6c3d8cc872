// Hydraulic brake system and ABS: pedal force and wheel speeds in, wheel pressures and torques out.
// Owner: engine/brakes. Only this room turns pressure into torque.
// Model and equations: docs/brakes.md. All quantities SI, pressures gauge (relative to atmosphere).
#pragma once
#include <array>
#include <vector>

#include "crashsim/abs.h"
#include "crashsim/types.h"

namespace crashsim {

struct BrakeInputs {
  double t_s = 0;             // the step's start on the caller's clock (steps x dt): the controller ticks at k P
  double pedal_force_N = 0;
  double pedal_rate_N_per_s = 0;  // the pedal is linear over the step (0: held)
  PerWheel<double> omega_radps{};  // at the step's start
  // For the ticks within a step whose speeds the caller does not give (StepTicks): the tyre's and the drive's
  // torque on each wheel at the step's start, and each wheel's spin inertia.
  PerWheel<double> wheel_torque_Nm{};
  PerWheel<double> spin_inertia_kgm2{1.0, 1.0, 1.0, 1.0};
  double wheel_radius_m = 0.3;
  double true_speed_mps = 0;  // for the ABS option that bypasses the reference-speed estimate
};

struct BrakeOutputs {
  double p_master_Pa = 0;  // primary cavity
  PerWheel<double> p_wheel_Pa{};
  PerWheel<double> torque_capacity_Nm{};
  PerWheel<int> abs_mode{};  // AbsMode
  double probe_pressure_Pa = 0, probe_velocity_mps = 0;
  double pedal_travel_m = 0;
  double p_secondary_Pa = 0;      // secondary cavity
  double reference_speed_mps = 0;  // the ABS controller's estimate (or the true speed)
  PerWheel<double> slip{};         // slip as the ABS controller sees it, eq. (9)
};

// A vehicle step longer than the control period has ABS ticks within it (after its start): at most this many.
constexpr int kMaxTicksWithinStep = 8;

// The ticks within a step (docs/brakes.md section 4): what the caller knows of them, and what the step did there.
struct StepTicks {
  // In: the wheel speeds at the first `known` ticks, in order. At the others each wheel's spin is carried on from
  // the step's start under BrakeInputs::wheel_torque_Nm held and its brake's Coulomb friction at the capacity the
  // hydraulics give.
  int known = 0;
  std::array<PerWheel<double>, kMaxTicksWithinStep> omega_radps{};
  // Out: how many; each one's offset from the step's start, the wheel pressures it saw, the valve commands it gave
  // and the torque capacity's impulse from the step's start to it; the impulse over the whole step (the hydraulic
  // sub-steps' trapezoids).
  int count = 0;
  std::array<double, kMaxTicksWithinStep> offset_s{};
  std::array<PerWheel<double>, kMaxTicksWithinStep> p_wheel_Pa{}, impulse_Nms{};
  std::array<PerWheel<int>, kMaxTicksWithinStep> valve{};
  PerWheel<double> step_impulse_Nms{};
};

struct BrakeFluid {
  double density_kg_m3 = 1050.0;
  double bulk_modulus_Pa = 1.7e9;       // air-free liquid
  double viscosity_m2_s = 8e-6;         // kinematic, ~20 C
  double air_fraction = 0.0;            // free air by volume at atmospheric pressure
  double atmosphere_Pa = 101325.0;      // absolute pressure of the entrained air at zero gauge
};

// One hydraulic line from a master-cylinder outlet to a wheel: a rigid tube followed by a flexible hose.
struct BrakeLine {
  double tube_length_m = 2.0, tube_bore_m = 3.2e-3, tube_wall_m = 0.7e-3, tube_modulus_Pa = 200e9;
  double hose_length_m = 0.4;
  double hose_compliance_m3_per_Pa_m = 1.5e-13;  // volumetric expansion per pressure per hose length
};

struct Caliper {
  double piston_area_m2 = 2.3e-3;    // total area pressing one pad (T = 2 mu p A r)
  double pad_mu = 0.4;
  double effective_radius_m = 0.11;
  double pad_clearance_m = 0.15e-3;  // piston travel before the pads touch the disc
  double seal_pressure_Pa = 3e4;     // pressure that moves the piston against its seal during clearance
  double compliance_m3_per_Pa = 8e-14;  // after contact: pads, caliper body, piston seal
  double fluid_volume_m3 = 20e-6;       // fluid inside the caliper (compressible, holds its share of the air)
};

struct BrakeParams {
  // Pedal and booster
  double pedal_ratio = 4.0;
  double booster_gain = 6.0;
  double booster_saturation_N = 6500.0;  // booster output at run-out; beyond it gain 1
  bool booster_failed = false;
  // Tandem master cylinder: primary piston (mass, spring to the floating piston, seal friction),
  // floating secondary piston (massless, spring to the bore end).
  double master_bore_m = 22.2e-3;
  double piston_mass_kg = 0.12;
  double primary_spring_N_per_m = 3000.0, primary_preload_N = 40.0;
  double secondary_spring_N_per_m = 3000.0, secondary_preload_N = 30.0;
  double friction_N = 15.0;           // Coulomb (slip) seal friction
  double static_friction_N = 20.0;    // breakaway
  double primary_dead_volume_m3 = 4e-6, secondary_dead_volume_m3 = 4e-6;  // cavity volume at full stroke
  double primary_stroke_m = 0.018, secondary_stroke_m = 0.018;
  // Lines, wheels, fluid
  bool diagonal_split = false;        // false: primary front, secondary rear; true: primary fl+rr
  bool distributed_lines = true;      // false: lumped (0-D) inertance-resistance lines
  PerWheel<BrakeLine> lines{};
  PerWheel<Caliper> calipers{};
  PerWheel<bool> isolated{false, false, false, false};  // braked_wheels: lines closed at the outlet
  BrakeFluid fluid;
  double cell_length_m = 0.5;         // target cell length of the tube (hose cells follow the CFL)
  double cfl = 1.0;                   // Courant limit; 1 is the method of characteristics (exact for air-free fluid)
  // Failures (times in s; a negative time disables)
  int failed_circuit = -1;            // 0 primary, 1 secondary
  double failure_time_s = 0.0;
  double leak_area_m2 = 3e-6;
  int pinched_wheel = -1;             // line with a pinch/block at mid tube
  double pinch_area_factor = 1.0;     // 0 blocked
  int prescribed_wheel = -1;          // line with a prescribed pressure point
  double prescribed_position = 0.5;   // fraction of the line length
  double prescribed_pressure_Pa = 0.0, prescribed_from_s = 0.0;
  // Probe: the paper's point (2, 1): a line and a fraction of its length
  int probe_wheel = kFL;
  double probe_position = 0.0;
  AbsParams abs;
};

// Compiled data of one line (derived from BrakeParams once, never changed by a run): its grid for the
// distributed model, or its inertance for the lumped one.
struct LineGrid {
  int n_tube = 0, n = 0;                 // cells in the tube and in all
  std::vector<double> dx, compliance;    // per cell: length, wall+hose compliance (1/Pa)
  std::vector<double> inv_volume, inv_rho_dx;  // per cell: 1/(A dx), 1/(rho dx)
  std::vector<double> stiffness;         // per cell: dp/dstrain of the liquid and wall, 1/((1-air)/K + compliance)
  std::vector<double> z;                 // per cell acoustic impedance rho a at zero gauge pressure
  int pinch_face = -1, probe_cell = 0, prescribed_cell = -1;
  double pinch_beta = 0;                 // quadratic loss of the pinch face (0 blocked: see pinch_closed)
  bool pinch_closed = false;
  double prescribed_strain = 0;          // strain of the prescribed cell at the prescribed pressure
  double area = 0, valve_beta = 0;       // bore area; inlet valve loss dp = valve_beta v|v|
  double laminar_rate = 0;               // Hagen-Poiseuille friction as a velocity decay rate, 1/s
  double turbulent_speed = 0;            // Re 2300: Blasius friction above it
  double inertance = 0;                  // lumped: rho L / A
  double inertance_rate = 0, inv_area = 0;  // lumped: the inertance over the sub-step; 1 / A
};

// An air-free caliper's uptake(p) is piecewise linear: the constants of its inverse (brakes/fluid.h).
struct CaliperInverse {
  double knee = 0;             // uptake at the seal pressure, m^3
  double soft = 0, stiff = 0;  // uptake per pascal below the knee (clearance stroke) and above it (pads, body)
  double inv_soft = 0, inv_stiff = 0;
  bool clearance = false;      // a clearance stroke before the pads touch
};

// The brake system compiled for a vehicle step: every grid, sub-step and map that follows from the parameters.
// Constant for a run (held by the Model); the evolving state is BrakeState.
struct BrakeModel {
  BrakeParams params;
  // The hydraulics' own clock: control_period_s / a whole number (the line grids have Courant <= cfl at it), the
  // same whatever the vehicle step, so a run converges as dt -> 0 (docs/brakes.md section 4, hydraulic clock).
  double dt_sub = 0;
  double master_area = 0;
  PerWheel<LineGrid> lines;
  PerWheel<int> circuit_of{};            // 0 primary, 1 secondary
  std::array<double, 2> lumped_volume{}, lumped_wall{};  // lumped: line volume, wall compliance x volume, per circuit
  // Per circuit, the cavity fluid's strain per pascal and its modulus where they are constants of the run (an
  // air-free fluid and no lumped line walls, as with distributed lines), else 0: evaluated at each sub-step.
  std::array<double, 2> cavity_compliance{}, cavity_modulus{};
  double liquid_compliance = 0;  // the fluid's strain per pascal without air, (1 - air) / K
  PerWheel<CaliperInverse> caliper_inverse{};
  std::array<int, 2> pump_outlets{};     // connected lines per circuit (the pump feeds their wheel ends)
};

// One line's evolving state: cell excess strain (volume per cell volume), pressure, velocity; the inlet valve
// face's values of the last sub-step.
struct LineState {
  std::vector<double> strain, p, v;      // per cell
  std::vector<double> z;                 // per cell impedance (varies with pressure only with air)
  double valve_flow = 0, valve_p = 0;    // face n: volume flow (m^3/s), pressure the last cell sees there
  double lumped_flow = 0;                // lumped model: the line's volume flow
};

// The outputs' hydraulic values at one sub-step boundary (the vehicle's step ends between two of them).
struct HydraulicSample {
  double p_master = 0, p_secondary = 0, x1 = 0, probe_p = 0, probe_v = 0;
  PerWheel<double> p_wheel{};
};

struct BrakeState {
  double t = 0;                          // the time the outputs describe: the end of the last vehicle step
  long sub_steps = 0;                    // hydraulic sub-steps done: the hydraulics are at sub_steps x dt_sub
  HydraulicSample before;                // at the boundary one sub-step before the hydraulics' time
  double x1 = 0, u1 = 0, x2 = 0, u2 = 0;  // primary and floating piston positions and velocities
  std::array<double, 2> cav_excess{};    // cavity excess volume V*eps(p), m^3
  std::array<double, 2> cav_p{};
  std::array<double, 2> accumulator_m3{};
  double leaked_m3 = 0, prescribed_m3 = 0;
  PerWheel<LineState> lines;
  PerWheel<double> uptake_m3{}, p_wheel{};  // caliper fluid uptake and pressure
  AbsController abs;
};

// Compiles the parameters (allocates). The sub-step and grids follow from the control period, not from the
// vehicle step, so one BrakeModel serves every dt.
BrakeModel compile_brakes(const BrakeParams&);
void brakes_init(const BrakeModel&, BrakeState&);  // allocates the state's grids
// Advances the brake system over the vehicle step [in.t_s, in.t_s + dt]: the controller ticks at every k P in
// it (at the step's start with its wheel speeds, within it as `ticks` says, which records them), the hydraulics
// run whole sub-steps of their own clock up to the first boundary at or after the step's end, and the outputs are
// interpolated to the step's end. At most kMaxTicksWithinStep ticks within the step. Never allocates. Reentrant.
void brakes_advance(const BrakeModel&, BrakeState&, const BrakeInputs&, double dt, BrakeOutputs&,
                    StepTicks* ticks = nullptr);
// The controller's ticks within the step again after brakes_advance took it from `start` to `s` (`ticks` as it
// recorded them), with the wheel speeds at them now given in ticks.omega_radps (all ticks known) and the pressures
// the step had there. When every valve command comes out as before the hydraulics stand, `s` and its outputs `out`
// take this pass's controller state and the result is true; otherwise nothing changes.
bool brakes_retick(const BrakeModel&, const BrakeState& start, const BrakeInputs&, double dt, const StepTicks& ticks,
                   BrakeState& s, BrakeOutputs& out);
// The controller's ticks after the step's start within the step [t_s, t_s + dt) that brakes_advance would take.
int brakes_ticks_within(const BrakeModel&, const BrakeState&, double t_s, double dt);

// Physics helpers shared with the tests and docs (pure functions).
double fluid_strain(const BrakeFluid& f, double wall_compliance_per_Pa, double p_Pa);  // eps(p)
double fluid_pressure(const BrakeFluid& f, double wall_compliance_per_Pa, double strain);  // inverse
double effective_bulk_modulus(const BrakeFluid& f, double wall_compliance_per_Pa, double p_Pa);
double korteweg_wall_compliance(const BrakeLine& l);  // D / (E e), 1/Pa
double booster_output_N(const BrakeParams& bp, double pushrod_in_N);
// Wheel-cylinder pressure for a fluid uptake: piston stroke (clearance, then pads) plus compression of the
// caliper's own fluid and air. p_guess warm-starts the Newton iteration.
double caliper_pressure(const BrakeFluid& f, const Caliper& c, double uptake_m3, double p_guess);
double caliper_compliance(const BrakeFluid& f, const Caliper& c, double p_Pa);  // d uptake / d p
double fluid_volume_stored(const BrakeModel&, const BrakeState&);  // excess in cavities, lines, calipers, ...

}  // namespace crashsim
