// Stage "momentum" (seed Eq. 8), for fluid particles:
//   a_a = −Σ_b m_b (p_a + p_b)/(ρ_a ρ_b) ∇_a W_ab + g
//         + Σ_b m_b (η_a + η_b)/(ρ_a ρ_b) · x_ab·∇_a W_ab/(r² + η²) · v_ab      (laminar, Morris
//         1997) − Σ_b m_b Π_ab ∇_a W_ab                                             (Monaghan α,
//         optional)
// η_a from the rheology stage; a wall neighbour takes η_a and its no-slip ghost velocity.
// Also records max_b |h v_ab·x_ab/(r² + η²)| for the acoustic time-step limit.
#pragma once

#include <cmath>

#include "concal/solver/neighbours.hpp"
#include "concal/solver/physics.hpp"

namespace concal::solver {

template <class Real>
CONCAL_HD void momentum_kernel(int i, const ParticleView<Real>& p, const GridView<Real>& grid,
                               const PhysicsParams<Real>& phys) {
  if (!p.is_fluid(i)) {
    p.ax[i] = p.ay[i] = p.az[i] = Real(0);
    return;
  }
  Real a[3] = {phys.gravity[0], phys.gravity[1], phys.gravity[2]};
  Real signal = 0;
  const Real h = phys.kernel.h;
  grid.for_each_neighbour(
      p, i, phys.kernel.support(), [&](int j, Real dx, Real dy, Real dz, Real r2) {
        using std::sqrt;
        using std::abs;
        const Real f = phys.kernel.gradient_factor(sqrt(r2));
        const Real rho_ab = p.rho[i] * p.rho[j];
        const Real vx = p.vx[i] - p.vx[j], vy = p.vy[i] - p.vy[j], vz = p.vz[i] - p.vz[j];
        const Real v_dot_x = vx * dx + vy * dy + vz * dz;
        const Real mu_ab = h * v_dot_x / (r2 + phys.eta2);
        signal = abs(mu_ab) > signal ? abs(mu_ab) : signal;
        // Pressure, and artificial viscosity on approaching pairs.
        Real scalar = -(p.pressure[i] + p.pressure[j]) / rho_ab;
        if (phys.artificial_viscosity > Real(0) && v_dot_x < Real(0)) {
          const Real mean_rho = Real(0.5) * (p.rho[i] + p.rho[j]);
          scalar += phys.artificial_viscosity * phys.c0 * mu_ab / mean_rho;
        }
        const Real pm = p.mass[j] * scalar * f;
        a[0] += pm * dx;
        a[1] += pm * dy;
        a[2] += pm * dz;
        if (phys.laminar_viscosity && !phys.implicit_viscosity) {
          const Real eta_j = p.is_fluid(j) ? p.eta[j] : p.eta[i];
          const Real visc = p.mass[j] * (p.eta[i] + eta_j) / rho_ab * f * r2 / (r2 + phys.eta2);
          a[0] += visc * (p.vx[i] - p.vvx[j]);
          a[1] += visc * (p.vy[i] - p.vvy[j]);
          a[2] += visc * (p.vz[i] - p.vvz[j]);
        }
      });
  p.ax[i] = a[0];
  p.ay[i] = a[1];
  p.az[i] = a[2];
  p.signal[i] = signal;
}

}  // namespace concal::solver
