// Stage "continuity": dρ_a/dt = ρ_a Σ_b (m_b/ρ_b) v_ab·∇_a W_ab (seed Eq. 7), for fluid and for
// dynamic boundary particles (DBC: walls gain density from approaching fluid, which is what
// pushes it back). With δ > 0 the δ-SPH density diffusion of Fourtakas et al. 2019 (Comput.
// Fluids 190), fluid–fluid only:
//   D_a = 2δ h c0 Σ_b V_b (ρ_a − ρ_b − Δρ^H_ab) x_ab·∇_a W_ab / (r² + η²),
// where Δρ^H_ab is the hydrostatic density difference, so a column at rest stays at rest.
//
// A moving wall that leaves the paste (the lifted slump cone) lowers the density of the fluid
// beside it through the fluid–wall terms of the sum. Down to ρ0 that is the paste unloading
// (p → 0, the free surface it becomes); below ρ0 it is suction: the paste would be put in
// tension by a wall it has already left. So a moving wall's part of a fluid particle's rate may
// take its density down to ρ0 but not below, as eos_pressure keeps a wall from pulling
// (physics.hpp). Measured without this rule, τy = 5000 Pa (dp 25 mm): the lift put the cone of
// paste at −2 to −26 kPa within 0.05 s, the tension yielded it, and its top sank 49 mm where
// theory says it does not move; with it, 1.0 mm (docs/solver.md, "Bodies and walls"). Static walls
// keep the plain sum: applied to the base plate too, the rule changed no slump measured (τy 400
// Pa, dp 15 mm: 216.0 mm either way) and the verification channels need none.
#pragma once

#include <cmath>

#include "concal/solver/neighbour_data.hpp"
#include "concal/solver/neighbours.hpp"
#include "concal/solver/physics.hpp"

namespace concal::solver {

// Δρ^H_ab: the density difference of hydrostatic equilibrium between a and b, from
// p_H(a) − p_H(b) = ρ0 g·(x_a − x_b) through the Tait law.
template <class Real>
CONCAL_HD Real hydrostatic_density_difference(const PhysicsParams<Real>& phys, Real dx, Real dy,
                                              Real dz) {
  using std::pow;
  const Real dp_h =
      phys.rho0 * (phys.hydrostatic_gravity[0] * dx + phys.hydrostatic_gravity[1] * dy +
                   phys.hydrostatic_gravity[2] * dz);
  // Fourtakas' Tait inversion ρ0((1 + x)^(1/γ) − 1), x = Δp_H/B. Within a kernel support
  // |x| ≤ 2h·|g|·γ/c0² is of order 1e-3, where the two-term series errs by ≈ 0.04·x³·ρ0
  // (1e-10 ρ0, below float rounding) and spares a pow per pair; pow beyond |x| = 0.01, and
  // the linearisation Δp/c0² where 1 + x leaves the law's range.
  const Real x = dp_h * (Real(1) / phys.tait_b);  // 1/b: loop-invariant, out of the pair loop
  const Real inv_gamma = Real(1) / phys.tait_gamma;
  if (x > Real(-0.01) && x < Real(0.01)) {
    return phys.rho0 * x * inv_gamma * (Real(1) + Real(0.5) * (inv_gamma - Real(1)) * x);
  }
  if (x > Real(-1)) return phys.rho0 * (pow(Real(1) + x, inv_gamma) - Real(1));
  return dp_h / (phys.c0 * phys.c0);
}

// The continuity sums of one particle a, pair by pair, so that the fused forces pass
// (stages/forces.hpp) adds the same terms in the same order as this stage's own pass.
template <class Real>
struct ContinuitySum {
  Real rate = 0, wall_rate = 0, diffusion = 0;  // wall_rate: a fluid particle's fluid–wall pairs

  // Pair (a, b) at separation x_ab = (dx, dy, dz), r², ∇_a W_ab = f·x_ab.
  CONCAL_HD void add(const Centre<Real>& a, const Neighbour<Real>& b, bool fluid_i, Real f, Real dx,
                     Real dy, Real dz, Real r2, const PhysicsParams<Real>& phys) {
    if (!fluid_i && !b.fluid) return;  // wall–wall pairs do not interact
    const Real volume = b.volume;
    const Real v_dot_grad = f * ((a.vx - b.vx) * dx + (a.vy - b.vy) * dy + (a.vz - b.vz) * dz);
    (fluid_i && b.moving_wall ? wall_rate : rate) += volume * v_dot_grad;
    if (phys.density_diffusion > Real(0) && fluid_i && b.fluid) {
      diffusion += volume * (a.rho - b.rho - hydrostatic_density_difference(phys, dx, dy, dz)) * f *
                   r2 * (Real(1) / (r2 + phys.eta2));
    }
  }

  // With several lanes per particle: every lane's share combined (lanes.hpp).
  CONCAL_HD void reduce(const Lanes& lanes) {
    rate = lanes.sum(rate);
    wall_rate = lanes.sum(wall_rate);
    diffusion = lanes.sum(diffusion);
  }

  CONCAL_HD Real density_rate(int i, const ParticleView<Real>& p,
                              const PhysicsParams<Real>& phys) const {
    // A receding wall (wall_rate < 0) unloads a fluid particle to ρ0, no further (see above).
    const Real from_walls = wall_rate < Real(0) && p.rho[i] <= phys.rho0 ? Real(0) : wall_rate;
    return p.rho[i] * (rate + from_walls) +
           Real(2) * phys.density_diffusion * phys.kernel.h * phys.c0 * diffusion;
  }
};

// The neighbours a continuity sum takes: all of a fluid particle's, a wall's fluid ones (wall–wall
// pairs add nothing), asked before the neighbour's position is read. The walls beside the paste
// then skip about half of their list.
template <class Real>
CONCAL_HD auto fluid_or_fluid_neighbour(const ParticleView<Real>& p, bool fluid_i) {
  return [&p, fluid_i](int j) { return fluid_i || p.is_fluid(j); };
}

// A wall particle with no density rate to sum: no fluid in reach, or a wall whose density comes
// from the fluid's pressure (stages/wall_pressure.hpp). Its rate is 0 and it needs no loop.
template <class Real>
CONCAL_HD bool wall_without_rate(int i, const ParticleView<Real>& p, const GridView<Real>& grid,
                                 const PhysicsParams<Real>& phys) {
  if (p.is_fluid(i)) return false;
  if (!has_extrapolated_pressure(phys, p, i) && grid.fluid_in_stencil(p, i)) return false;
  p.drho[i] = Real(0);
  return true;
}

template <class Real>
CONCAL_HD void continuity_kernel(int i, const ParticleView<Real>& p, const GridView<Real>& grid,
                                 const PhysicsParams<Real>& phys, Lanes lanes = {}) {
  if (wall_without_rate(i, p, grid, phys)) return;
  const bool fluid_i = p.is_fluid(i);
  ContinuitySum<Real> sum;
  const Centre<Real> a = centre_of(p, i);
  for_each_gradient_if(
      grid, p, i, phys.kernel, fluid_or_fluid_neighbour(p, fluid_i),
      [&](int j, Real f, Real dx, Real dy, Real dz, Real r2) {
        sum.add(a, neighbour_of(phys, p, j), fluid_i, f, dx, dy, dz, r2, phys);
      },
      lanes);
  sum.reduce(lanes);
  p.drho[i] = sum.density_rate(i, p, phys);
}

}  // namespace concal::solver
