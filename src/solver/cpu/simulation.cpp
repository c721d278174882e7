#include "concal/solver/simulation.hpp"

#include <fmt/format.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <tuple>
#include <unordered_map>

#include "concal/analytic/errors.hpp"
#include "concal/solver/device.hpp"
#include "concal/solver/stages/implicit_viscosity.hpp"
#include "concal/solver/stages/momentum.hpp"
#include "concal/solver/stages/rigid_motion.hpp"

namespace concal::solver {

namespace {

// Lattice points of spacing dp filling [lo, hi] (cell-centred, so periodic lengths that are a
// multiple of dp tile without gaps). A flat axis (2-D y) holds the single value lo.
template <class Fn>
void lattice(const Vec& lo, const Vec& hi, double dp, int dimension, Fn&& fn) {
  int n[3];
  for (int a = 0; a < 3; ++a) {
    n[a] = (dimension == 2 && a == 1)
               ? 1
               : std::max(0, static_cast<int>(std::lround((hi[a] - lo[a]) / dp)));
  }
  for (int k = 0; k < n[2]; ++k) {
    for (int j = 0; j < n[1]; ++j) {
      for (int i = 0; i < n[0]; ++i) {
        const double y = dimension == 2 ? 0.0 : lo[1] + (j + 0.5) * dp;
        fn(Vec{lo[0] + (i + 0.5) * dp, y, lo[2] + (k + 0.5) * dp});
      }
    }
  }
}

double horizontal_distance(const Vec& p, const Shape& s, int dimension) {
  const double dx = p[0] - s.center_m[0];
  const double dy = dimension == 2 ? 0.0 : p[1] - s.center_m[1];
  return std::sqrt(dx * dx + dy * dy);
}

bool inside_solid(const Vec& p, const Shape& s, int dimension) {
  if (s.kind == ShapeKind::box) {
    for (int a = 0; a < 3; ++a) {
      if (dimension == 2 && a == 1) continue;
      if (p[a] < s.min_m[a] || p[a] > s.max_m[a]) return false;
    }
    return true;
  }
  return p[2] >= s.z_min_m && p[2] <= s.z_max_m &&
         horizontal_distance(p, s, dimension) < s.radius_at(p[2]);
}

// A wall shell: `layers` particle layers just outside the radius.
bool inside_shell(const Vec& p, const Shape& s, int dimension, double dp) {
  if (p[2] < s.z_min_m || p[2] > s.z_max_m) return false;
  const double r = horizontal_distance(p, s, dimension), inner = s.radius_at(p[2]);
  return r >= inner && r < inner + s.layers * dp;
}

// A plane wall: `layers` particle layers behind the plane (opposite to its normal).
bool inside_plane_layers(const Vec& p, const Shape& s, double dp) {
  const double d = (p[0] - s.point_m[0]) * s.normal[0] + (p[1] - s.point_m[1]) * s.normal[1] +
                   (p[2] - s.point_m[2]) * s.normal[2];
  return d < 0 && d >= -s.layers * dp;
}

// Blade k's direction (its first along +x) and the direction across it.
void blade_axes(const Shape& s, int k, double along[2], double across[2]) {
  const double angle = 2 * std::numbers::pi * k / s.blades;
  along[0] = std::cos(angle);
  along[1] = std::sin(angle);
  across[0] = -along[1];
  across[1] = along[0];
}

// A fluid lattice point the vane leaves out: inside a blade (the slab from the axis to the radius,
// `layers` spacings thick, from z_min_m to z_max_m) or nearer than 0.75 dp to one of its particles
// (vane_points), which lie on each blade's own lattice, not the fluid's: the paste starts between
// 0.75 and about 1 dp from the blades, as it does from walls on the shared lattice.
bool near_vane(const Vec& p, const Shape& s, double dp) {
  const double dx = p[0] - s.center_m[0], dy = p[1] - s.center_m[1], dz = p[2] - s.z_min_m;
  const double height = s.z_max_m - s.z_min_m, half = 0.5 * s.layers * dp;
  const int along_n = std::max(1, static_cast<int>(std::lround(s.radius_bottom_m / dp)));
  const int up_n = std::max(1, static_cast<int>(std::lround(height / dp)));
  // The nearest of n particles at (k + offset) dp, k = 0 … n − 1, to coordinate x.
  const auto nearest = [dp](double x, int n, double offset) {
    const double k = std::clamp(std::round(x / dp - offset), 0.0, n - 1.0);
    return x - (k + offset) * dp;
  };
  for (int k = 0; k < s.blades; ++k) {
    double along[2], across[2];
    blade_axes(s, k, along, across);
    const double a = dx * along[0] + dy * along[1], c = dx * across[0] + dy * across[1];
    if (a >= 0 && a <= s.radius_bottom_m && std::abs(c) <= half && dz >= 0 && dz <= height) {
      return true;
    }
    const double da = nearest(a, along_n, 0.5), dc = nearest(c + half, s.layers, 0.5),
                 du = nearest(dz, up_n, 0.5);
    if (da * da + dc * dc + du * du < 0.75 * 0.75 * dp * dp) return true;
  }
  return false;
}

// A vane's particles, blade by blade on each blade's own lattice: along it at (i + ½) dp from the
// axis out to the radius (so its edge is the radius, as a wall's surface lies half a spacing
// beyond its particles), `layers` across it centred on its plane, and (k + ½) dp up from z_min_m.
// Near the axis the blades overlap; a point within half a spacing of one kept is left out.
std::vector<Vec> vane_points(const Shape& s, double dp) {
  const int along_n = std::max(1, static_cast<int>(std::lround(s.radius_bottom_m / dp)));
  const int up_n = std::max(1, static_cast<int>(std::lround((s.z_max_m - s.z_min_m) / dp)));
  std::vector<Vec> points, hub;  // hub: the kept points where blades may overlap
  const double hub_radius = (s.layers + 1) * dp;
  for (int k = 0; k < s.blades; ++k) {
    double along[2], across[2];
    blade_axes(s, k, along, across);
    for (int i = 0; i < along_n; ++i) {
      for (int j = 0; j < s.layers; ++j) {
        const double a = (i + 0.5) * dp, c = (j - 0.5 * (s.layers - 1)) * dp;
        const double x = a * along[0] + c * across[0], y = a * along[1] + c * across[1];
        const bool at_hub = std::hypot(x, y) < hub_radius;
        if (at_hub) {
          bool taken = false;
          for (const Vec& q : hub) taken = taken || std::hypot(q[0] - x, q[1] - y) < 0.5 * dp;
          if (taken) continue;
          hub.push_back({x, y, 0});
        }
        for (int m = 0; m < up_n; ++m) {
          points.push_back({s.center_m[0] + x, s.center_m[1] + y, s.z_min_m + (m + 0.5) * dp});
        }
      }
    }
  }
  return points;
}

// A cylinder shell's or a disc's particles on rings about the axis (Shape::rings): shell layer k
// at R + (k + ½) dp, a disc's rings at (k + ½) dp out to its radius, each ring with
// round(2π r/dp) points (every other layer turned by half a point, so that no two layers' points
// line up radially), stacked a spacing apart from z_min_m + dp/2.
std::vector<Vec> ring_points(const Shape& s, double dp) {
  std::vector<double> radii;
  const double R = s.radius_bottom_m;
  if (s.kind == ShapeKind::disc) {
    for (int k = 0; (k + 0.5) * dp < R; ++k) radii.push_back((k + 0.5) * dp);
  } else {
    for (int k = 0; k < s.layers; ++k) radii.push_back(R + (k + 0.5) * dp);
  }
  std::vector<Vec> points;
  const int levels = static_cast<int>(std::lround((s.z_max_m - s.z_min_m) / dp));
  for (int m = 0; m < levels; ++m) {
    const double z = s.z_min_m + (m + 0.5) * dp;
    for (std::size_t k = 0; k < radii.size(); ++k) {
      const double r = radii[k];
      const int count = std::max(3, static_cast<int>(std::lround(2 * std::numbers::pi * r / dp)));
      const double turn = k % 2 == 1 ? 0.5 : 0.0;
      for (int j = 0; j < count; ++j) {
        const double angle = 2 * std::numbers::pi * (j + turn) / count;
        points.push_back(
            {s.center_m[0] + r * std::cos(angle), s.center_m[1] + r * std::sin(angle), z});
      }
    }
  }
  return points;
}

bool inside_wall(const Vec& p, const Shape& s, int dimension, double dp) {
  switch (s.kind) {
    case ShapeKind::box:
      return inside_solid(p, s, dimension);
    case ShapeKind::plane:
      return inside_plane_layers(p, s, dp);
    case ShapeKind::vane:
      return near_vane(p, s, dp);
    case ShapeKind::disc:
      return inside_solid(p, s, dimension);
    default:
      return inside_shell(p, s, dimension, dp);
  }
}

// Bounding box of a shape (shells grown by their layers) for lattice generation.
void bounds(const Shape& s, double dp, bool wall, Vec* lo, Vec* hi) {
  s.bounds(wall ? s.layers * dp : 0.0, lo, hi);
}

// Neighbour cells: h on the GPU (1.5× faster than 2h on an H200 at 1–4 M particles,
// docs/performance.md), 2h on the CPU (no clear gain measured there; the reference keeps its
// candidate order).
int default_cells_per_support(Backend backend) {
  return backend == Backend::cuda ? 2 : 1;
}

// The point a wall's pose starts at: a rotation's axis point, else the shape's own point (a box's
// centre, a cylinder's or cone's axis at its base, a plane's point). Its loads' torque is taken
// about it.
Vec reference_point(const Wall& w) {
  if (w.motion.kind == MotionKind::rotate) return w.motion.axis_point_m;
  const Shape& s = w.shape;
  switch (s.kind) {
    case ShapeKind::box:
      return {0.5 * (s.min_m[0] + s.max_m[0]), 0.5 * (s.min_m[1] + s.max_m[1]),
              0.5 * (s.min_m[2] + s.max_m[2])};
    case ShapeKind::plane:
      return s.point_m;
    default:
      return {s.center_m[0], s.center_m[1], s.z_min_m};
  }
}

// A wall as a row of the body table; its motion table's rows appended to `table`.
BodySetup body_of(const Wall& w, WallPressure pressure, std::vector<MotionSample>* table) {
  BodySetup b;
  b.flags = static_cast<std::uint8_t>(
      (w.slip ? kBodySlip : 0) | (w.motion.moves() ? kBodyMoving : 0) |
      (pressure == WallPressure::extrapolated ? kBodyExtrapolatedPressure : 0) |
      (w.lubrication.present() ? kBodyLubricated : 0));
  if (w.lubrication.present()) b.wall_friction_Pasm = w.lubrication.friction_Pasm();
  const Motion& m = w.motion;
  b.motion.kind = m.kind;
  b.motion.omega_rads = m.omega_rads;
  b.motion.start_s = m.start_s;
  b.motion.stop_s = m.stop_s;
  for (int a = 0; a < 3; ++a) {
    const auto k = static_cast<std::size_t>(a);
    b.motion.velocity_ms[a] = m.velocity_ms[k];
    b.motion.axis_point_m[a] = m.axis_point_m[k];
    b.motion.axis[a] = m.axis[k];
  }
  b.motion.table_begin = static_cast<int>(table->size());
  b.motion.table_count = static_cast<int>(m.table.size());
  table->insert(table->end(), m.table.begin(), m.table.end());
  const Vec point = reference_point(w);
  for (int a = 0; a < 3; ++a) b.pose.position_m[a] = point[static_cast<std::size_t>(a)];
  return b;
}

// A sphere's boundary particles: shells at R − (k + ½) dp, each with round(4π r²/dp²) points
// spread by the golden-angle spiral, and one at the centre when the innermost shell leaves room.
// Shells give every outer particle the same depth below the surface; a lattice inside R − dp/2
// leaves a staircase whose holes let the paste in and make the sphere hydrodynamically smaller.
std::vector<Vec> sphere_points(const Vec& c, double radius_m, double dp) {
  std::vector<Vec> out;
  const double golden_angle = std::numbers::pi * (3 - std::sqrt(5.0));
  double innermost = radius_m;
  for (double r = radius_m - 0.5 * dp; r > 0.25 * dp; r -= dp) {
    const int n =
        std::max(1, static_cast<int>(std::lround(4 * std::numbers::pi * r * r / (dp * dp))));
    for (int k = 0; k < n; ++k) {
      const double z = 1 - (2 * k + 1.0) / n;
      const double across = std::sqrt(std::max(0.0, 1 - z * z));
      const double phi = golden_angle * k;
      out.push_back(
          {c[0] + r * across * std::cos(phi), c[1] + r * across * std::sin(phi), c[2] + r * z});
    }
    innermost = r;
  }
  if (innermost >= 0.75 * dp) out.push_back(c);
  return out;
}

// A clump's boundary particles: each sphere's shells (sphere_points) where the union is no deeper
// than the shell (a point another sphere buries further is inside the stone, not in its layer),
// thinned to half a spacing where two spheres' shells cross.
std::vector<Vec> clump_points(const std::vector<analytic::ClumpSphere>& spheres, double dp) {
  std::vector<Vec> out;
  std::unordered_map<long long, std::vector<int>> cells;
  auto cell_key = [&](long long i, long long j, long long k) {
    return (i * 73856093) ^ (j * 19349663) ^ (k * 83492791);
  };
  const double min_gap = 0.5 * dp;
  for (std::size_t s = 0; s < spheres.size(); ++s) {
    const Vec c{spheres[s].center_m[0], spheres[s].center_m[1], spheres[s].center_m[2]};
    const double r = spheres[s].radius_m;
    for (const Vec& p : sphere_points(c, r, dp)) {
      const double own = r - std::hypot(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
      double deepest = own;
      for (const auto& o : spheres) {
        const auto& q = o.center_m;
        deepest = std::max(deepest, o.radius_m - std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]));
      }
      if (deepest > own + 0.5 * dp) continue;
      const long long ci = std::llround(std::floor(p[0] / min_gap)),
                      cj = std::llround(std::floor(p[1] / min_gap)),
                      ck = std::llround(std::floor(p[2] / min_gap));
      bool crowded = false;
      for (long long i = ci - 1; i <= ci + 1 && !crowded; ++i) {
        for (long long j = cj - 1; j <= cj + 1 && !crowded; ++j) {
          for (long long k = ck - 1; k <= ck + 1 && !crowded; ++k) {
            const auto it = cells.find(cell_key(i, j, k));
            if (it == cells.end()) continue;
            for (int other : it->second) {
              const Vec& q = out[std::size_t(other)];
              if (std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]) < min_gap) crowded = true;
            }
          }
        }
      }
      if (crowded) continue;
      cells[cell_key(ci, cj, ck)].push_back(static_cast<int>(out.size()));
      out.push_back(p);
    }
  }
  return out;
}

