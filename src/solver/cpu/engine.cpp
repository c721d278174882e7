// The CPU backend: the shared engine in double, run with OpenMP.
#include <omp.h>

#include <algorithm>

#include <fmt/format.h>

#include "../engine_impl.hpp"
#include "concal/analytic/errors.hpp"
#include "concal/solver/device.hpp"

namespace concal::solver {

std::string CpuExec::describe(std::size_t real_bytes) const {
  return fmt::format("cpu ({}, {} OpenMP threads)", real_bytes == 8 ? "double" : "float",
                     omp_get_max_threads());
}

Backend choose_backend(const std::string& name) {
  if (name == "cpu") return Backend::cpu;
  if (name == "cuda") return Backend::cuda;
  if (name == "cpu-float") return Backend::cpu_float;
  if (name == "auto") {
    return built_with_cuda() && !cuda_devices().empty() ? Backend::cuda : Backend::cpu;
  }
  throw InputError(fmt::format("backend '{}' is not auto, cpu, cuda or cpu-float", name));
}

void share_cpu_cores(int jobs) {
  // omp_set_num_threads sets the calling thread's own nthreads-var, which its parallel regions
  // use; other threads keep theirs.
  omp_set_num_threads(std::max(1, omp_get_num_procs() / std::max(1, jobs)));
}

std::string to_string(Backend backend) {
  switch (backend) {
    case Backend::cuda:
      return "cuda";
    case Backend::cpu_float:
      return "cpu-float";
    default:
      return "cpu";
  }
}

std::unique_ptr<Engine> make_cpu_engine(const EngineSetup& setup, bool single_precision) {
  if (single_precision) return std::make_unique<EngineImpl<CpuExec, float>>(setup);
  return std::make_unique<EngineImpl<CpuExec, double>>(setup);
}

}  // namespace concal::solver
