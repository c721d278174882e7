// The run loop (run_loop.hpp), its observers, the VTK frames, and Simulation::run: `concal
// simulate`'s run, the loop with the frame writer, the time series, the totals and the progress.
#include "concal/solver/run_loop.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <type_traits>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"

namespace concal::solver {

namespace fs = std::filesystem;

// A sample is due at the first step at or past its time (1e-12 s: the steps' sums of dt).
constexpr double kDueSlack_s = 1e-12;

namespace {
// Lock-free, so a signal handler may set it.
std::atomic<int> stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);
}  // namespace

bool resumable(const StopReason& stop) {
  return stop.kind == StopKind::interrupted || stop.kind == StopKind::wall_time;
}

void request_stop(int signal) {
  stop_signal.store(signal, std::memory_order_relaxed);
}

int stop_requested() {
  return stop_signal.load(std::memory_order_relaxed);
}

void Observer::restore(Simulation&, const std::string&) {
  throw InputError(
      "this run keeps measurements a checkpoint does not hold, so it cannot continue from one; "
      "run it from the start");
}

RunLoopResult run_loop(Simulation& sim, const std::vector<Observer*>& observers,
                       const Checkpoint* resume) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const Scene& scene = sim.scene();
  RunLoopResult result;
  if (resume) {
    if (resume->observers.size() != observers.size()) {
      throw InputError(
          fmt::format("the checkpoint holds {} observers' states, the run has {}: it "
                      "was written by another command",
                      resume->observers.size(), observers.size()));
    }
    sim.restore(*resume);
    for (std::size_t i = 0; i < observers.size(); ++i) {
      observers[i]->restore(sim, resume->observers[i]);
    }
    for (const Observer* o : observers) {
      if (std::optional<StopReason> stop = o->stop_on_restore(sim)) {
        result.stop = *stop;
        for (Observer* each : observers) each->on_stop(sim, result.stop);
        return result;
      }
    }
  } else {
    for (Observer* o : observers) o->on_start(sim);
  }
  for (;;) {
    if (sim.time_s() >= scene.end_time_s - kDueSlack_s) {
      result.stop = {StopKind::end_time,
                     fmt::format("end time {:.4g} s reached", scene.end_time_s)};
      break;
    }
    if (sim.steps() >= scene.max_steps) {
      result.stop = {StopKind::max_steps, fmt::format("max_steps {} reached at t = {:.4g} s",
                                                      scene.max_steps, sim.time_s())};
      break;
    }
    if (const int signal = stop_requested()) {
      result.stop = {StopKind::interrupted,
                     fmt::format("interrupted (signal {}) at t = {:.4g} s", signal, sim.time_s())};
      break;
    }
    const StepInfo info = sim.step();
    if (!sim.failure().empty()) {
      result.stop = {StopKind::failed, sim.failure()};
      break;
    }
    ++result.steps;
    result.particle_steps += sim.engine().size();
    std::optional<StopReason> stop;
    for (Observer* o : observers) {
      if ((stop = o->on_step(sim, info))) break;
    }
    if (stop) {
      result.stop = *stop;
      break;
    }
  }
  result.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  for (Observer* o : observers) o->on_stop(sim, result.stop);
  return result;
}

void Sampler::on_start(Simulation& sim) {
  call(sim);
  next_s_ = sim.time_s() + interval_s_;
}

std::optional<StopReason> Sampler::on_step(Simulation& sim, const StepInfo&) {
  if (sim.time_s() >= next_s_ - kDueSlack_s) {
    call(sim);
    next_s_ += interval_s_;
  }
  return std::nullopt;
}

void Sampler::on_stop(Simulation& sim, const StopReason& stop) {
  // A run that may go on (interrupted, out of wall time) saves the schedule without the stop's
  // sample, which the samples it goes on to take replace; a finished run's checkpoint keeps it,
  // and restarting it gives the result again without a step.
  if (resumable(stop)) before_stop_ = saved_state();
  if (last_s_ < sim.time_s()) call(sim);
}

