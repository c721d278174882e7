// A scene is data: what to simulate, read from TOML and validated once at load. Every error names
// the file, the line and the key. Units are in the key names. Every key, its type, unit, default,
// range and meaning is declared once, in the scene schema (scene_schema.hpp, cpu/scene_schema.cpp):
// the parser reads by it and `concal scene-keys` (docs/scene-reference.md) prints it.
// 2-D scenes live in the x–z plane (y = 0); cylinders and cones become strips |x − cx| < r(z).
#pragma once

#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "concal/analytic/lubrication.hpp"
#include "concal/analytic/rheology.hpp"
#include "concal/analytic/stone.hpp"
#include "concal/solver/bodies.hpp"

namespace concal::solver {

using Vec = std::array<double, 3>;

// A vane (walls only): `blades` flat blades of radius radius_bottom_m (= radius_top_m) from the
// vertical axis through center_m, from z_min_m to z_max_m, each `layers` particles thick, the
// first along +x (the rheometer's vane; its particles are placed blade by blade, not on the
// scene's lattice).
// disc: a wall only, a solid cylinder (a piston) where a wall `cylinder` is a shell.
enum class ShapeKind { box, cylinder, cone, plane, vane, disc };

struct Shape {
  ShapeKind kind = ShapeKind::box;
  Vec min_m{0, 0, 0}, max_m{0, 0, 0};  // box
  Vec center_m{0, 0, 0};               // cylinder / cone axis (vertical, through center x, y)
  double radius_bottom_m = 0, radius_top_m = 0;
  double z_min_m = 0, z_max_m = 0;
  Vec point_m{0, 0, 0}, normal{0, 0, 1};  // plane: a point on it and the unit normal into the fluid
  int layers = 3;                         // wall shells and planes; a vane blade's thickness
  int blades = 4;                         // vane
  // A cylinder shell's or a disc's particles on rings about the axis (3-D), a spacing apart, in
  // place of the scene's lattice: a smooth surface. The lattice's staircase has notches at 45°
  // to its axes that paste under pressure is pressed into and stays in (a pumped pipe's wall took
  // 28 paste particles at dp 10 mm, which a piston sliding past then hit).
  bool rings = false;

  // Radius of a cylinder/cone at height z (linear between bottom and top).
  double radius_at(double z) const;
  // Bounding box of a box, cylinder or cone, its radius grown by `grow_m` (a shell's layers).
  void bounds(double grow_m, Vec* lo, Vec* hi) const;
};

// A wall's prescribed motion as the scene gives it (bodies.hpp evaluates it): a translation at
// velocity_ms, or a rotation at omega_rads about the axis through axis_point_m, between start_s
// and stop_s; a time table, when given, replaces the constant velocity (rows [t_s, vx, vy, vz]) or
// angular speed (rows [t_s, omega_rads]).
struct Motion {
  MotionKind kind = MotionKind::fixed;
  Vec velocity_ms{0, 0, 0};
  std::vector<MotionSample> table;
  Vec axis_point_m{0, 0, 0};
  Vec axis{0, 0, 1};
  double omega_rads = 0;
  double start_s = 0;
  double stop_s = std::numeric_limits<double>::infinity();

