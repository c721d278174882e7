#include "concal/analytic/errors.hpp"
#include "concal/solver/dem.hpp"
#include "concal/solver/device.hpp"
#include "concal/solver/engine.hpp"

namespace concal::solver {

namespace {
constexpr const char* kNoCudaBackend =
    "--backend cuda: this build has no CUDA backend (configure with CONCAL_CUDA=AUTO or ON where "
    "nvcc is installed); use --backend cpu or auto";
}  // namespace

bool built_with_cuda() {
  return false;
}

std::vector<DeviceInfo> cuda_devices(std::string* why) {
  if (why) *why = "this build has no CUDA backend (configure with CONCAL_CUDA=AUTO or ON)";
  return {};
}

bool gpu_evaluate_law(const analytic::RheologyLaw<float>&, const std::vector<float>&,
                      std::vector<float>*, std::vector<float>*, std::string* why) {
  if (why) *why = "this build has no CUDA backend";
  return false;
}

double gpu_memory_used_bytes() {
  return 0;
}

std::unique_ptr<Engine> make_cuda_engine(const EngineSetup&) {
  throw InputError(kNoCudaBackend);
}

std::unique_ptr<DemEngine> make_cuda_dem_engine(const DemSetup&) {
  throw InputError(kNoCudaBackend);
}

}  // namespace concal::solver