std::string Sampler::saved_state() const {
  if (!before_stop_.empty()) return before_stop_;
  StateWriter w;
  save_schedule(w);
  return w.bytes();
}

void Sampler::restore(Simulation&, const std::string& state) {
  StateReader r(state, "the checkpoint");
  restore_schedule(r);
}

void Sampler::save_schedule(StateWriter& w) const {
  w.put(next_s_);
  w.put(last_s_);
}

void Sampler::restore_schedule(StateReader& r) {
  next_s_ = r.real();
  last_s_ = r.real();
}

void Sampler::call(Simulation& sim) {
  fn_(sim);
  last_s_ = sim.time_s();
}

OnEachStep OnEachStep::watching(std::function<void(Simulation&, const StepInfo&)> fn) {
  return OnEachStep([fn = std::move(fn)](Simulation& sim, const StepInfo& info) {
    fn(sim, info);
    return std::optional<StopReason>();
  });
}

std::string RestRule::saved_state() const {
  StateWriter w;
  w.put(since_s_);
  return w.bytes();
}

void RestRule::restore(Simulation&, const std::string& state) {
  StateReader r(state, "the checkpoint");
  since_s_ = r.real();
}

std::optional<StopReason> RestRule::on_step(Simulation& sim, const StepInfo&) {
  if (!armed_(sim)) return std::nullopt;
  const double t = sim.time_s();
  if (sim.max_fluid_speed_ms() >= speed_ms_) {
    since_s_ = -1;
    return std::nullopt;
  }
  if (since_s_ < 0) since_s_ = t;
  return held(t);
}

std::optional<StopReason> RestRule::stop_on_restore(Simulation& sim) const {
  return since_s_ < 0 ? std::nullopt : held(sim.time_s());
}

std::optional<StopReason> RestRule::held(double t) const {
  if (t - since_s_ < hold_s_) return std::nullopt;
  return StopReason{StopKind::at_rest,
                    fmt::format("at rest: fastest particle below {:.3g} m/s for {:.3g} s (since t "
                                "= {:.4g} s)",
                                speed_ms_, hold_s_, since_s_)};
}

void WallTimeLimit::on_start(Simulation&) {
  clock_ = ProgressBar(false);
}

std::optional<StopReason> WallTimeLimit::on_step(Simulation& sim, const StepInfo&) {
  if (max_wall_s_ <= 0 || clock_.elapsed_s() <= max_wall_s_) return std::nullopt;
  return StopReason{
      StopKind::wall_time,
      fmt::format("wall-time limit {:.4g} s reached at t = {:.4g} s", max_wall_s_, sim.time_s())};
}

std::optional<StopReason> ProgressReporter::on_step(Simulation& sim, const StepInfo& info) {
  bar_.update(sim.time_s() / sim.scene().end_time_s, detail_(sim, info));
  return std::nullopt;
}

FrameWriter::FrameWriter(std::string out_dir, double interval_s, std::string pvd_name)
    : Sampler(interval_s, [this](Simulation& sim) { write(sim); }),
      dir_(std::move(out_dir)),
      pvd_name_(std::move(pvd_name)) {
  fs::create_directories(dir_);
}

void FrameWriter::on_start(Simulation& sim) {
  // A reused folder: an earlier run's frames (this writer's own names, frame_NNNN.vtp) would
  // outlast this run's last frame and mix two runs in one folder. Nothing else is touched.
  for (const auto& entry : fs::directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    const bool frame = name.size() == 14 && name.rfind("frame_", 0) == 0 &&
                       name.compare(10, 4, ".vtp") == 0 &&
                       std::all_of(name.begin() + 6, name.begin() + 10,
                                   [](char c) { return c >= '0' && c <= '9'; });
    if (frame && entry.is_regular_file()) fs::remove(entry.path());
  }
  Sampler::on_start(sim);
}

