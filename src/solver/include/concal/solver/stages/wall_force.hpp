// Measurement "wall force": the force the fluid exerts on each wall particle, the reaction to the
// wall terms of the momentum stage (stages/momentum.hpp: pressure, Monaghan α where set, the
// contact force, and the viscous term through the wall's ghost velocity, seed Eq. 8). Newton's
// third law pair by pair: F_wall = −Σ_fluid m_a a_a←wall, with a_a←wall the momentum stage's own
// pair term, evaluated here from the wall's side. Stored as the wall particle's acceleration
// a = F/m (walls have none of their own: they move as prescribed, and the forces pass clears it),
// so the fluid's accelerations, which the next step's predictor reuses, are untouched. Summed per
// wall on the host (Simulation::measure_wall_forces_N): the filled cone presses the plate with
// its base column (Pascal), and the cone pushes and drags the paste as it lifts.
//
// The viscous term is included also when the viscosity is integrated implicitly: the solve's wall
// coupling is the same pair term at the end-of-step velocities (stages/implicit_viscosity.hpp),
// which the state holds when this pass runs.
#pragma once

#include "concal/solver/neighbour_data.hpp"
#include "concal/solver/neighbours.hpp"
#include "concal/solver/physics.hpp"
#include "concal/solver/stages/momentum.hpp"

namespace concal::solver {

template <class Real>
CONCAL_HD void wall_force_kernel(int i, const ParticleView<Real>& p, const GridView<Real>& grid,
                                 const PhysicsParams<Real>& phys, Lanes lanes = {}) {
  if (p.kind[i] != std::uint8_t(ParticleKind::boundary)) return;
  Real force[3] = {0, 0, 0};
  if (grid.fluid_in_stencil(p, i)) {
    // The momentum stage's pair term with the viscous part always explicit (see above).
    PhysicsParams<Real> explicit_phys = phys;
    explicit_phys.implicit_viscosity = false;
    const Neighbour<Real> wall = neighbour_of(phys, p, i);
    for_each_gradient_if(
        grid, p, i, phys.kernel, [&](int j) { return p.is_fluid(j); },
        [&](int j, Real f, Real dx, Real dy, Real dz, Real r2) {
          // Fluid j's acceleration from this wall particle: x_ji = −(dx, dy, dz).
          MomentumSum<Real> pair(explicit_phys);
          pair.a[0] = pair.a[1] = pair.a[2] = Real(0);
          pair.add(centre_of(p, j), i, wall, f, -dx, -dy, -dz, r2, p, explicit_phys);
          force[0] -= p.mass[j] * pair.a[0];
          force[1] -= p.mass[j] * pair.a[1];
          force[2] -= p.mass[j] * pair.a[2];
        },
        lanes);
    lanes.sum(force);
  }
  p.ax[i] = force[0] / p.mass[i];
  p.ay[i] = force[1] / p.mass[i];
  p.az[i] = force[2] / p.mass[i];
}

}  // namespace concal::solver
