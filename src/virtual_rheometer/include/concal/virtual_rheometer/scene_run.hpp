// What every virtual test says of its run besides its measurements: the particles, steps and
// wall time, the backend and stages, and how the run ended. The vane's and the pump's results
// carry it; `record_setup` and `record_stop` fill it from the simulation and the run loop.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "concal/solver/run_loop.hpp"
#include "concal/solver/simulation.hpp"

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
  std::string stop_reason;
  bool failed = false;
  std::string failure;
  bool interrupted = false;
  bool wall_time_limited = false;
};

// The run's set-up as the simulation was built: particles, spacing, backend, stages.
void record_setup(solver::Simulation& sim, SceneRun* run);

// The run's end: time, steps, wall time, the walls' events, the phases and the implicit solve's
// totals, and the stop. A run cut short (interrupted, out of wall time) has `unfinished` appended
// to its message ("the programme is not finished"); one that reached its end says `finished`.
void record_stop(solver::Simulation& sim, const solver::RunLoopResult& loop,
                 const solver::StepTotals& totals, const std::string& unfinished,
                 const std::string& finished, SceneRun* run);

}  // namespace concal::virtual_rheometer