std::string FrameWriter::saved_state() const {
  if (!before_stop_.empty()) return before_stop_;
  StateWriter w;
  save_schedule(w);
  w.put(frame_);
  w.put(index_);
  return w.bytes();
}

void FrameWriter::restore(Simulation&, const std::string& state) {
  StateReader r(state, "the checkpoint");
  restore_schedule(r);
  frame_ = r.int32();
  index_ = r.text();
}

void FrameWriter::write(Simulation& sim) {
  const std::string name = fmt::format("frame_{:04d}.vtp", frame_++);
  write_vtp((fs::path(dir_) / name).string(), sim.snapshot());
  index_ += fmt::format("    <DataSet timestep=\"{:.9g}\" group=\"\" part=\"0\" file=\"{}\"/>\n",
                        sim.time_s(), name);
  write_file_atomically((fs::path(dir_) / pvd_name_).string(),
                        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" "
                        "version=\"0.1\">\n  <Collection>\n" +
                            index_ + "  </Collection>\n</VTKFile>\n");
}

std::optional<StopReason> StepTotals::on_step(Simulation&, const StepInfo& info) {
  if (info.limit == "force") ++limited_by_force;
  if (info.limit == "acoustic") ++limited_by_acoustic;
  if (info.limit == "viscous") ++limited_by_viscous;
  picard_iterations += std::abs(info.picard_iterations);
  cg_iterations += info.cg_iterations;
  max_cg_residual = std::max(max_cg_residual, info.cg_residual);
  return std::nullopt;
}

std::string StepTotals::saved_state() const {
  StateWriter w;
  for (long v : {limited_by_force, limited_by_acoustic, limited_by_viscous, picard_iterations,
                 cg_iterations}) {
    w.put(v);
  }
  w.put(max_cg_residual);
  return w.bytes();
}

void StepTotals::restore(Simulation&, const std::string& state) {
  StateReader r(state, "the checkpoint");
  for (long* v : {&limited_by_force, &limited_by_acoustic, &limited_by_viscous, &picard_iterations,
                  &cg_iterations}) {
    *v = r.integer();
  }
  max_cg_residual = r.real();
}

std::string TimeSeriesWriter::saved_state() const {
  StateWriter w;
  w.put(implicit_);
  w.put(csv_);
  return w.bytes();
}

void TimeSeriesWriter::restore(Simulation&, const std::string& state) {
  StateReader r(state, "the checkpoint");
  implicit_ = r.boolean();
  csv_ = r.text();
}

void CheckpointWriter::on_start(Simulation& sim) {
  next_s_ = sim.time_s() + interval_s_;
}

std::optional<StopReason> CheckpointWriter::on_step(Simulation& sim, const StepInfo&) {
  if (sim.time_s() >= next_s_ - kDueSlack_s) {
    while (next_s_ <= sim.time_s() + kDueSlack_s) next_s_ += interval_s_;
    write(sim);
  }
  return std::nullopt;
}

void CheckpointWriter::on_stop(Simulation& sim, const StopReason&) {
  if (last_s_ < sim.time_s()) write(sim);
}

std::string CheckpointWriter::saved_state() const {
  StateWriter w;
  w.put(interval_s_);
  w.put(next_s_);
  w.put(last_s_);
  w.put(written_);
  return w.bytes();
}

void CheckpointWriter::restore(Simulation& sim, const std::string& state) {
  StateReader r(state, "the checkpoint");
  const double interval_s = r.real();
  next_s_ = r.real();
  last_s_ = r.real();
  written_ = r.int32();
  if (interval_s_ <= 0) {
    interval_s_ = interval_s;
  } else if (interval_s_ != interval_s) {
    next_s_ = sim.time_s() + interval_s_;
  }
}

void CheckpointWriter::write(Simulation& sim) {
  last_s_ = sim.time_s();
  ++written_;
  Checkpoint c = sim.checkpoint();
  c.run_key = run_key_;
  for (const Observer* o : *observers_) c.observers.push_back(o->saved_state());
  write_checkpoint(path_, c);
}

