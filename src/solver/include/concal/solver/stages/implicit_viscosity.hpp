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
//
// Free rigid bodies (coarse aggregate) can be unknowns of the same system: body B's velocity
// U_B = (V, ω) sets its particles' velocities w_k = J_k U_B = V + ω × r_k (seed Eq. 19), and a
// no-slip ghost 2 w_k − ṽ_k (stages/no_slip.hpp, ṽ lagged by a Picard iteration like every
// ghost) enters fluid row a with 2 dt|c_ak| J_k on U_B. The body's row is its momentum balance
// over the step, M_B (U_B − U*_B) = dt Σ_k J_kᵀ Σ_a m_a |c_ak| (v_a − ghost_k), the exact reaction
// of the fluid rows' wall terms; written twice over it is the fluid rows' transpose:
//   [2 M_B + 4 dt Σ_k Σ_a m_a|c_ak| J_kᵀJ_k] U_B − 2 dt Σ_k J_kᵀ Σ_a m_a|c_ak| v_a = 2 M_B U*_B +
//   …,
// and the whole matrix stays symmetric positive definite (each body pair adds
// dt m_a|c_ak| (v_a − 2 w_k)² ≥ 0 to the energy), so one CG solves paste and bodies together
// (as Gissler et al. 2019 couple rigid bodies into an SPH pressure solve): the paste's grip on a
// piece needs no step of its own, however stiff, and the momentum the paste loses the pieces gain
// to the CG's tolerance. The body rows' sums over particles are coupled_body_terms below; their
// 6×6 algebra is the host's (coupled_rows.hpp).
#pragma once

#include <cmath>

#include "concal/solver/neighbours.hpp"
#include "concal/solver/physics.hpp"
#include "concal/solver/stages/rigid_motion.hpp"

namespace concal::solver {

// Three components of a per-particle vector, as plain pointers.
template <class Real>
struct Vec3View {
  Real* x;
  Real* y;
  Real* z;
};

// The free bodies whose velocities are unknowns of the solve: row[b] is body b's row among them,
// −1 for every other body; null: none.
struct CoupledBodies {
  const int* row = nullptr;
  const double* centre_m = nullptr;  // 3 per row: the centre of mass, where the particles are

