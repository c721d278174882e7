// The rheology laws of src/analytic evaluated on the GPU in float: the same CONCAL_HD templates
// the CPU runs. Used by tests/test_device.cpp to compare GPU and CPU values on a GPU machine, and
// compiled in CI to keep the laws device-clean.
#include <cuda_runtime.h>

#include <string>
#include <vector>

#include "concal/analytic/rheology.hpp"
#include "concal/solver/device.hpp"

namespace concal::solver {
namespace {

__global__ void evaluate_laws(analytic::RheologyLaw<float> law, const float* rate, float* stress,
                              float* viscosity, int n) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  stress[i] = analytic::stress(law, rate[i]);
  viscosity[i] = analytic::apparent_viscosity(law, rate[i]);
}

}  // namespace

bool gpu_evaluate_law(const analytic::RheologyLaw<float>& law, const std::vector<float>& rates,
                      std::vector<float>* stress, std::vector<float>* viscosity, std::string* why) {
  const int n = static_cast<int>(rates.size());
  float *d_rate = nullptr, *d_stress = nullptr, *d_viscosity = nullptr;
  auto fail = [&](cudaError_t status) {
    if (why) *why = cudaGetErrorString(status);
    cudaFree(d_rate);
    cudaFree(d_stress);
    cudaFree(d_viscosity);
    return false;
  };
  const size_t bytes = sizeof(float) * static_cast<size_t>(n);
  cudaError_t status = cudaMalloc(&d_rate, bytes);
  if (status == cudaSuccess) status = cudaMalloc(&d_stress, bytes);
  if (status == cudaSuccess) status = cudaMalloc(&d_viscosity, bytes);
  if (status == cudaSuccess)
    status = cudaMemcpy(d_rate, rates.data(), bytes, cudaMemcpyHostToDevice);
  if (status != cudaSuccess) return fail(status);
  evaluate_laws<<<(n + 127) / 128, 128>>>(law, d_rate, d_stress, d_viscosity, n);
  status = cudaGetLastError();
  if (status == cudaSuccess) status = cudaDeviceSynchronize();
  if (status != cudaSuccess) return fail(status);
  stress->resize(static_cast<size_t>(n));
  viscosity->resize(static_cast<size_t>(n));
  status = cudaMemcpy(stress->data(), d_stress, bytes, cudaMemcpyDeviceToHost);
  if (status == cudaSuccess) {
    status = cudaMemcpy(viscosity->data(), d_viscosity, bytes, cudaMemcpyDeviceToHost);
  }
  if (status != cudaSuccess) return fail(status);
  cudaFree(d_rate);
  cudaFree(d_stress);
  cudaFree(d_viscosity);
  return true;
}

}  // namespace concal::solver
