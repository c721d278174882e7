// Which accelerators this build can use. Built with CUDA, it asks the driver; without, it reports
// none. `--backend auto` (later issues) picks CUDA exactly when cuda_device_count() > 0.
#pragma once

#include <string>
#include <vector>

#include "concal/analytic/rheology.hpp"
#include "concal/solver/engine.hpp"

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

// Device memory in use now (total − free) in bytes; 0 without CUDA or a GPU.
double gpu_memory_used_bytes();

// --backend: "cpu", "cuda" (checked when the engine starts: InputError without a GPU) or "auto"
// (CUDA exactly when this build has it and a GPU is visible). InputError for another name.
Backend choose_backend(const std::string& name);
std::string to_string(Backend backend);

// Runs that share the CPU (a batch of slumps, one host thread each) split its cores: the CPU
// engine's OpenMP team on the calling thread gets `share` of them (at least one), so `jobs` runs
// at once do not oversubscribe the cores.
void share_cpu_cores(int jobs);

// Evaluates stress and apparent viscosity of a law at each rate on the GPU (float), with the same
// templates the CPU uses. False (with the reason) without CUDA or without a GPU.
bool gpu_evaluate_law(const analytic::RheologyLaw<float>& law, const std::vector<float>& rates,
                      std::vector<float>* stress, std::vector<float>* viscosity,
                      std::string* why = nullptr);

}  // namespace concal::solver
