// Which accelerators this build can use. Built with CUDA, it asks the driver; without, it reports
// none. `--backend auto` (later issues) picks CUDA exactly when cuda_device_count() > 0.
#pragma once

#include <string>
#include <vector>

namespace concal::solver {

struct DeviceInfo {
  std::string name;
  int compute_major = 0;
  int compute_minor = 0;
  double memory_GiB = 0;
  int multiprocessors = 0;
};

// True when this executable contains the CUDA backend.
bool built_with_cuda();

// The CUDA devices visible now (empty without CUDA, without a driver, or without a GPU); `why`
// receives the driver's message when the query fails.
std::vector<DeviceInfo> cuda_devices(std::string* why = nullptr);

}  // namespace concal::solver
