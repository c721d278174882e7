// Stage "wall pressure": a boundary particle's pressure from the fluid around it (Adami, Hu &
// Adams 2012, Eq. 27),
//   p_w = (Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f (x_w − x_f) W_wf) / Σ_f W_wf,
// the Shepard average of the neighbouring fluid's pressure plus the hydrostatic (and inertial)
// difference across the distance to each, and its density from the equation of state inverted,
// so that the pair terms see the wall as more of the fluid at the fluid's own pressure.
//
// Why: with dynamic boundary particles (DBC, Crespo et al. 2007) a wall's density, and so its
// pressure, comes from its own continuity equation. Paste flowing over such a wall compresses it
// until it pushes back from about a smoothing length away: the column-collapse layer's lowest
// particles rested 1.5–1.6 dp above the plate (0.5 dp is the lattice's), also with the walls
// started at ρ0, so it is not their hydrostatic start. With the extrapolated pressure the wall
// answers the local fluid pressure, which a thin layer's is, and the layer rests on the plate.
//
// The body force g is the part that builds hydrostatic pressure (none along a periodic axis, as
// the density diffusion's correction); a_w is the wall particle's own acceleration from its body's
// motion (a translation's change of velocity over the step; a rotation's centripetal and angular
// parts). A wall never pulls: the pressure is clamped at 0 (physics.hpp, eos_pressure), which keeps
// a lifted mould from holding the paste by suction. A wall with no fluid in reach holds ρ0 and no
// pressure.
#pragma once

#include <cmath>

#include "concal/solver/bodies.hpp"
#include "concal/solver/neighbours.hpp"
#include "concal/solver/physics.hpp"

namespace concal::solver {

// The acceleration of boundary particle i from its body's last step [m/s²].
template <class Real>
CONCAL_HD void wall_acceleration(int i, const ParticleView<Real>& p, const BodyStep* steps,
                                 double a[3]) {
  a[0] = a[1] = a[2] = 0;
  const int b = p.body[i];
  if (!steps || b < 0) return;
  const BodyStep& s = steps[b];
  if (s.kind == MotionKind::translate) {
    for (int k = 0; k < 3; ++k) a[k] = s.acceleration_ms2[k];
  } else if (s.kind == MotionKind::rotate) {
    // a = α k × r − ω² r⊥, r from the axis point, r⊥ its part across the axis.
    const double r[3] = {double(p.x[i]) - s.axis_point_m[0], double(p.y[i]) - s.axis_point_m[1],
                         double(p.z[i]) - s.axis_point_m[2]};
    const double* k = s.axis;
    const double along = r[0] * k[0] + r[1] * k[1] + r[2] * k[2];
    const double w2 = s.omega_rads * s.omega_rads, alpha = s.angular_acceleration_rads2;
    const double k_cross_r[3] = {k[1] * r[2] - k[2] * r[1], k[2] * r[0] - k[0] * r[2],
                                 k[0] * r[1] - k[1] * r[0]};
    for (int c = 0; c < 3; ++c) a[c] = alpha * k_cross_r[c] - w2 * (r[c] - along * k[c]);
  } else if (s.kind == MotionKind::free) {
    // a = a_c + α × r + ω × (ω × r), r from the centre of mass at the step's end.
    double r[3];
    for (int c = 0; c < 3; ++c) r[c] = -(s.axis_point_m[c] + s.displacement_m[c]);
    r[0] += double(p.x[i]);
    r[1] += double(p.y[i]);
    r[2] += double(p.z[i]);
    const double* w = s.spin_rads;
    const double* al = s.spin_acceleration_rads2;
    const double w_cross_r[3] = {w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2],
                                 w[0] * r[1] - w[1] * r[0]};
    a[0] = s.acceleration_ms2[0] + al[1] * r[2] - al[2] * r[1] + w[1] * w_cross_r[2] -
           w[2] * w_cross_r[1];
    a[1] = s.acceleration_ms2[1] + al[2] * r[0] - al[0] * r[2] + w[2] * w_cross_r[0] -
           w[0] * w_cross_r[2];
    a[2] = s.acceleration_ms2[2] + al[0] * r[1] - al[1] * r[0] + w[0] * w_cross_r[1] -
           w[1] * w_cross_r[0];
  }
}

template <class Real>
CONCAL_HD void wall_pressure_kernel(int i, const ParticleView<Real>& p, const GridView<Real>& grid,
                                    const PhysicsParams<Real>& phys, Lanes lanes = {}) {
  if (p.is_fluid(i) || !has_extrapolated_pressure(phys, p, i)) return;
  if (!grid.fluid_in_stencil(p, i)) {
    p.pressure[i] = Real(0);
    p.rho[i] = phys.rho0;
    return;
  }
  double a_w[3];
  wall_acceleration(i, p, phys.body_steps, a_w);
  // The hydrostatic part of the body force less the wall's acceleration.
  const Real gx = phys.hydrostatic_gravity[0] - Real(a_w[0]);
  const Real gy = phys.hydrostatic_gravity[1] - Real(a_w[1]);
  const Real gz = phys.hydrostatic_gravity[2] - Real(a_w[2]);
  Real s[3] = {0, 0, 0};  // Σ W, Σ W p_f, Σ W ρ_f (g − a_w)·(x_w − x_f)
  grid.for_each_neighbour_if(
      p, i, phys.kernel.support(), [&](int j) { return p.is_fluid(j); },
      [&](int j, Real dx, Real dy, Real dz, Real r2) {
        using std::sqrt;
        const Real w = phys.kernel.value(sqrt(r2));
        s[0] += w;
        s[1] += w * p.pressure[j];
        // (dx, dy, dz) = x_i − x_j: from the fluid particle to the wall.
        s[2] += w * p.rho[j] * (gx * dx + gy * dy + gz * dz);
      },
      lanes);
  lanes.sum(s);
  const Real weight = s[0];
  Real pressure = weight > Real(0) ? (s[1] + s[2]) / weight : Real(0);
  if (pressure < Real(0)) pressure = Real(0);  // walls push, never pull
  p.pressure[i] = pressure;
  using std::pow;
  p.rho[i] = phys.rho0 * pow(pressure / phys.tait_b + Real(1), Real(1) / phys.tait_gamma);
}

}  // namespace concal::solver
