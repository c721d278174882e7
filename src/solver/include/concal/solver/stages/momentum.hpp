// Stage "momentum" (seed Eq. 8), for fluid particles:
//   a_a = −Σ_b m_b (p_a + p_b)/(ρ_a ρ_b) ∇_a W_ab + g
//         + Σ_b m_b (η_a + η_b)/(ρ_a ρ_b) · x_ab·∇_a W_ab/(r² + η²) · v_ab      (laminar, Morris
//         1997) − Σ_b m_b Π_ab ∇_a W_ab                                             (Monaghan α,
//         optional)
// η_a from the rheology stage; a wall neighbour takes η_a and its no-slip ghost velocity.
// A wall neighbour closer than r0 (0.8 dp) also pushes with the contact acceleration
//   A (1 − r/r0) x_ab/r,   A = 0.5 c0²/dp,
// which DBC lacks where it is needed: ∇W vanishes as r → 0, and the four wall particles around a
// hollow of a square wall lattice push sideways only, so a fluid particle that has reached the
// hollow (any start off the lattice) can be pressed through the layers by the column above
// (measured: 23 mm into the slump's base plate in 0.6 s at dp 25 mm). r0 = 0.8 dp leaves alone
// the exact lattice (fluid at ≥ dp from walls) and paste resting in a hollow at the surface
// (0.87 dp), and acts before the hollow's narrowest gap (0.707 dp, half a spacing below the
// surface); there the four walls' upward sum peaks at ≈ 0.09 A, 9× the ≈ gH/dp ≤ c0²/(200 dp) a
// column of height H presses with (c0 ≥ 10 √(2gH)). (r0 = 0.9 dp reached the resting paste too
// and kept the slump creeping at 1 mm/s: docs/solver.md.)
// Also records max_b |h v_ab·x_ab/(r² + η²)| for the acoustic time-step limit.
#pragma once

#include <cmath>

#include "concal/solver/neighbour_data.hpp"
#include "concal/solver/neighbours.hpp"
#include "concal/solver/physics.hpp"

namespace concal::solver {

// The contact force's range r0 in particle spacings and strength A in c0²/dp (derivation above).
inline constexpr double kWallContactRangeDp = 0.8;
inline constexpr double kWallContactStrength = 0.5;

// The momentum sums of one fluid particle a, pair by pair (shared with the fused forces pass,
// stages/forces.hpp).
template <class Real>
struct MomentumSum {
  Real a[3];
  Real signal = 0;

  // Gravity enters once: on the leading lane only.
  CONCAL_HD explicit MomentumSum(const PhysicsParams<Real>& phys, const Lanes& lanes = {})
      : a{lanes.leader() ? phys.gravity[0] : Real(0), lanes.leader() ? phys.gravity[1] : Real(0),
          lanes.leader() ? phys.gravity[2] : Real(0)} {}

  // Pair (a, b = j) at separation x_ab = (dx, dy, dz), r², ∇_a W_ab = f·x_ab.
  CONCAL_HD void add(const Centre<Real>& centre, int j, const Neighbour<Real>& b, Real f, Real dx,
                     Real dy, Real dz, Real r2, const ParticleView<Real>& p,
                     const PhysicsParams<Real>& phys) {
    using std::abs;
    // m_b/(ρ_a ρ_b) and 1/(r² + η²) as products: one division here instead of four
    // (the continuity sum takes the same reciprocal).
    const Real m_over_rho_ab = b.volume * centre.inv_rho;
    const Real inv_r2_eta2 = Real(1) / (r2 + phys.eta2);
    const Real vx = centre.vx - b.vx, vy = centre.vy - b.vy, vz = centre.vz - b.vz;
    const Real v_dot_x = vx * dx + vy * dy + vz * dz;
    const Real mu_ab = phys.kernel.h * v_dot_x * inv_r2_eta2;
    signal = abs(mu_ab) > signal ? abs(mu_ab) : signal;
    // Pressure, and artificial viscosity on approaching pairs.
    Real pm = -(centre.pressure + b.pressure) * m_over_rho_ab;
    if (phys.artificial_viscosity > Real(0) && v_dot_x < Real(0)) {
      const Real mean_rho = Real(0.5) * (centre.rho + b.rho);
      pm += b.mass * phys.artificial_viscosity * phys.c0 * mu_ab / mean_rho;
    }
    pm *= f;
    a[0] += pm * dx;
    a[1] += pm * dy;
    a[2] += pm * dz;
    if (!b.fluid && r2 < phys.wall_contact_radius * phys.wall_contact_radius) {
      using std::sqrt;
      const Real r = sqrt(r2);
      if (r > Real(1e-6) * phys.wall_contact_radius) {
        const Real push = phys.wall_contact_accel * (Real(1) - r / phys.wall_contact_radius) / r;
        a[0] += push * dx;
        a[1] += push * dy;
        a[2] += push * dz;
      }
    }
    if (phys.laminar_viscosity && !phys.implicit_viscosity) {
      const NeighbourViscous<Real> bv = viscous_neighbour_of(p, j);
      const Real eta_j = b.fluid ? bv.eta : centre.eta;
      const Real visc = (centre.eta + eta_j) * m_over_rho_ab * f * r2 * inv_r2_eta2;
      a[0] += visc * (centre.vx - bv.vx);
      a[1] += visc * (centre.vy - bv.vy);
      a[2] += visc * (centre.vz - bv.vz);
    }
  }

  // With several lanes per particle: every lane's share combined (lanes.hpp).
  CONCAL_HD void reduce(const Lanes& lanes) {
    lanes.sum(a);
    signal = lanes.max(signal);
  }

  CONCAL_HD void store(int i, const ParticleView<Real>& p) const {
    p.ax[i] = a[0];
    p.ay[i] = a[1];
    p.az[i] = a[2];
    p.signal[i] = signal;
  }
};

// Walls carry no acceleration of their own (DBC: they move as prescribed).
template <class Real>
CONCAL_HD void clear_acceleration(int i, const ParticleView<Real>& p) {
  p.ax[i] = p.ay[i] = p.az[i] = Real(0);
}

template <class Real>
CONCAL_HD void momentum_kernel(int i, const ParticleView<Real>& p, const GridView<Real>& grid,
                               const PhysicsParams<Real>& phys, Lanes lanes = {}) {
  if (!p.is_fluid(i)) {
    clear_acceleration(i, p);
    return;
  }
  MomentumSum<Real> sum(phys, lanes);
  const Centre<Real> a = centre_of(p, i);
  for_each_gradient(
      grid, p, i, phys.kernel,
      [&](int j, Real f, Real dx, Real dy, Real dz, Real r2) {
        sum.add(a, j, neighbour_of(phys, p, j), f, dx, dy, dz, r2, p, phys);
      },
      lanes);
  sum.reduce(lanes);
  sum.store(i, p);
}

}  // namespace concal::solver
