// What the build says about GPUs must match what is there. On a machine without a GPU the
// device test skips with the reason; it never passes silently.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "concal/solver/device.hpp"
#include "concal/solver/engine.hpp"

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

namespace engine_parity {

using namespace concal::solver;

// A random 3-D particle set: fluid above a wall slab, random velocities and densities, a
// bi-viscosity law, density diffusion and artificial viscosity, so that every force stage has work.
ParticleArrays<double> random_particles(unsigned seed, double dp, EngineSetup* setup) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double L = 20 * dp;
  ParticleArrays<double> p;
  const int n = 20 * 20 * 20;
  for (int i = 0; i < n; ++i) {
    // Positions representable in float, so both backends start from the same particles.
    const auto f = [](double v) { return static_cast<double>(static_cast<float>(v)); };
    const bool wall = i < n / 8;
    const double z = wall ? -3 * dp * u(rng) : L * u(rng);
    p.add(wall ? ParticleKind::boundary : ParticleKind::fluid, {f(L * u(rng)), f(L * u(rng)), f(z)},
          f(1000.0 * (1 + 0.01 * (u(rng) - 0.5))), f(1000.0 * dp * dp * dp), wall ? 0 : -1);
    if (!wall) {
      p.vx.back() = f(0.2 * (u(rng) - 0.5));
      p.vy.back() = f(0.2 * (u(rng) - 0.5));
      p.vz.back() = f(0.2 * (u(rng) - 0.5));
    }
  }
  PhysicsParams<double>& ph = setup->physics;
  ph.dimension = 3;
  ph.kernel = WendlandC2<double>::make(3, 1.2 * std::sqrt(3.0) * dp);
  ph.rho0 = 1000;
  ph.c0 = 20;
  ph.tait_b = ph.c0 * ph.c0 * ph.rho0 / 7;
  ph.eta2 = 0.01 * ph.kernel.h * ph.kernel.h;
  ph.gravity[2] = ph.hydrostatic_gravity[2] = -9.81;
  ph.density_diffusion = 0.1;
  ph.artificial_viscosity = 0.01;
  ph.law.kind = concal::analytic::ModelKind::bi_viscosity;
  ph.law.tau_y_Pa = 50;
  ph.law.mu = 5;
  ph.law.mu_max_Pas = 500;
  for (int a = 0; a < 3; ++a) {
    setup->domain.lo[a] = -4 * dp;
    setup->domain.hi[a] = L + dp;
    setup->domain.active[a] = true;
  }
  setup->has_walls = true;
  return p;
}

// The force stages of one evaluation; `fused`: continuity and momentum in their shared pass (what
// the simulation runs), otherwise each in its own pass.
void evaluate(Engine& e, bool fused) {
  e.neighbour_search();
  e.equation_of_state();
  e.no_slip();
  e.rheology();
  if (fused) {
    e.continuity_and_momentum();
  } else {
    e.continuity();
    e.momentum();
  }
}

// ‖Δ‖/‖·‖ over all particles of dρ/dt, and over the fluid of a and η, between `a` and `b`
// (matched by position: both sorts are stable over the same keys, but stay independent of order).
std::array<double, 3> relative_differences(const ParticleArrays<double>& a,
                                           const ParticleArrays<double>& b) {
  std::map<std::array<double, 3>, int> where;
  for (int i = 0; i < b.size(); ++i) where[{b.x[i], b.y[i], b.z[i]}] = i;
  double d_drho = 0, n_drho = 0, d_acc = 0, n_acc = 0, d_eta = 0, n_eta = 0;
  for (int i = 0; i < a.size(); ++i) {
    const auto it = where.find({a.x[i], a.y[i], a.z[i]});
    if (it == where.end()) return {INFINITY, INFINITY, INFINITY};  // a particle went missing
    const int j = it->second;
    d_drho += std::pow(a.drho[i] - b.drho[j], 2);
    n_drho += a.drho[i] * a.drho[i];
    if (a.kind[i] != 0) continue;
    d_acc += std::pow(a.ax[i] - b.ax[j], 2) + std::pow(a.ay[i] - b.ay[j], 2) +
             std::pow(a.az[i] - b.az[j], 2);
    n_acc += a.ax[i] * a.ax[i] + a.ay[i] * a.ay[i] + a.az[i] * a.az[i];
    d_eta += std::pow(a.eta[i] - b.eta[j], 2);
    n_eta += a.eta[i] * a.eta[i];
  }
  return {std::sqrt(d_drho / n_drho), std::sqrt(d_acc / n_acc), std::sqrt(d_eta / n_eta)};
}

