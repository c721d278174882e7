// Walls: where a layer flowing over a no-slip plate rests, and what the plate carries.
//
// A particle stands for a cell of side dp, so a layer resting on a plate has its lowest row at
// 0.5 dp above the plate's surface on the lattice, and at √3/2 − 1/2 = 0.37 dp where the row rests
// in the hollows of the wall's lattice (a staggered row, as a flowing layer's becomes). With
// dynamic boundary particles (the seed's walls) a layer that flows out over the plate floats
// 1.2–1.7 dp above it; with the wall pressure extrapolated from the fluid (Adami et al. 2012) it
// rests on it. The band [0.25, 0.75] dp holds both rows and the start's ±0.1 dp jitter.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "concal/solver/device.hpp"
#include "concal/solver/run_loop.hpp"
#include "concal/solver/scene.hpp"
#include "concal/solver/simulation.hpp"

namespace {

using namespace concal::solver;

// The lowest fluid particle of each column (2-D) or ring (3-D) of width 3 dp, in dp above the
// plate's surface z = 0, over the columns the fluid covers. (A column one spacing wide may hold no
// particle of the bottom row, which is not on the lattice: its lowest would be the second row's.)
std::map<long, double> lowest_rows_dp(const ParticleArrays<double>& P, double dp, int dimension) {
  std::map<long, double> low;
  for (int i = 0; i < P.size(); ++i) {
    if (P.kind[i] != std::uint8_t(ParticleKind::fluid)) continue;
    const double r = dimension == 2 ? std::abs(P.x[i]) : std::hypot(P.x[i], P.y[i]);
    const long bin = std::lround(std::floor(r / (3 * dp)));
    const auto it = low.find(bin);
    const double z = P.z[i] / dp;
    if (it == low.end() || z < it->second) low[bin] = z;
  }
  return low;
}

// A 2-D layer that spreads over a no-slip plate from a column at its left end.
Scene spreading_column(WallPressure walls, bool yield_stress, double end_time_s) {
  Scene s = parse_scene(R"(
[simulation]
dimension = 2
particle_spacing_m = 0.01
smoothing_factor = 1.0
end_time_s = 1.0
gravity_ms2 = [0.0, 0.0, -9.81]
position_jitter = 0.1
[solver]
viscosity_integration = "auto"
cg_floor_c0 = 1e-6
[domain]
min_m = [-0.04, 0.0, -0.04]
max_m = [1.04, 0.0, 0.4]
[material]
density_kgm3 = 2400.0
sound_speed_factor = 10.0
reference_speed_ms = 1.981
model = "bi-viscosity"
tau_y_Pa = 50.0
mu_p_Pas = 80.0
mu_max_Pas = 4.0e5
[[fluid]]
shape = "box"
min_m = [0.0, 0.0, 0.0]
max_m = [0.1, 0.0, 0.2]
[[wall]]
name = "plate"
shape = "box"
min_m = [-0.03, 0.0, -0.03]
max_m = [1.0, 0.0, 0.0]
[[wall]]
name = "symmetry"
shape = "box"
min_m = [-0.03, 0.0, 0.0]
max_m = [0.0, 0.0, 0.25]
slip = true
)",
                        "spreading.toml");
  s.wall_pressure = walls;
  s.end_time_s = end_time_s;
  if (!yield_stress) {
    // A Newtonian film (20 Pa·s): it spreads as a thin layer without stopping, slowly enough to
    // stay on the 1 m plate (Re ≈ ρUH/μ ≈ 10).
    s.material.law = {};
    s.material.law.kind = concal::analytic::ModelKind::newtonian;
    s.material.law.mu = 20.0;
  }
  return s;
}

struct Band {
  double lowest = 1e9, highest = -1e9;
  int columns = 0;
};

// The band of the lowest rows over the columns from `from_m` on (the part of the layer that has
// flowed out over the plate: the column stood on x < 0.1 m), short of the front's last column (a
// nose one particle thick, where the layer is not yet a layer) unless `with_front`.
Band rows_band(Simulation& sim, double from_m, bool with_front = false) {
  const double dp = sim.scene().particle_spacing_m;
  const auto rows = lowest_rows_dp(sim.snapshot(), dp, sim.scene().dimension);
  const long front = rows.empty() ? 0 : rows.rbegin()->first;
  Band b;
  for (const auto& [bin, z] : rows) {
    if ((double(bin) + 0.5) * 3 * dp < from_m || (bin >= front && !with_front)) continue;
    b.lowest = std::min(b.lowest, z);
    b.highest = std::max(b.highest, z);
    ++b.columns;
  }
  return b;
}

