// A run's restart file: everything a Simulation and its observers carry from one step to the
// next, so that a run continued from it takes the steps the run that wrote it took, bit for bit
// on the same backend and build. Written by the CheckpointWriter observer (run_loop.hpp) with
// `--checkpoint-every-s`, read with `--restart FILE`.
//
// Writing a checkpoint makes the writing run build its neighbour list anew at the next step, as
// the restarted run must (the list's reuse depends on where the particles were when it was built,
// which the file does not hold); a run that writes checkpoints therefore differs from one that
// does not by the rounding of one re-sort per checkpoint, as any re-sort does.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "concal/solver/dem.hpp"
#include "concal/solver/engine.hpp"
#include "concal/solver/particles.hpp"

namespace concal::solver {

struct Checkpoint {
  // What the run is: its command's settings and scene (everything but the end time and
  // max_steps, which a restart may extend), the backend and the build; a restart must match it.
  std::string run_key;
  double time_s = 0;
  long steps = 0;
  long force_evaluations = 0;
  int removed_particles = 0;
  bool forces_current = false;  // the particles' accelerations are the next predictor's forces
  std::vector<int> removable_walls;
  std::vector<std::string> wall_events;
  ParticleArrays<double> particles;
  EngineCarry engine;
  // With aggregate (docs/dem.md): the DEM's state, and the pieces as the simulation holds them
  // between steps (poses, the paste's last loads, the coupled solve's last viscous load and
  // velocity change, which pieces it couples) and the walls that have left; empty without.
  struct Aggregate {
    DemState dem;
    std::vector<DemBody> poses;
    std::vector<double> loads, viscous_loads, viscous_change;
    std::vector<int> coupled_pieces, removed_walls;
    long dem_sub_steps = 0;
    int departed = 0;
  } aggregate;
  std::vector<std::string> observers;  // each observer's saved_state(), in the run's order
  std::string source;                  // the file it was read from, for messages (not written)
};

// A binary stream of plain values (native byte order: a checkpoint is read on the machine type
// that wrote it), for the checkpoint and the observers' saved states.
class StateWriter {
 public:
  void put(double v) { raw(&v, sizeof v); }
  void put(long v) { raw(&v, sizeof v); }
  void put(int v) { raw(&v, sizeof v); }
  void put(bool v) { put(int(v)); }
  void put(const std::string& s);
  template <class T>
  void put_array(const std::vector<T>& v) {
    put(long(v.size()));
    raw(v.data(), v.size() * sizeof(T));
  }
  const std::string& bytes() const { return bytes_; }

 private:
  void raw(const void* data, std::size_t size);
  std::string bytes_;
};

// Reads what a StateWriter wrote; throws InputError naming `source` when the bytes run out or a
// count is impossible (a truncated or foreign file).
class StateReader {
 public:
  StateReader(const std::string& bytes, std::string source)
      : bytes_(bytes), source_(std::move(source)) {}
  double real();
  long integer();
  int int32();
  bool boolean() { return int32() != 0; }
  std::string text();
  template <class T>
  std::vector<T> array() {
    const long count = integer();
    if (count < 0 || std::size_t(count) > (bytes_.size() - at_) / sizeof(T)) fail();
    std::vector<T> v(static_cast<std::size_t>(count));
    raw(v.data(), v.size() * sizeof(T));
    return v;
  }
  bool done() const { return at_ == bytes_.size(); }

 private:
  [[noreturn]] void fail() const;
  void raw(void* data, std::size_t size);
  const std::string& bytes_;
  std::string source_;
  std::size_t at_ = 0;
};

// Atomically (files.hpp); throws InputError when the file cannot be written.
void write_checkpoint(const std::string& path, const Checkpoint& checkpoint);
// Throws InputError naming the file unless `checkpoint` was written by the run `run_key` names
// (its command, settings, scene, backend and build).
void require_run(const Checkpoint& checkpoint, const std::string& run_key);
// Throws InputError naming the file when it is not a concal checkpoint of this version.
Checkpoint read_checkpoint(const std::string& path);
// The same from the file's bytes; `source` names it in errors.
Checkpoint parse_checkpoint(const std::string& bytes, const std::string& source);

}  // namespace concal::solver
