// SPH core: kernel, neighbour search, scene validation, stages, and the verification cases with
// their analytic answers (validation-references.md §6–9).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <string>

#include "concal/analytic/errors.hpp"
#include "concal/solver/kernel.hpp"
#include "concal/solver/neighbours.hpp"
#include "concal/solver/scene.hpp"
#include "concal/solver/simulation.hpp"
#include "concal/virtual_rheometer/verification.hpp"

namespace {

using namespace concal::solver;
using concal::virtual_rheometer::run_verification;

TEST(Kernel, NormalisedAndSmooth) {
  // ∫W = 1 by radial quadrature (independent of the lattice sum in the verification case).
  for (int dim : {2, 3}) {
    const auto k = WendlandC2<double>::make(dim, 0.7);
    double integral = 0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
      const double r = (i + 0.5) * 1.4 / n;
      const double shell = dim == 2 ? 2 * M_PI * r : 4 * M_PI * r * r;
      integral += k.value(r) * shell * 1.4 / n;
    }
    EXPECT_NEAR(integral, 1.0, 1e-8) << dim << "-D";
    // The paper's printed (2 − q)⁴(1 + 2q) with the same α_D would integrate to 16.
    // Gradient factor = (dW/dr)/r, checked by central differences.
    for (double r : {0.1, 0.5, 1.0, 1.3}) {
      const double d = 1e-6;
      const double dwdr = (k.value(r + d) - k.value(r - d)) / (2 * d);
      EXPECT_NEAR(k.gradient_factor(r) * r, dwdr, 1e-6 * std::abs(dwdr) + 1e-9) << "r=" << r;
    }
    EXPECT_EQ(k.value(1.4), 0.0);
    EXPECT_EQ(k.gradient_factor(1.5), 0.0);
  }
}

TEST(Neighbours, CellListFindsExactlyTheBruteForcePairs) {
  // Random particles in a box periodic along x and z: every pair within the support, found once.
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  ParticleArrays<double> p;
  for (int i = 0; i < 600; ++i) p.add(ParticleKind::fluid, {u(rng), 0.4 * u(rng), u(rng)}, 1, 1);
  const double lo[3] = {0, 0, 0}, hi[3] = {1, 0.4, 1};
  const bool periodic[3] = {true, false, true};
  const double support = 0.12;
  CellGrid<double> grid(lo, hi, periodic, support);
  grid.build(p);
  const auto view = p.view();
  const auto g = grid.view();
  long found = 0, expected = 0;
  for (int i = 0; i < p.size(); ++i) {
    std::set<int> seen;
    g.for_each_neighbour(view, i, support, [&](int j, double, double, double, double) {
      EXPECT_TRUE(seen.insert(j).second) << "pair counted twice";
      ++found;
    });
    for (int j = 0; j < p.size(); ++j) {
      if (j == i) continue;
      double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
      dx -= std::round(dx);  // minimum image, period 1
      dz -= std::round(dz);
      expected += dx * dx + dy * dy + dz * dz < support * support;
    }
  }
  EXPECT_EQ(found, expected);
  EXPECT_GT(expected, 1000);
}

const char* kMinimalScene = R"(
[simulation]
dimension = 2
particle_spacing_m = 0.01
end_time_s = 0.01

[domain]
min_m = [0.0, 0.0, 0.0]
max_m = [0.2, 0.0, 0.2]

[material]
density_kgm3 = 1000.0
sound_speed_ms = 10.0
model = "newtonian"
mu_Pas = 0.001

[[fluid]]
shape = "box"
min_m = [0.05, 0.0, 0.05]
max_m = [0.15, 0.0, 0.15]
)";

TEST(Scene, ParsesAMinimalScene) {
  const Scene s = parse_scene(kMinimalScene, "min.toml");
  EXPECT_EQ(s.dimension, 2);
  EXPECT_EQ(s.fluid.size(), 1u);
  EXPECT_DOUBLE_EQ(s.material.law.mu, 0.001);
  EXPECT_NEAR(s.smoothing_length_m(), 1.2 * std::sqrt(2.0) * 0.01, 1e-15);
}

struct SceneError {
  const char* name;
  std::string from, to;  // replace `from` by `to` in the minimal scene
  const char* expected;
};

TEST(Scene, ErrorsNameFileLineAndKey) {
  const std::vector<SceneError> cases = {
      {"misspelt", "sound_speed_ms", "sound_sped_ms",
       "min.toml:13: material.sound_sped_ms: unknown key (did you mean 'sound_speed_ms'?)"},
      {"wrong_type", "mu_Pas = 0.001", "mu_Pas = \"thin\"",
       "min.toml:15: material.mu_Pas: must be a number"},
      {"missing", "mu_Pas = 0.001", "", "material.mu_Pas: is required"},
      {"unphysical", "density_kgm3 = 1000.0", "density_kgm3 = -5.0",
       "min.toml:12: material.density_kgm3: must be > 0"},
      {"bad_model", "\"newtonian\"", "\"casson\"", "unknown model 'casson'"},
      {"bad_dimension", "dimension = 2", "dimension = 4",
       "min.toml:3: simulation.dimension: must be 2 or 3"},
      {"bad_shape", "shape = \"box\"", "shape = \"sphere\"",
       "fluid[0].shape: unknown shape 'sphere'"},
      {"short_vector", "max_m = [0.2, 0.0, 0.2]", "max_m = [0.2, 0.0]",
       "min.toml:9: domain.max_m: must be an array of 3 numbers"},
      {"syntax", "[material]", "[material", "min.toml:11"},
      {"bad_law", "mu_Pas = 0.001", "mu_Pas = -0.001", "newtonian: mu_Pas = -0.001 is invalid"},
  };
  for (const auto& c : cases) {
    std::string text = kMinimalScene;
    const auto at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.name;
    text.replace(at, c.from.size(), c.to);
    try {
      parse_scene(text, "min.toml");
      ADD_FAILURE() << c.name << ": no error";
    } catch (const concal::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos)
          << c.name << ": " << e.what();
    }
  }
}