// The same stages on the same particles: `other` (float) against the CPU reference (double).
// Float sums over ~300 neighbours carry ~√300 · 6e-8 ≈ 1e-6 relative rounding; 1e-5 (the issue's
// bound) leaves a factor ten, norm-wise over all particles.
void expect_parity_with_the_reference(Engine& other, const EngineSetup& setup,
                                      const ParticleArrays<double>& start) {
  auto cpu = make_cpu_engine(setup);
  cpu->upload(start);
  other.upload(start);
  evaluate(*cpu, /*fused=*/false);
  evaluate(other, /*fused=*/true);
  ParticleArrays<double> a, b;
  cpu->download(&a);
  other.download(&b);
  ASSERT_EQ(a.size(), b.size());
  const auto [e_drho, e_acc, e_eta] = relative_differences(a, b);
  std::printf("parity: ‖Δ dρ/dt‖/‖dρ/dt‖ = %.3g, ‖Δa‖/‖a‖ = %.3g, ‖Δη‖/‖η‖ = %.3g (%s)\n", e_drho,
              e_acc, e_eta, other.description().c_str());
  EXPECT_LT(e_drho, 1e-5);
  EXPECT_LT(e_acc, 1e-5);
  EXPECT_LT(e_eta, 1e-5);
}

TEST(EngineParity, DensityRateAndAccelerationMatchTheCpu) {
  EngineSetup setup;
  const ParticleArrays<double> start = random_particles(7, 0.01, &setup);
  std::unique_ptr<Engine> gpu;
  try {
    gpu = make_cuda_engine(setup);
  } catch (const std::exception& e) {
    GTEST_SKIP() << "no CUDA engine: " << e.what();
  }
  expect_parity_with_the_reference(*gpu, setup, start);
}

TEST(EngineParity, FloatCpuEngineMatchesTheDoubleReference) {
  // The GPU's arithmetic (float) through the CPU engine: the same bound as the CUDA parity, run
  // on every machine, so float rounding in the shared kernels is checked without a GPU.
  EngineSetup setup;
  const ParticleArrays<double> start = random_particles(7, 0.01, &setup);
  auto single = make_cpu_engine(setup, /*single_precision=*/true);
  EXPECT_EQ(single->backend(), Backend::cpu_float);
  expect_parity_with_the_reference(*single, setup, start);
}

TEST(EngineParity, FusedForcesPassMatchesTheSeparateStages) {
  // stages/forces.hpp adds the continuity and momentum terms in the same order as the two
  // separate passes, so in double on the CPU the results agree to the last bits (1e-13 leaves
  // room for a compiler contracting the two loops differently); on the GPU in float the same
  // order gives agreement to float rounding (1e-6).
  EngineSetup setup;
  const ParticleArrays<double> start = random_particles(11, 0.01, &setup);
  std::vector<std::pair<std::unique_ptr<Engine>, double>> engines;
  engines.emplace_back(make_cpu_engine(setup), 1e-13);
  engines.emplace_back(make_cpu_engine(setup, /*single_precision=*/true), 1e-6);
  try {
    engines.emplace_back(make_cuda_engine(setup), 1e-6);
  } catch (const std::exception& e) {
    std::printf("CUDA engine not compared (%s)\n", e.what());
  }
  for (auto& [engine, bound] : engines) {
    ParticleArrays<double> separate, fused;
    engine->upload(start);
    evaluate(*engine, /*fused=*/false);
    engine->download(&separate);
    engine->upload(start);
    evaluate(*engine, /*fused=*/true);
    engine->download(&fused);
    const auto d = relative_differences(separate, fused);
    for (double v : d) EXPECT_LE(v, bound) << engine->description();
  }
}

}  // namespace engine_parity