// The lattice points of a box at spacing dp (an upper bound of the particles a shape inside it
// gives), as a double: a scene at dp 1e-6 m would overflow any integer count.
double lattice_points(const Vec& lo, const Vec& hi, double dp, int dimension) {
  double n = 1;
  for (int a = 0; a < 3; ++a) {
    if (dimension == 2 && a == 1) continue;
    n *= std::max(0.0, std::round((hi[a] - lo[a]) / dp));
  }
  return n;
}

// The memory the machine offers a run [bytes]: the limit set (set_memory_limit_bytes), else the
// host's available memory (MemAvailable) and, on CUDA, the device's free memory.
double memory_limit_bytes_ = 0;
double available_memory_bytes(Backend backend) {
  if (memory_limit_bytes_ > 0) return memory_limit_bytes_;
  double host = static_cast<double>(::sysconf(_SC_AVPHYS_PAGES)) *
                static_cast<double>(::sysconf(_SC_PAGESIZE));
  std::ifstream meminfo("/proc/meminfo");
  for (std::string key; meminfo >> key;) {
    double kB = 0;
    if (key == "MemAvailable:" && meminfo >> kB) host = 1024 * kB;
  }
  if (backend != Backend::cuda) return host;
  const auto devices = cuda_devices();
  if (devices.empty()) return host;
  return std::min(host, devices.front().memory_GiB * 0x1p30 - gpu_memory_used_bytes());
}

}  // namespace

void set_memory_limit_bytes(double bytes) {
  memory_limit_bytes_ = bytes;
}

