// Stage "no-slip": the velocity wall particles present to the viscous terms (Adami, Hu & Adams
// 2012, J. Comput. Phys. 231, Eq. 22–23): v_ghost = 2 v_wall − ṽ, ṽ the Shepard average of the
// neighbouring fluid velocity. The fluid then sees zero relative velocity at the wall surface
// (half-way between the last fluid and the first wall layer), not at the first wall layer: with
// plain DBC velocities the no-slip plane sits ~0.8 dp inside the wall (measured on Poiseuille
// flow, docs/solver.md). Pressure and density keep the DBC treatment of the seed.
#pragma once

#include <cmath>

#include "concal/solver/neighbours.hpp"
#include "concal/solver/physics.hpp"

namespace concal::solver {

// Returns whether particle i is a wall with fluid in reach (or fluid).
template <class Real>
CONCAL_HD bool no_slip_kernel(int i, const ParticleView<Real>& p, const GridView<Real>& grid,
                              const PhysicsParams<Real>& phys, Lanes lanes = {}) {
  if (p.is_fluid(i)) {
    p.vvx[i] = p.vx[i];
    p.vvy[i] = p.vy[i];
    p.vvz[i] = p.vz[i];
    return true;
  }
  if (!grid.fluid_in_stencil(p, i)) {  // no fluid in reach: the wall keeps its own velocity
    p.vvx[i] = p.vx[i];
    p.vvy[i] = p.vy[i];
    p.vvz[i] = p.vz[i];
    return false;
  }
  Real s[4] = {0, 0, 0, 0};  // Σ W, Σ W v
  grid.for_each_neighbour(
      p, i, phys.kernel.support(),
      [&](int j, Real, Real, Real, Real r2) {
        if (!p.is_fluid(j)) return;
        using std::sqrt;
        const Real w = phys.kernel.value(sqrt(r2));
        s[0] += w;
        s[1] += w * p.vx[j];
        s[2] += w * p.vy[j];
        s[3] += w * p.vz[j];
      },
      lanes);
  lanes.sum(s);
  const Real weight = s[0], sx = s[1], sy = s[2], sz = s[3];
  if (weight > Real(0) && is_slip_wall(phys, p, i)) {
    // Free slip (approximate): the wall presents the neighbouring fluid's Shepard-averaged
    // velocity, so it adds almost no shear. Dropping the viscous coupling to slip walls instead
    // (exact free slip) doubled the Picard iterations of the slump scene (measured, 0.1 s at
    // dp = 25 mm: 18 vs 12 per step), so the cheaper form is kept.
    p.vvx[i] = sx / weight;
    p.vvy[i] = sy / weight;
    p.vvz[i] = sz / weight;
  } else if (weight > Real(0)) {
    p.vvx[i] = Real(2) * p.vx[i] - sx / weight;
    p.vvy[i] = Real(2) * p.vy[i] - sy / weight;
    p.vvz[i] = Real(2) * p.vz[i] - sz / weight;
  } else {
    p.vvx[i] = p.vx[i];
    p.vvy[i] = p.vy[i];
    p.vvz[i] = p.vz[i];
  }
  return weight > Real(0);
}

}  // namespace concal::solver
