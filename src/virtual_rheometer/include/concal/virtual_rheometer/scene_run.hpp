// What every virtual test says of its run besides its measurements: the particles, steps and
// wall time, the backend and stages, and how the run ended. The vane's and the pump's results
// carry it; `record_setup` and `record_stop` fill it from the simulation and the run loop.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "concal/solver/run_loop.hpp"
#include "concal/solver/simulation.hpp"
#include "concal/virtual_rheometer/law_choice.hpp"

namespace concal::virtual_rheometer {

struct SceneRun {
  int particles = 0;
  double dp_m = 0;
  double final_time_s = 0;
  long steps_taken = 0;
  double wall_s = 0;
  std::string backend;
  std::string viscosity_integration;
  std::vector<std::string> stages;
  std::vector<std::string> events;
  std::map<std::string, double> phase_seconds;  // with profiling on
  long picard_iterations = 0, cg_iterations = 0;
  long dem_sub_steps = 0;  // with aggregate: the DEM's sub-steps over the run (docs/dem.md)
  std::string stop_reason;
  bool failed = false;
  std::string failure;
  bool interrupted = false;
  bool wall_time_limited = false;
};

// A built-in scene's paste from a test's spec (the vane's, the pump's): its law chosen as
// law_choice.hpp says (the scene's unless the spec gives one) and validated, and the spec's density
// and spacing where given. Returns where the law came from.
template <class Spec>
std::string set_paste(const Spec& spec, solver::Scene* scene) {
  std::string note = "the built-in scene's law";
  choose_law(&scene->material.law, &note, spec.law, spec.law_source, spec.model, spec.inputs);
  analytic::validate(scene->material.law);
  if (spec.density_kgm3) scene->material.density_kgm3 = *spec.density_kgm3;
  if (spec.dp_m) scene->particle_spacing_m = *spec.dp_m;
  return note;
}

// The wall of a built-in scene by its name (a missing one is the scene file's fault: logic_error).
std::size_t wall_index(const solver::Scene& scene, const char* name);

// How a virtual test runs besides its measurement: VTK frames into `out_dir` every `vtk_every_s`
// (none when either is unset) under `pvd_name`, a wall-time limit (0: none) and the progress bar
// with the test's own detail.
struct SceneRunOptions {
  std::string out_dir;
  double vtk_every_s = 0;
  std::string pvd_name;
  double max_wall_s = 0;
  bool progress = false;
  solver::ProgressReporter::Detail detail;
};

// A spec's frames, wall-time limit and progress bar as the run's options (the vane's and the
// pump's specs name them alike); the caller adds the progress line's detail.
template <class Spec>
SceneRunOptions scene_run_options(const Spec& spec, std::string pvd_name) {
  SceneRunOptions options;
  options.out_dir = spec.out_dir;
  options.vtk_every_s = spec.vtk_every_s;
  options.pvd_name = std::move(pvd_name);
  options.max_wall_s = spec.max_wall_s;
  options.progress = spec.progress;
  return options;
}

// The run loop with the totals, the test's `measurement` (a sampler), the frames, the wall-time
// limit and the progress bar, in that order; the totals come back through `totals`.
solver::RunLoopResult run_scene(solver::Simulation& sim, solver::Observer& measurement,
                                const SceneRunOptions& options, solver::StepTotals* totals);

// The run's set-up as the simulation was built: particles, spacing, backend, stages.
void record_setup(solver::Simulation& sim, SceneRun* run);

// The run's end: time, steps, wall time, the walls' events, the phases and the implicit solve's
// totals, and the stop. A run cut short (interrupted, out of wall time) has `unfinished` appended
// to its message ("the programme is not finished"); one that reached its end says `finished`.
void record_stop(solver::Simulation& sim, const solver::RunLoopResult& loop,
                 const solver::StepTotals& totals, const std::string& unfinished,
                 const std::string& finished, SceneRun* run);

}  // namespace concal::virtual_rheometer
