// Particle storage: owning structure-of-arrays (ParticleArrays) and the plain view kernels take by
// value (ParticleView). Positions are always 3-D; 2-D scenes keep y = 0 (the x–z plane).
//
// Every per-particle field is declared once, in CONCAL_PARTICLE_FIELDS below. The host storage,
// the view, the engines' device buffers, upload and download, the permutation after the sort, the
// VTK frames and the bytes-per-particle figure all expand that one list, so a new field is one
// line there (and the stage that computes it).
#pragma once

#include <cstdint>
#include <vector>

#include "concal/analytic/hd.hpp"

namespace concal::solver {

// `removed`: fluid that left the domain, or the particles of a body taken out of the computation;
// cut off at the next sort. `boundary`: a particle of a body (a wall, and later an aggregate).
enum class ParticleKind : std::uint8_t { fluid = 0, boundary = 1, removed = 2 };

// How a field lives through a time step:
//  state   – the particle's own state: travels with it through the sort (permuted), uploaded and
//            downloaded;
//  derived – recomputed from the state after every sort before anything reads it, so never
//            permuted; uploaded (its initial value) and downloaded (output);
//  kept    – recomputed like a derived field, but an engine may keep the last value as the start of
//            the next computation (the implicit solve's wall ghost velocities): permuted while it
//            keeps it, else like derived.
enum class FieldRole { state, derived, kept };

// X(name, type, role, vtk): `type` is Real (the engine's number type), std::uint8_t or
// std::int32_t; `vtk` the array's name in the frames (components of one vector share a name and
// follow each other in x, y, z order), or nullptr when the field is not written.
#define CONCAL_PARTICLE_FIELDS(X)                                                              \
  X(x, Real, state, "position_m")                                                              \
  X(y, Real, state, "position_m")                                                              \
  X(z, Real, state, "position_m")                                                              \
  X(vx, Real, state, "velocity_ms")                                                            \
  X(vy, Real, state, "velocity_ms")                                                            \
  X(vz, Real, state, "velocity_ms")                                                            \
  X(rho, Real, state, "density_kgm3")                                                          \
  X(mass, Real, state, nullptr) /* [kg] */                                                     \
  X(pressure, Real, derived, "pressure_Pa")                                                    \
  X(eta, Real, derived, "apparent_viscosity_Pas")                                              \
  X(shear_rate, Real, derived, "shear_rate_s") /* γ̇ = √(2 D:D) */                         \
  X(drho, Real, derived, nullptr)              /* dρ/dt [kg/m³/s] */                         \
  X(ax, Real, derived, nullptr)                /* acceleration [m/s²] */                      \
  X(ay, Real, derived, nullptr)                                                                \
  X(az, Real, derived, nullptr)                                                                \
  X(signal, Real, derived, nullptr) /* max_b |h v_ab·x_ab/(r² + η²)|, acoustic dt */       \
  /* The velocity the viscous terms see: v for fluid; for a body's particles the no-slip ghost \
     velocity 2 v_wall − ṽ (stages/no_slip.hpp). */                                        \
  X(vvx, Real, kept, nullptr)                                                                  \
  X(vvy, Real, kept, nullptr)                                                                  \
  X(vvz, Real, kept, nullptr)                                                                  \
  X(kind, std::uint8_t, state, "kind") /* ParticleKind */                                      \
  X(body, std::int32_t, state, "body") /* the body table's row; −1 for fluid */

template <class Real>
struct Vec3 {
  Real x, y, z;
};

template <class Real>
CONCAL_HD Vec3<Real> operator-(const Vec3<Real>& a, const Vec3<Real>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class Real>
CONCAL_HD Real dot(const Vec3<Real>& a, const Vec3<Real>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}

// A 16-byte record: a neighbour's fields packed for one load (neighbour_data.hpp).
template <class Real>
struct alignas(4 * sizeof(Real)) Packed4 {
  Real a, b, c, d;
};

// The packed records of every particle (neighbour_data.hpp); null: not packed, the pair terms
// read the arrays.
template <class Real>
struct PackedNeighbours {
  Packed4<Real>* position = nullptr;  // (x, y, z, m)
  Packed4<Real>* motion = nullptr;    // (vx, vy, vz, ρ)
  Packed4<Real>* viscous = nullptr;   // (ṽx, ṽy, ṽz, η)
  Packed4<Real>* stress = nullptr;    // (p, flags, m, m/ρ)
};

// Non-owning view: pointers and a count, passed by value into kernels.
template <class Real>
struct ParticleView {
  int count = 0;
#define CONCAL_VIEW_MEMBER(name, type, role, vtk) type* name = nullptr;
  CONCAL_PARTICLE_FIELDS(CONCAL_VIEW_MEMBER)
#undef CONCAL_VIEW_MEMBER
  // Float engines only (null in double): the low part of each position, x_true = x + x_lo, kept
  // by compensated (Kahan) updates. In float a step's displacement of a slow particle is a few
  // thousand ulps of x, and rounding it every half step biased the streamwise drift enough to
  // slow the Bingham channel by 5 % over 21 000 steps (docs/performance.md, float).
  Real* x_lo = nullptr;
  Real* y_lo = nullptr;
  Real* z_lo = nullptr;
  // Set for the forces pass only, refreshed just before it (neighbour_data.hpp).
  PackedNeighbours<Real> packed{};

  CONCAL_HD Vec3<Real> position(int i) const {
    return {x[i], y[i], z[i]};
  }
  CONCAL_HD Vec3<Real> velocity(int i) const {
    return {vx[i], vy[i], vz[i]};
  }
  CONCAL_HD bool is_fluid(int i) const {
    return kind[i] == std::uint8_t(ParticleKind::fluid);
  }
};

// A view of any structure-of-arrays storage whose members carry the field names (the host
// ParticleArrays, the engines' buffers).
template <class Real, class Storage>
ParticleView<Real> view_of(Storage& s, int count) {
  ParticleView<Real> v;
  v.count = count;
#define CONCAL_VIEW_OF(name, type, role, vtk) v.name = s.name.data();
  CONCAL_PARTICLE_FIELDS(CONCAL_VIEW_OF)
#undef CONCAL_VIEW_OF
  return v;
}

// Calls fn(name, values, role, vtk) for every field of a structure-of-arrays storage, in the
// list's order.
template <class Storage, class Fn>
void for_each_field(Storage& s, Fn&& fn) {
#define CONCAL_VISIT_FIELD(name, type, role, vtk) fn(#name, s.name, FieldRole::role, vtk);
  CONCAL_PARTICLE_FIELDS(CONCAL_VISIT_FIELD)
#undef CONCAL_VISIT_FIELD
}

template <class Real>
struct ParticleArrays {
#define CONCAL_HOST_MEMBER(name, type, role, vtk) std::vector<type> name;
  CONCAL_PARTICLE_FIELDS(CONCAL_HOST_MEMBER)
#undef CONCAL_HOST_MEMBER

  int size() const {
    return static_cast<int>(x.size());
  }

  // A particle at rest at `p`: every field 0 but its position, density, mass, kind and body.
  void add(ParticleKind k, Vec3<Real> p, Real density, Real particle_mass,
           std::int32_t body_id = -1) {
    for_each_field(
        *this, [](const char*, auto& values, FieldRole, const char*) { values.emplace_back(); });
    x.back() = p.x;
    y.back() = p.y;
    z.back() = p.z;
    rho.back() = density;
    mass.back() = particle_mass;
    kind.back() = static_cast<std::uint8_t>(k);
    body.back() = body_id;
  }

  // Applies a permutation to every field: element i of the result is element order[i] of the
  // current arrays.
  void permute(const std::vector<int>& order) {
    for_each_field(*this, [&](const char*, auto& values, FieldRole, const char*) {
      auto copy = values;
      values.resize(order.size());
      for (std::size_t i = 0; i < order.size(); ++i) {
        values[i] = copy[static_cast<std::size_t>(order[i])];
      }
    });
  }

  ParticleView<Real> view() {
    return view_of<Real>(*this, size());
  }
};

}  // namespace concal::solver
