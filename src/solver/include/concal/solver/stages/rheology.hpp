// Stage "rheology": the strain-rate magnitude γ̇ = √(2 D:D) of each fluid particle from the SPH
// velocity gradient ∇v_a = Σ_b V_b (v_b − v_a) ⊗ ∇_a W_ab (walls with their no-slip ghost
// velocity), and its apparent viscosity η(γ̇)
// from src/analytic (the same law the fitter uses). Built only for viscous scenes.
#pragma once

#include <cmath>

#include "concal/solver/neighbours.hpp"
#include "concal/solver/physics.hpp"

namespace concal::solver {

template <class Real>
CONCAL_HD void rheology_kernel(int i, const ParticleView<Real>& p, const GridView<Real>& grid,
                               const PhysicsParams<Real>& phys, Lanes lanes = {}) {
  if (!p.is_fluid(i)) {
    // A wall's slot holds what the sort left there (derived fields are not permuted): no pass
    // reads a wall's γ̇, and the frames show 0. Its η stays: a Newtonian step recomputes no η,
    // so a fluid particle sorted into a wall's slot reads that slot's.
    p.shear_rate[i] = Real(0);
    return;
  }
  Real g[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};  // g[k][l] = ∂v_l/∂x_k
  const Real v_a[3] = {p.vx[i], p.vy[i], p.vz[i]};   // once, not per pair (neighbour_data.hpp)
  for_each_gradient(
      grid, p, i, phys.kernel,
      [&](int j, Real gradient, Real dx, Real dy, Real dz, Real) {
        const Real f = gradient * p.mass[j] / p.rho[j];
        const Real dv[3] = {p.vvx[j] - v_a[0], p.vvy[j] - v_a[1], p.vvz[j] - v_a[2]};
        const Real grad[3] = {f * dx, f * dy, f * dz};
        for (int k = 0; k < 3; ++k) {
          for (int l = 0; l < 3; ++l) g[k][l] += dv[l] * grad[k];
        }
      },
      lanes);
  for (auto& row : g) lanes.sum(row);
  Real dd = 0;  // D:D with D = (g + gᵀ)/2
  for (int k = 0; k < 3; ++k) {
    for (int l = 0; l < 3; ++l) {
      const Real d = Real(0.5) * (g[k][l] + g[l][k]);
      dd += d * d;
    }
  }
  using std::sqrt;
  const Real rate = sqrt(Real(2) * dd);
  p.shear_rate[i] = rate;
  p.eta[i] = analytic::apparent_viscosity(phys.law, rate);
}

}  // namespace concal::solver
