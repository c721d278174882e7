// The SPH run: particles from a scene, a list of named stages built once from what the scene calls
// for, and the symplectic time loop of DualSPHysics with a variable time step.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "concal/solver/checkpoint.hpp"
#include "concal/solver/dem.hpp"
#include "concal/solver/engine.hpp"
#include "concal/solver/particles.hpp"
#include "concal/solver/physics.hpp"
#include "concal/solver/scene.hpp"

namespace concal::solver {

class Observer;  // run_loop.hpp

using Real = double;  // the CPU reference backend runs in double

struct StepInfo {
  double dt_s = 0;
  std::string limit;          // "force", "acoustic" or "viscous": the criterion that set dt
  int picard_iterations = 0;  // implicit viscosity only
  int cg_iterations = 0;      // summed over the Picard iterations
  double cg_residual = 0;     // the last solve's ‖r‖/‖b‖
};

// Simulation::run's output: the options of `concal simulate`.
struct RunOptions {
  std::string out_dir;     // VTK frames, run.pvd and timeseries.csv; empty: no files
  double vtk_every_s = 0;  // 0: the scene's output interval
  bool progress = false;   // a progress bar with ETA on stderr
  // A checkpoint (checkpoint.hpp) every this much simulated time and at the stop, to
  // checkpoint_path; 0: none. run_key says what the run is (the restart checks it).
  double checkpoint_every_s = 0;
  std::string checkpoint_path;
  std::string run_key;
  const Checkpoint* restart = nullptr;  // continue from this checkpoint instead of starting
};

struct RunSummary {
  long steps = 0;
  double final_time_s = 0;
  double wall_s = 0;
  int particles = 0;
  int fluid_particles = 0;
  int wall_particles = 0;
  int removed_particles = 0;  // fluid that left the domain
  std::vector<std::string> stages;
  bool failed = false;
  std::string failure;       // step, time, particle and quantity when a run stops on NaN/runaway
  bool interrupted = false;  // SIGINT/SIGTERM ended it (run_loop.hpp, request_stop)
  double started_at_s = 0;   // 0, or the checkpoint's time for a restarted run
  double particle_steps_per_s = 0;
  double wall_s_per_physical_s = 0;
  long limited_by_force = 0, limited_by_acoustic = 0, limited_by_viscous = 0;
  std::string viscosity_integration;  // "explicit" or "implicit", and why
  std::string backend;                // "cpu (double, …)" or "cuda (float, <device>)"
  double bytes_per_particle = 0;
  long picard_iterations = 0, cg_iterations = 0;
  double max_cg_residual = 0;
  long dem_sub_steps = 0;  // with aggregate: the DEM's sub-steps (docs/dem.md)
};

// A run's memory per particle, at most: 3.3 kB measured on the CPU (double, with the neighbour
// list, h = 1.73 dp; `concal simulate --json` bytes_per_particle), 1.9 kB on the GPU (float);
// 4 kB bounds both with a margin for the sort's buffers.
inline constexpr double kBytesPerParticleBound = 4096;

// Refuses (InputError, with the estimate and the nearest workable spacing) a scene whose particles,
// counted from the lattice of each shape's bounding box (an upper bound), would not fit the memory
// the machine offers: a spacing of 1e-6 m once allocated until the process died. Called by
// Simulation before it allocates.
void check_scene_fits_memory(const Scene& scene, Backend backend);

// The memory a run may use [bytes] (`concal --max-memory-GiB`); 0: what the machine has available.
void set_memory_limit_bytes(double bytes);

class Simulation {
 public:
  // The CPU backend is the reference (double); Backend::cuda runs the same stages in float on the
  // GPU and throws InputError when there is none.
  explicit Simulation(const Scene& scene, Backend backend = Backend::cpu);

  // One symplectic step; throws nothing, reports a NaN/runaway through failure().
  StepInfo step();
  // The run loop (run_loop.hpp) to the scene's end time with the totals, the progress bar and,
  // with an output folder, the frames and the time series; `observers` (measurements, stop rules)
  // see each step after the totals.
  RunSummary run(const RunOptions& options = {}, const std::vector<Observer*>& observers = {});