// On each backend; the GPU's where one is present.
class WallsOn : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    std::string why;
    if (GetParam() == Backend::cuda && cuda_devices(&why).empty()) {
      GTEST_SKIP() << "no GPU visible: " << why;
    }
  }
};

TEST_P(WallsOn, ALayerFlowingOverTheExtrapolatedWallRestsOnIt) {
  for (const bool yield_stress : {false, true}) {
    SCOPED_TRACE(yield_stress ? "yield-stress layer" : "Newtonian film");
    Simulation sim(spreading_column(WallPressure::extrapolated, yield_stress, 3.0), GetParam());
    const auto summary = sim.run();
    ASSERT_FALSE(summary.failed) << summary.failure;
    const Band b = rows_band(sim, 0.12);
    ASSERT_GE(b.columns, 6);  // the layer has flowed ≥ 0.18 m out over the plate
    EXPECT_GE(b.lowest, 0.25) << "columns " << b.columns;
    EXPECT_LE(b.highest, 0.75) << "columns " << b.columns;
  }
}

TEST(Walls, OnDynamicBoundaryParticlesTheSameLayerFloats) {
  // The check above on the seed's walls: the layer that flowed out rides 1.2–1.7 dp above the
  // plate, which is what the band must catch.
  Simulation sim(spreading_column(WallPressure::dynamic, true, 3.0));
  const auto summary = sim.run();
  ASSERT_FALSE(summary.failed) << summary.failure;
  const Band b = rows_band(sim, 0.12);
  ASSERT_GE(b.columns, 6);
  EXPECT_GT(b.lowest, 1.0) << "columns " << b.columns;
}

TEST(Walls, TheSlumpsPasteRestsOnTheExtrapolatedPlateIn3D) {
  // The built-in slump at dp 30 mm, to rest (1.7–1.8 s): beyond the cone's footprint (r > 0.12 m)
  // the paste's lowest particles per 90 mm ring, on the scene's walls (the plate extrapolated) and
  // on all-dynamic ones. In 3-D a bottom row resting in the hollows of the plate's cubic lattice
  // sits at 1/√2 − 1/2 = 0.21 dp; pressed into a hollow it reaches the surface, whose four wall
  // particles are still 0.87 dp away (measured: 0.00–0.16 dp). The dynamic plate's cushion: 1.71
  // dp.
  for (const bool extrapolated : {true, false}) {
    SCOPED_TRACE(extrapolated ? "the scene's extrapolated plate" : "dynamic");
    Scene s = load_scene(std::string(CONCAL_SOURCE_DIR) + "/data/scenes/slump.toml");
    s.particle_spacing_m = 0.03;
    s.end_time_s = 1.8;
    ASSERT_EQ(s.pressure_of(s.walls[0]), WallPressure::extrapolated) << s.walls[0].name;
    if (!extrapolated) {
      for (Wall& w : s.walls) w.pressure = WallPressure::dynamic;
    }
    Simulation sim(s);
    const auto summary = sim.run();
    ASSERT_FALSE(summary.failed) << summary.failure;
    // The paste at rest reaches r ≈ 0.15 m: the ring beyond the footprint is its edge.
    const Band b = rows_band(sim, 0.12, true);
    ASSERT_GE(b.columns, 1);
    if (extrapolated) {
      EXPECT_GE(b.lowest, -0.25);  // in a hollow at most, never through the plate
      EXPECT_LE(b.highest, 0.75);
    } else {
      EXPECT_GT(b.lowest, 1.0);
    }
  }
}