TEST(Scene, PeriodicLengthMustHoldThreeSupports) {
  std::string text = kMinimalScene;
  text.replace(text.find("max_m = [0.2, 0.0, 0.2]"), 23,
               "max_m = [0.05, 0.0, 0.2]\nperiodic = [\"x\"]");
  EXPECT_THROW(parse_scene(text, "p.toml"), concal::InputError);
}

TEST(Stages, OnlyWhatTheSceneCallsFor) {
  Scene s = parse_scene(kMinimalScene, "min.toml");
  auto names = [](const Simulation& sim) {
    std::string all;
    for (const auto& n : sim.stage_names()) all += n + "|";
    return all;
  };
  const std::string viscous = names(Simulation(s));
  EXPECT_NE(viscous.find("rheology"), std::string::npos);
  EXPECT_EQ(viscous.find("wall-motion"), std::string::npos);  // no moving wall
  EXPECT_EQ(viscous.find("no-slip"), std::string::npos);      // no wall at all
  EXPECT_EQ(viscous.find("periodic"), std::string::npos);
  EXPECT_EQ(viscous.find("body force"), std::string::npos);  // no gravity
  s.material.inviscid = true;
  s.material.artificial_viscosity = 0.05;
  const std::string inviscid = names(Simulation(s));
  EXPECT_EQ(inviscid.find("rheology"), std::string::npos);
  EXPECT_EQ(inviscid.find("laminar"), std::string::npos);
  EXPECT_NE(inviscid.find("artificial viscosity"), std::string::npos);
  Wall lid;
  lid.shape.min_m = {0.0, 0, 0.16};
  lid.shape.max_m = {0.2, 0, 0.19};
  lid.motion.kind = MotionKind::translate;
  lid.motion.velocity_ms = {0.1, 0, 0};
  s.walls.push_back(lid);
  EXPECT_NE(names(Simulation(s)).find("wall-motion"), std::string::npos);
}

TEST(Robustness, ParticlesLeavingTheDomainAreRemovedAndCounted) {
  // A blob thrown at 2 m/s towards an open side of the domain, no walls.
  Scene s = parse_scene(kMinimalScene, "min.toml");
  s.end_time_s = 0.08;
  Simulation sim(s);
  for (int i = 0; i < sim.particles().size(); ++i) sim.particles().vx[i] = 2.0;
  const auto summary = sim.run({});
  EXPECT_FALSE(summary.failed) << summary.failure;
  EXPECT_GT(summary.removed_particles, 0);
  EXPECT_EQ(summary.removed_particles + summary.fluid_particles, 100);
}

TEST(Robustness, RunawayStopsWithAMessage) {
  // A sound speed far below the flow speed: the weakly compressible model cannot represent it.
  Scene s = parse_scene(kMinimalScene, "min.toml");
  s.material.sound_speed_ms = 0.01;
  s.end_time_s = 0.05;
  Simulation sim(s);
  for (int i = 0; i < sim.particles().size(); ++i) sim.particles().vx[i] = (i % 2) ? 1.0 : -1.0;
  const auto summary = sim.run({});
  EXPECT_TRUE(summary.failed);
  EXPECT_NE(summary.failure.find("step"), std::string::npos) << summary.failure;
  EXPECT_NE(summary.failure.find("particle"), std::string::npos) << summary.failure;
}

// One test body per verification case, at the CI resolution.
class Verification : public testing::TestWithParam<const char*> {};

TEST_P(Verification, MatchesTheAnalyticAnswer) {
  const auto r = run_verification(GetParam());
  EXPECT_TRUE(r.passed) << r.name << ": error " << r.error << " > tolerance " << r.tolerance << " ("
                        << r.error_measure << ") " << r.notes;
}

INSTANTIATE_TEST_SUITE_P(Cases, Verification,
                         testing::Values("kernel", "hydrostatic", "poiseuille-newtonian", "couette",
                                         "poiseuille-bingham-hbp",
                                         "poiseuille-bingham-biviscosity"),
                         [](const testing::TestParamInfo<const char*>& param_info) {
                           std::string n = param_info.param;
                           for (char& c : n) c = c == '-' ? '_' : c;
                           return n;
                         });

TEST(Convergence, PoiseuilleErrorFallsWithResolution) {
  // Two resolutions: the error must fall; the observed order is reported in docs/solver.md.
  const auto coarse = run_verification("poiseuille-newtonian", 10);
  const auto fine = run_verification("poiseuille-newtonian", 20);
  EXPECT_LT(fine.error, coarse.error);
  const double order = std::log(coarse.error / fine.error) / std::log(2.0);
  EXPECT_GT(order, 0.4) << "coarse " << coarse.error << ", fine " << fine.error;
}

}  // namespace
