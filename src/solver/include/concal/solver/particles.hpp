// Particle storage: owning structure-of-arrays (ParticleArrays) and the plain view kernels take by
// value (ParticleView). Positions are always 3-D; 2-D scenes keep y = 0 (the x–z plane).
#pragma once

#include <cstdint>
#include <vector>

#include "concal/analytic/hd.hpp"

namespace concal::solver {

// `removed`: fluid that left the domain, cut off at the next sort.
enum class ParticleKind : std::uint8_t { fluid = 0, wall = 1, removed = 2 };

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
  Real* x = nullptr;
  Real* y = nullptr;
  Real* z = nullptr;
  Real* vx = nullptr;
  Real* vy = nullptr;
  Real* vz = nullptr;
  Real* rho = nullptr;         // density [kg/m³]
  Real* mass = nullptr;        // [kg]
  Real* pressure = nullptr;    // [Pa]
  Real* eta = nullptr;         // apparent viscosity [Pa·s]
  Real* shear_rate = nullptr;  // γ̇ = √(2 D:D) [1/s]
  Real* drho = nullptr;        // dρ/dt
  Real* ax = nullptr;          // acceleration [m/s²]
  Real* ay = nullptr;
  Real* az = nullptr;
  Real* signal = nullptr;  // max_b |h v_ab·x_ab/(r² + η²)|, for the acoustic time step
  // Velocity the viscous terms see: v for fluid; for walls the no-slip ghost velocity
  // 2 v_wall − ṽ (stages/no_slip.hpp).
  Real* vvx = nullptr;
  Real* vvy = nullptr;
  Real* vvz = nullptr;
  std::uint8_t* kind = nullptr;
  std::int32_t* wall_id = nullptr;  // which wall a wall particle belongs to (−1 for fluid)
  // Float engines only (null in double): the low part of each position, x_true = x + x_lo, kept
  // by compensated (Kahan) updates. In float a step's displacement of a slow particle is a few
  // thousand ulps of x, and rounding it every half step biased the streamwise drift enough to
  // slow the Bingham channel by 5 % over 21 000 steps (docs/gpu-notes.md).
  Real* x_lo = nullptr;
  Real* y_lo = nullptr;
  Real* z_lo = nullptr;
  // Set for the forces pass only, refreshed just before it (neighbour_data.hpp).
  PackedNeighbours<Real> packed{};

  CONCAL_HD Vec3<Real> position(int i) const { return {x[i], y[i], z[i]}; }
  CONCAL_HD Vec3<Real> velocity(int i) const { return {vx[i], vy[i], vz[i]}; }
  CONCAL_HD bool is_fluid(int i) const { return kind[i] == std::uint8_t(ParticleKind::fluid); }
};

// A view of any structure-of-arrays storage whose members carry the view's names (the host
// ParticleArrays, the engines' buffers).
template <class Real, class Storage>
ParticleView<Real> view_of(Storage& s, int count) {
  ParticleView<Real> v;
  v.count = count;
  v.x = s.x.data();
  v.y = s.y.data();
  v.z = s.z.data();
  v.vx = s.vx.data();
  v.vy = s.vy.data();
  v.vz = s.vz.data();
  v.rho = s.rho.data();
  v.mass = s.mass.data();
  v.pressure = s.pressure.data();
  v.eta = s.eta.data();
  v.shear_rate = s.shear_rate.data();
  v.drho = s.drho.data();
  v.ax = s.ax.data();
  v.ay = s.ay.data();
  v.az = s.az.data();
  v.signal = s.signal.data();
  v.vvx = s.vvx.data();
  v.vvy = s.vvy.data();
  v.vvz = s.vvz.data();
  v.kind = s.kind.data();
  v.wall_id = s.wall_id.data();
  return v;
}

template <class Real>
struct ParticleArrays {
  std::vector<Real> x, y, z, vx, vy, vz, rho, mass, pressure, eta, shear_rate, drho, ax, ay, az,
      signal, vvx, vvy, vvz;
  std::vector<std::uint8_t> kind;
  std::vector<std::int32_t> wall_id;

  int size() const { return static_cast<int>(x.size()); }

  void add(ParticleKind k, Vec3<Real> p, Real density, Real particle_mass, std::int32_t wall = -1) {
    x.push_back(p.x);
    y.push_back(p.y);
    z.push_back(p.z);
    for (auto* v : {&vx, &vy, &vz, &pressure, &eta, &shear_rate, &drho, &ax, &ay, &az, &signal,
                    &vvx, &vvy, &vvz}) {
      v->push_back(Real(0));
    }
    rho.push_back(density);
    mass.push_back(particle_mass);
    kind.push_back(static_cast<std::uint8_t>(k));
    wall_id.push_back(wall);
  }

  // Applies a permutation: element i of the result is element order[i] of the current arrays.
  void permute(const std::vector<int>& order) {
    auto apply = [&](auto& v) {
      auto copy = v;
      v.resize(order.size());
      for (std::size_t i = 0; i < order.size(); ++i)
        v[i] = copy[static_cast<std::size_t>(order[i])];
    };
    for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &rho, &mass, &pressure, &eta, &shear_rate, &drho,
                    &ax, &ay, &az, &signal, &vvx, &vvy, &vvz}) {
      apply(*v);
    }
    apply(kind);
    apply(wall_id);
  }

  ParticleView<Real> view() { return view_of<Real>(*this, size()); }
};

}  // namespace concal::solver
