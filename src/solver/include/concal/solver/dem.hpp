// Rigid bodies in contact (DEM): coarse aggregate as clumps of spheres (seed Methodology, Fig. 2),
// walls (stages/dem_walls.hpp), the Hertz–Mindlin-type contact of seed Eqs. 10–14
// (stages/dem_contact.hpp) and Newton–Euler motion (stages/rigid_motion.hpp). The engine keeps
// everything on its backend's device and steps it in its own sub-steps (a fraction of the smallest
// sphere's Rayleigh time, far below an SPH step); a caller adds loads per body (the paste's, from
// the SPH body reduction) and reads poses back. The same kernels run on the CPU (OpenMP, double)
// and the GPU (double: overlaps are 1e-5 of a sphere's radius).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "concal/analytic/hertz.hpp"
#include "concal/solver/engine.hpp"
#include "concal/solver/stages/dem_contact.hpp"
#include "concal/solver/stages/dem_walls.hpp"

namespace concal::solver {

struct DemMaterial {
  std::string name = "aggregate";
  analytic::ElasticSolid solid;
  double restitution = 0.5;     // normal coefficient of restitution of a contact with itself
  double friction = 0.5;        // Coulomb coefficient
  double rolling_friction = 0;  // rolling resistance μ_r (stages/dem_contact.hpp; 0: none)
  double density_kgm3 = 2600;
};

// A clump: mass, principal inertia and pose; its spheres are spheres[sphere_begin, +count).
// A body that is not free keeps its pose and velocity (a wall made of spheres, a held sample).
struct DemBody {
  double mass_kg = 0;
  double inertia_kgm2[3] = {0, 0, 0};  // principal, body frame
  double position_m[3] = {0, 0, 0};    // centre of mass
  double orientation[4] = {1, 0, 0, 0};
  double velocity_ms[3] = {0, 0, 0};
  double angular_velocity_rads[3] = {0, 0, 0};
  int sphere_begin = 0;
  int sphere_count = 0;
  bool free = true;
  bool present = true;  // false once taken out (DemEngine::retire): no contacts, no motion
};

struct DemSphere {
  int body = 0;
  int material = 0;
  double radius_m = 0;
  double offset_m[3] = {0, 0, 0};  // centre in the body frame, from the centre of mass
};

struct DemSetup {
  std::vector<DemMaterial> materials;
  std::vector<DemBody> bodies;
  std::vector<DemSphere> spheres;
  std::vector<DemWall> walls;
  double gravity_ms2[3] = {0, 0, 0};
  // The contact search's box (spheres outside it are searched in its border cells: correct, and
  // slower where many gather there).
  double domain_min_m[3] = {-1, -1, -1};
  double domain_max_m[3] = {1, 1, 1};
  // Sub-step = this fraction of the smallest sphere's Rayleigh time (analytic::rayleigh_time_s);
  // 0.2 is the common bound (0.1–0.3 in the DEM literature).
  double rayleigh_fraction = 0.2;
};

// The mass and principal inertia of a solid sphere, for a body of one sphere.
DemBody solid_sphere_body(double radius_m, double density_kgm3, const double position_m[3]);

// What the last sub-step saw.
struct DemStepStats {
  int contacts = 0;         // sphere–sphere pairs (each once) and sphere–plane contacts
  int most_per_sphere = 0;  // of kDemContactSlots
};

// Contacts one sphere can hold at once (its history slots); more is an error, not a dropped pair.
inline constexpr int kDemContactSlots = 24;

// The engine's state between SPH steps: the time, the bodies, and each sphere's contact histories
// (kDemContactSlots per sphere: the partner, −1 for none, and the tangential spring's 3
// components).
struct DemState {
  double time_s = 0;
  std::vector<DemBody> bodies;
  std::vector<int> slot_partners;
  std::vector<double> slot_springs_m;
};

class DemEngine {
 public:
  virtual ~DemEngine() = default;
  // The longest sub-step the materials and radii allow.
  virtual double sub_step_s() const = 0;
  // Advances by duration_s in equal sub-steps no longer than sub_step_s(), with the given extra
  // loads per body (force [N] and torque [N·m] about the centre of mass, world frame, 6 per body;
  // empty: none) held over them. Returns the sub-steps taken.
  virtual int advance(double duration_s, const std::vector<double>& body_loads = {}) = 0;
  // Adds (Δv, Δω) per body (6 each, world frame; bodies that are not free are left alone) and
  // moves each pose by drift_s of it (stages/rigid_motion.hpp, rigid_body_kick).
  virtual void kick(const std::vector<double>& velocity_change, double drift_s) = 0;
  // Takes the body out of the computation for good (a piece that has left the domain): its
  // spheres touch nothing and it no longer moves.
  virtual void retire(int body) = 0;
  // The walls' current state (offsets, velocities, which are still there), as many as the setup's.
  virtual void set_walls(const std::vector<DemWall>& walls) = 0;
  // Keeps the bodies and contact histories (on the device), and returns to what was kept: the
  // SPH step's corrector runs the bodies again from the start of the step with the mid-step
  // loads, as the paste's own corrector does.
  virtual void save_state() = 0;
  virtual void restore_state() = 0;
  // What the engine carries from one SPH step to the next, for a checkpoint, and back.
  virtual DemState state() const = 0;
  virtual void resume(const DemState& state) = 0;
  // The contacts' force [N] and torque about the centre of mass [N·m] on each body in the last
  // sub-step, 6 per body (world frame).
  virtual std::vector<double> contact_loads() const = 0;
  virtual std::vector<DemBody> bodies() const = 0;  // downloaded
  virtual DemStepStats stats() const = 0;
  virtual double time_s() const = 0;
  virtual Backend backend() const = 0;
};

// Validates the setup (radii, masses, inertia, materials, sphere ranges) and builds the engine on
// the backend; throws InvalidParameter naming what is wrong.
std::unique_ptr<DemEngine> make_dem_engine(const DemSetup& setup, Backend backend);
// The GPU's (cuda/dem.cu; without CUDA, an InputError saying so).
std::unique_ptr<DemEngine> make_cuda_dem_engine(const DemSetup& setup);

}  // namespace concal::solver