  // The state a restart continues from (checkpoint.hpp; the observers' states and the run key
  // are the caller's to add), and the restart itself: the run then takes the steps this run
  // would have. Taking a checkpoint makes the next step build its neighbour list anew.
  Checkpoint checkpoint();
  // Throws InputError when the checkpoint does not fit this simulation's body table.
  void restore(const Checkpoint& checkpoint);
  double time_s() const { return time_s_; }
  long steps() const { return steps_; }
  const std::vector<std::string>& stage_names() const { return stage_names_; }
  // The particles on the host, brought up to date from the engine; changes made through this
  // reference are sent back before the next step.
  ParticleArrays<Real>& particles();
  // The same, read-only: nothing is sent back (measurements during a run).
  const ParticleArrays<Real>& snapshot();
  // The loads the fluid exerts on every body now (stages/body_loads.hpp), indexed as
  // scene().walls, about the frames given (one per body) or by default body_frames(): one
  // reduction on the device. Afterwards snapshot()'s boundary particles hold each its force as
  // its acceleration times its mass (stages/wall_force.hpp). The run itself is not changed by
  // measuring.
  std::vector<BodyLoad> measure_body_loads(const std::vector<LoadFrame>& frames = {});
  // Each body's own frame: its reference point (a rotation's axis point, else the shape's point:
  // a box's centre, a cylinder's or cone's axis at its base, a plane's point) and its rotation's
  // axis (z for a body that does not rotate).
  std::vector<LoadFrame> body_frames() const;
  Engine& engine() { return *engine_; }
  std::string backend_description() const { return engine_->description(); }
  const PhysicsParams<Real>& physics() const { return physics_; }
  const Scene& scene() const { return scene_; }
  const std::string& failure() const { return failure_; }
  bool implicit_viscosity() const { return physics_.implicit_viscosity; }
  const std::string& viscosity_choice() const { return viscosity_choice_; }
  int removed_particles() const { return removed_; }
  // Force evaluations so far (neighbour search and forces): one per step with
  // force_evaluations_per_step = 1, plus one after every step that re-sorted between steps.
  long force_evaluations() const { return force_evaluations_; }
  // Walls that were taken out (remove_when_clear), with the time.
  const std::vector<std::string>& wall_events() const { return wall_events_; }
  bool walls_pending_removal() const { return !removable_walls_.empty(); }

  // Per-phase wall time (each phase synchronised with the device when on): for benchmarks only,
  // since the synchronisation itself costs time.
  void set_profiling(bool on) { profiling_ = on; }
  const std::map<std::string, double>& phase_seconds() const { return phase_s_; }

  double max_fluid_speed_ms();
  double kinetic_energy_J();

  // Coarse aggregate (docs/dem.md): each piece's pose and velocity now, in scene().aggregates'
  // order (empty without aggregates; `present` false once it has left the domain), the pieces
  // that left, the DEM sub-steps taken so far, and each piece's body id in the body table (after
  // the walls').
  const std::vector<DemBody>& aggregates() const { return aggregate_poses_; }
  int departed_aggregates() const { return departed_aggregates_; }
  long dem_sub_steps() const { return dem_sub_steps_; }
  int aggregate_body(int piece) const { return static_cast<int>(scene_.walls.size()) + piece; }

 private:
  struct Stage {
    std::string name;
    std::function<void()> run;
  };

