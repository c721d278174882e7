// What the build says about GPUs must match what is there. On a machine without a GPU the
// device test skips with the reason; it never passes silently.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "concal/solver/device.hpp"

namespace {

TEST(Device, QueryReportsVisibleGpus) {
  std::string why;
  const auto devices = concal::solver::cuda_devices(&why);
  if (!concal::solver::built_with_cuda()) {
    EXPECT_TRUE(devices.empty());
    GTEST_SKIP() << "no CUDA backend in this build: " << why;
  }
  if (devices.empty()) GTEST_SKIP() << "no GPU visible: " << why;
  for (const auto& d : devices) {
    EXPECT_FALSE(d.name.empty());
    EXPECT_GE(d.compute_major, 7) << d.name;  // the build targets sm_90 with PTX
    EXPECT_GT(d.memory_GiB, 1.0) << d.name;
    EXPECT_GT(d.multiprocessors, 0) << d.name;
  }
}

TEST(Device, RheologyLawsOnTheGpuMatchTheCpu) {
  // The same templates in float on the GPU and on the CPU: equal to float rounding (a few ulp;
  // 1e-5 relative leaves room for fused multiply-adds and device expm1/pow).
  std::vector<float> rates;
  for (float r = 1e-7f; r < 1e5f; r *= 1.9f) rates.push_back(r);
  rates.push_back(0.0f);
  for (auto kind : concal::analytic::kAllModelKinds) {
    concal::analytic::RheologyLaw<float> law;
    law.kind = kind;
    law.tau_y_Pa = 400.0f;
    law.mu = 40.0f;
    law.n = 0.7f;
    law.m_s = 100.0f;
    law.mu_max_Pas = 4e4f;
    law.c_Pas2 = 3.0f;
    std::vector<float> stress, viscosity;
    std::string why;
    if (!concal::solver::gpu_evaluate_law(law, rates, &stress, &viscosity, &why)) {
      GTEST_SKIP() << "no GPU evaluation possible: " << why;
    }
    for (std::size_t i = 0; i < rates.size(); ++i) {
      const float cpu_stress = concal::analytic::stress(law, rates[i]);
      const float cpu_viscosity = concal::analytic::apparent_viscosity(law, rates[i]);
      EXPECT_NEAR(stress[i], cpu_stress, 1e-5f * std::abs(cpu_stress) + 1e-30f)
          << concal::analytic::to_string(kind) << " rate " << rates[i];
      EXPECT_NEAR(viscosity[i], cpu_viscosity, 1e-5f * std::abs(cpu_viscosity))
          << concal::analytic::to_string(kind) << " rate " << rates[i];
    }
  }
}

}  // namespace
