// One run loop for every scene: `concal simulate`, the slump, the verification cases and the
// validation suite (later the vane, the piston and calibration) step a Simulation through
// run_loop() until a stop rule fires, with observers that sample, write and report as it goes.
//
//   a new measurement      an Observer whose on_step samples (Sampler calls a function at an
//                          interval; OnEachStep after every step)
//   a new stop rule        an Observer whose on_step returns a StopReason (RestRule, WallTimeLimit)
//   output                 FrameWriter (VTK frames and their .pvd), TimeSeriesWriter (CSV)
//
// The loop itself stops at the scene's end time, at its max_steps, when a step fails (NaN or a
// runaway: the state is then the last good one, and the failure is in sim.failure()), and when
// the process is asked to stop (request_stop, from SIGINT/SIGTERM): every run in the process then
// ends after its current step, and its observers write what was done.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "concal/solver/checkpoint.hpp"
#include "concal/solver/progress.hpp"
#include "concal/solver/simulation.hpp"

namespace concal::solver {

enum class StopKind { end_time, max_steps, failed, at_rest, wall_time, interrupted };

// Asks every run loop of the process to stop after its current step (async-signal-safe: a signal
// handler calls it with its signal number); stop_requested() is that number, 0 if none.
void request_stop(int signal);
int stop_requested();

struct StopReason {
  StopKind kind = StopKind::end_time;
  std::string message;
};

// A run stopped by an interrupt or its wall-time limit may go on from its checkpoint; the other
// stops finish it (a restart of a finished run ends at once with its result).
bool resumable(const StopReason& stop);

class Observer {
 public:
  virtual ~Observer() = default;
  // Before the first step: the state at the start.
  virtual void on_start(Simulation&) {}
  // After every step that succeeded. A stop rule returns why the run ends here; the observers
  // after it in the list do not see this step.
  virtual std::optional<StopReason> on_step(Simulation&, const StepInfo&) { return std::nullopt; }
  // Once, after the last step, with the reason.
  virtual void on_stop(Simulation&, const StopReason&) {}
  // A restart (checkpoint.hpp): what the observer carries from step to step, as bytes
  // (StateWriter), and restore(), which replaces on_start when a run continues from a checkpoint.
  // An observer that cannot continue a run says so: the default refuses.
  virtual std::string saved_state() const { return {}; }
  virtual void restore(Simulation&, const std::string& state);
  // A stop rule whose restored state has already fired (the checkpoint a finished run wrote at
  // its stop) says why: the restarted run then ends at once with the result it had.
  virtual std::optional<StopReason> stop_on_restore(Simulation&) const { return std::nullopt; }
};

struct RunLoopResult {
  StopReason stop;
  long steps = 0;           // the steps this loop took
  long particle_steps = 0;  // particles × steps, for the speed figure
  double wall_s = 0;
};

// Steps `sim` until its scene's end time or max_steps, a failed step, or an observer's stop;
// observers are called in the order given. With `resume`, the run continues from that checkpoint
// (the simulation's state and each observer's, in this order) instead of starting.
RunLoopResult run_loop(Simulation& sim, const std::vector<Observer*>& observers,
                       const Checkpoint* resume = nullptr);

// ---- observers --------------------------------------------------------------------------------

// Calls fn(sim) every interval_s of simulated time: at the start, then at the first step at or
// past each multiple of the interval, and at the stop when the state is newer than the last call
// (a sample a restarted run replaces when the run is resumable: saved_state() is then the
// schedule's before it).
class Sampler : public Observer {
 public:
  Sampler(double interval_s, std::function<void(Simulation&)> fn)
      : interval_s_(interval_s), fn_(std::move(fn)) {}
  void on_start(Simulation& sim) override;
  std::optional<StopReason> on_step(Simulation& sim, const StepInfo&) override;
  void on_stop(Simulation& sim, const StopReason& stop) override;
  std::string saved_state() const override;
  void restore(Simulation&, const std::string& state) override;

 protected:
  void save_schedule(StateWriter& w) const;
  void restore_schedule(StateReader& r);
  // The saved state as it was before a resumable stop's sample: a restart continues the schedule,
  // and the stop's extra sample is overwritten by the samples the run goes on to take.
  std::string before_stop_;

 private:
  void call(Simulation& sim);
  double interval_s_;
  std::function<void(Simulation&)> fn_;
  double next_s_ = 0, last_s_ = -1;
};

// Calls fn(sim, info) after every step; a fn that returns a StopReason ends the run.
class OnEachStep : public Observer {
 public:
  using Fn = std::function<std::optional<StopReason>(Simulation&, const StepInfo&)>;
  explicit OnEachStep(Fn fn) : fn_(std::move(fn)) {}
  // A function without a stop rule.
  static OnEachStep watching(std::function<void(Simulation&, const StepInfo&)> fn);
  std::optional<StopReason> on_step(Simulation& sim, const StepInfo& info) override {
    return fn_(sim, info);
  }