void TimeSeriesWriter::on_start(Simulation& sim) {
  implicit_ = sim.implicit_viscosity();
  csv_ = implicit_ ? "time_s,dt_s,limit,kinetic_energy_J,max_speed_ms,picard_iterations,"
                     "cg_iterations,cg_residual\n"
                   : "time_s,dt_s,limit,kinetic_energy_J,max_speed_ms\n";
}

std::optional<StopReason> TimeSeriesWriter::on_step(Simulation& sim, const StepInfo& info) {
  csv_ += fmt::format("{:.9g},{:.6g},{},{:.9g},{:.9g}", sim.time_s(), info.dt_s, info.limit,
                      sim.kinetic_energy_J(), sim.max_fluid_speed_ms());
  csv_ += implicit_ ? fmt::format(",{},{},{:.3g}\n", info.picard_iterations, info.cg_iterations,
                                  info.cg_residual)
                    : std::string("\n");
  return std::nullopt;
}

void TimeSeriesWriter::on_stop(Simulation&, const StopReason&) {
  write_file_atomically(path_, csv_);
}

namespace {

const char* vtk_type(double) {
  return "Float64";
}
const char* vtk_type(std::uint8_t) {
  return "UInt8";
}
const char* vtk_type(std::int32_t) {
  return "Int32";
}

// One DataArray of `components` interleaved fields (a vector's x, y, z, or one scalar).
template <class T>
void data_array(std::string& out, const char* name, const std::vector<const std::vector<T>*>& parts,
                int n) {
  out += fmt::format(
      "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" "
      "format=\"ascii\">\n",
      vtk_type(T{}), name, parts.size());
  for (int i = 0; i < n; ++i) {
    for (const auto* part : parts) {
      if constexpr (std::is_floating_point_v<T>) {
        out += fmt::format("{:.9g} ", (*part)[static_cast<std::size_t>(i)]);
      } else {
        out += fmt::format("{} ", static_cast<long>((*part)[static_cast<std::size_t>(i)]));
      }
    }
  }
  out += "\n        </DataArray>\n";
}

}  // namespace

void write_vtp(const std::string& path, const ParticleArrays<Real>& P) {
  const int n = P.size();
  std::string out;
  out.reserve(static_cast<std::size_t>(n) * 200);
  out +=
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" "
      "byte_order=\"LittleEndian\">\n";
  out +=
      fmt::format("  <PolyData>\n    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\">\n", n, n);
  // The fields with a VTK name, in the list's order; consecutive fields of one name are the
  // components of one array. The positions are the points, everything else point data.
  struct Array {
    const char* name;
    std::vector<const std::vector<double>*> reals;
    std::vector<const std::vector<std::uint8_t>*> bytes;
    std::vector<const std::vector<std::int32_t>*> ints;
  };
  std::vector<Array> arrays;
  std::string points, point_data;
  for_each_field(P, [&](const char*, const auto& values, FieldRole, const char* vtk) {
    if (!vtk) return;
    if (arrays.empty() || std::string_view(arrays.back().name) != vtk)
      arrays.push_back({vtk, {}, {}, {}});
    using T = typename std::decay_t<decltype(values)>::value_type;
    if constexpr (std::is_same_v<T, double>) arrays.back().reals.push_back(&values);
    if constexpr (std::is_same_v<T, std::uint8_t>) arrays.back().bytes.push_back(&values);
    if constexpr (std::is_same_v<T, std::int32_t>) arrays.back().ints.push_back(&values);
  });
  for (const Array& a : arrays) {
    std::string& target = std::string_view(a.name) == "position_m" ? points : point_data;
    if (!a.reals.empty()) data_array(target, a.name, a.reals, n);
    if (!a.bytes.empty()) data_array(target, a.name, a.bytes, n);
    if (!a.ints.empty()) data_array(target, a.name, a.ints, n);
  }
  out += "      <Points>\n" + points + "      </Points>\n      <PointData>\n" + point_data;
  out += "      </PointData>\n      <Verts>\n";
  out += "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (int i = 0; i < n; ++i) out += fmt::format("{} ", i);
  out +=
      "\n        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" "
      "format=\"ascii\">\n";
  for (int i = 0; i < n; ++i) out += fmt::format("{} ", i + 1);
  out += "\n        </DataArray>\n      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
  write_file_atomically(path, out);
}

