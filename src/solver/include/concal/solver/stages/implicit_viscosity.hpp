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

// |c_ab| for a pair (a with η_a and ρ_a, read once before its pair loop: neighbour_data.hpp's
// Centre says why), and whether b is fluid (unknown) or wall (known ghost velocity).
template <class Real>
CONCAL_HD Real viscous_coupling(const ParticleView<Real>& p, const PhysicsParams<Real>& phys,
                                Real eta_a, Real rho_a, int j, Real r2) {
  using std::sqrt;
  const Real f = phys.kernel.gradient_factor(sqrt(r2));
  const Real eta_j = p.is_fluid(j) ? p.eta[j] : eta_a;
  return -p.mass[j] * (eta_a + eta_j) / (rho_a * p.rho[j]) * f * r2 / (r2 + phys.eta2);
}

// One fluid row of the system, summed over a's neighbours in one loop: the diagonal
// 1 + dt Σ_b |c_ab|, the fluid part Σ_{b fluid} dt|c_ab| in_b (when `in` is given) and the wall
// part Σ_{b wall} dt|c_ab| v_ghost,b (when `walls`). The three uses below take what they need.
template <class Real>
struct ViscousRow {
  Real diagonal = Real(1);
  Real fluid[3] = {0, 0, 0};
  Real wall[3] = {0, 0, 0};
};

// The coefficients dt|c_ab| of a Picard iteration, stored per neighbour-list entry by the solve's
// start and read back by every CG iteration: η, the positions and dt are fixed within a Picard
// iteration, so the CG's product needs only Σ_b stored_b in_b, not the kernel, the law's inputs
// and two divisions per pair again. Wall and out-of-support entries
// hold 0 (a wall's CG direction is 0 anyway), so the sum runs over the whole list in its order:
// the same terms as recomputed, to the bit.
template <class Real>
struct StoredCoefficients {
  Real* per_entry = nullptr;  // dt|c_ab| at the entry's list slot (fluid b), else 0
  Real* diagonal = nullptr;   // 1 + dt Σ_b |c_ab| per particle (the row's unscaled diagonal)
};

template <class Real>
CONCAL_HD ViscousRow<Real> viscous_row(int i, const ParticleView<Real>& p,
                                       const GridView<Real>& grid, const PhysicsParams<Real>& phys,
                                       Real dt, const Vec3View<Real>* in, bool walls,
                                       const Lanes& lanes, Real* stored = nullptr) {
  ViscousRow<Real> row;
  Real coupling = 0;  // dt Σ_b |c_ab|
  const Real eta_a = p.eta[i], rho_a = p.rho[i];
  auto pair = [&](int j, Real r2) {
    const Real c = dt * viscous_coupling(p, phys, eta_a, rho_a, j, r2);
    coupling += c;
    if (p.is_fluid(j)) {
      if (in) {
        row.fluid[0] += c * in->x[j];
        row.fluid[1] += c * in->y[j];
        row.fluid[2] += c * in->z[j];
      }
    } else if (walls) {
      row.wall[0] += c * p.vvx[j];
      row.wall[1] += c * p.vvy[j];
      row.wall[2] += c * p.vvz[j];
    }
    return p.is_fluid(j) ? c : Real(0);
  };
  if (stored) {
    grid.for_each_list_entry(
        p, i, phys.kernel.support(),
        [&](long slot, int j, Real r2, bool inside) {
          stored[slot] = inside ? pair(j, r2) : Real(0);
        },
        lanes);
  } else {
    grid.for_each_neighbour(
        p, i, phys.kernel.support(), [&](int j, Real, Real, Real, Real r2) { pair(j, r2); }, lanes);
  }
  row.diagonal += lanes.sum(coupling);
  if (in) lanes.sum(row.fluid);
  if (walls) lanes.sum(row.wall);
  return row;
}

