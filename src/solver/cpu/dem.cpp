// The DEM engine's setup checks, the CPU backend (dem_impl.hpp over CpuExec, double) and the
// choice of backend.
#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "../dem_impl.hpp"
#include "concal/analytic/errors.hpp"

namespace concal::solver {

DemBody solid_sphere_body(double radius_m, double density_kgm3, const double position_m[3]) {
  DemBody b;
  b.mass_kg = density_kgm3 * 4.0 / 3.0 * std::numbers::pi * radius_m * radius_m * radius_m;
  for (int a = 0; a < 3; ++a) {
    b.inertia_kgm2[a] = 0.4 * b.mass_kg * radius_m * radius_m;
    b.position_m[a] = position_m[a];
  }
  return b;
}

namespace {

void check(bool ok, const std::string& what) {
  if (!ok) throw InvalidParameter("DEM setup: " + what);
}

void validate(const DemSetup& s) {
  check(!s.materials.empty(), "no material");
  for (const DemMaterial& m : s.materials) {
    check(m.solid.youngs_modulus_Pa > 0,
          fmt::format("material '{}': youngs_modulus_Pa must be > 0", m.name));
    check(m.solid.poisson_ratio > -1 && m.solid.poisson_ratio < 0.5,
          fmt::format("material '{}': poisson_ratio must lie in (-1, 0.5)", m.name));
    check(m.restitution >= 0.05 && m.restitution <= 1,
          fmt::format("material '{}': restitution must lie in [0.05, 1]", m.name));
    check(m.friction >= 0, fmt::format("material '{}': friction must be >= 0", m.name));
    check(m.rolling_friction >= 0,
          fmt::format("material '{}': rolling_friction must be >= 0", m.name));
    check(m.density_kgm3 > 0, fmt::format("material '{}': density_kgm3 must be > 0", m.name));
  }
  check(s.rayleigh_fraction > 0 && s.rayleigh_fraction <= 0.5,
        "rayleigh_fraction must lie in (0, 0.5]");
  int next = 0;
  for (std::size_t b = 0; b < s.bodies.size(); ++b) {
    const DemBody& body = s.bodies[b];
    check(body.sphere_begin == next && body.sphere_count > 0,
          fmt::format("body {}: its spheres must follow the previous body's (begin {}, count {})",
                      b, body.sphere_begin, body.sphere_count));
    next += body.sphere_count;
    if (body.free) {
      check(body.mass_kg > 0 && body.inertia_kgm2[0] > 0 && body.inertia_kgm2[1] > 0 &&
                body.inertia_kgm2[2] > 0,
            fmt::format("body {}: a free body needs mass and principal inertia > 0", b));
    }
    const double* q = body.orientation;
    check(std::abs(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] - 1) < 1e-9,
          fmt::format("body {}: orientation is not a unit quaternion", b));
  }
  check(next == static_cast<int>(s.spheres.size()),
        fmt::format("the bodies hold {} spheres, the setup has {}", next, s.spheres.size()));
  for (std::size_t i = 0; i < s.spheres.size(); ++i) {
    const DemSphere& sp = s.spheres[i];
    check(sp.radius_m > 0, fmt::format("sphere {}: radius_m must be > 0", i));
    check(sp.material >= 0 && sp.material < static_cast<int>(s.materials.size()),
          fmt::format("sphere {}: material {} does not exist", i, sp.material));
    check(sp.body >= 0 && sp.body < static_cast<int>(s.bodies.size()) &&
              static_cast<int>(i) >= s.bodies[sp.body].sphere_begin &&
              static_cast<int>(i) < s.bodies[sp.body].sphere_begin + s.bodies[sp.body].sphere_count,
          fmt::format("sphere {}: body {} does not hold it", i, sp.body));
  }
  for (std::size_t k = 0; k < s.walls.size(); ++k) {
    const DemWall& w = s.walls[k];
    if (w.kind == DemWallKind::plane) {
      const double* n = w.normal;
      check(std::abs(n[0] * n[0] + n[1] * n[1] + n[2] * n[2] - 1) < 1e-9,
            fmt::format("wall {}: normal is not a unit vector", k));
    }
    if (w.kind == DemWallKind::disc) {
      check(w.z_max_m > w.z_min_m && w.radius_bottom_m > 0,
            fmt::format("wall {}: a disc needs z_max_m > z_min_m and a radius > 0", k));
    }
    if (w.kind == DemWallKind::revolution) {
      check(w.z_max_m > w.z_min_m && w.radius_bottom_m >= 0 && w.radius_top_m >= 0,
            fmt::format("wall {}: a surface of revolution needs z_max_m > z_min_m and radii >= 0",
                        k));
    }
    check(w.material >= 0 && w.material < static_cast<int>(s.materials.size()),
          fmt::format("wall {}: material {} does not exist", k, w.material));
  }
  for (int a = 0; a < 3; ++a) {
    check(s.domain_max_m[a] > s.domain_min_m[a], "the search box is empty");
  }
}

}  // namespace

std::unique_ptr<DemEngine> make_dem_engine(const DemSetup& setup, Backend backend) {
  validate(setup);
  if (backend == Backend::cuda) return make_cuda_dem_engine(setup);
  // cpu-float runs the DEM in double too: overlaps are 1e-5 of a radius.
  return std::make_unique<DemImpl<CpuExec>>(setup);
}

}  // namespace concal::solver
