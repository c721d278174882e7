// The CPU backend: the shared engine in double, run with OpenMP.
#include <omp.h>

#include <fmt/format.h>

#include "../engine_impl.hpp"

namespace concal::solver {

std::string CpuExec::describe(std::size_t real_bytes) const {
  return fmt::format("cpu ({}, {} OpenMP threads)", real_bytes == 8 ? "double" : "float",
                     omp_get_max_threads());
}

std::unique_ptr<Engine> make_cpu_engine(const EngineSetup& setup) {
  return std::make_unique<EngineImpl<CpuExec, double>>(setup);
}

}  // namespace concal::solver
