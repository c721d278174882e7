// Stage "implicit viscosity": backward Euler for the laminar viscous term of seed Eq. 8,
//   (I − dt L_η) v^{n+1} = v*,   (L_η v)_a = Σ_b c_ab (v_a − v_b),
//   c_ab = m_b (η_a + η_b)/(ρ_a ρ_b) · x_ab·∇_a W_ab/(r² + 0.01h²)   (≤ 0, the explicit operator),
// solved matrix-free by conjugate gradients with a Jacobi preconditioner, as in Weiler, Koschier,
// Brand & Bender 2018 (Comput. Graph. Forum 37(2), "A physically consistent implicit viscosity
// solver for SPH fluids") but with the Morris operator the explicit step uses, so the two
// integrations discretise the same equation. Multiplying row a by m_a makes the matrix symmetric
// (m_a c_ab = m_b c_ba) and positive definite: CG applies. Wall neighbours enter with their
// no-slip ghost velocity (stages/no_slip.hpp), lagged by one Picard iteration, on the right-hand
// side. η depends on the strain rate of v^{n+1}: Picard iterations re-evaluate it (cpu/
// implicit_viscosity.cpp). Without the explicit limit 0.125 h²ρ/η_max the time step is set by the
// acoustic and force limits only.
#pragma once

#include <cmath>

#include "concal/solver/neighbours.hpp"
#include "concal/solver/physics.hpp"

namespace concal::solver {

// Three components of a per-particle vector, as plain pointers.
template <class Real>
struct Vec3View {
  Real* x;
  Real* y;
  Real* z;
};

// |c_ab| for a pair, and whether b is fluid (unknown) or wall (known ghost velocity).
template <class Real>
CONCAL_HD Real viscous_coupling(const ParticleView<Real>& p, const PhysicsParams<Real>& phys, int i,
                                int j, Real r2) {
  using std::sqrt;
  const Real f = phys.kernel.gradient_factor(sqrt(r2));
  const Real eta_j = p.is_fluid(j) ? p.eta[j] : p.eta[i];
  return -p.mass[j] * (p.eta[i] + eta_j) / (p.rho[i] * p.rho[j]) * f * r2 / (r2 + phys.eta2);
}

// out = M A in (fluid rows; wall rows 0): m_a[(1 + dt Σ_b |c_ab|) in_a − dt Σ_{b fluid} |c_ab|
// in_b].
template <class Real>
CONCAL_HD void implicit_viscosity_apply(int i, const ParticleView<Real>& p,
                                        const GridView<Real>& grid, const PhysicsParams<Real>& phys,
                                        Real dt, Vec3View<Real> in, Vec3View<Real> out) {
  if (!p.is_fluid(i)) {
    out.x[i] = out.y[i] = out.z[i] = Real(0);
    return;
  }
  Real diagonal = Real(1), sx = 0, sy = 0, sz = 0;
  grid.for_each_neighbour(p, i, phys.kernel.support(), [&](int j, Real, Real, Real, Real r2) {
    const Real c = dt * viscous_coupling(p, phys, i, j, r2);
    diagonal += c;
    if (p.is_fluid(j)) {
      sx += c * in.x[j];
      sy += c * in.y[j];
      sz += c * in.z[j];
    }
  });
  out.x[i] = p.mass[i] * (diagonal * in.x[i] - sx);
  out.y[i] = p.mass[i] * (diagonal * in.y[i] - sy);
  out.z[i] = p.mass[i] * (diagonal * in.z[i] - sz);
}

// rhs = M (v* + dt Σ_{b wall} |c_ab| v_ghost,b) and the Jacobi preconditioner diag(M A).
template <class Real>
CONCAL_HD void implicit_viscosity_rhs(int i, const ParticleView<Real>& p,
                                      const GridView<Real>& grid, const PhysicsParams<Real>& phys,
                                      Real dt, Vec3View<Real> v_star, Vec3View<Real> rhs,
                                      Real* diagonal_out) {
  if (!p.is_fluid(i)) {
    rhs.x[i] = rhs.y[i] = rhs.z[i] = Real(0);
    diagonal_out[i] = Real(1);
    return;
  }
  Real diagonal = Real(1), wx = 0, wy = 0, wz = 0;
  grid.for_each_neighbour(p, i, phys.kernel.support(), [&](int j, Real, Real, Real, Real r2) {
    const Real c = dt * viscous_coupling(p, phys, i, j, r2);
    diagonal += c;
    if (!p.is_fluid(j)) {
      wx += c * p.vvx[j];
      wy += c * p.vvy[j];
      wz += c * p.vvz[j];
    }
  });
  rhs.x[i] = p.mass[i] * (v_star.x[i] + wx);
  rhs.y[i] = p.mass[i] * (v_star.y[i] + wy);
  rhs.z[i] = p.mass[i] * (v_star.z[i] + wz);
  diagonal_out[i] = p.mass[i] * diagonal;
}

}  // namespace concal::solver
