// The run loop around Simulation::step(): output frames, time series, progress, summary.
#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "concal/analytic/errors.hpp"
#include "concal/solver/files.hpp"
#include "concal/solver/progress.hpp"
#include "concal/solver/simulation.hpp"

namespace concal::solver {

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

RunSummary Simulation::run(const RunOptions& options) {
  RunSummary summary;
  summary.stages = stage_names_;
  summary.viscosity_integration = viscosity_choice_;
  summary.backend = engine_->description();
  namespace fs = std::filesystem;
  const bool files = !options.out_dir.empty();
  const double frame_every =
      options.vtk_every_s > 0 ? options.vtk_every_s : scene_.output_interval_s;
  std::string series = physics_.implicit_viscosity
                           ? "time_s,dt_s,limit,kinetic_energy_J,max_speed_ms,picard_iterations,"
                             "cg_iterations,cg_residual\n"
                           : "time_s,dt_s,limit,kinetic_energy_J,max_speed_ms\n";
  std::string pvd;
  int frame = 0;
  auto write_frame = [&] {
    if (!files) return;
    const std::string name = fmt::format("frame_{:04d}.vtp", frame++);
    write_vtp((fs::path(options.out_dir) / name).string(), snapshot());
    pvd += fmt::format("    <DataSet timestep=\"{:.9g}\" group=\"\" part=\"0\" file=\"{}\"/>\n",
                       time_s_, name);
  };
  if (files) fs::create_directories(options.out_dir);
  if (!options.quiet) {
    fmt::print(
        "concal simulate {}: {} particles, h = {:.4g} m, c0 = {:.4g} m/s\n  backend: {}\n  "
        "stages: ",
        scene_.source, engine_->size(), physics_.kernel.h, physics_.c0, engine_->description());
    for (std::size_t i = 0; i < stage_names_.size(); ++i) {
      fmt::print("{}{}", i ? " → " : "", stage_names_[i]);
    }
    fmt::print("\n  viscosity: {}\n", viscosity_choice_);
  }
  write_frame();
  double next_frame = frame_every;
  ProgressBar progress(options.progress);
  long particle_steps = 0;
  while (time_s_ < scene_.end_time_s - 1e-12 && steps_ < scene_.max_steps) {
    const StepInfo info = step();
    particle_steps += engine_->size();
    if (info.limit == "force") ++summary.limited_by_force;
    if (info.limit == "acoustic") ++summary.limited_by_acoustic;
    if (info.limit == "viscous") ++summary.limited_by_viscous;
    summary.picard_iterations += std::abs(info.picard_iterations);
    summary.cg_iterations += info.cg_iterations;
    summary.max_cg_residual = std::max(summary.max_cg_residual, info.cg_residual);
    series += fmt::format("{:.9g},{:.6g},{},{:.9g},{:.9g}", time_s_, info.dt_s, info.limit,
                          kinetic_energy_J(), max_fluid_speed_ms());
    series += physics_.implicit_viscosity ? fmt::format(",{},{},{:.3g}\n", info.picard_iterations,
                                                        info.cg_iterations, info.cg_residual)
                                          : std::string("\n");
    if (!failure_.empty()) {
      summary.failed = true;
      summary.failure = failure_;
      break;
    }
    if (time_s_ >= next_frame - 1e-12) {
      write_frame();
      next_frame += frame_every;
    }
    progress.update(time_s_ / scene_.end_time_s,
                    fmt::format("t = {:.4g} s  step {}  dt {:.3g} s ({})", time_s_, steps_,
                                info.dt_s, info.limit));
  }
  progress.finish();
  summary.wall_s = progress.elapsed_s();
  summary.steps = steps_;
  summary.final_time_s = time_s_;
  summary.bytes_per_particle = engine_->bytes_per_particle();
  const auto& P = snapshot();  // also leaves the host mirror current for the caller
  summary.particles = P.size();
  for (int i = 0; i < P.size(); ++i) {
    (P.kind[i] == std::uint8_t(ParticleKind::fluid) ? summary.fluid_particles
                                                    : summary.wall_particles)++;
  }
  summary.removed_particles = removed_;
  summary.particle_steps_per_s =
      summary.wall_s > 0 ? static_cast<double>(particle_steps) / summary.wall_s : 0;
  summary.wall_s_per_physical_s = time_s_ > 0 ? summary.wall_s / time_s_ : 0;
  if (files) {
    write_frame();  // the final state (or the state at failure)
    write_file_atomically((fs::path(options.out_dir) / "timeseries.csv").string(), series);
    std::string index = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n";
    index.append("  <Collection>\n").append(pvd).append("  </Collection>\n</VTKFile>\n");
    write_file_atomically((fs::path(options.out_dir) / "run.pvd").string(), index);
  }
  return summary;
}

}  // namespace concal::solver