void check_scene_fits_memory(const Scene& scene, Backend backend) {
  const double dp = scene.particle_spacing_m;
  double points = 0;
  for (const Wall& wall : scene.walls) {
    Vec lo, hi;
    if (wall.shape.kind == ShapeKind::plane) {
      lo = {scene.domain_min_m[0], scene.domain_min_m[1], scene.domain_min_m[2]};
      hi = {scene.domain_max_m[0], scene.domain_max_m[1], scene.domain_max_m[2]};
      // A plane's layers span the domain across it, `layers` deep along its normal.
      const double across = lattice_points(lo, hi, dp, scene.dimension);
      const double along = std::max({std::abs(wall.shape.normal[0]) * (hi[0] - lo[0]),
                                     std::abs(wall.shape.normal[1]) * (hi[1] - lo[1]),
                                     std::abs(wall.shape.normal[2]) * (hi[2] - lo[2])}) /
                           dp;
      points += across * std::min(1.0, (wall.shape.layers + 1) / std::max(along, 1.0));
    } else {
      bounds(wall.shape, dp, true, &lo, &hi);
      points += lattice_points(lo, hi, dp, scene.dimension);
    }
  }
  for (const Shape& s : scene.fluid) {
    Vec lo, hi;
    bounds(s, dp, false, &lo, &hi);
    points += lattice_points(lo, hi, dp, scene.dimension);
  }
  const double need = points * kBytesPerParticleBound;
  const double have = available_memory_bytes(backend);
  if (need <= have) return;
  const double workable = dp * std::pow(need / have, 1.0 / scene.dimension);
  throw InputError(fmt::format(
      "{}: particle_spacing_m = {:.3g} m asks for up to {:.3g} particles, ~{:.3g} GiB at {:.0f} "
      "kB each, where {:.3g} GiB is available ({}): use dp >= {:.2g} m",
      scene.source, dp, points, need / 0x1p30, kBytesPerParticleBound / 1024, have / 0x1p30,
      memory_limit_bytes_ > 0    ? "the bound --max-memory-GiB sets"
      : backend == Backend::cuda ? "host and GPU memory free now; --max-memory-GiB sets a bound"
                                 : "host memory available now; --max-memory-GiB sets a bound",
      workable));
}

Simulation::Simulation(const Scene& scene, Backend backend) : scene_(scene) {
  validate(scene_);
  const double h = scene_.smoothing_length_m();
  physics_.dimension = scene_.dimension;
  physics_.kernel = WendlandC2<Real>::make(scene_.dimension, h);
  physics_.rho0 = scene_.material.density_kgm3;
  physics_.c0 = scene_.material.sound_speed_ms;
  physics_.tait_gamma = 7;
  physics_.tait_b = physics_.c0 * physics_.c0 * physics_.rho0 / physics_.tait_gamma;
  physics_.eta2 = 0.01 * h * h;
  for (int a = 0; a < 3; ++a) {
    const auto k = static_cast<std::size_t>(a);
    physics_.gravity[a] = scene_.gravity_ms2[k];
    physics_.hydrostatic_gravity[a] = scene_.periodic[k] ? 0.0 : scene_.gravity_ms2[k];
  }
  physics_.density_diffusion = scene_.material.density_diffusion;
  physics_.artificial_viscosity = scene_.material.artificial_viscosity;
  physics_.laminar_viscosity = !scene_.material.inviscid;
  physics_.law = scene_.material.law;
  physics_.extrapolated_wall_pressure = false;
  for (const Wall& w : scene_.walls) {
    physics_.extrapolated_wall_pressure =
        physics_.extrapolated_wall_pressure || scene_.pressure_of(w) == WallPressure::extrapolated;
  }
  if (!scene_.aggregates.empty() && scene_.wall_pressure == WallPressure::extrapolated) {
    physics_.extrapolated_wall_pressure = true;
  }
  if (has_bodies() && scene_.wall_contact) {
    // stages/momentum.hpp: the range and strength of the fluid–wall contact force.
    const double dp = scene_.particle_spacing_m;
    physics_.wall_contact_radius = kWallContactRangeDp * dp;
    physics_.wall_contact_accel = kWallContactStrength * physics_.c0 * physics_.c0 / dp;
  }
  // Each wall is one body, its id its index in scene().walls.
  EngineSetup setup;
  for (std::size_t w = 0; w < scene_.walls.size(); ++w) {
    const Wall& wall = scene_.walls[w];
    any_moving_wall_ = any_moving_wall_ || wall.motion.moves();
    if (wall.remove_when_clear) removable_walls_.push_back(static_cast<int>(w));
    setup.bodies.push_back(body_of(wall, scene_.pressure_of(wall), &setup.motion_table));
  }
  // Each piece of aggregate is a free body after them, moved by the DEM engine (build_dem).
  for (std::size_t k = 0; k < scene_.aggregates.size(); ++k) {
    BodySetup b;
    b.flags = static_cast<std::uint8_t>(
        kBodyMoving | kBodyFree |
        (scene_.wall_pressure == WallPressure::extrapolated ? kBodyExtrapolatedPressure : 0));
    b.motion.kind = MotionKind::free;
    for (int a = 0; a < 3; ++a) {
      b.pose.position_m[a] = scene_.aggregates[k].center_m[static_cast<std::size_t>(a)];
    }
    setup.bodies.push_back(b);
    aggregate_bodies_.push_back(aggregate_body(static_cast<int>(k)));
  }
  check_scene_fits_memory(scene_, backend);
  build_particles();
  choose_viscosity_integration();
  // With implicit viscosity, each free piece's velocity is found in its solve with the paste's.
  if (physics_.implicit_viscosity && physics_.laminar_viscosity) {
    for (std::size_t k = 0; k < scene_.aggregates.size(); ++k) {
      if (scene_.aggregates[k].held) continue;
      setup.bodies[static_cast<std::size_t>(aggregate_body(static_cast<int>(k)))].flags |=
          kBodyCoupled;
      coupled_pieces_.push_back(static_cast<int>(k));
    }
  }
  setup.physics = physics_;
  for (int a = 0; a < 3; ++a) {
    const auto k = static_cast<std::size_t>(a);
    setup.domain.lo[a] = scene_.domain_min_m[k];
    setup.domain.hi[a] = scene_.domain_max_m[k];
    setup.domain.periodic[a] = scene_.periodic[k];
    setup.domain.active[a] = !(scene_.dimension == 2 && a == 1);
  }
  if (scene_.dimension == 2) setup.domain.lo[1] = setup.domain.hi[1] = 0;
  setup.has_walls = has_bodies();
  setup.planar = scene_.dimension == 2;
  setup.cells_per_support = scene_.solver.cells_per_support > 0
                                ? scene_.solver.cells_per_support
                                : default_cells_per_support(backend);
  setup.neighbour_lanes = scene_.solver.neighbour_lanes;
  setup.neighbour_list = scene_.solver.neighbour_list;
  setup.neighbour_skin = scene_.solver.neighbour_skin;
  setup.packed_neighbours = scene_.solver.packed_neighbours;
  setup.store_viscous_coefficients = scene_.solver.store_viscous_coefficients;
  engine_ = backend == Backend::cuda ? make_cuda_engine(setup)
                                     : make_cpu_engine(setup, backend == Backend::cpu_float);
  engine_->upload(particles_);
  if (!scene_.aggregates.empty()) {
    check_aggregate_coupling();
    build_dem(backend);
  }
  build_stages();
}

namespace {

// What a wall is made of for the DEM contacts of aggregate with it: steel (the slump plate and
// cone, a rheometer's cup); its restitution and friction are the aggregate's.
constexpr analytic::ElasticSolid kWallSolid{2e11, 0.3};

}  // namespace

