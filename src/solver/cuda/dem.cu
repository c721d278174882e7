// The DEM engine on the GPU: dem_impl.hpp over CudaExec, in double.
#include "../dem_impl.hpp"
#include "concal/analytic/errors.hpp"
#include "concal/solver/device.hpp"
#include "exec.cuh"

namespace concal::solver {

std::unique_ptr<DemEngine> make_cuda_dem_engine(const DemSetup& setup) {
  std::string why;
  if (cuda_devices(&why).empty()) {
    throw InputError("--backend cuda: no usable GPU (" + why + "); use --backend cpu or auto");
  }
  return std::make_unique<DemImpl<CudaExec>>(setup);
}

}  // namespace concal::solver
