#include "concal/solver/device.hpp"

namespace concal::solver {

bool built_with_cuda() {
  return false;
}

std::vector<DeviceInfo> cuda_devices(std::string* why) {
  if (why) *why = "this build has no CUDA backend (configure with CONCAL_CUDA=AUTO or ON)";
  return {};
}

}  // namespace concal::solver