void Simulation::build_dem(Backend backend) {
  DemSetup d;
  // One material per distinct piece material, and its wall counterpart.
  auto material_of = [&](const Aggregate& a, bool wall) {
    DemMaterial m;
    m.name = wall ? "wall" : "aggregate";
    m.solid = wall ? kWallSolid : analytic::ElasticSolid{a.youngs_modulus_Pa, a.poisson_ratio};
    m.restitution = a.restitution;
    m.friction = a.friction;
    m.rolling_friction = a.rolling_friction;
    m.density_kgm3 = a.density_kgm3;
    for (std::size_t k = 0; k < d.materials.size(); ++k) {
      const DemMaterial& o = d.materials[k];
      if (o.name == m.name && o.solid.youngs_modulus_Pa == m.solid.youngs_modulus_Pa &&
          o.solid.poisson_ratio == m.solid.poisson_ratio && o.restitution == m.restitution &&
          o.friction == m.friction && o.rolling_friction == m.rolling_friction &&
          o.density_kgm3 == m.density_kgm3) {
        return static_cast<int>(k);
      }
    }
    d.materials.push_back(m);
    return static_cast<int>(d.materials.size() - 1);
  };
  // Each piece is a body of its clump's spheres (a sphere: one), its principal frame turned to
  // the world by its orientation.
  for (std::size_t k = 0; k < scene_.aggregates.size(); ++k) {
    const Aggregate& a = scene_.aggregates[k];
    const analytic::Clump clump = a.body_clump();
    DemBody b;
    b.mass_kg = a.density_kgm3 * clump.volume_m3;
    for (int i = 0; i < 3; ++i) {
      b.inertia_kgm2[i] = a.density_kgm3 * clump.inertia_m5[std::size_t(i)];
      b.position_m[i] = a.center_m[std::size_t(i)];
      b.velocity_ms[i] = a.held ? 0.0 : a.velocity_ms[std::size_t(i)];
    }
    for (int i = 0; i < 4; ++i) b.orientation[i] = a.orientation[std::size_t(i)];
    b.free = !a.held;
    b.sphere_begin = static_cast<int>(d.spheres.size());
    b.sphere_count = static_cast<int>(clump.spheres.size());
    const int material = material_of(a, false);
    for (const auto& sp : clump.spheres) {
      DemSphere sphere;
      sphere.body = static_cast<int>(k);
      sphere.radius_m = sp.radius_m;
      for (int i = 0; i < 3; ++i) sphere.offset_m[i] = sp.center_m[std::size_t(i)];
      sphere.material = material;
      d.spheres.push_back(sphere);
    }
    d.bodies.push_back(b);
  }
  // Every wall but a turning one (the vane's blades meet the pieces through the paste) is a DEM
  // wall at its shape's nominal surface, moved with its body (update_dem_walls).
  const int wall_material = material_of(scene_.aggregates.front(), true);
  for (std::size_t k = 0; k < scene_.walls.size(); ++k) {
    const Wall& w = scene_.walls[k];
    if (w.motion.kind == MotionKind::rotate || w.shape.kind == ShapeKind::vane) continue;
    const Shape& sh = w.shape;
    DemWall dw;
    dw.material = wall_material;
    for (int a = 0; a < 3; ++a) {
      const auto i = std::size_t(a);
      dw.point_m[a] = sh.kind == ShapeKind::plane ? sh.point_m[i] : sh.center_m[i];
      dw.normal[a] = sh.normal[i];
      dw.min_m[a] = sh.min_m[i];
      dw.max_m[a] = sh.max_m[i];
    }
    dw.kind = sh.kind == ShapeKind::plane  ? DemWallKind::plane
              : sh.kind == ShapeKind::box  ? DemWallKind::box
              : sh.kind == ShapeKind::disc ? DemWallKind::disc
                                           : DemWallKind::revolution;
    dw.z_min_m = sh.z_min_m;
    dw.z_max_m = sh.z_max_m;
    dw.radius_bottom_m = sh.radius_bottom_m;
    dw.radius_top_m = sh.radius_top_m;
    d.walls.push_back(dw);
    dem_wall_of_.push_back(static_cast<int>(k));
    dem_walls_move_ = dem_walls_move_ || w.motion.moves() || w.remove_when_clear;
  }
  dem_walls_ = d.walls;
  for (int a = 0; a < 3; ++a) {
    d.gravity_ms2[a] = scene_.gravity_ms2[std::size_t(a)];
    d.domain_min_m[a] = scene_.domain_min_m[std::size_t(a)];
    d.domain_max_m[a] = scene_.domain_max_m[std::size_t(a)];
  }
  d.rayleigh_fraction = scene_.solver.dem_rayleigh_fraction;
  dem_ = make_dem_engine(d, backend == Backend::cuda ? Backend::cuda : Backend::cpu);
  body_frames_at_start_ = body_frames();
  aggregate_poses_ = dem_->bodies();
  aggregate_start_poses_ = aggregate_poses_;
  aggregate_loads_.assign(6 * aggregate_poses_.size(), 0.0);
  aggregate_viscous_loads_.assign(6 * aggregate_poses_.size(), 0.0);
  aggregate_viscous_change_.assign(6 * aggregate_poses_.size(), 0.0);
}

void Simulation::check_aggregate_coupling() const {
  // With explicit viscosity a piece moves with the paste's load of the step before, so the
  // paste's viscous grip on it, ~6πηR (Stokes) against its mass, must not turn it round within a
  // step: 6πηR·dt/m < 1, with η the paste's at rest (a yield-stress paste's plateau) and dt the
  // acoustic step. With implicit viscosity the pieces are in its solve, stable at any grip.
  if (!physics_.laminar_viscosity || physics_.implicit_viscosity) return;
  const double eta_Pas = analytic::apparent_viscosity(physics_.law, 0.0);
  const double dt_s = scene_.cfl * physics_.kernel.h / physics_.c0;
  for (std::size_t k = 0; k < scene_.aggregates.size(); ++k) {
    const Aggregate& a = scene_.aggregates[k];
    if (a.held) continue;
    // A clump's grip as its volume's sphere's.
    const double volume_m3 = a.volume_m3();
    const double mass_kg = a.density_kgm3 * volume_m3;
    const double radius_m = std::cbrt(3 * volume_m3 / (4 * std::numbers::pi));
    const double grip = 6 * std::numbers::pi * eta_Pas * radius_m * dt_s / mass_kg;
    if (grip > 1) {
      throw InputError(fmt::format(
          "aggregate[{}] ('{}'): the paste's viscosity at rest ({:.3g} Pa·s) grips it over a "
          "step {:.3g} times harder than its inertia can follow explicitly (6πηR·dt/m, stable "
          "below 1). Pieces in a stiff or yield-stress paste need the implicit coupling: set "
          "[solver] viscosity_integration = \"implicit\" (or \"auto\"), which solves the "
          "pieces' velocities with the paste's (docs/dem.md)",
          k, a.name, eta_Pas, grip));
    }
  }
}

void Simulation::update_aggregate_loads() {
  // The forces pass left the paste's accelerations; the wall-force pass turns them into each body
  // particle's load (the exact reaction for free bodies, stages/wall_force.hpp).
  engine_->wall_forces();
  const auto loads = engine_->body_loads(body_frames());
  // With explicit viscosity the pair terms' reaction misses the spin torque −η K Ω
  // (stages/implicit_viscosity.hpp, spin_drag_Nms); the coupled solve adds it itself.
  std::vector<double> eta;
  if (physics_.laminar_viscosity && !coupled_aggregates()) eta = engine_->surface_viscosities();
  for (std::size_t k = 0; k < aggregate_bodies_.size(); ++k) {
    const auto body = static_cast<std::size_t>(aggregate_bodies_[k]);
    const BodyLoad& l = loads[body];
    const double drag =
        eta.empty() ? 0.0
                    : spin_drag_Nms(eta[body], body_spin_drag_m3(scene_.aggregates[k].volume_m3()));
    for (int a = 0; a < 3; ++a) {
      aggregate_loads_[6 * k + std::size_t(a)] = l.force_N[a];
      aggregate_loads_[6 * k + 3 + std::size_t(a)] =
          l.torque_Nm[a] - drag * aggregate_poses_[k].angular_velocity_rads[a];
    }
  }
  host_stale_ = true;
}

void Simulation::update_dem_walls() {
  if (!dem_walls_move_) return;
  const std::vector<BodyPose> poses = engine_->body_poses();
  const std::vector<LoadFrame> start = body_frames_at_start_;
  for (std::size_t k = 0; k < dem_walls_.size(); ++k) {
    const auto w = static_cast<std::size_t>(dem_wall_of_[k]);
    for (int a = 0; a < 3; ++a) {
      dem_walls_[k].offset_m[a] = poses[w].position_m[a] - start[w].point_m[a];
      dem_walls_[k].velocity_ms[a] = poses[w].velocity_ms[a];
    }
    dem_walls_[k].active =
        std::find(removed_walls_.begin(), removed_walls_.end(), int(w)) == removed_walls_.end();
  }
  dem_->set_walls(dem_walls_);
}

void Simulation::advance_aggregates(double duration_s, bool with_viscous) {
  update_dem_walls();
  std::vector<double> loads = aggregate_loads_;
  if (with_viscous && !aggregate_viscous_loads_.empty()) {
    for (std::size_t i = 0; i < loads.size(); ++i) loads[i] += aggregate_viscous_loads_[i];
  }
  dem_sub_steps_ += dem_->advance(duration_s, loads);
}

std::vector<CoupledBody> Simulation::coupled_bodies() const {
  const std::vector<DemBody> after = dem_->bodies();
  std::vector<CoupledBody> out;
  for (int k : coupled_pieces_) {
    const auto piece = static_cast<std::size_t>(k);
    const DemBody& u = after[piece];
    const DemBody& here = aggregate_poses_[piece];  // where the particles are (mid-step)
    CoupledBody c;
    c.body = aggregate_body(k);
    c.spin_drag_m3 = body_spin_drag_m3(scene_.aggregates[piece].volume_m3());
    c.mass = analytic::world_rigid_mass(u.mass_kg, u.inertia_kgm2, here.orientation);
    for (int a = 0; a < 3; ++a) {
      c.centre_m[a] = here.position_m[a];
      c.velocity[a] = u.velocity_ms[a];
      c.velocity[3 + a] = u.angular_velocity_rads[a];
    }
    // The first iterate: U* plus the last step's viscous change (the paste's own warm start).
    const double* change = aggregate_viscous_change_.data() + 6 * piece;
    for (int a = 0; a < 6; ++a) c.start[a] = c.velocity[a] + change[a];
    out.push_back(c);
  }
  return out;
}

