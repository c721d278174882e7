// What a pair term of the forces pass reads of its neighbour j, and the packed copy of it the
// GPU gathers instead of the structure-of-arrays fields (docs/performance.md, "What each
// optimisation gave").
//
// Why: the fused continuity + momentum pass reads up to 15 scalars of each neighbour (position,
// velocity, density, mass, pressure, kind, wall id; η and the no-slip ghost velocity for the
// explicit viscous term), each from its own array: 15 scattered 4-byte loads per pair, each its
// own instruction and its own cache-line request. Packed into four records of 16 B refreshed
// before the pass, they are four loads, the same values, so the pass gives the same numbers to
// the bit (tested on the CPU in float).
//   position: (x, y, z, m)      motion: (vx, vy, vz, ρ)
//   viscous:  (ṽx, ṽy, ṽz, η)   stress: (p, flags, m, m/ρ)   flags: 0 fluid, 1 wall, 2 moving wall
// m is in two records: the distance test reads the position record alone, and nvcc did not reuse
// that load for m in the pair terms, which sit behind the test; reading m there from the position
// record was a fifth scattered load per pair (the sm_90 code), and the stress record had the
// room (8 B more per particle than (p, flags)). m/ρ fills its last slot.
#pragma once

#include "concal/analytic/hd.hpp"
#include "concal/solver/particles.hpp"
#include "concal/solver/physics.hpp"

namespace concal::solver {

// Particle a, at the centre of the kernel, as its own pair terms see it: loaded once before its
// pair loop. Why: read through the arrays inside the pair terms (p.vx[i], …), which sit in
// conditional blocks (fluid or wall a and b) the compiler does not hoist loads out of, these
// fields were loaded again on every pair: 13 of the fused pass's 19 loads per fluid pair in the
// sm_90 code. As values they stay in registers.
// 1/ρ_a with them: the pair terms multiply by it instead of dividing by ρ_a ρ_b.
template <class Real>
struct Centre {
  Real vx, vy, vz, rho, inv_rho, pressure, eta;
};

template <class Real>
CONCAL_HD Centre<Real> centre_of(const ParticleView<Real>& p, int i) {
  return {p.vx[i], p.vy[i], p.vz[i], p.rho[i], Real(1) / p.rho[i], p.pressure[i], p.eta[i]};
}

// Neighbour j as the continuity and momentum sums see it. volume = m/ρ, which both sums need
// (V_b, and m_b/(ρ_a ρ_b) = V_b/ρ_a): the packed record holds it, so a pair divides by ρ_b no more.
template <class Real>
struct Neighbour {
  Real vx, vy, vz, rho, mass, pressure, volume;
  bool fluid, moving_wall;
};
// Its explicit viscous term's inputs: the velocity it shows the viscous terms and its η.
template <class Real>
struct NeighbourViscous {
  Real vx, vy, vz, eta;
};

template <class Real>
CONCAL_HD_INLINE Neighbour<Real> neighbour_of(const PhysicsParams<Real>& phys,
                                              const ParticleView<Real>& p, int j) {
  const auto& packed = p.packed;
  if (packed.motion) {
    const Packed4<Real> m = packed.motion[j];
    const Packed4<Real> s = packed.stress[j];
    return {m.a, m.b, m.c, m.d, s.c, s.a, s.d, s.b == Real(0), s.b == Real(2)};
  }
  return {p.vx[j],
          p.vy[j],
          p.vz[j],
          p.rho[j],
          p.mass[j],
          p.pressure[j],
          p.mass[j] / p.rho[j],
          p.is_fluid(j),
          is_moving_body(phys, p, j)};
}

template <class Real>
CONCAL_HD_INLINE NeighbourViscous<Real> viscous_neighbour_of(const ParticleView<Real>& p, int j) {
  if (p.packed.viscous) {
    const Packed4<Real> v = p.packed.viscous[j];
    return {v.a, v.b, v.c, v.d};
  }
  return {p.vvx[j], p.vvy[j], p.vvz[j], p.eta[j]};
}

// Particle i's records, from the arrays as they are before the forces pass (the viscous one
// only where `out` has it: the explicit viscous term).
template <class Real>
CONCAL_HD void pack_neighbour(int i, const PhysicsParams<Real>& phys, const ParticleView<Real>& p,
                              const PackedNeighbours<Real>& out) {
  out.position[i] = {p.x[i], p.y[i], p.z[i], p.mass[i]};
  out.motion[i] = {p.vx[i], p.vy[i], p.vz[i], p.rho[i]};
  if (out.viscous) out.viscous[i] = {p.vvx[i], p.vvy[i], p.vvz[i], p.eta[i]};
  const Real flags = p.is_fluid(i) ? Real(0) : (is_moving_body(phys, p, i) ? Real(2) : Real(1));
  out.stress[i] = {p.pressure[i], flags, p.mass[i], p.mass[i] / p.rho[i]};
}

}  // namespace concal::solver