// A wall's own `pressure` key: every wall saying "extrapolated" under a dynamic scene is the
// extrapolated scene, bit for bit; and a mixed scene (the plate extrapolated, the symmetry wall
// dynamic) keeps the plate's layer on it while the dynamic wall beside the paste integrates its
// own density (the lifted cone's case in the slump).
TEST(Walls, EachWallMayTakeItsOwnPressure) {
  Scene scene_wide = spreading_column(WallPressure::extrapolated, true, 0.05);
  Scene per_wall = spreading_column(WallPressure::dynamic, true, 0.05);
  for (Wall& w : per_wall.walls) w.pressure = WallPressure::extrapolated;
  Simulation a(scene_wide), b(per_wall);
  for (int i = 0; i < 40; ++i) {
    a.step();
    b.step();
  }
  ASSERT_TRUE(a.failure().empty() && b.failure().empty()) << a.failure() << b.failure();
  const auto& pa = a.snapshot();
  const auto& pb = b.snapshot();
  EXPECT_EQ(pa.x, pb.x);
  EXPECT_EQ(pa.vz, pb.vz);
  EXPECT_EQ(pa.rho, pb.rho);

  Scene mixed = spreading_column(WallPressure::extrapolated, true, 3.0);
  mixed.walls[1].pressure = WallPressure::dynamic;  // the symmetry wall at x = 0
  Simulation sim(mixed);
  const auto summary = sim.run();
  ASSERT_FALSE(summary.failed) << summary.failure;
  const Band band = rows_band(sim, 0.12);
  ASSERT_GE(band.columns, 6);
  EXPECT_LT(band.highest, 0.75) << "the layer floats over the extrapolated plate";
  // The dynamic wall integrates its own density: 40 steps in, its particles' densities are not
  // those the extrapolation gives the same wall.
  Simulation c(spreading_column(WallPressure::extrapolated, true, 0.05));
  Scene short_mixed = spreading_column(WallPressure::extrapolated, true, 0.05);
  short_mixed.walls[1].pressure = WallPressure::dynamic;
  Simulation d(short_mixed);
  for (int i = 0; i < 40; ++i) {
    c.step();
    d.step();
  }
  const auto symmetry_densities = [](Simulation& run) {
    std::vector<double> rho;
    const auto& q = run.snapshot();
    for (int i = 0; i < q.size(); ++i) {
      if (q.kind[i] == std::uint8_t(ParticleKind::boundary) && q.body[i] == 1) {
        rho.push_back(q.rho[i]);
      }
    }
    std::sort(rho.begin(), rho.end());
    return rho;
  };
  EXPECT_NE(symmetry_densities(c), symmetry_densities(d));
}

TEST_P(WallsOn, AColumnAtRestLoadsThePlateWithItsWeight) {
  // A water column at rest in a tank: the base carries its weight, the side walls only push
  // sideways. Summed over the fluid, the weight is Σ m g; the plate's load from the wall-force
  // reduction (stages/body_loads.hpp) must match it within 1 % with the extrapolated walls. The
  // dynamic walls carry 1.2 % more (measured: 99.27 N for 98.10 N), within 2 %.
  for (const WallPressure walls : {WallPressure::extrapolated, WallPressure::dynamic}) {
    SCOPED_TRACE(walls == WallPressure::extrapolated ? "extrapolated" : "dynamic");
    Scene s = parse_scene(R"(
[simulation]
dimension = 2
particle_spacing_m = 0.005
end_time_s = 0.3
gravity_ms2 = [0.0, 0.0, -9.81]
[domain]
min_m = [-0.02, 0.0, -0.02]
max_m = [0.12, 0.0, 0.15]
[material]
density_kgm3 = 1000.0
sound_speed_ms = 10.0
model = "newtonian"
mu_Pas = 0.001
artificial_viscosity = 0.01
[[fluid]]
shape = "box"
min_m = [0.0, 0.0, 0.0]
max_m = [0.1, 0.0, 0.1]
[[wall]]
name = "base"
shape = "box"
min_m = [-0.015, 0.0, -0.015]
max_m = [0.115, 0.0, 0.0]
[[wall]]
name = "left"
shape = "box"
min_m = [-0.015, 0.0, 0.0]
max_m = [0.0, 0.0, 0.12]
[[wall]]
name = "right"
shape = "box"
min_m = [0.1, 0.0, 0.0]
max_m = [0.115, 0.0, 0.12]
)",
                          "tank.toml");
    s.wall_pressure = walls;
    Simulation sim(s, GetParam());
    const auto summary = sim.run();
    ASSERT_FALSE(summary.failed) << summary.failure;
    const auto loads = sim.measure_body_loads();
    const auto& P = sim.snapshot();
    double weight = 0;
    for (int i = 0; i < P.size(); ++i) {
      if (P.kind[i] == std::uint8_t(ParticleKind::fluid)) weight += P.mass[i] * 9.81;
    }
    const double plate = -loads.at(0).force_N[2];
    const double tolerance = walls == WallPressure::extrapolated ? 0.01 : 0.02;
    EXPECT_NEAR(plate, weight, tolerance * weight);
    std::printf("plate %.3f N for a weight of %.3f N (%+.2f %%)\n", plate, weight,
                100 * (plate / weight - 1));
    // The side walls push sideways, not up.
    EXPECT_LT(std::abs(loads[1].force_N[2]) + std::abs(loads[2].force_N[2]), 0.01 * weight);
  }
}

std::string backend_name(const ::testing::TestParamInfo<Backend>& param) {
  return param.param == Backend::cuda ? "cuda" : "cpu";
}

INSTANTIATE_TEST_SUITE_P(Backends, WallsOn, ::testing::Values(Backend::cpu, Backend::cuda),
                         backend_name);

}  // namespace