void Simulation::kick_aggregates(const std::vector<CoupledBody>& rows,
                                 const std::vector<double>& velocities, double dt_s) {
  std::vector<double> change(6 * aggregate_poses_.size(), 0.0);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const auto piece = static_cast<std::size_t>(coupled_pieces_[r]);
    double dv[6], momentum[6];
    for (int a = 0; a < 6; ++a) dv[a] = velocities[6 * r + std::size_t(a)] - rows[r].velocity[a];
    analytic::rigid_mass_times(rows[r].mass, dv, momentum);
    for (int a = 0; a < 6; ++a) {
      change[6 * piece + std::size_t(a)] = dv[a];
      aggregate_viscous_loads_[6 * piece + std::size_t(a)] = momentum[a] / dt_s;
    }
  }
  aggregate_viscous_change_ = change;
  // The pose sees the impulse for half the step, as the paste's drift sees its new velocity.
  dem_->kick(change, 0.5 * dt_s);
}

void Simulation::place_aggregates(double duration_s) {
  const std::vector<DemBody> after = dem_->bodies();
  std::vector<BodyStep> steps(after.size());
  for (std::size_t k = 0; k < after.size(); ++k) {
    const DemBody& from = aggregate_poses_[k];
    const DemBody& to = after[k];
    BodyStep& st = steps[k];
    st.kind = MotionKind::free;
    // The turn from the pose the particles have to the new one: q_to q_from⁻¹ as an axis and angle.
    const double inverse[4] = {from.orientation[0], -from.orientation[1], -from.orientation[2],
                               -from.orientation[3]};
    double turn[4];
    quaternion_multiply(to.orientation, inverse, turn);
    if (turn[0] < 0) {
      for (double& c : turn) c = -c;
    }
    const double sine = std::sqrt(turn[1] * turn[1] + turn[2] * turn[2] + turn[3] * turn[3]);
    st.angle_rad = 2 * std::atan2(sine, turn[0]);
    for (int a = 0; a < 3; ++a) {
      st.axis[a] = sine > 0 ? turn[a + 1] / sine : (a == 2 ? 1.0 : 0.0);
      st.axis_point_m[a] = from.position_m[a];
      st.displacement_m[a] = to.position_m[a] - from.position_m[a];
      st.velocity_ms[a] = to.velocity_ms[a];
      st.spin_rads[a] = to.angular_velocity_rads[a];
      // The acceleration over the duration, from the step's start (the predictor's half step
      // and the corrector's whole one both start there).
      const DemBody& start = aggregate_start_poses_[k];
      st.acceleration_ms2[a] = (to.velocity_ms[a] - start.velocity_ms[a]) / duration_s;
      st.spin_acceleration_rads2[a] =
          (to.angular_velocity_rads[a] - start.angular_velocity_rads[a]) / duration_s;
    }
  }
  engine_->move_free_bodies(aggregate_bodies_, steps);
  aggregate_poses_ = after;
}

ParticleArrays<Real>& Simulation::particles() {
  if (host_stale_) {
    engine_->download(&particles_);
    host_stale_ = false;
  }
  host_dirty_ = true;
  return particles_;
}

const ParticleArrays<Real>& Simulation::snapshot() {
  if (host_stale_) {
    // A Newtonian run has no strain-rate pass in its step; the frames still show γ̇.
    if (physics_.laminar_viscosity && law_is_newtonian()) engine_->rheology();
    engine_->download(&particles_);
    host_stale_ = false;
  }
  return particles_;
}

std::vector<LoadFrame> Simulation::body_frames() const {
  std::vector<LoadFrame> frames(scene_.walls.size() + scene_.aggregates.size());
  // A piece of aggregate's loads are about its centre of mass where its particles are.
  for (std::size_t k = 0; k < aggregate_poses_.size(); ++k) {
    for (int a = 0; a < 3; ++a) {
      frames[scene_.walls.size() + k].point_m[a] = aggregate_poses_[k].position_m[a];
    }
  }
  for (std::size_t w = 0; w < scene_.walls.size(); ++w) {
    const Vec point = reference_point(scene_.walls[w]);
    const Motion& m = scene_.walls[w].motion;
    for (int a = 0; a < 3; ++a) {
      const auto k = static_cast<std::size_t>(a);
      frames[w].point_m[a] = point[k];
      frames[w].axis[a] = m.kind == MotionKind::rotate ? m.axis[k] : (a == 2 ? 1.0 : 0.0);
    }
  }
  return frames;
}

std::vector<BodyLoad> Simulation::measure_body_loads(const std::vector<LoadFrame>& frames) {
  sync_to_engine();
  if (!loads_current_) {
    if (!forces_current_ || !neighbours_built_) {
      // No neighbour data for the present state yet (before the first step, after an upload, a
      // removal or a restore): a force evaluation of the present state, as the next step would
      // start with (after a restore, the forces it carried to rounding).
      interact();
      forces_current_ = true;
    }
    // The pressures of the present densities: the step's were those of its mid-step state. The
    // next step computes its own again before its forces pass.
    engine_->equation_of_state();
    if (physics_.extrapolated_wall_pressure) engine_->wall_pressure();
    engine_->wall_forces();
    host_stale_ = true;
    loads_current_ = true;  // until the state changes: other frames need only the reduction
  }
  const std::vector<LoadFrame> used = frames.empty() ? body_frames() : frames;
  std::vector<BodyLoad> loads = engine_->body_loads(used);
  // A coupled piece's viscous load is the implicit solve's (over the last step), not the
  // particles': added about the frame's point.
  for (int k : coupled_pieces_) {
    const auto piece = static_cast<std::size_t>(k);
    BodyLoad& l = loads[static_cast<std::size_t>(aggregate_body(k))];
    const double* v = aggregate_viscous_loads_.data() + 6 * piece;
    const LoadFrame& f = used[static_cast<std::size_t>(aggregate_body(k))];
    double arm[3];
    for (int a = 0; a < 3; ++a) arm[a] = aggregate_poses_[piece].position_m[a] - f.point_m[a];
    const double moment[3] = {arm[1] * v[2] - arm[2] * v[1], arm[2] * v[0] - arm[0] * v[2],
                              arm[0] * v[1] - arm[1] * v[0]};
    for (int a = 0; a < 3; ++a) {
      l.force_N[a] += v[a];
      l.torque_Nm[a] += v[3 + a] + moment[a];
    }
  }
  return loads;
}

// What a checkpoint keeps of the pieces besides the DEM's state, as members and as the
// checkpoint's fields in the same order.
auto Simulation::aggregate_state() {
  return std::tie(aggregate_poses_, aggregate_loads_, aggregate_viscous_loads_,
                  aggregate_viscous_change_, coupled_pieces_, removed_walls_, dem_sub_steps_,
                  departed_aggregates_);
}
template <class Aggregate>
auto aggregate_carry(Aggregate& g) {
  return std::tie(g.poses, g.loads, g.viscous_loads, g.viscous_change, g.coupled_pieces,
                  g.removed_walls, g.dem_sub_steps, g.departed);
}

Checkpoint Simulation::checkpoint() {
  Checkpoint c;
  if (dem_) {
    c.aggregate.dem = dem_->state();
    aggregate_carry(c.aggregate) = aggregate_state();
  }
  c.time_s = time_s_;
  c.steps = steps_;
  c.force_evaluations = force_evaluations_;
  c.removed_particles = removed_;
  c.forces_current = forces_current_;
  c.removable_walls = removable_walls_;
  c.wall_events = wall_events_;
  c.particles = snapshot();
  c.engine = engine_->carry();
  engine_->forget_neighbour_list();
  return c;
}

void Simulation::restore(const Checkpoint& c) {
  const std::size_t bodies = scene_.walls.size() + scene_.aggregates.size();
  if (c.engine.body_poses.size() != bodies || c.engine.body_steps.size() != bodies) {
    throw InputError(fmt::format("the checkpoint holds {} bodies, the scene {}",
                                 c.engine.body_poses.size(), bodies));
  }
  const Checkpoint::Aggregate& g = c.aggregate;
  if (g.poses.size() != aggregate_poses_.size() || g.loads.size() != aggregate_loads_.size() ||
      g.viscous_loads.size() != aggregate_viscous_loads_.size() ||
      g.viscous_change.size() != aggregate_viscous_change_.size()) {
    throw InputError(fmt::format("the checkpoint holds {} aggregate pieces, the scene {}",
                                 g.poses.size(), aggregate_poses_.size()));
  }
  if (dem_) {
    dem_->resume(g.dem);
    aggregate_state() = aggregate_carry(g);
    aggregate_start_poses_ = aggregate_poses_;
  }
  particles_ = c.particles;
  engine_->resume(particles_, c.engine);
  host_dirty_ = host_stale_ = false;
  state_valid_ = loads_current_ = neighbours_built_ = false;
  forces_current_ = c.forces_current;
  time_s_ = c.time_s;
  steps_ = c.steps;
  force_evaluations_ = c.force_evaluations;
  removed_ = c.removed_particles;
  removable_walls_ = c.removable_walls;
  wall_events_ = c.wall_events;
  failure_.clear();
}

