// What the build says about GPUs must match what is there. On a machine without a GPU the
// device test skips with the reason; it never passes silently.
#include <gtest/gtest.h>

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

}  // namespace