RunSummary Simulation::run(const RunOptions& options, const std::vector<Observer*>& measurements) {
  StepTotals totals;
  std::vector<Observer*> observers{&totals};
  observers.insert(observers.end(), measurements.begin(), measurements.end());
  std::optional<TimeSeriesWriter> series;
  std::optional<FrameWriter> frames;
  if (!options.out_dir.empty()) {
    fs::create_directories(options.out_dir);
    series.emplace((fs::path(options.out_dir) / "timeseries.csv").string());
    frames.emplace(options.out_dir,
                   options.vtk_every_s > 0 ? options.vtk_every_s : scene_.output_interval_s,
                   "run.pvd");
    observers.push_back(&*series);
    observers.push_back(&*frames);
  }
  ProgressReporter progress(options.progress, [](Simulation& sim, const StepInfo& info) {
    return fmt::format("t = {:.4g} s  step {}  dt {:.3g} s ({})", sim.time_s(), sim.steps(),
                       info.dt_s, info.limit);
  });
  observers.push_back(&progress);
  std::optional<CheckpointWriter> checkpoints;
  // A restarted run keeps writing checkpoints (at the interval it is given, else the one it
  // continues): the writer is one of the observers whose states the checkpoint holds.
  if (options.checkpoint_every_s > 0 || options.restart) {
    checkpoints.emplace(options.checkpoint_path, options.checkpoint_every_s, options.run_key,
                        &observers);
    observers.push_back(&*checkpoints);
  }
  if (options.restart) require_run(*options.restart, options.run_key);
  const double started_at_s = options.restart ? options.restart->time_s : 0.0;
  const RunLoopResult loop = run_loop(*this, observers, options.restart);
  RunSummary summary;
  summary.stages = stage_names_;
  summary.viscosity_integration = viscosity_choice_;
  summary.backend = engine_->description();
  summary.wall_s = loop.wall_s;
  summary.steps = steps_;
  summary.final_time_s = time_s_;
  summary.failed = loop.stop.kind == StopKind::failed;
  summary.failure = summary.failed ? loop.stop.message : std::string();
  summary.interrupted = loop.stop.kind == StopKind::interrupted;
  summary.started_at_s = started_at_s;
  summary.limited_by_force = totals.limited_by_force;
  summary.limited_by_acoustic = totals.limited_by_acoustic;
  summary.limited_by_viscous = totals.limited_by_viscous;
  summary.picard_iterations = totals.picard_iterations;
  summary.cg_iterations = totals.cg_iterations;
  summary.max_cg_residual = totals.max_cg_residual;
  summary.dem_sub_steps = dem_sub_steps_;
  summary.bytes_per_particle = engine_->bytes_per_particle();
  const auto& P = snapshot();  // also leaves the host mirror current for the caller
  summary.particles = P.size();
  for (int i = 0; i < P.size(); ++i) {
    (P.kind[i] == std::uint8_t(ParticleKind::fluid) ? summary.fluid_particles
                                                    : summary.wall_particles)++;
  }
  summary.removed_particles = removed_;
  summary.particle_steps_per_s =
      loop.wall_s > 0 ? static_cast<double>(loop.particle_steps) / loop.wall_s : 0;
  summary.wall_s_per_physical_s =
      time_s_ > started_at_s ? loop.wall_s / (time_s_ - started_at_s) : 0;
  return summary;
}

}  // namespace concal::solver