  bool moves() const { return kind != MotionKind::fixed; }
};

// How a wall particle gets its pressure: extrapolated from the fluid around it (Adami, Hu & Adams
// 2012; stages/wall_pressure.hpp), or from its own density's continuity equation (dynamic boundary
// particles, as the seed: paste flowing over such a wall floats 1.5 dp above it).
enum class WallPressure { extrapolated, dynamic };

struct Wall {
  std::string name;
  Shape shape;
  Motion motion;
  // Free slip: the wall presents the neighbouring fluid's own velocity to the viscous terms (no
  // shear from the wall; DBC pressure still keeps the fluid out). Default no-slip.
  bool slip = false;
  // A lubrication layer thinner than a particle spacing (analytic/lubrication.hpp): the wall holds
  // the paste with Navier's traction μ_l u_s/δ instead of no slip; none: no slip (or `slip`).
  analytic::LubricationLayer lubrication;
  // Taken out of the computation once its lowest particle is a kernel support above the highest
  // fluid particle (a lifted slump cone).
  bool remove_when_clear = false;
  // This wall's pressure; unset: the scene's wall_pressure.
  std::optional<WallPressure> pressure;
};

// A piece of coarse aggregate: a rigid stone carried by the paste and in contact with the other
// pieces and the walls (docs/dem.md). Its particles are boundary particles of a body of its
// own; its motion comes from the DEM engine under the paste's loads, gravity and its contacts.
// The smallest piece, in particle spacings of radius (half its intermediate dimension, for a stone
// that is not a sphere): its particles lie on shells a spacing apart inside its surface
// (Simulation::build_particles), at 1.5 spacings one shell of 15 and a centre; below that the
// paste would see a lump rather than a stone.
inline constexpr double kSmallestAggregateRadiusDp = 1.5;

// The shapes a stone may have: a sphere, or a clump of spheres fitted in an ellipsoid, a random
// convex polyhedron or an STL mesh (analytic/stone.hpp).
enum class StoneKind { sphere, ellipsoid, polyhedron, stl };

struct Aggregate {
  std::string name;
  Vec center_m{0, 0, 0};   // a sphere's centre; a clump's centre of mass
  double radius_m = 0.01;  // a sphere's; a clump's bounding radius (set from its clump)
  Vec velocity_ms{0, 0, 0};
  bool held = false;  // kept where it is (its loads are measured; a fixed sphere's drag)
  double density_kgm3 = 2600;
  double youngs_modulus_Pa = 5e10;  // natural gravel, 30–70 GPa
  double poisson_ratio = 0.25;
  double restitution = 0.5;
  double friction = 0.5;
  double rolling_friction = 0;  // rolling resistance μ_r (stages/dem_contact.hpp)
  // A stone that is not a sphere: what it is fitted to (the scene's keys), and the fit.
  StoneKind shape = StoneKind::sphere;
  double size_m = 0.02;     // intermediate dimension (the sieve size)
  double elongation = 0.7;  // I/L
  double flatness = 0.7;    // S/I
  int vertices = 20;        // a polyhedron's random points on its ellipsoid
  long shape_seed = 1;
  std::string stl_file;      // relative to the scene file
  double stl_unit_m = 1e-3;  // metres per STL unit (scans are in mm)
  Vec turn_axis{0, 0, 1};    // the stone's turn from its shape's frame, about this axis
  double turn_deg = 0;
  analytic::Clump clump;  // the fit's spheres in the principal frame; none for a sphere
  std::array<double, 4> orientation{1, 0, 0, 0};  // principal frame → world (w, x, y, z)

