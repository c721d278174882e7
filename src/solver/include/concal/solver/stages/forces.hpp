// Stages "continuity" and "momentum" in one neighbour pass (the default of every scene): both
// sum over the same pairs with the same kernel gradient, so one loop loads each candidate and
// evaluates ∇W once instead of twice (docs/performance.md). The terms and their
// order are those of the two stages' own passes (ContinuitySum, MomentumSum), so the fused pass
// gives the same numbers; tests compare the two.
#pragma once

#include <cmath>

#include "concal/solver/neighbours.hpp"
#include "concal/solver/physics.hpp"
#include "concal/solver/stages/continuity.hpp"
#include "concal/solver/stages/momentum.hpp"

namespace concal::solver {

template <class Real>
CONCAL_HD void continuity_momentum_kernel(int i, const ParticleView<Real>& p,
                                          const GridView<Real>& grid,
                                          const PhysicsParams<Real>& phys, Lanes lanes = {}) {
  const bool fluid_i = p.is_fluid(i);
  if (!fluid_i) clear_acceleration(i, p);  // walls: density rate only
  if (wall_without_rate(i, p, grid, phys)) return;
  // One loop for walls and fluid, so a warp holding both (the paste against the cone and the
  // plate) runs it once rather than a wall loop and then a fluid loop.
  ContinuitySum<Real> continuity;
  MomentumSum<Real> momentum(phys, lanes);
  const Centre<Real> a = centre_of(p, i);  // once, not per pair (neighbour_data.hpp)
  for_each_gradient_if(
      grid, p, i, phys.kernel, fluid_or_fluid_neighbour(p, fluid_i),
      [&](int j, Real f, Real dx, Real dy, Real dz, Real r2) {
        const Neighbour<Real> b = neighbour_of(phys, p, j);
        continuity.add(a, b, fluid_i, f, dx, dy, dz, r2, phys);
        if (fluid_i) momentum.add(a, j, b, f, dx, dy, dz, r2, p, phys);
      },
      lanes);
  continuity.reduce(lanes);
  p.drho[i] = continuity.density_rate(i, p, phys);
  if (fluid_i) {
    momentum.reduce(lanes);
    momentum.store(i, p);
  }
}

}  // namespace concal::solver