  template <class Real>
  CONCAL_HD int row_of(const ParticleView<Real>& p, int j) const {
    if (!row || p.is_fluid(j)) return -1;
    const int b = p.body[j];
    return b >= 0 ? row[b] : -1;
  }
  // Particle j's arm r_j = x_j − centre of its row.
  template <class Real>
  CONCAL_HD void arm(const ParticleView<Real>& p, int j, int r, double out[3]) const {
    out[0] = double(p.x[j]) - centre_m[3 * r];
    out[1] = double(p.y[j]) - centre_m[3 * r + 1];
    out[2] = double(p.z[j]) - centre_m[3 * r + 2];
  }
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
// A coupled body's particle is an unknown with coefficient 2 dt|c_ab| and a known part
// dt|c_ab| (v_ghost,b − 2 v_b) (the header's comment).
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
                                       const Lanes& lanes, Real* stored = nullptr,
                                       CoupledBodies coupled = {}) {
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
      return c;
    }
    if (coupled.row_of(p, j) >= 0) {
      // ghost = 2 w_j − ṽ_j = 2 (J U)_j + (vv_j − 2 v_j): the iterate's entry at j is (J U)_j.
      if (in) {
        row.fluid[0] += Real(2) * c * in->x[j];
        row.fluid[1] += Real(2) * c * in->y[j];
        row.fluid[2] += Real(2) * c * in->z[j];
      }
      if (walls) {
        row.wall[0] += c * (p.vvx[j] - Real(2) * p.vx[j]);
        row.wall[1] += c * (p.vvy[j] - Real(2) * p.vy[j]);
        row.wall[2] += c * (p.vvz[j] - Real(2) * p.vz[j]);
      }
      return Real(2) * c;
    }
    if (walls) {
      row.wall[0] += c * p.vvx[j];
      row.wall[1] += c * p.vvy[j];
      row.wall[2] += c * p.vvz[j];
    }
    return Real(0);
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
                                          StoredCoefficients<Real> stored = {},
                                          CoupledBodies coupled = {}) {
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
    row =
        viscous_row(i, p, grid, phys, dt, &in, false, lanes, static_cast<Real*>(nullptr), coupled);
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
                                        Lanes lanes = {}, StoredCoefficients<Real> stored = {},
                                        CoupledBodies coupled = {}) {
  if (!p.is_fluid(i)) {
    rhs.x[i] = rhs.y[i] = rhs.z[i] = Real(0);
    r.x[i] = r.y[i] = r.z[i] = z.x[i] = z.y[i] = z.z[i] = d.x[i] = d.y[i] = d.z[i] = Real(0);
    diagonal_out[i] = Real(1);
    return;
  }
  const auto row = viscous_row(i, p, grid, phys, dt, &v, true, lanes, stored.per_entry, coupled);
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

// The body rows' sums over coupled body particle k (single lane), keyed by its row (−1: not a
// coupled body's particle), each particle's share the force and torque about the centre of
//   g_k = Σ_{a fluid} w_ak (2 in_k − in_a),   w_ak = m_a dt|c_ak| (a's row's coefficient),
// Σ_k J_kᵀ g_k, which the body rows' product (A in)_U = 2 M_B in_U + 2 Σ_k J_kᵀ g_k needs
// (kCoupledApplyTerms). The solve's start (kCoupledStartTerms, in = the iterate v) adds the
// residual's Σ_k J_kᵀ Σ_a w_ak (v_a − v_ghost,k) before them and the preconditioner's sums
// s_k = Σ_a w_ak, s_k r_k and s_k (r_k² I − r_k r_kᵀ) (xx, yy, zz, xy, xz, yz) after, whose
// J_kᵀJ_k sum the 6×6 diagonal block 2 M_B + 4 Σ_k s_k J_kᵀ J_k is made of, and Σ_a w_ak η_a,
// the weighted viscosity at the body's surface (spin_drag_Nms below).
inline constexpr int kCoupledApplyTerms = 6;
inline constexpr int kCoupledStartTerms = 23;

template <int K, class Real>
CONCAL_HD int coupled_body_terms(int k, const ParticleView<Real>& p, const GridView<Real>& grid,
                                 const PhysicsParams<Real>& phys, Real dt, CoupledBodies coupled,
                                 Vec3View<Real> in, double* out) {
  static_assert(K == kCoupledApplyTerms || K == kCoupledStartTerms);
  const int row = coupled.row_of(p, k);
  if (row < 0 || !grid.fluid_in_stencil(p, k)) return -1;
  constexpr bool start = K == kCoupledStartTerms;
  double g[3] = {0, 0, 0}, residual[3] = {0, 0, 0}, s = 0, s_eta = 0;
  const double ink[3] = {double(in.x[k]), double(in.y[k]), double(in.z[k])};
  grid.for_each_neighbour_if(
      p, k, phys.kernel.support(), [&](int a) { return p.is_fluid(a); },
      [&](int a, Real, Real, Real, Real r2) {
        const double w =
            double(p.mass[a]) * double(dt * viscous_coupling(p, phys, p.eta[a], p.rho[a], k, r2));
        const double ina[3] = {double(in.x[a]), double(in.y[a]), double(in.z[a])};
        for (int c = 0; c < 3; ++c) g[c] += w * (2 * ink[c] - ina[c]);
        if constexpr (start) {
          const double ghost[3] = {double(p.vvx[k]), double(p.vvy[k]), double(p.vvz[k])};
          for (int c = 0; c < 3; ++c) residual[c] += w * (ina[c] - ghost[c]);
          s += w;
          s_eta += w * double(p.eta[a]);
        }
      });
  double r[3];
  coupled.arm(p, k, row, r);
  auto force_and_torque = [&](const double f[3], double* o) {
    o[0] = f[0], o[1] = f[1], o[2] = f[2];
    o[3] = r[1] * f[2] - r[2] * f[1];
    o[4] = r[2] * f[0] - r[0] * f[2];
    o[5] = r[0] * f[1] - r[1] * f[0];
  };
  if constexpr (!start) {
    force_and_torque(g, out);
  } else {
    force_and_torque(residual, out);
    force_and_torque(g, out + 6);
    out[12] = s;
    for (int c = 0; c < 3; ++c) out[13 + c] = s * r[c];
    const double r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    out[16] = s * (r2 - r[0] * r[0]);
    out[17] = s * (r2 - r[1] * r[1]);
    out[18] = s * (r2 - r[2] * r[2]);
    out[19] = -s * r[0] * r[1];
    out[20] = -s * r[0] * r[2];
    out[21] = -s * r[1] * r[2];
    out[22] = s_eta;
  }
  return row;
}

// The pair terms' exact reaction on a body is the traction of the Morris operator's stress η∇v
// (stages/wall_force.hpp), not of 2ηD: on a rigid no-slip surface the two differ by η (∇v)ᵀn =
// η n × Ω (the tangential derivatives there are the body's rigid ones, the normal one of the normal
// velocity vanishes), so the body misses the torque −η ∮ r × (Ω × n) dA = −η K Ω, K = (8π/3) R³ I
// for a sphere. Without it a torque-free sphere in simple shear spins at 1.5 γ̇/2 in the continuum
// limit (at 3 spacings per radius 1.83 γ̇/2) instead of γ̇/2. The missing term is the body's own
// rotational drag at the viscosity of the paste around it: added here to its rows (implicit, a
// positive diagonal term) and, with explicit viscosity, to its loads. [N·m·s per rad/s]
inline double spin_drag_Nms(double surface_viscosity_Pas, double spin_drag_m3) {
  return surface_viscosity_Pas * spin_drag_m3;
}
// K = ∮ (r·n I − n rᵀ) dA = 3V I − V I = 2V I for any closed surface of volume V (the divergence
// theorem on ∇·r = 3 and ∂_i r_j = δ_ij): a sphere's (8π/3) R³, a clump's the same of its volume.
inline double body_spin_drag_m3(double volume_m3) {
  return 2.0 * volume_m3;
}

// Coupled body particle i's entry of a per-particle vector from its body's 6 (J_i U = V + ω × r_i):
// out_i = J_i six + keep·out_i. Other particles are left alone.
template <class Real>
CONCAL_HD void coupled_body_map(int i, const ParticleView<Real>& p, CoupledBodies coupled,
                                const double* six, Real keep, Vec3View<Real> out) {
  const int row = coupled.row_of(p, i);
  if (row < 0) return;
  double r[3], w[3];
  coupled.arm(p, i, row, r);
  rigid_point_velocity(six + 6 * row, six + 6 * row + 3, r, w);
  out.x[i] = Real(w[0]) + keep * out.x[i];
  out.y[i] = Real(w[1]) + keep * out.y[i];
  out.z[i] = Real(w[2]) + keep * out.z[i];
}

}  // namespace concal::solver