 private:
  Fn fn_;
};

// At rest once the fastest fluid particle has stayed below speed_ms for hold_s, counted only while
// `armed` says so (the slump: once the cone has left; inside it the paste is held, not at rest).
class RestRule : public Observer {
 public:
  RestRule(double speed_ms, double hold_s, std::function<bool(Simulation&)> armed)
      : speed_ms_(speed_ms), hold_s_(hold_s), armed_(std::move(armed)) {}
  std::optional<StopReason> on_step(Simulation& sim, const StepInfo&) override;
  std::string saved_state() const override;
  void restore(Simulation&, const std::string& state) override;
  std::optional<StopReason> stop_on_restore(Simulation& sim) const override;
  double rest_since_s() const { return since_s_; }  // −1: not at rest

 private:
  std::optional<StopReason> held(double time_s) const;  // at rest long enough by time_s
  double speed_ms_, hold_s_;
  std::function<bool(Simulation&)> armed_;
  double since_s_ = -1;
};

// Ends the run once it has taken max_wall_s of wall time (0: never).
class WallTimeLimit : public Observer {
 public:
  explicit WallTimeLimit(double max_wall_s) : max_wall_s_(max_wall_s) {}
  void on_start(Simulation&) override;
  std::optional<StopReason> on_step(Simulation& sim, const StepInfo&) override;
  void restore(Simulation& sim, const std::string&) override { on_start(sim); }  // this run's

 private:
  double max_wall_s_;
  ProgressBar clock_{false};
};

// The progress bar with ETA on stderr (a terminal only); `detail` says what follows the time.
class ProgressReporter : public Observer {
 public:
  using Detail = std::function<std::string(Simulation&, const StepInfo&)>;
  ProgressReporter(bool shown, Detail detail) : bar_(shown), detail_(std::move(detail)) {}
  std::optional<StopReason> on_step(Simulation& sim, const StepInfo& info) override;
  void on_stop(Simulation&, const StopReason&) override { bar_.finish(); }
  void restore(Simulation&, const std::string&) override {}

 private:
  ProgressBar bar_;
  Detail detail_;
};

// VTK frames (frame_NNNN.vtp, every field with a VTK name in particles.hpp) at the start, every
// interval_s and at the stop, and their ParaView index `pvd_name`, rewritten (atomically) with
// each frame so that a run cut short still leaves an index of what it wrote. An earlier run's
// frames in the folder are removed at the start, so that it holds one run; a restarted run
// continues the numbering and the index of the run it continues.
class FrameWriter : public Sampler {
 public:
  FrameWriter(std::string out_dir, double interval_s, std::string pvd_name);
  FrameWriter(const FrameWriter&) = delete;  // its sampling function holds `this`
  FrameWriter& operator=(const FrameWriter&) = delete;
  void on_start(Simulation& sim) override;
  std::string saved_state() const override;
  void restore(Simulation& sim, const std::string& state) override;
  int frames() const { return frame_; }

 private:
  void write(Simulation& sim);
  std::string dir_, pvd_name_, index_;
  int frame_ = 0;
};

// What every step cost and what limited it: the RunSummary's totals.
class StepTotals : public Observer {
 public:
  std::optional<StopReason> on_step(Simulation& sim, const StepInfo& info) override;
  std::string saved_state() const override;
  void restore(Simulation&, const std::string& state) override;
  long limited_by_force = 0, limited_by_acoustic = 0, limited_by_viscous = 0;
  long picard_iterations = 0, cg_iterations = 0;
  double max_cg_residual = 0;
};

// One CSV row per step (time_s, dt_s, limit, kinetic_energy_J, max_speed_ms and, with implicit
// viscosity, picard_iterations, cg_iterations, cg_residual), written at the stop.
class TimeSeriesWriter : public Observer {
 public:
  explicit TimeSeriesWriter(std::string path) : path_(std::move(path)) {}
  void on_start(Simulation& sim) override;
  std::optional<StopReason> on_step(Simulation& sim, const StepInfo& info) override;
  void on_stop(Simulation& sim, const StopReason&) override;
  std::string saved_state() const override;
  void restore(Simulation&, const std::string& state) override;

 private:
  std::string path_, csv_;
  bool implicit_ = false;
};

// A checkpoint (checkpoint.hpp) every interval_s of simulated time after the start and at the
// stop, written atomically to `path` with `run_key` and the saved states of `observers` (the
// run's, this one among them, in the order a restart restores them). Put it last: it saves what
// the others made of the step. A restarted writer keeps the interval of the run it continues
// when given 0.
class CheckpointWriter : public Observer {
 public:
  CheckpointWriter(std::string path, double interval_s, std::string run_key,
                   const std::vector<Observer*>* observers)
      : path_(std::move(path)),
        run_key_(std::move(run_key)),
        interval_s_(interval_s),
        observers_(observers) {}
  void on_start(Simulation& sim) override;
  std::optional<StopReason> on_step(Simulation& sim, const StepInfo&) override;
  void on_stop(Simulation& sim, const StopReason&) override;
  std::string saved_state() const override;
  void restore(Simulation&, const std::string& state) override;
  int written() const { return written_; }

 private:
  void write(Simulation& sim);
  std::string path_, run_key_;
  double interval_s_;
  const std::vector<Observer*>* observers_;
  double next_s_ = 0, last_s_ = -1;
  int written_ = 0;
};

// Writes one frame as VTK XML PolyData (ParaView): every field with a VTK name in particles.hpp.
void write_vtp(const std::string& path, const ParticleArrays<double>& particles);

}  // namespace concal::solver