  void build_particles();
  void build_stages();
  void interact();  // the force evaluation: every stage in order
  void choose_viscosity_integration();
  // Backward-Euler viscosity on the fluid velocities (which hold v* on entry); false on failure.
  bool solve_implicit_viscosity(double dt, StepInfo* info);
  bool law_is_newtonian() const { return physics_.law.kind == analytic::ModelKind::newtonian; }
  void wrap_and_remove();
  void remove_clear_walls();
  void remove_departed_aggregates();
  auto aggregate_state();  // the pieces' members a checkpoint keeps, tied (simulation.cpp)
  bool check_state();
  void sync_to_engine();
  template <class Fn>
  void timed(const char* phase, Fn&& fn);
  const StateCheck& current_state();
  bool has_bodies() const { return !scene_.walls.empty() || !scene_.aggregates.empty(); }
  // Coarse aggregate: the DEM engine from the scene, the paste's loads on the pieces after a force
  // evaluation, and the pieces moved on by the DEM over a duration with them (their particles
  // follow).
  void build_dem(Backend backend);
  void check_aggregate_coupling() const;  // InputError where the explicit coupling is unstable
  void update_aggregate_loads();
  // The DEM over a duration under the paste's loads (and the last solve's viscous ones when
  // `with_viscous`); then the pieces' particles to the DEM's poses.
  void advance_aggregates(double duration_s, bool with_viscous);
  void place_aggregates(double duration_s);
  // With implicit viscosity the free pieces are unknowns of its solve (stages/
  // implicit_viscosity.hpp): their rows from the DEM's state after the corrector (U*), and the
  // solve's velocities given back to the DEM as a kick.
  bool coupled_aggregates() const { return dem_ && physics_.implicit_viscosity; }
  std::vector<CoupledBody> coupled_bodies() const;
  void kick_aggregates(const std::vector<CoupledBody>& rows, const std::vector<double>& velocities,
                       double dt_s);
  void update_dem_walls();  // the walls' offsets and velocities from their bodies' poses

  Scene scene_;
  PhysicsParams<Real> physics_;
  ParticleArrays<Real> particles_;  // host mirror of the engine's state
  std::unique_ptr<Engine> engine_;
  bool host_dirty_ = false;  // the mirror was handed out: upload before the next step
  bool host_stale_ = false;  // the engine has moved on since the last download
  bool state_valid_ = false;
  // The engine's forces are the last step's mid-step forces, in the current particle order: with
  // one force evaluation per step the next predictor may use them. Cleared by whatever changes
  // the state or the order behind the step's back (an upload, a restore, a re-sort after fluid
  // or a wall was removed).
  bool forces_current_ = false;
  // The boundary particles hold the wall-force pass's forces of the present state
  // (measure_body_loads).
  bool loads_current_ = false;
  // The engine holds neighbour data for the particles' present order (none after a restore,
  // whose forces may still be current for the next predictor).
  bool neighbours_built_ = false;
  long force_evaluations_ = 0;
  bool profiling_ = false;
  std::map<std::string, double> phase_s_;
  StateCheck state_{};
  std::vector<Stage> stages_;
  std::string viscosity_choice_;
  std::vector<std::string> stage_names_;
  double time_s_ = 0;
  long steps_ = 0;
  int removed_ = 0;
  std::vector<int> removable_walls_;
  std::vector<std::string> wall_events_;
  bool any_moving_wall_ = false;
  std::string failure_;
  std::unique_ptr<DemEngine> dem_;
  std::vector<int> aggregate_bodies_;
  std::vector<double> aggregate_loads_;  // 6 per piece: force [N], torque about its centre [N·m]
  // With the coupled solve: its viscous load on each piece over the last step (M ΔU / dt, 6 per
  // piece), for the next predictor and the measured loads, and the coupled pieces' indices.
  std::vector<double> aggregate_viscous_loads_, aggregate_viscous_change_;  // and its ΔU
  std::vector<int> coupled_pieces_;
  std::vector<DemBody> aggregate_poses_, aggregate_start_poses_;  // where their particles are
  long dem_sub_steps_ = 0;
  int departed_aggregates_ = 0;
  std::vector<DemWall> dem_walls_;
  std::vector<int> dem_wall_of_;                 // each DEM wall's index in scene().walls
  std::vector<LoadFrame> body_frames_at_start_;  // where the walls' poses started
  std::vector<int> removed_walls_;
  bool dem_walls_move_ = false;
};

}  // namespace concal::solver