// out = M A in (fluid rows; wall rows 0): m_a[(1 + dt Σ_b |c_ab|) in_a − dt Σ_{b fluid} |c_ab|
// in_b]. Returns in_a·out_a (the CG's d·Ad, summed in the same launch; on the leading lane, 0 on
// the others).
// With `stored` (the list's coefficients of this Picard iteration, StoredCoefficients): the same
// row from them.
template <class Real>
CONCAL_HD double implicit_viscosity_apply(int i, const ParticleView<Real>& p,
                                          const GridView<Real>& grid,
                                          const PhysicsParams<Real>& phys, Real dt,
                                          Vec3View<Real> in, Vec3View<Real> out, Lanes lanes = {},
                                          StoredCoefficients<Real> stored = {}) {
  if (!p.is_fluid(i)) {
    out.x[i] = out.y[i] = out.z[i] = Real(0);
    return 0.0;
  }
  ViscousRow<Real> row;
  if (stored.per_entry) {
    const int count = grid.list_count[i];
    for (int k = lanes.index; k < count; k += lanes.count) {
      const long slot = i * grid.list_particle_stride + k * grid.list_entry_stride;
      const int j = grid.list[slot];
      const Real c = stored.per_entry[slot];
      row.fluid[0] += c * in.x[j];
      row.fluid[1] += c * in.y[j];
      row.fluid[2] += c * in.z[j];
    }
    lanes.sum(row.fluid);
    row.diagonal = stored.diagonal[i];
  } else {
    row = viscous_row(i, p, grid, phys, dt, &in, false, lanes);
  }
  out.x[i] = p.mass[i] * (row.diagonal * in.x[i] - row.fluid[0]);
  out.y[i] = p.mass[i] * (row.diagonal * in.y[i] - row.fluid[1]);
  out.z[i] = p.mass[i] * (row.diagonal * in.z[i] - row.fluid[2]);
  if (!lanes.leader()) return 0.0;
  return double(in.x[i]) * double(out.x[i]) + double(in.y[i]) * double(out.y[i]) +
         double(in.z[i]) * double(out.z[i]);
}

// The start of a CG solve in one neighbour pass: rhs b = M (v* + dt Σ_{b wall} |c_ab| v_ghost,b),
// the Jacobi preconditioner diag(M A), the residual r = b − M A v of the iterate v and the first
// direction d = z = r/diag. Writes b·b, r·z and r·r to `norms` (on the leading lane), and with
// `stored` the coefficients the CG iterations then read.
template <class Real>
CONCAL_HD void implicit_viscosity_start(int i, const ParticleView<Real>& p,
                                        const GridView<Real>& grid, const PhysicsParams<Real>& phys,
                                        Real dt, Vec3View<Real> v_star, Vec3View<Real> v,
                                        Vec3View<Real> rhs, Real* diagonal_out, Vec3View<Real> r,
                                        Vec3View<Real> z, Vec3View<Real> d, double* norms,
                                        Lanes lanes = {}, StoredCoefficients<Real> stored = {}) {
  if (!p.is_fluid(i)) {
    rhs.x[i] = rhs.y[i] = rhs.z[i] = Real(0);
    r.x[i] = r.y[i] = r.z[i] = z.x[i] = z.y[i] = z.z[i] = d.x[i] = d.y[i] = d.z[i] = Real(0);
    diagonal_out[i] = Real(1);
    return;
  }
  const auto row = viscous_row(i, p, grid, phys, dt, &v, true, lanes, stored.per_entry);
  if (stored.diagonal) stored.diagonal[i] = row.diagonal;
  const Real m = p.mass[i], diagonal = m * row.diagonal;
  const Real b3[3] = {m * (v_star.x[i] + row.wall[0]), m * (v_star.y[i] + row.wall[1]),
                      m * (v_star.z[i] + row.wall[2])};
  const Real v3[3] = {v.x[i], v.y[i], v.z[i]};
  Real r3[3];
  for (int k = 0; k < 3; ++k) r3[k] = b3[k] - m * (row.diagonal * v3[k] - row.fluid[k]);
  rhs.x[i] = b3[0], rhs.y[i] = b3[1], rhs.z[i] = b3[2];
  r.x[i] = r3[0], r.y[i] = r3[1], r.z[i] = r3[2];
  Real z3[3];
  for (int k = 0; k < 3; ++k) z3[k] = r3[k] / diagonal;
  d.x[i] = z.x[i] = z3[0];
  d.y[i] = z.y[i] = z3[1];
  d.z[i] = z.z[i] = z3[2];
  diagonal_out[i] = diagonal;
  if (!lanes.leader()) return;
  for (int k = 0; k < 3; ++k) {
    norms[0] += double(b3[k]) * double(b3[k]);
    norms[1] += double(r3[k]) * double(z3[k]);
    norms[2] += double(r3[k]) * double(r3[k]);
  }
}

}  // namespace concal::solver
