#include "concal/solver/checkpoint.hpp"

#include <fmt/format.h>
#include <cstring>
#include <type_traits>
#include <vector>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"

namespace concal::solver {

namespace {

// The file's first bytes; the version changes with whatever a checkpoint holds.
// 2: free bodies in the body table; 3: the aggregate's state
constexpr char kMagic[] = "concal checkpoint 3\n";

}  // namespace

void StateWriter::put(const std::string& s) {
  put(long(s.size()));
  raw(s.data(), s.size());
}

void StateWriter::raw(const void* data, std::size_t size) {
  bytes_.append(static_cast<const char*>(data), size);
}

void StateReader::fail() const {
  throw InputError(
      fmt::format("{}: not a whole concal checkpoint (cut short at byte {}); give the "
                  "file a run wrote, or start afresh",
                  source_, at_));
}

void StateReader::raw(void* data, std::size_t size) {
  if (size > bytes_.size() - at_) fail();
  if (size > 0) std::memcpy(data, bytes_.data() + at_, size);
  at_ += size;
}

double StateReader::real() {
  double v;
  raw(&v, sizeof v);
  return v;
}

long StateReader::integer() {
  long v;
  raw(&v, sizeof v);
  return v;
}

int StateReader::int32() {
  int v;
  raw(&v, sizeof v);
  return v;
}

std::string StateReader::text() {
  const long size = integer();
  if (size < 0 || std::size_t(size) > bytes_.size() - at_) fail();
  std::string s(static_cast<std::size_t>(size), '\0');
  raw(s.data(), s.size());
  return s;
}

// The aggregate's fields in the file's order, for writing and reading alike.
template <class Aggregate, class Fn>
void for_each_aggregate_field(Aggregate& g, Fn&& fn) {
  fn(g.dem.time_s);
  fn(g.dem.bodies);
  fn(g.dem.slot_partners);
  fn(g.dem.slot_springs_m);
  fn(g.poses);
  fn(g.loads);
  fn(g.viscous_loads);
  fn(g.viscous_change);
  fn(g.coupled_pieces);
  fn(g.removed_walls);
  fn(g.dem_sub_steps);
  fn(g.departed);
}

template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};

void write_checkpoint(const std::string& path, const Checkpoint& c) {
  StateWriter w;
  w.put(c.run_key);
  w.put(c.time_s);
  w.put(c.steps);
  w.put(c.force_evaluations);
  w.put(c.removed_particles);
  w.put(c.forces_current);
  w.put_array(c.removable_walls);
  w.put(long(c.wall_events.size()));
  for (const auto& e : c.wall_events) w.put(e);
  for_each_field(c.particles, [&](const char*, const auto& values, FieldRole, const char*) {
    w.put_array(values);
  });
  for (const auto& a : c.engine.viscous_acceleration) w.put_array(a);
  w.put(c.engine.wall_ghosts);
  w.put_array(c.engine.body_poses);
  w.put_array(c.engine.body_steps);
  for_each_aggregate_field(c.aggregate, [&](const auto& v) {
    if constexpr (IsVector<std::decay_t<decltype(v)>>::value) {
      w.put_array(v);
    } else {
      w.put(v);
    }
  });
  w.put(long(c.observers.size()));
  for (const auto& o : c.observers) w.put(o);
  write_file_atomically(path, std::string(kMagic) + w.bytes());
}

void require_run(const Checkpoint& c, const std::string& run_key) {
  if (c.run_key == run_key) return;
  throw InputError(fmt::format(
      "{}: the checkpoint was written by another run (another scene, option, backend or concal "
      "build); restart with the command that wrote it",
      c.source));
}

Checkpoint read_checkpoint(const std::string& path) {
  return parse_checkpoint(read_file(path, "the checkpoint"), path);
}

Checkpoint parse_checkpoint(const std::string& file, const std::string& path) {
  const std::size_t magic = sizeof kMagic - 1;
  if (file.compare(0, magic, kMagic) != 0) {
    throw InputError(fmt::format(
        "{}: not a concal checkpoint of this version ({}); give a file --checkpoint-every-s wrote",
        path, std::string(kMagic, magic - 1)));
  }
  const std::string body = file.substr(magic);
  StateReader r(body, path);
  Checkpoint c;
  c.source = path;
  c.run_key = r.text();
  c.time_s = r.real();
  c.steps = r.integer();
  c.force_evaluations = r.integer();
  c.removed_particles = r.int32();
  c.forces_current = r.boolean();
  c.removable_walls = r.array<int>();
  const long events = r.integer();
  for (long i = 0; i < events; ++i) c.wall_events.push_back(r.text());
  std::size_t particles = 0;
  bool first = true, same = true;
  for_each_field(c.particles, [&](const char*, auto& values, FieldRole, const char*) {
    values = r.array<typename std::decay_t<decltype(values)>::value_type>();
    if (!first && values.size() != particles) same = false;
    particles = values.size();
    first = false;
  });
  for (auto& a : c.engine.viscous_acceleration) a = r.array<double>();
  c.engine.wall_ghosts = r.boolean();
  c.engine.body_poses = r.array<BodyPose>();
  c.engine.body_steps = r.array<BodyStep>();
  for_each_aggregate_field(c.aggregate, [&](auto& v) {
    using T = std::decay_t<decltype(v)>;
    if constexpr (IsVector<T>::value) {
      v = r.array<typename T::value_type>();
    } else if constexpr (std::is_same_v<T, double>) {
      v = r.real();
    } else if constexpr (std::is_same_v<T, long>) {
      v = r.integer();
    } else {
      v = r.int32();
    }
  });
  const long observers = r.integer();
  for (long i = 0; i < observers; ++i) c.observers.push_back(r.text());
  if (!r.done() || !same) {
    throw InputError(
        fmt::format("{}: not a whole concal checkpoint (its arrays disagree); give "
                    "the file a run wrote, or start afresh",
                    path));
  }
  return c;
}

}  // namespace concal::solver
