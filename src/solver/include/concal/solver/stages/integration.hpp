// Per-particle pieces of the time step, written once for both backends: the symplectic predictor
// and corrector of DualSPHysics, the final drift, the bodies' prescribed motion, periodic wrap and
// the marking of fluid that left the domain (compacted away by the next sort).
#pragma once

#include <cmath>
#include <cstdint>

#include "concal/solver/bodies.hpp"
#include "concal/solver/neighbours.hpp"
#include "concal/solver/particles.hpp"
#include "concal/solver/stages/rigid_motion.hpp"

namespace concal::solver {

// Start-of-step state (the corrector restarts from it; a failed step restores it).
template <class Real>
struct StepStartView {
  Real *x, *y, *z, *vx, *vy, *vz, *rho;
};

template <class Real>
CONCAL_HD StepStartView<Real> state_of(const ParticleView<Real>& p) {
  return {p.x, p.y, p.z, p.vx, p.vy, p.vz, p.rho};
}

// Copies the state (positions, velocities, density) of particle i: saving the start of a step is
// copy(state_of(p), start), restoring it copy(start, state_of(p)).
template <class Real>
CONCAL_HD void copy_state_kernel(int i, StepStartView<Real> from, StepStartView<Real> to) {
  to.x[i] = from.x[i];
  to.y[i] = from.y[i];
  to.z[i] = from.z[i];
  to.vx[i] = from.vx[i];
  to.vy[i] = from.vy[i];
  to.vz[i] = from.vz[i];
  to.rho[i] = from.rho[i];
}

// Predictor: half a step with the start-of-step rates (walls change density only).
// x += dx, compensated when the engine keeps the position's low part (float, see ParticleView).
template <class Real>
CONCAL_HD void advance_position(Real* x, Real* lo, int i, Real dx) {
  if (!lo) {
    x[i] += dx;
    return;
  }
  const Real y = dx + lo[i];
  const Real t = x[i] + y;
  lo[i] = y - (t - x[i]);
  x[i] = t;
}

template <class Real>
CONCAL_HD void advance_positions(const ParticleView<Real>& p, int i, Real dt) {
  advance_position(p.x, p.x_lo, i, dt * p.vx[i]);
  advance_position(p.y, p.y_lo, i, dt * p.vy[i]);
  advance_position(p.z, p.z_lo, i, dt * p.vz[i]);
}

// Predictor: half a step with the start-of-step rates. `visc_*` (null without implicit viscosity):
// the last implicit solve's viscous acceleration, the viscous force of the current state, which
// the explicit forces then leave out. Without it the mid-step velocities, from which continuity
// and pressure are evaluated, miss each particle's viscous force, which off the lattice is large
// and noisy (it balances the pressure noise), and the steady state moves with dt: Bingham
// channel, 30 rows, 1 % jitter, error 0.155 at the acoustic dt, 0.113 / 0.098 at dt capped to
// 0.4 / 0.16 of it, 0.092 with the viscous kick (explicit: 0.092; docs/solver.md).
template <class Real>
CONCAL_HD void predictor_kernel(int i, const ParticleView<Real>& p, Real half_dt,
                                const Real* visc_x, const Real* visc_y, const Real* visc_z) {
  p.rho[i] += half_dt * p.drho[i];
  if (!p.is_fluid(i)) return;
  advance_positions(p, i, half_dt);
  const bool kick = visc_x != nullptr;
  p.vx[i] += half_dt * (p.ax[i] + (kick ? visc_x[i] : Real(0)));
  p.vy[i] += half_dt * (p.ay[i] + (kick ? visc_y[i] : Real(0)));
  p.vz[i] += half_dt * (p.az[i] + (kick ? visc_z[i] : Real(0)));
}

// Corrector: the full step from the saved start state with the mid-step rates.
// ρ^{n+1} = ρ^n (2 − ε)/(2 + ε), ε = −(dρ/dt / ρ)^{n+½} dt: DualSPHysics' density update.
template <class Real>
CONCAL_HD void corrector_kernel(int i, const ParticleView<Real>& p, StepStartView<Real> s,
                                Real dt) {
  // A wall without a density rate (no fluid in reach, or one whose density the fluid's pressure
  // sets: stages/wall_pressure.hpp) keeps the density it has. For an extrapolated wall that is
  // the mid-step state's, which the implicit viscosity's pairs then see; taken back to the start
  // value it stayed the density of the run's start, and a measurement between steps (which
  // extrapolates the end state's) changed the run.
  if (!p.is_fluid(i) && p.drho[i] == Real(0)) return;
  const Real eps = -p.drho[i] / p.rho[i] * dt;
  p.rho[i] = s.rho[i] * (Real(2) - eps) / (Real(2) + eps);
  if (!p.is_fluid(i)) return;
  p.vx[i] = s.vx[i] + dt * p.ax[i];
  p.vy[i] = s.vy[i] + dt * p.ay[i];
  p.vz[i] = s.vz[i] + dt * p.az[i];
}

// x^{n+1} = x^{n+½} + ½dt v^{n+1}; a 2-D scene stays in the x–z plane.
template <class Real>
CONCAL_HD void drift_kernel(int i, const ParticleView<Real>& p, Real half_dt, bool planar) {
  if (p.is_fluid(i)) advance_positions(p, i, half_dt);
  if (planar) {
    p.y[i] = p.vy[i] = Real(0);
    if (p.y_lo) p.y_lo[i] = Real(0);
  }
}

// A boundary particle follows its body's step (bodies.hpp): a translation moves it by the
// displacement and gives it the body's velocity; a rotation turns it about the axis (Rodrigues, in
// double: a wall turning for thousands of steps must not drift off its radius in float) and gives
// it ω × r.
template <class Real>
CONCAL_HD void move_body_particle_kernel(int i, const ParticleView<Real>& p,
                                         const BodyStep* steps) {
  if (p.is_fluid(i)) return;
  const int b = p.body[i];
  if (b < 0) return;
  const BodyStep& m = steps[b];
  if (m.kind == MotionKind::translate) {
    p.x[i] += Real(m.displacement_m[0]);
    p.y[i] += Real(m.displacement_m[1]);
    p.z[i] += Real(m.displacement_m[2]);
    p.vx[i] = Real(m.velocity_ms[0]);
    p.vy[i] = Real(m.velocity_ms[1]);
    p.vz[i] = Real(m.velocity_ms[2]);
  } else if (m.kind == MotionKind::rotate) {
    const double v[3] = {double(p.x[i]) - m.axis_point_m[0], double(p.y[i]) - m.axis_point_m[1],
                         double(p.z[i]) - m.axis_point_m[2]};
    const double* k = m.axis;
    double r[3];
    rotate_about(k, m.angle_rad, v, r);
    p.x[i] = Real(m.axis_point_m[0] + r[0]);
    p.y[i] = Real(m.axis_point_m[1] + r[1]);
    p.z[i] = Real(m.axis_point_m[2] + r[2]);
    const double w_now = m.omega_rads;
    p.vx[i] = Real(w_now * (k[1] * r[2] - k[2] * r[1]));
    p.vy[i] = Real(w_now * (k[2] * r[0] - k[0] * r[2]));
    p.vz[i] = Real(w_now * (k[0] * r[1] - k[1] * r[0]));
  } else if (m.kind == MotionKind::free) {
    // x' = c1 + ΔR (x − c0), v = V + ω × (x' − c1) (seed Eq. 19).
    const double v[3] = {double(p.x[i]) - m.axis_point_m[0], double(p.y[i]) - m.axis_point_m[1],
                         double(p.z[i]) - m.axis_point_m[2]};
    double r[3];
    rotate_about(m.axis, m.angle_rad, v, r);
    p.x[i] = Real(m.axis_point_m[0] + m.displacement_m[0] + r[0]);
    p.y[i] = Real(m.axis_point_m[1] + m.displacement_m[1] + r[1]);
    p.z[i] = Real(m.axis_point_m[2] + m.displacement_m[2] + r[2]);
    double v_new[3];
    rigid_point_velocity(m.velocity_ms, m.spin_rads, r, v_new);
    p.vx[i] = Real(v_new[0]);
    p.vy[i] = Real(v_new[1]);
    p.vz[i] = Real(v_new[2]);
  }
}

// The domain's box and periodic axes, for wrapping and removal.
template <class Real>
struct DomainBox {
  Real lo[3];
  Real hi[3];
  bool periodic[3];
  bool active[3];  // false for the flat axis of a 2-D scene
};

// Wraps periodic coordinates; a fluid particle outside a closed side is marked removed (walls may
// leave: a lifted cone). Returns 1 for a newly removed particle.
template <class Real>
CONCAL_HD int wrap_kernel(int i, const ParticleView<Real>& p, const DomainBox<Real>& box) {
  Real* coordinate[3] = {p.x + i, p.y + i, p.z + i};
  bool outside = false;
  for (int a = 0; a < 3; ++a) {
    if (!box.active[a]) continue;
    Real& c = *coordinate[a];
    if (box.periodic[a]) {
      const Real length = box.hi[a] - box.lo[a];
      while (c < box.lo[a]) c += length;
      while (c >= box.hi[a]) c -= length;
    } else if (c < box.lo[a] || c > box.hi[a]) {
      outside = true;
    }
  }
  if (outside && p.is_fluid(i)) {
    p.kind[i] = std::uint8_t(ParticleKind::removed);
    return 1;
  }
  return 0;
}

// Sort key: the cell index, or one past the last cell for a removed particle (sorted to the end
// and cut off).
template <class Real>
CONCAL_HD std::uint32_t cell_key(int i, const ParticleView<Real>& p, const GridView<Real>& g) {
  if (p.kind[i] == std::uint8_t(ParticleKind::removed)) {
    return std::uint32_t(g.cells[0] * g.cells[1] * g.cells[2]);
  }
  return std::uint32_t(g.cell_index(g.cell_coordinate(p.x[i], 0), g.cell_coordinate(p.y[i], 1),
                                    g.cell_coordinate(p.z[i], 2)));
}

// Cell ranges from the sorted keys: the first and one-past-last position of each cell.
CONCAL_HD inline void cell_range_kernel(int k, int n, const std::uint32_t* sorted_keys,
                                        std::int32_t* cell_start, std::int32_t* cell_end,
                                        std::uint32_t removed_key) {
  const std::uint32_t c = sorted_keys[k];
  if (c == removed_key) return;
  if (k == 0 || sorted_keys[k - 1] != c) cell_start[c] = k;
  if (k == n - 1 || sorted_keys[k + 1] != c) cell_end[c] = k + 1;
}

// Whether cell c holds a fluid particle (the cell ranges of the sorted order).
CONCAL_HD inline void cell_fluid_kernel(int c, const std::int32_t* cell_start,
                                        const std::int32_t* cell_end, const std::uint8_t* kind,
                                        std::uint8_t* cell_has_fluid) {
  std::uint8_t any = 0;
  for (int k = cell_start[c]; k < cell_end[c] && !any; ++k) {
    any = kind[k] == std::uint8_t(ParticleKind::fluid) ? 1 : 0;
  }
  cell_has_fluid[c] = any;
}

// Whether cell c's stencil holds fluid (grid.cell_has_fluid set): GridView::stencil_has_fluid.
template <class Real>
CONCAL_HD void stencil_fluid_kernel(int c, const GridView<Real>& grid,
                                    std::uint8_t* stencil_has_fluid) {
  const int coordinate[3] = {c % grid.cells[0], (c / grid.cells[0]) % grid.cells[1],
                             c / (grid.cells[0] * grid.cells[1])};
  stencil_has_fluid[c] = grid.fluid_in_cell_stencil(coordinate) ? 1 : 0;
}

}  // namespace concal::solver
