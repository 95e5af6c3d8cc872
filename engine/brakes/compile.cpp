// The brake system compiled for a vehicle step: circuit map, sub-step, line grids and every constant the
// sub-steps use, derived once from BrakeParams (docs/brakes.md section 4).
#include <algorithm>
#include <cmath>

#include "brakes/fluid.h"
#include "brakes/lines.h"
#include "crashsim/brakes.h"

namespace crashsim {

namespace {

double tube_crossing_s(const BrakeParams& bp, const BrakeLine& l) { return l.tube_length_m / tube_speed_max(bp, l); }
double hose_crossing_s(const BrakeParams& bp, const BrakeLine& l) { return l.hose_length_m / hose_speed_max(bp, l); }

// Cells of a segment crossed in `crossing` seconds at sub-step h: the most that keep Courant <= cfl.
int segment_cells(double crossing, double cfl, double h, int at_least) {
  return std::max(at_least, static_cast<int>(crossing * cfl / h + 1e-9));
}

// Worst Courant number over all line segments at sub-step h (1 is the method of characteristics: no diffusion).
double worst_courant(const BrakeParams& bp, double h) {
  double worst = 1.0;
  for (const BrakeLine& l : bp.lines) {
    const double t = tube_crossing_s(bp, l);
    worst = std::min(worst, segment_cells(t, bp.cfl, h, 2) * h / t);
    if (l.hose_length_m <= 0.0) continue;
    const double th = hose_crossing_s(bp, l);
    worst = std::min(worst, segment_cells(th, bp.cfl, h, 1) * h / th);
  }
  return worst;
}

// One sub-step for all lines (the master cylinder couples them): at most the time the fastest wave takes over a
// target cell, and over half a tube and a whole hose, so every tube has two cells and every hose one. Of the
// whole fractions of the control period dt that satisfy it, the coarsest whose worst Courant number is at least
// 0.75 cfl (the numerical diffusion of the first-order scheme is proportional to 1 - Courant; docs/brakes.md has
// the accuracy against a fine grid), else the best up to twice as many sub-steps.
double distributed_substep(const BrakeParams& bp, double dt) {
  double limit = 1e-3;
  for (const BrakeLine& l : bp.lines) {
    const double a = tube_speed_max(bp, l);
    limit = std::min(limit, bp.cfl * std::min(bp.cell_length_m, 0.5 * l.tube_length_m) / a);
    if (l.hose_length_m > 0.0) limit = std::min(limit, bp.cfl * hose_crossing_s(bp, l));
  }
  const int k0 = std::max(1, static_cast<int>(std::ceil(dt / limit - 1e-9)));
  int best = k0;
  for (int k = k0; k <= 2 * k0; ++k) {
    if (worst_courant(bp, dt / k) > worst_courant(bp, dt / best)) best = k;
    if (worst_courant(bp, dt / best) >= 0.75 * bp.cfl) break;
  }
  return dt / best;
}

// Lumped: the line's flow and the wheel cylinder's pressure implicit together, so the line's LC mode is stable at
// any sub-step; the sub-step divides the control period and is at most 1 ms (the stops it gives agree with 8 times
// finer sub-steps and with distributed lines within the ABS cycles' scatter, docs/brakes.md section 4).
double lumped_substep(double period) {
  constexpr double kMaxSubstep_s = 1e-3;
  return period / std::max(1.0, std::ceil(period / kMaxSubstep_s - 1e-9));
}

LineGrid compile_line(const BrakeParams& bp, int w, double h) {
  const BrakeLine& l = bp.lines[w];
  LineGrid g;
  g.area = area_of(l.tube_bore_m);
  g.valve_beta = valve_beta(bp, g.area);
  g.laminar_rate = 32.0 * bp.fluid.viscosity_m2_s / (l.tube_bore_m * l.tube_bore_m);
  g.turbulent_speed = 2300.0 * bp.fluid.viscosity_m2_s / l.tube_bore_m;
  g.inertance = bp.fluid.density_kg_m3 * line_length(l) / g.area;
  g.inertance_rate = g.inertance / h, g.inv_area = 1.0 / g.area;
  const int nt = bp.distributed_lines ? segment_cells(tube_crossing_s(bp, l), bp.cfl, h, 2) : 1;
  const int nh =
      bp.distributed_lines && l.hose_length_m > 0.0 ? segment_cells(hose_crossing_s(bp, l), bp.cfl, h, 1) : 0;
  g.n_tube = nt;
  g.n = nt + nh;
  g.dx.assign(g.n, l.tube_length_m / nt);
  g.compliance.assign(g.n, korteweg_wall_compliance(l));
  for (int i = nt; i < g.n; ++i) g.dx[i] = l.hose_length_m / nh, g.compliance[i] = hose_compliance(l);
  for (int i = 0; i < g.n; ++i) {
    g.inv_volume.push_back(1.0 / (g.area * g.dx[i]));
    g.inv_rho_dx.push_back(1.0 / (bp.fluid.density_kg_m3 * g.dx[i]));
    g.stiffness.push_back(1.0 / ((1.0 - bp.fluid.air_fraction) / bp.fluid.bulk_modulus_Pa + g.compliance[i]));
    g.z.push_back(std::sqrt(bp.fluid.density_kg_m3 * effective_bulk_modulus(bp.fluid, g.compliance[i], 0.0)));
  }
  if (w == bp.pinched_wheel) {
    g.pinch_face = std::max(1, nt / 2);
    g.pinch_closed = bp.pinch_area_factor <= 0.0;
    const double zeta = g.pinch_closed ? 0.0 : 1.0 / bp.pinch_area_factor - 1.0;
    g.pinch_beta = 0.5 * bp.fluid.density_kg_m3 * zeta * zeta;
  }
  g.probe_cell = std::min(g.n - 1, static_cast<int>(bp.probe_position * g.n));
  if (w == bp.prescribed_wheel) {
    g.prescribed_cell = std::min(g.n - 1, static_cast<int>(bp.prescribed_position * g.n));
    g.prescribed_strain = fluid_strain(bp.fluid, g.compliance[g.prescribed_cell], bp.prescribed_pressure_Pa);
  }
  return g;
}

}  // namespace

BrakeModel compile_brakes(const BrakeParams& bp) {
  BrakeModel m;
  m.params = bp;
  m.master_area = area_of(bp.master_bore_m);
  m.liquid_compliance = fluid::liquid_compliance(bp.fluid, 0.0);
  // The hydraulic clock divides the control period, so every valve command starts on a sub-step boundary, and
  // does not depend on the vehicle step (docs/brakes.md section 4).
  const double period = bp.abs.control_period_s;
  m.dt_sub = bp.distributed_lines ? distributed_substep(bp, period) : lumped_substep(period);
  for (int w = 0; w < kWheels; ++w) {
    const bool primary = bp.diagonal_split ? (w == kFL || w == kRR) : (w == kFL || w == kFR);
    const int c = primary ? 0 : 1;
    m.circuit_of[w] = c;
    m.lines[w] = compile_line(bp, w, m.dt_sub);
    m.caliper_inverse[w] = fluid::caliper_inverse(bp.fluid, bp.calipers[w]);
    if (bp.isolated[w]) continue;
    ++m.pump_outlets[c];
    if (bp.distributed_lines) continue;
    // Lumped lines fold their compression into the cavity node: volume and wall compliance x volume.
    const BrakeLine& l = bp.lines[w];
    const double A = m.lines[w].area;
    m.lumped_volume[c] += A * line_length(l);
    m.lumped_wall[c] += A * (l.tube_length_m * korteweg_wall_compliance(l) + l.hose_length_m * hose_compliance(l));
  }
  for (int c = 0; c < 2; ++c)
    if (bp.fluid.air_fraction == 0.0 && m.lumped_wall[c] == 0.0) {
      m.cavity_compliance[c] = fluid::liquid_compliance(bp.fluid, 0.0);
      m.cavity_modulus[c] = fluid::bulk_modulus(bp.fluid, 0.0, 0.0);
    }
  return m;
}

}  // namespace crashsim