  // Its clump: the fit, or a sphere's one sphere.
  analytic::Clump body_clump() const {
    return clump.spheres.empty() ? analytic::sphere_clump(radius_m) : clump;
  }
  double volume_m3() const { return body_clump().volume_m3; }
  // The clump's spheres in the world at the start.
  std::vector<analytic::ClumpSphere> world_spheres() const;
};

struct Material {
  double density_kgm3 = 1000;
  // c0 [m/s]: given, or sound_speed_factor × reference_speed_ms (the fastest speed expected), which
  // keeps density errors near (1/factor)² (a file gives one or the other).
  double sound_speed_ms = 0;
  double sound_speed_factor = 10;
  double reference_speed_ms = 0;
  double artificial_viscosity = 0;
  double density_diffusion = 0.1;
  bool inviscid = false;
  analytic::RheologyLaw<double> law{};
};

// How the laminar viscous term is integrated: explicitly (dt ≤ 0.125 h²ρ/η_max), by
// backward Euler with Picard iterations and CG, or chosen at start from the two time-step limits.
enum class ViscosityIntegration { explicit_euler, implicit, automatic };

struct ImplicitSolverOptions {
  // ‖r‖/‖b‖ of the preconditioned CG: 100× below the Picard tolerance, so the linear solve's error
  // does not decide when Picard stops; also the floor float (the GPU) reaches. 1e-8 gave the same
  // slump to 0.01 mm with 40 % more CG iterations (docs/solver.md).
  double cg_tolerance = 1e-6;
  int cg_max_iterations = 2000;
  double picard_tolerance = 1e-4;  // RMS change of v between Picard iterations / RMS of v
  int picard_max_iterations = 30;
  // Absolute floors as fractions of c0 (RMS speeds over the fluid): Picard also stops once the
  // RMS change is below picard_floor_c0·c0, CG once the RMS residual speed is below
  // cg_floor_c0·c0 (why these values: Simulation::solve_implicit_viscosity).
  double picard_floor_c0 = 1e-5;
  double cg_floor_c0 = 1e-7;
};

// How the solver computes, not what ([solver] in a scene file): the viscosity's integration, its
// implicit solve's tolerances, the force evaluations per step and the neighbour search's tuning.
// None of these changes the physics; most change only the speed (docs/performance.md).
struct SolverSettings {
  ViscosityIntegration viscosity_integration = ViscosityIntegration::automatic;
  ImplicitSolverOptions implicit;
  // Force evaluations per step: 2, the symplectic scheme (forces at the start and at mid-step);
  // 1, its predictor reuses the last step's mid-step forces (docs/solver.md): half the neighbour
  // passes, still second order, the same results to 1e-5 in the cases measured.
  int force_evaluations_per_step = 1;
  // Neighbour-search cells per kernel support: 1 (cells of 2h, 27-cell stencil), 2 (cells of h,
  // 125 cells, 0.58 of the candidates) or 3 (cells of 2h/3); 0: the backend's choice.
  int cells_per_support = 0;
  // GPU threads per particle in the neighbour passes (lanes.hpp): 0 chooses from the fluid count.
  int neighbour_lanes = 0;
  // A neighbour list per sort, read by every pass of the step (neighbours.hpp), kept without a
  // sort while no particle has moved half the skin (a fraction of the support 2h).
  bool neighbour_list = true;
  double neighbour_skin = 0.05;
  // The forces pass's packed neighbour records (neighbour_data.hpp): 1 on, 0 off, −1 the
  // backend's choice (on for the GPU).
  int packed_neighbours = -1;
  // The implicit solve's CG reads its pair coefficients stored per list entry (engine.hpp).
  bool store_viscous_coefficients = true;
  // The DEM sub-step as a fraction of the smallest aggregate's Rayleigh time (dem.hpp).
  double dem_rayleigh_fraction = 0.2;
};

struct Scene {
  std::string source;  // file name, for messages
  int dimension = 3;
  double particle_spacing_m = 0.01;
  double smoothing_factor = 1.2;  // DualSPHysics' coefh: h = coefh·√dim·dp
  double end_time_s = 1.0;
  double output_interval_s = 0.1;
  double cfl = 0.2;
  // Cap on the time step: the stability limits set dt, this sets time accuracy where a transient
  // matters (implicit viscosity lets dt grow far beyond the viscous time scale).
  double max_dt_s = std::numeric_limits<double>::infinity();
  long max_steps = 100000000;
  // Fluid particles start this fraction of dp (per axis, uniform, fixed seed) off the lattice:
  // 0 keeps the lattice. A run's sensitivity to its particle arrangement (docs/solver.md).
  double position_jitter = 0;
  // The fluid–wall contact force that keeps fluid out of the walls (stages/momentum.hpp).
  bool wall_contact = true;
  WallPressure wall_pressure = WallPressure::dynamic;  // a wall's, where it does not say
  WallPressure pressure_of(const Wall& w) const { return w.pressure.value_or(wall_pressure); }
  SolverSettings solver;
  Vec domain_min_m{0, 0, 0}, domain_max_m{0, 0, 0};
  std::array<bool, 3> periodic{false, false, false};
  Vec gravity_ms2{0, 0, 0};
  Material material;
  std::vector<Shape> fluid;
  std::vector<Wall> walls;
  std::vector<Aggregate> aggregates;  // body ids follow the walls'

  double smoothing_length_m() const {
    return smoothing_factor * std::sqrt(static_cast<double>(dimension)) * particle_spacing_m;
  }
};

// Throws concal::InputError("FILE:LINE: key: problem") for unknown or misspelt keys, wrong
// types, missing values and unphysical values.
Scene load_scene(const std::string& path);
Scene parse_scene(const std::string& text, const std::string& source);

// Checks a scene built in code (the verification cases) the same way.
// The largest law parameters the solver represents. Fresh concrete's yield stress is below
// ~1e4 Pa (a paste above ρgH/2 ≈ 3.4 kPa does not slump at all, Pashias et al. 1996) and its
// viscosities below ~1e3 Pa·s. At τy = 1e6 Pa the plateau that holds it is 1e9 Pa·s and the slump
// stands still (0.1 mm); at τy = 1e200 Pa the implicit solve's coefficients overflowed the number
// type and the paste moved.
inline constexpr double kLargestYieldStress_Pa = 1e6;
inline constexpr double kLargestViscosity_Pas = 1e6;  // μ, μp, K
inline constexpr double kLargestPlateauViscosity_Pas = 1e10;

void validate(const Scene& scene);

}  // namespace concal::solver