void Simulation::sync_to_engine() {
  if (!host_dirty_) return;
  engine_->upload(particles_);
  host_dirty_ = false;
  state_valid_ = false;
  forces_current_ = false;
  loads_current_ = false;
}

const StateCheck& Simulation::current_state() {
  sync_to_engine();
  if (!state_valid_) {
    state_ = engine_->check_state();
    state_valid_ = true;
  }
  return state_;
}

void Simulation::choose_viscosity_integration() {
  if (!physics_.laminar_viscosity) {
    viscosity_choice_ = "none (inviscid)";
    return;
  }
  // The explicit limit at the law's plateau viscosity (γ̇ → 0) against the acoustic limit.
  const double h = physics_.kernel.h;
  const double eta_plateau = analytic::apparent_viscosity(physics_.law, 0.0);
  const double dt_viscous = 0.125 * h * h * physics_.rho0 / eta_plateau;
  const double dt_acoustic = scene_.cfl * h / physics_.c0;
  const double ratio = dt_acoustic / dt_viscous;
  // Explicit viscosity needs up to `ratio` times the steps. With the CG's warm start and floor an
  // implicit step of a slow paste costs about one explicit step (1 Picard, ~0.5 CG), so implicit
  // pays from a ratio of about 2: on the slump scene at dp 40 mm (CPU, 2 cores) it
  // was 2.3× faster at a ratio of 3, 4.1× at 6 and 10× at 12.6 (Herschel–Bulkley n = 2.5), with
  // the slump and spread of the explicit run to 0.2 mm (docs/solver.md, "Implicit viscosity").
  constexpr double kImplicitWhenRatioAbove = 2.0;
  switch (scene_.solver.viscosity_integration) {
    case ViscosityIntegration::explicit_euler:
      physics_.implicit_viscosity = false;
      viscosity_choice_ =
          fmt::format("explicit (as the scene asks; acoustic/viscous dt = {:.3g})", ratio);
      break;
    case ViscosityIntegration::implicit:
      physics_.implicit_viscosity = true;
      viscosity_choice_ =
          fmt::format("implicit (as the scene asks; acoustic/viscous dt = {:.3g})", ratio);
      break;
    case ViscosityIntegration::automatic:
      physics_.implicit_viscosity = ratio > kImplicitWhenRatioAbove;
      // Say "below" or "above" as it is: a ratio of 0.02 "below" reads as the wrong way round.
      viscosity_choice_ = fmt::format(
          "{} (auto: at the plateau viscosity {:.4g} Pa·s the explicit viscous limit {:.3g} s is "
          "{:.3g}x {} the acoustic {:.3g} s; implicit when more than {:.0f}x below)",
          physics_.implicit_viscosity ? "implicit" : "explicit", eta_plateau, dt_viscous,
          ratio >= 1 ? ratio : 1 / ratio, ratio >= 1 ? "below" : "above", dt_acoustic,
          kImplicitWhenRatioAbove);
      break;
  }
}

void Simulation::build_particles() {
  const double dp = scene_.particle_spacing_m;
  const double volume = std::pow(dp, scene_.dimension);
  const double rho0 = physics_.rho0;
  // Walls first, so fluid lattice points inside a wall are left out.
  std::vector<Vec> wall_points;
  std::vector<int> wall_of;
  for (std::size_t w = 0; w < scene_.walls.size(); ++w) {
    const Shape& s = scene_.walls[w].shape;
    Vec lo, hi;
    if (s.kind == ShapeKind::vane || s.rings) {
      for (const Vec& p : s.rings ? ring_points(s, dp) : vane_points(s, dp)) {
        wall_points.push_back(p);
        wall_of.push_back(static_cast<int>(w));
      }
      continue;
    }
    if (s.kind == ShapeKind::plane) {
      // A plane spans the domain; its lattice is aligned with the plane's point.
      for (int a = 0; a < 3; ++a) {
        const double span = scene_.domain_max_m[a] - scene_.domain_min_m[a];
        const double cells = std::ceil((s.point_m[a] - scene_.domain_min_m[a]) / dp);
        lo[a] = s.point_m[a] - cells * dp;
        hi[a] = lo[a] + std::ceil(span / dp + 1) * dp;
      }
    } else {
      bounds(s, dp, true, &lo, &hi);
    }
    lattice(lo, hi, dp, scene_.dimension, [&](const Vec& p) {
      if (inside_wall(p, s, scene_.dimension, dp)) {
        wall_points.push_back(p);
        wall_of.push_back(static_cast<int>(w));
      }
    });
  }
  // Each piece of aggregate: its boundary particles on shells (sphere_points), and no paste
  // within half a spacing outside it. A clump's sphere under 0.75 spacings of radius has no
  // particles (its shell would lie within a quarter spacing of its centre): the paste is kept out
  // only where particles hold it, so such a sphere (a rounded corner's) is the DEM's alone, and no
  // empty pocket opens in the paste around it.
  const int first_piece = static_cast<int>(wall_points.size());
  std::vector<analytic::ClumpSphere> piece_spheres;
  for (std::size_t k = 0; k < scene_.aggregates.size(); ++k) {
    const Aggregate& a = scene_.aggregates[k];
    const auto spheres = a.world_spheres();
    for (const Vec& p : spheres.size() == 1 ? sphere_points(a.center_m, a.radius_m, dp)
                                            : clump_points(spheres, dp)) {
      wall_points.push_back(p);
      wall_of.push_back(aggregate_body(static_cast<int>(k)));
    }
    for (const auto& sp : spheres) {
      if (sp.radius_m >= 0.75 * dp) piece_spheres.push_back(sp);
    }
  }
  auto inside_aggregate = [&](const Vec& p) {
    for (const auto& sp : piece_spheres) {
      const auto& c = sp.center_m;
      if (std::hypot(p[0] - c[0], p[1] - c[1], p[2] - c[2]) < sp.radius_m + 0.5 * dp) return true;
    }
    return false;
  };
  std::vector<Vec> fluid_points;
  double fluid_top = -std::numeric_limits<double>::infinity();
  for (const Shape& s : scene_.fluid) {
    Vec lo, hi;
    bounds(s, dp, false, &lo, &hi);
    lattice(lo, hi, dp, scene_.dimension, [&](const Vec& p) {
      if (!inside_solid(p, s, scene_.dimension)) return;
      for (const Wall& w : scene_.walls) {
        if (inside_wall(p, w.shape, scene_.dimension, dp)) return;
      }
      if (inside_aggregate(p)) return;
      fluid_points.push_back(p);
      fluid_top = std::max(fluid_top, p[2] + 0.5 * dp);
    });
  }
  // Hydrostatic initial density under gravity along −z (Tait inverted), so a column starts at
  // rest instead of ringing: ρ = ρ0 (1 + ρ0 g d / b)^{1/γ}.
  const double g = -scene_.gravity_ms2[2];
  auto density_at = [&](double z) {
    const double depth = std::max(0.0, fluid_top - z);
    if (!(g > 0)) return rho0;
    return rho0 * std::pow(1.0 + rho0 * g * depth / physics_.tait_b, 1.0 / physics_.tait_gamma);
  };
  for (std::size_t k = 0; k < wall_points.size(); ++k) {
    const Vec& p = wall_points[k];
    particles_.add(ParticleKind::boundary, {p[0], p[1], p[2]}, density_at(p[2]), rho0 * volume,
                   wall_of[k]);
    if (static_cast<int>(k) >= first_piece) {  // a piece starts at its own velocity
      const auto& v = scene_.aggregates[std::size_t(wall_of[k] - aggregate_body(0))].velocity_ms;
      const int i = particles_.size() - 1;
      particles_.vx[i] = v[0];
      particles_.vy[i] = v[1];
      particles_.vz[i] = v[2];
    }
  }
  // Optional jitter: a fixed-seed SplitMix64 stream, so a run is reproducible.
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  auto uniform = [&state] {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;  // [0, 1)
  };
  const double jitter = scene_.position_jitter * dp;
  for (Vec p : fluid_points) {
    if (jitter > 0) {
      for (int a = 0; a < 3; ++a) {
        if (scene_.dimension == 2 && a == 1) continue;  // 2-D scenes are the x–z plane
        p[a] += jitter * (2 * uniform() - 1);
      }
    }
    particles_.add(ParticleKind::fluid, {p[0], p[1], p[2]}, density_at(p[2]), rho0 * volume);
  }
  if (fluid_points.empty()) throw InputError("the fluid regions hold no particle at this spacing");
  const double eta0 =
      physics_.laminar_viscosity ? analytic::apparent_viscosity(physics_.law, 0.0) : 0.0;
  for (int i = 0; i < particles_.size(); ++i) particles_.eta[i] = eta0;
}

