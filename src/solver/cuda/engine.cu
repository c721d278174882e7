// The CUDA backend: the shared engine (engine_impl.hpp) in float with the whole state on the GPU.
#include <cstring>

#include "../engine_impl.hpp"
#include "concal/analytic/errors.hpp"
#include "concal/solver/device.hpp"
#include "exec.cuh"

namespace concal::solver {

std::unique_ptr<Engine> make_cuda_engine(const EngineSetup& setup) {
  std::string why;
  if (cuda_devices(&why).empty()) {
    throw InputError("--backend cuda: no usable GPU (" + why + "); use --backend cpu or auto");
  }
  return std::make_unique<EngineImpl<CudaExec, float>>(setup);
}

}  // namespace concal::solver
