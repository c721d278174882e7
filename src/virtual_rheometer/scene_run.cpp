#include "concal/virtual_rheometer/scene_run.hpp"

#include <fmt/format.h>
#include <filesystem>
#include <optional>
#include <stdexcept>

namespace concal::virtual_rheometer {

std::size_t wall_index(const solver::Scene& scene, const char* name) {
  for (std::size_t w = 0; w < scene.walls.size(); ++w) {
    if (scene.walls[w].name == name) return w;
  }
  throw std::logic_error(fmt::format("the built-in scene has no wall '{}'", name));
}

solver::RunLoopResult run_scene(solver::Simulation& sim, solver::Observer& measurement,
                                const SceneRunOptions& options, solver::StepTotals* totals) {
  std::vector<solver::Observer*> observers{totals, &measurement};
  std::optional<solver::FrameWriter> frames;
  if (!options.out_dir.empty() && options.vtk_every_s > 0) {
    std::filesystem::create_directories(options.out_dir);
    frames.emplace(options.out_dir, options.vtk_every_s, options.pvd_name);
    observers.push_back(&*frames);
  }
  solver::WallTimeLimit wall_limit(options.max_wall_s);
  solver::ProgressReporter progress(options.progress, options.detail);
  observers.push_back(&wall_limit);
  observers.push_back(&progress);
  return solver::run_loop(sim, observers);
}

void record_setup(solver::Simulation& sim, SceneRun* run) {
  run->particles = sim.engine().size();
  run->dp_m = sim.scene().particle_spacing_m;
  run->backend = sim.backend_description();
  run->viscosity_integration = sim.viscosity_choice();
  run->stages = sim.stage_names();
}

void record_stop(solver::Simulation& sim, const solver::RunLoopResult& loop,
                 const solver::StepTotals& totals, const std::string& unfinished,
                 const std::string& finished, SceneRun* run) {
  run->final_time_s = sim.time_s();
  run->steps_taken = sim.steps();
  run->wall_s = loop.wall_s;
  run->events = sim.wall_events();
  run->phase_seconds = sim.phase_seconds();
  run->picard_iterations = totals.picard_iterations;
  run->cg_iterations = totals.cg_iterations;
  run->dem_sub_steps = sim.dem_sub_steps();
  switch (loop.stop.kind) {
    case solver::StopKind::failed:
      run->failed = true;
      run->failure = loop.stop.message;
      run->stop_reason = "failed: " + run->failure;
      break;
    case solver::StopKind::interrupted:
      run->interrupted = true;
      run->stop_reason = loop.stop.message + " (" + unfinished + ")";
      break;
    case solver::StopKind::wall_time:
      run->wall_time_limited = true;
      run->stop_reason = loop.stop.message + " (" + unfinished + ")";
      break;
    default:
      run->stop_reason = finished;
  }
}

}  // namespace concal::virtual_rheometer