void Simulation::build_stages() {
  // Each stage is built only when the scene calls for it (DEVELOPERS.md: no pass for an effect
  // the scene does not have).
  Engine* e = engine_.get();
  stages_.push_back({scene_.solver.neighbour_list
                         ? "neighbour-search (cell list, sorted; neighbour list)"
                         : "neighbour-search (cell list, sorted)",
                     [e] { e->neighbour_search(); }});
  stages_.push_back({"equation-of-state (Tait)", [e] { e->equation_of_state(); }});
  if (physics_.extrapolated_wall_pressure) {
    stages_.push_back(
        {"wall pressure (extrapolated from the fluid, Adami 2012)", [e] { e->wall_pressure(); }});
  }
  // Explicit viscosity: ghost velocities and η before the forces. Implicit: inside the solve.
  if (physics_.laminar_viscosity && !physics_.implicit_viscosity) {
    if (has_bodies()) {
      stages_.push_back({"no-slip walls (Adami 2012 ghost velocity)", [e] { e->no_slip(); }});
    }
    // A Newtonian η is the constant set with the particles: no strain-rate pass in the step
    // (γ̇ for the output frames is computed when they are written: Simulation::snapshot).
    if (!law_is_newtonian()) {
      stages_.push_back({fmt::format("rheology ({})", analytic::to_string(physics_.law.kind)),
                         [e] { e->rheology(); }});
    }
  }
  // Continuity and momentum share their neighbour pass (stages/forces.hpp).
  std::string forces = physics_.density_diffusion > 0
                           ? "continuity + density diffusion (Fourtakas 2019)"
                           : "continuity";
  forces += " and momentum (pressure";
  const bool gravity =
      scene_.gravity_ms2[0] != 0 || scene_.gravity_ms2[1] != 0 || scene_.gravity_ms2[2] != 0;
  if (gravity) forces += ", body force";
  if (physics_.laminar_viscosity && !physics_.implicit_viscosity) forces += ", laminar viscosity";
  if (physics_.artificial_viscosity > 0) forces += ", artificial viscosity";
  if (physics_.wall_contact_radius > 0) forces += ", wall contact";
  forces += "), one neighbour pass";
  stages_.push_back({forces, [e] { e->continuity_and_momentum(); }});
  for (const auto& st : stages_) stage_names_.push_back(st.name);
  if (physics_.implicit_viscosity) {
    stage_names_.push_back(
        fmt::format("implicit viscosity ({}{}Picard + Jacobi-PCG, Weiler 2018)",
                    has_bodies() ? "no-slip walls, " : "",
                    law_is_newtonian()
                        ? ""
                        : fmt::format("rheology ({}), ", analytic::to_string(physics_.law.kind))));
  }
  if (any_moving_wall_) stage_names_.push_back("wall-motion (prescribed)");
  if (dem_) {
    stage_names_.push_back(fmt::format(
        "aggregate ({} rigid spheres: the paste's loads, Hertz contacts with each other and {} "
        "walls, Newton–Euler in DEM sub-steps of at most {:.3g} s)",
        scene_.aggregates.size(), dem_walls_.size(), dem_->sub_step_s()));
  }
  if (!removable_walls_.empty()) stage_names_.push_back("wall-removal (once clear of the fluid)");
  if (scene_.periodic[0] || scene_.periodic[1] || scene_.periodic[2]) {
    stage_names_.push_back("periodic-wrap");
  }
  stage_names_.push_back(scene_.solver.force_evaluations_per_step == 1
                             ? "symplectic-integration (variable dt, one force evaluation per "
                               "step: the predictor reuses the last mid-step forces)"
                             : "symplectic-integration (variable dt)");
}

template <class Fn>
void Simulation::timed(const char* phase, Fn&& fn) {
  if (!profiling_) {
    fn();
    return;
  }
  engine_->synchronize();
  const auto start = std::chrono::steady_clock::now();
  fn();
  engine_->synchronize();
  phase_s_[phase] +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Simulation::interact() {
  for (const Stage& s : stages_) timed(s.name.c_str(), s.run);
  ++force_evaluations_;
  neighbours_built_ = true;
}

void Simulation::remove_clear_walls() {
  const double top = engine_->fluid_top_m();
  for (auto it = removable_walls_.begin(); it != removable_walls_.end();) {
    if (engine_->body_bottom_m(*it) > top + physics_.kernel.support()) {
      const int count = engine_->remove_body(*it);
      removed_walls_.push_back(*it);
      forces_current_ = false;  // the removal re-sorted the particles
      wall_events_.push_back(
          fmt::format("t = {:.4g} s: wall '{}' ({} particles) is clear of the "
                      "fluid and leaves the computation",
                      time_s_, scene_.walls[static_cast<std::size_t>(*it)].name, count));
      it = removable_walls_.erase(it);
    } else {
      ++it;
    }
  }
}

void Simulation::remove_departed_aggregates() {
  // A piece wholly outside the domain across a face that is not periodic has left it, as paste
  // leaving there does (wrap_and_remove): its particles and its DEM body leave the computation.
  for (std::size_t k = 0; k < aggregate_poses_.size(); ++k) {
    DemBody& pose = aggregate_poses_[k];
    if (!pose.present) continue;
    const double r = scene_.aggregates[k].radius_m;
    bool outside = false;
    for (std::size_t a = 0; a < 3; ++a) {
      const double c = pose.position_m[a];
      outside = outside || (!scene_.periodic[a] &&
                            (c - r > scene_.domain_max_m[a] || c + r < scene_.domain_min_m[a]));
    }
    if (!outside) continue;
    const int piece = static_cast<int>(k);
    const int count = engine_->remove_body(aggregate_body(piece));
    dem_->retire(piece);
    pose.present = pose.free = false;
    for (int a = 0; a < 3; ++a) pose.velocity_ms[a] = pose.angular_velocity_rads[a] = 0;
    aggregate_start_poses_[k] = pose;
    for (std::size_t a = 0; a < 6; ++a) {
      aggregate_loads_[6 * k + a] = aggregate_viscous_loads_[6 * k + a] =
          aggregate_viscous_change_[6 * k + a] = 0;
    }
    std::erase(coupled_pieces_, piece);
    ++departed_aggregates_;
    if (count > 0) forces_current_ = false;  // the removal re-sorted the particles
  }
}

void Simulation::wrap_and_remove() {
  const int removed = engine_->wrap_and_remove();
  // A removal compacts the particles (a re-sort), and the forces are not carried along.
  if (removed > 0) forces_current_ = false;
  removed_ += removed;
}

bool Simulation::check_state() {
  state_ = engine_->check_state();
  state_valid_ = true;
  // A piece's particles move rigidly about its centre without the periodic wrap's image: one
  // reaching a periodic boundary would be torn apart, so the run stops there and says so.
  for (std::size_t k = 0; k < aggregate_poses_.size(); ++k) {
    if (!aggregate_poses_[k].present) continue;
    for (int a = 0; a < 3; ++a) {
      const auto axis = static_cast<std::size_t>(a);
      if (!scene_.periodic[axis]) continue;
      const double c = aggregate_poses_[k].position_m[a], r = scene_.aggregates[k].radius_m;
      if (c - r >= scene_.domain_min_m[axis] && c + r <= scene_.domain_max_m[axis]) continue;
      failure_ = fmt::format(
          "step {}, t = {:.6g} s: aggregate[{}] ('{}') reaches the periodic boundary along {}; "
          "pieces cannot cross a periodic boundary yet (enlarge the domain along it)",
          steps_, time_s_, k, scene_.aggregates[k].name, "xyz"[a]);
      return false;
    }
  }
  // A runaway: faster than the sound speed, which a weakly compressible model cannot represent.
  const double limit = 1.0 * physics_.c0;
  if (state_.finite && state_.max_speed_ms <= limit) return true;
  // Rare path: find the particle on the host for the message.
  engine_->download(&particles_);
  const auto& P = particles_;
  for (int i = 0; i < P.size(); ++i) {
    if (P.kind[i] != std::uint8_t(ParticleKind::fluid)) continue;
    const double values[] = {P.x[i], P.y[i], P.z[i], P.vx[i], P.vy[i], P.vz[i], P.rho[i]};
    const char* names[] = {"x", "y", "z", "vx", "vy", "vz", "density"};
    for (int k = 0; k < 7; ++k) {
      if (!std::isfinite(values[k])) {
        failure_ = fmt::format("step {}, t = {:.6g} s: particle {} has {} = {}", steps_, time_s_, i,
                               names[k], values[k]);
        return false;
      }
    }
    const double speed = std::sqrt(P.vx[i] * P.vx[i] + P.vy[i] * P.vy[i] + P.vz[i] * P.vz[i]);
    if (speed > limit) {
      failure_ = fmt::format(
          "step {}, t = {:.6g} s: particle {} at ({:.4g}, {:.4g}, {:.4g}) runs away: speed "
          "{:.4g} m/s exceeds the sound speed {:.4g} m/s (raise sound_speed_ms or lower the time "
          "step with cfl)",
          steps_, time_s_, i, P.x[i], P.y[i], P.z[i], speed, physics_.c0);
      return false;
    }
  }
  failure_ = fmt::format("step {}, t = {:.6g} s: non-finite or runaway state", steps_, time_s_);
  return false;
}

StepInfo Simulation::step() {
  sync_to_engine();
  host_stale_ = true;
  state_valid_ = false;
  loads_current_ = false;
  Engine& E = *engine_;
  // Predictor forces at the start of the step; they also set dt. With one evaluation per step
  // the predictor takes the last step's mid-step forces instead (F^{n−½} for F^n: the half-step
  // velocity is off by O(dt²), which the corrector's F^{n+½} sees only through v^{n+½}, so the
  // step stays second order; DualSPHysics' symplectic scheme evaluates twice).
  if (scene_.solver.force_evaluations_per_step != 1 || !forces_current_) {
    interact();
    if (dem_) timed("aggregate loads", [&] { update_aggregate_loads(); });
  }
  forces_current_ = false;
  const double h = physics_.kernel.h;
  StepMaxima maxima;
  timed("time-step reduction", [&] { maxima = E.step_maxima(); });
  // DualSPHysics' limits: force √(h/|a|), acoustic h/(c0 + max|h v·x/(r²+η²)|), and for explicit
  // viscosity 0.125 h² ρ0/η_max (the diffusion limit), all times the CFL number.
  StepInfo info;
  const double dt_force = maxima.accel_ms2 > 0 ? std::sqrt(h / maxima.accel_ms2)
                                               : std::numeric_limits<double>::infinity();
  const double dt_acoustic = h / (physics_.c0 + maxima.signal);
  const double dt_viscous =
      physics_.laminar_viscosity && !physics_.implicit_viscosity && maxima.eta_Pas > 0
          ? 0.125 * h * h * physics_.rho0 / maxima.eta_Pas / scene_.cfl
          : std::numeric_limits<double>::infinity();
  double dt = std::min({dt_force, dt_acoustic, dt_viscous});
  info.limit = dt == dt_viscous ? "viscous" : dt == dt_force ? "force" : "acoustic";
  dt *= scene_.cfl;
  if (dt > scene_.max_dt_s) {
    dt = scene_.max_dt_s;
    info.limit = "max_dt";
  }
  dt = std::min(dt, scene_.end_time_s - time_s_ + 1e-15);
  info.dt_s = dt;

  // Symplectic (DualSPHysics): the predictor moves half a step with the start-of-step forces,
  // the corrector evaluates forces there and completes the step from the saved start state.
  const double half = 0.5 * dt;
  timed("integration", [&] {
    E.save_step_start();
    E.predictor(half);
    engine_->move_bodies(time_s_, half);
  });
  if (dem_) {
    // The pieces to mid-step with the start-of-step loads (the paste's predictor), from a state
    // the corrector returns to.
    timed("aggregate DEM", [&] {
      dem_->save_state();
      aggregate_start_poses_ = aggregate_poses_;
      advance_aggregates(half, true);
    });
    timed("aggregate placement", [&] { place_aggregates(half); });
  }
  timed("integration", [&] { wrap_and_remove(); });
  interact();  // re-sorts; the start-of-step state travels with its particles
  forces_current_ = true;
  if (dem_) timed("aggregate loads", [&] { update_aggregate_loads(); });
  timed("integration", [&] { E.corrector(dt); });
  if (coupled_aggregates()) {
    // The pieces' whole step from its start with the mid-step loads but the paste's viscous
    // one, whose impulse the solve below finds with the paste's (U* → U).
    timed("aggregate DEM", [&] {
      dem_->restore_state();
      advance_aggregates(dt, false);
    });
  }
  // Implicit viscosity acts on v* at the half-step positions the neighbour lists were built for
  // (first-order splitting: pressure and body force explicit, viscosity backward Euler).
  bool solved = true;
  if (physics_.implicit_viscosity) {
    timed("implicit viscosity", [&] { solved = solve_implicit_viscosity(dt, &info); });
  }
  // A failed step returns the pieces to its start with the particles.
  auto restore_aggregates = [&] {
    if (!dem_) return;
    dem_->restore_state();
    aggregate_poses_ = aggregate_start_poses_;
  };
  if (!solved) {
    E.restore_step_start();
    restore_aggregates();
    forces_current_ = false;
    info.limit = "failed";
    return info;
  }
  timed("integration", [&] {
    E.drift(half);
    engine_->move_bodies(time_s_ + half, half);
  });
  if (coupled_aggregates()) {
    timed("aggregate placement", [&] { place_aggregates(dt); });
  } else if (dem_) {
    // The whole step again from its start with the mid-step loads (the paste's corrector).
    timed("aggregate DEM", [&] {
      dem_->restore_state();
      advance_aggregates(dt, true);
    });
    timed("aggregate placement", [&] { place_aggregates(dt); });
  }
  timed("integration", [&] { wrap_and_remove(); });
  time_s_ += dt;
  ++steps_;
  if (!removable_walls_.empty()) remove_clear_walls();
  if (dem_) remove_departed_aggregates();
  bool good = true;
  timed("state check", [&] { good = check_state(); });
  if (!good) {
    // Back to the state at the start of this step, the last good one, for the final frame.
    E.restore_step_start();
    restore_aggregates();
    state_valid_ = false;
    forces_current_ = false;
    time_s_ -= dt;
    info.limit = "failed";
  }
  return info;
}

bool Simulation::solve_implicit_viscosity(double dt, StepInfo* info) {
  ImplicitSettings settings;
  settings.dt_s = dt;
  // Float (the CUDA backend) cannot reach a relative residual much below its 6e-8 rounding over
  // thousands of terms; 1e-6 is the floor there (docs/solver.md).
  settings.cg_tolerance = engine_->backend() != Backend::cpu
                              ? std::max(scene_.solver.implicit.cg_tolerance, 1e-6)
                              : scene_.solver.implicit.cg_tolerance;
  settings.cg_max_iterations = scene_.solver.implicit.cg_max_iterations;
  settings.picard_tolerance = scene_.solver.implicit.picard_tolerance;
  settings.picard_max_iterations = scene_.solver.implicit.picard_max_iterations;
  settings.newtonian = law_is_newtonian();
  // Default 1e-5 c0 (0.1 mm/s at c0 = 10 m/s, a tenth of the stopped-block case's at-rest
  // threshold): 1e-4 c0 let the Picard lag alone reach 1.7 mm/s of creep there (docs/solver.md).
  settings.picard_floor_ms = scene_.solver.implicit.picard_floor_c0 * physics_.c0;
  // Default 1e-7 c0: bounds the solver's drift by 1e-7 c0 × the run time, and stops CG from
  // resolving a paste at rest to 1e-6 of its creep speed. The slump scene sets 1e-5 c0 (0.24 mm/s,
  // 1/4 of its at-rest speed): the same slump to 0.3 mm at equal time, 1.2–2.7× faster per step.
  settings.cg_floor_ms = scene_.solver.implicit.cg_floor_c0 * physics_.c0;
  if (coupled_aggregates()) settings.coupled = coupled_bodies();
  const ImplicitResult r = engine_->implicit_viscosity(settings);
  info->picard_iterations = r.picard_iterations;
  info->cg_iterations = r.cg_iterations;
  info->cg_residual = r.cg_residual;
  if (!r.converged) {
    failure_ = fmt::format(
        "step {}, t = {:.6g} s: the implicit viscosity solver did not converge: relative "
        "residual {:.3g} after {} CG iterations (tolerance {:.3g}); lower cfl or the plateau "
        "viscosity",
        steps_, time_s_, r.cg_residual, r.last_cg_iterations, settings.cg_tolerance);
    return false;
  }
  if (!settings.coupled.empty()) kick_aggregates(settings.coupled, r.body_velocities, dt);
  return true;
}

double Simulation::max_fluid_speed_ms() {
  return current_state().max_speed_ms;
}

double Simulation::kinetic_energy_J() {
  sync_to_engine();
  return engine_->kinetic_energy_J();
}

}  // namespace concal::solver
