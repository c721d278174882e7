// The virtual slump: measurements on shapes with known answers, the built-in scene, and a short
// run. Full runs to rest are GPU-sized (docs/slump.md); at CI size the CPU runs a short lift.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <sstream>

#include "concal/solver/device.hpp"
#include "concal/solver/scene.hpp"
#include "concal/virtual_rheometer/slump.hpp"

namespace {

using namespace concal;

// A cylinder on the lattice of spacing dp, without the columns where `skip(x, y)` holds.
solver::ParticleArrays<double> lattice_cylinder(
    double radius, double height, double dp,
    const std::function<bool(double, double)>& skip = [](double, double) { return false; }) {
  solver::ParticleArrays<double> p;
  const int n = static_cast<int>(std::ceil(radius / dp)) + 1;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = 0; (k + 0.5) * dp < height; ++k) {
        const double x = (i + 0.5) * dp, y = (j + 0.5) * dp;
        if (std::hypot(x, y) <= radius && !skip(x, y)) {
          p.add(solver::ParticleKind::fluid, {x, y, (k + 0.5) * dp}, 1000, 1);
        }
      }
  // A wall particle far above must not count as material.
  p.add(solver::ParticleKind::boundary, {0, 0, 0.5}, 1000, 1, 0);
  return p;
}

TEST(Slump, MeasuresAKnownCylinder) {
  // A lattice cylinder of radius 0.15 m and height 0.2 m: slump = 300 − 200 mm, both diameters
  // and the area-equivalent diameter 300 mm, each within one spacing (the lattice's staircase).
  const double dp = 0.01;
  const auto p = lattice_cylinder(0.15, 0.2, dp);
  const auto m = virtual_rheometer::measure_slump(p, dp, 1.0, 0.0);
  EXPECT_NEAR(m.slump_mm, 100.0, 1e3 * dp);
  EXPECT_NEAR(m.spread_x_mm, 300.0, 1e3 * dp);
  EXPECT_NEAR(m.spread_y_mm, 300.0, 1e3 * dp);
  EXPECT_NEAR(m.spread_mm, 300.0, 1e3 * dp);
  EXPECT_NEAR(m.spread_area_mm, 300.0, 1e3 * dp);
}

// Paste of 10 particles in the centre and 30 in the rim (each m/ρ = 1e-3 m³), one stone of 1e-4 m³
// in the centre and two in the rim, the front at 150 mm: by hand, 1e-4/(1e-4 + 1e-2) = 0.9901 %
// in the centre, 2e-4/(2e-4 + 3e-2) = 0.6623 % in the rim, their ratio 0.6689, and the halo 150 mm
// less the outer stone's edge (110 mm + R, R = ∛(3e-4/4π) = 28.79 mm). The base shifts the axis.
TEST(Slump, TheAggregateSpreadSharesTheStonesBetweenCentreAndRim) {
  const virtual_rheometer::PasteBase base{0.2, -0.1, 0.0};
  solver::ParticleArrays<double> p;
  for (int k = 0; k < 40; ++k) {
    const double r = k < 10 ? 0.03 : 0.12, angle = 0.3 * k;
    p.add(solver::ParticleKind::fluid,
          {base.x_m + r * std::cos(angle), base.y_m + r * std::sin(angle), 0.01}, 1000, 1);
  }
  p.add(solver::ParticleKind::boundary, {base.x_m, base.y_m, -0.01}, 1000, 1, 0);
  const double R = std::cbrt(3e-4 / (4 * std::numbers::pi));
  const std::vector<virtual_rheometer::Stone> stones = {
      {{base.x_m + 0.01, base.y_m, 0.02}, R, 1e-4},
      {{base.x_m, base.y_m + 0.075, 0.02}, R, 1e-4},  // on the centre's edge: the rim's
      {{base.x_m - 0.11, base.y_m, 0.02}, R, 1e-4}};
  const auto a = virtual_rheometer::aggregate_spread(p, stones, 0.15, base);
  EXPECT_EQ(a.stones, 3);
  EXPECT_NEAR(a.centre_radius_mm, 75.0, 1e-9);
  EXPECT_NEAR(a.centre_fraction, 1e-4 / (1e-4 + 1e-2), 1e-12);
  EXPECT_NEAR(a.rim_fraction, 2e-4 / (2e-4 + 3e-2), 1e-12);
  EXPECT_NEAR(a.rim_over_centre, 0.66887, 1e-5);
  EXPECT_NEAR(a.halo_mm, 150.0 - 110.0 - 1e3 * R, 1e-9);
  EXPECT_NEAR(a.halo_mm, 11.21, 0.01);
  // No stone in the centre: no ratio.
  const auto rim_only = virtual_rheometer::aggregate_spread(p, {stones[2]}, 0.15, base);
  EXPECT_EQ(rim_only.centre_fraction, 0.0);
  EXPECT_EQ(rim_only.rim_over_centre, 0.0);
}

TEST(Slump, TheHeightProfileOfACylinderIsItsHeightOutToItsRadius) {
  // A lattice cylinder of radius 150 mm and height 200 mm (top row's centres at 195 mm): every
  // ring of width dp out to the radius reads 200 mm (the top particle's centre + dp/2), and there
  // is no ring beyond the lattice's last column; the wall particle above does not count.
  const double dp = 0.01;
  const auto profile = virtual_rheometer::height_profile(lattice_cylinder(0.15, 0.2, dp), dp);
  ASSERT_EQ(profile.size(), 15u);  // rings 0–10 mm, ..., 140–150 mm
  for (std::size_t k = 0; k < profile.size(); ++k) {
    EXPECT_NEAR(profile[k].radius_mm, 5.0 + 10.0 * static_cast<double>(k), 1e-9);
    EXPECT_NEAR(profile[k].height_mm, 200.0, 1e-9);
  }
  // A cone: the column at x = 55 mm is lower; its ring reads its own top, measured from the base.
  auto cone = lattice_cylinder(0.03, 0.1, dp);
  cone.add(solver::ParticleKind::fluid, {0.055, 0.0, 0.025}, 1000, 1);
  const auto shifted = virtual_rheometer::height_profile(cone, dp, {0.0, 0.0, -0.1});
  ASSERT_EQ(shifted.size(), 4u);  // rings 0, 1, 2 of the cylinder, 5 of the lone particle
  EXPECT_NEAR(shifted[0].height_mm, 200.0, 1e-9);
  EXPECT_NEAR(shifted[3].radius_mm, 55.0, 1e-9);
  EXPECT_NEAR(shifted[3].height_mm, 130.0, 1e-9);
}

TEST(Slump, ARimParticleMissingOnAnAxisDoesNotMoveTheDiameter) {
  // A spread's rim is one or two particles thick: which particle sits on an axis is chance, not
  // the material's extent. Taking out the outermost columns on the +x axis (x = 145 mm, y = ±5
  // mm) shortened a diameter read from the strip |y| ≤ dp by one spacing (300 → 290 mm); the
  // sector of ±10° still holds rim particles at 145–147 mm from the axis, so the diameter stays
  // within a quarter spacing (the sector's farthest particle may be one of those instead).
  const double dp = 0.01;
  const auto full = virtual_rheometer::measure_slump(lattice_cylinder(0.15, 0.2, dp), dp, 1.0, 0.0);
  const auto gap = virtual_rheometer::measure_slump(
      lattice_cylinder(0.15, 0.2, dp,
                       [&](double x, double y) { return x > 0.14 && std::abs(y) < dp; }),
      dp, 1.0, 0.0);
  EXPECT_NEAR(gap.spread_x_mm, full.spread_x_mm, 0.25e3 * dp);
  EXPECT_NEAR(gap.spread_y_mm, full.spread_y_mm, 1e-9);
}

TEST(Slump, CentreHeightIgnoresAnOffAxisPeak) {
  // The standard measures at the centre: a column 0.1 m off the axis, higher than the centre,
  // must not change the slump.
  const double dp = 0.01;
  auto p = lattice_cylinder(0.15, 0.2, dp);
  for (int k = 0; k < 25; ++k) p.add(solver::ParticleKind::fluid, {0.1, 0.0, 0.2 + k * dp}, 1, 1);
  const auto m = virtual_rheometer::measure_slump(p, dp, 1.0, 0.0);
  EXPECT_NEAR(m.slump_mm, 100.0, 1e3 * dp);
}

TEST(Slump, MeasuresFromThePastesBaseWhereverItStands) {
  // A scene may put its mould anywhere on the plate: the same cylinder moved by (0.3, −0.2, 0.1) m
  // and measured from its base reads the same to rounding.
  const double dp = 0.01;
  auto moved = lattice_cylinder(0.15, 0.2, dp);
  for (int i = 0; i < moved.size(); ++i) {
    moved.x[i] += 0.3;
    moved.y[i] -= 0.2;
    moved.z[i] += 0.1;
  }
  const auto here = virtual_rheometer::measure_slump(lattice_cylinder(0.15, 0.2, dp), dp, 1, 0);
  const auto there =
      virtual_rheometer::measure_slump(moved, dp, 1, 0, virtual_rheometer::kConeHeight_m,
                                       virtual_rheometer::PasteBase{0.3, -0.2, 0.1});
  EXPECT_NEAR(there.slump_mm, here.slump_mm, 1e-9);
  EXPECT_NEAR(there.spread_x_mm, here.spread_x_mm, 1e-9);
  EXPECT_NEAR(there.spread_y_mm, here.spread_y_mm, 1e-9);
  EXPECT_NEAR(there.spread_area_mm, here.spread_area_mm, 1e-9);
  EXPECT_NEAR(there.lowest_mm, here.lowest_mm, 1e-9);
  // Measured from the origin instead, the moved cylinder has no centre column: all slump.
  const auto wrong = virtual_rheometer::measure_slump(moved, dp, 1, 0);
  EXPECT_GT(wrong.slump_mm, here.slump_mm + 100);
}

TEST(Slump, KnowsTheAbramsConeFromOtherMoulds) {
  // The correlations are the Abrams cone's only; the pancake takes any mould's volume.
  auto s = virtual_rheometer::slump_scene();
  EXPECT_TRUE(virtual_rheometer::paste_is_abrams_cone(s));
  EXPECT_NEAR(virtual_rheometer::paste_volume_m3(s), 5.498e-3, 1e-6);  // π h (R² + R r + r²)/3
  const auto base = virtual_rheometer::paste_base(s);
  EXPECT_EQ(base.x_m, 0);
  EXPECT_EQ(base.z_m, 0);
  // EN 1015-3's mortar cone (flow table): bottom 100, top 70, height 60 mm.
  s.fluid.front().radius_bottom_m = 0.05;
  s.fluid.front().radius_top_m = 0.035;
  s.fluid.front().z_max_m = 0.06;
  EXPECT_FALSE(virtual_rheometer::paste_is_abrams_cone(s));
  EXPECT_NEAR(virtual_rheometer::paste_volume_m3(s), M_PI * 0.06 * (25 + 17.5 + 12.25) * 1e-4 / 3,
              1e-12);
}

TEST(Slump, BuiltInSceneIsTheDataFile) {
  std::ifstream in(std::string(CONCAL_SOURCE_DIR) + "/data/scenes/slump.toml");
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), virtual_rheometer::slump_scene_toml());
  const auto s = virtual_rheometer::slump_scene();
  ASSERT_EQ(s.walls.size(), 2u);
  EXPECT_FALSE(s.walls[0].slip);  // base: no-slip
  EXPECT_TRUE(s.walls[1].slip);   // cone: free slip, lifted, removed once clear
  EXPECT_TRUE(s.walls[1].remove_when_clear);
  EXPECT_EQ(s.material.law.kind, analytic::ModelKind::bi_viscosity);
  EXPECT_DOUBLE_EQ(s.walls[1].shape.radius_bottom_m, 0.1);
  EXPECT_DOUBLE_EQ(s.walls[1].shape.radius_top_m, 0.05);
  EXPECT_DOUBLE_EQ(s.walls[1].shape.z_max_m - s.walls[1].shape.z_min_m, 0.3);
  // Lifted at the standard's pace: 300 mm in 2.5 s (EN 12350-2: 2–5 s), the suite's default.
  EXPECT_DOUBLE_EQ(s.walls[1].motion.velocity_ms[2], virtual_rheometer::kStandardLiftSpeed_ms);
  EXPECT_DOUBLE_EQ(virtual_rheometer::kConeHeight_m / virtual_rheometer::kStandardLiftSpeed_ms,
                   2.5);
  // The slump scene's CG floor (1e-5 c0) is the file's, not the solver's default (1e-7 c0).
  EXPECT_DOUBLE_EQ(s.solver.implicit.cg_floor_c0, 1e-5);
  EXPECT_DOUBLE_EQ(s.solver.implicit.picard_floor_c0,
                   solver::ImplicitSolverOptions{}.picard_floor_c0);
}

TEST(Slump, PasteFillsTheConeVolume) {
  // At dp = 10 mm the paste particles times dp³ must give the cone's Ω = 5.498 L
  // within the lattice's staircase error, ~ surface × dp/2 / Ω ≈ 6 %.
  const auto s = virtual_rheometer::slump_scene();
  solver::Simulation sim(s, solver::Backend::cpu);
  const auto& p = sim.snapshot();
  int fluid = 0;
  for (int i = 0; i < p.size(); ++i)
    fluid += p.kind[i] == std::uint8_t(solver::ParticleKind::fluid);
  const double volume = fluid * std::pow(s.particle_spacing_m, 3);
  EXPECT_NEAR(volume, 5.498e-3, 0.06 * 5.498e-3) << fluid << " particles";
}

TEST(Slump, ShortLiftRunsOnlyThePasteStagesAndStaysFinite) {
  // 0.15 s of a coarse (30 mm) paste-only slump inside the lifting cone: the stage list has no DEM
  // or rigid-body pass (paste only), the stiff plateau goes implicit, and every measurement is
  // finite and physical (no rise above the cone, less than half the cone height of slump).
  auto s = virtual_rheometer::slump_scene();
  s.particle_spacing_m = 0.03;
  s.domain_min_m = {-0.2, -0.2, -0.15};
  s.domain_max_m = {0.2, 0.2, 0.6};
  s.end_time_s = 0.15;
  s.material.sound_speed_ms = 10;
  const auto r = virtual_rheometer::run_slump(s, solver::Backend::cpu, {});
  ASSERT_FALSE(r.failed) << r.failure;
  std::string stages;
  for (const auto& st : r.stages) stages += st + "|";
  EXPECT_EQ(stages.find("DEM"), std::string::npos) << stages;
  EXPECT_EQ(stages.find("rigid"), std::string::npos) << stages;
  EXPECT_NE(stages.find("wall-motion"), std::string::npos) << stages;
  EXPECT_NE(stages.find("wall-removal"), std::string::npos) << stages;
  EXPECT_NE(r.viscosity_integration.find("implicit"), std::string::npos);
  EXPECT_FALSE(r.stopped);  // still inside the lifting cone
  EXPECT_TRUE(std::isfinite(r.final.slump_mm));
  EXPECT_GE(r.final.slump_mm, -1e3 * s.particle_spacing_m);
  EXPECT_LT(r.final.slump_mm, 150.0);
  EXPECT_GT(r.series.size(), 2u);
  // The series carries the run's totals so far: they never fall, start at zero and end at the
  // result's totals (the implicit solve iterates, so CG counts rise).
  EXPECT_EQ(r.series.front().steps, 0);
  for (std::size_t k = 1; k < r.series.size(); ++k) {
    EXPECT_GE(r.series[k].steps, r.series[k - 1].steps);
    EXPECT_GE(r.series[k].cg_iterations, r.series[k - 1].cg_iterations);
  }
  EXPECT_EQ(r.series.back().steps, r.steps);
  EXPECT_EQ(r.series.back().picard_iterations, r.picard_iterations);
  EXPECT_EQ(r.series.back().cg_iterations, r.cg_iterations);
  EXPECT_GT(r.cg_iterations, 0);
}

TEST(Slump, NewtonianPasteFallsAsTheConeLiftsAndStaysOnThePlate) {
  // Hard case τy = 0 (a Newtonian 40 Pa·s paste), the built-in scene at dp = 25 mm for 0.6 s,
  // started 0.1 dp off the lattice (the scene's default). (1) As the cone lifts the paste must
  // fall, never rise with it: with walls allowed to pull (negative DBC pressure) the lifted cone
  // carried paste up at its own 0.12 m/s (slump −44 mm in this run). The measured height may
  // wobble by a particle spacing, not more, and the column falls by more than two spacings (115 mm
  // measured). (2) Off the lattice, fluid reaches the hollows of the base plate's square wall
  // lattice, where DBC alone pushes sideways only: without the wall contact force the centre
  // particle sank 8.3 mm below the plate surface by 0.25 s and 23 mm (below the first wall layer)
  // by 0.6 s (docs/solver.md). With it no paste centre may go below the surface by more than a
  // quarter spacing (measured: −3.1 mm); the first layer's narrowest gap is half a spacing down.
  // At the scene's smoothing factor 1.0 DBC alone already holds the paste (lowest centre +2.8 mm
  // without the contact force, +5.3 mm with it), so the test runs at 1.2 (h = 2.08 dp),
  // where it does not and the contact force must.
  auto s = virtual_rheometer::slump_scene();
  s.particle_spacing_m = 0.025;
  s.smoothing_factor = 1.2;
  s.end_time_s = 0.6;
  s.position_jitter = 0.1;
  s.material.law.tau_y_Pa = 0;
  const auto r = virtual_rheometer::run_slump(s, solver::Backend::cpu, {});
  ASSERT_FALSE(r.failed) << r.failure;
  const double dp_mm = 1e3 * s.particle_spacing_m;
  double lowest_so_far = 0;
  for (const auto& m : r.series) {
    EXPECT_GT(m.slump_mm, -dp_mm) << "t = " << m.time_s << " s: the paste rose with the cone";
    EXPECT_GT(m.slump_mm, lowest_so_far - dp_mm) << "t = " << m.time_s << " s";
    lowest_so_far = std::max(lowest_so_far, m.slump_mm);
    EXPECT_GT(m.lowest_mm, -0.25 * dp_mm) << "t = " << m.time_s << " s: paste inside the plate";
  }
  double lowest = 1e9;
  for (const auto& m : r.series) lowest = std::min(lowest, m.lowest_mm);
  std::printf("slump %.1f mm at %.2f s, lowest paste centre %.2f mm\n", r.final.slump_mm,
              r.final_time_s, lowest);
  EXPECT_GT(r.final.slump_mm, 2 * dp_mm);
  EXPECT_FALSE(r.leaked_through_plate);
  EXPECT_EQ(r.paste_lost, 0);
}

}  // namespace

namespace {

TEST(Slump, AStiffPasteStaysInTheConeShapeAsTheConeLifts) {
  // Hard case τy = 5000 Pa at ρ = 2300: τy/(ρgH) = 0.74 > 0.5, so no part of the cone yields and
  // the paste keeps its shape (Pashias et al. 1996; the suite's tau5000 case, plateau
  // 4e6 Pa·s). The built-in scene at dp = 30 mm for 0.5 s of the standard lift. The plateau's
  // creep in that time is of order τ t H / μ_max = 5000·0.5·0.3/4e6 ≈ 0.2 mm and the measured
  // top is a particle's centre, so a quarter spacing (7.5 mm) bounds the slump. Before a receding
  // wall was kept from stretching the paste (stages/continuity.hpp) the lift put the paste in
  // tension, it yielded, and the top sank 32.4 mm in this run.
  auto s = virtual_rheometer::slump_scene();
  s.particle_spacing_m = 0.03;
  s.end_time_s = 0.5;
  s.material.law.tau_y_Pa = 5000;
  s.material.law.mu_max_Pas = 4e6;
  const auto r = virtual_rheometer::run_slump(s, solver::Backend::cpu, {});
  ASSERT_FALSE(r.failed) << r.failure;
  const double dp_mm = 1e3 * s.particle_spacing_m;
  for (const auto& m : r.series) {
    EXPECT_LT(std::abs(m.slump_mm), 0.25 * dp_mm) << "t = " << m.time_s << " s";
  }
  EXPECT_FALSE(r.leaked_through_plate);
  EXPECT_EQ(r.paste_lost, 0);
}

bool has_event(const virtual_rheometer::SlumpResult& r, const std::string& start) {
  return std::any_of(r.events.begin(), r.events.end(),
                     [&](const std::string& e) { return e.rfind(start, 0) == 0; });
}

TEST(Slump, WarnsWhenThePasteOutrunsATenthOfTheSoundSpeed) {
  // The same short lift with the scene's c0 (24 m/s) and with c0 = 1 m/s: the paste's first fall
  // (~0.2 m/s in 0.1 s) is Mach 0.01 against the first and 0.2 against the second, where weakly
  // compressible density errors pass 1 %: only the second run may warn.
  auto s = virtual_rheometer::slump_scene();
  s.particle_spacing_m = 0.03;
  s.end_time_s = 0.1;
  const std::string warning = "WARNING: the paste reached";
  const auto fine = virtual_rheometer::run_slump(s, solver::Backend::cpu, {});
  EXPECT_LT(fine.max_mach, 0.1);
  EXPECT_FALSE(has_event(fine, warning));
  s.material.sound_speed_ms = 1.0;
  const auto slow = virtual_rheometer::run_slump(s, solver::Backend::cpu, {});
  ASSERT_FALSE(slow.failed) << slow.failure;
  EXPECT_GT(slow.max_mach, 0.1);
  EXPECT_TRUE(has_event(slow, warning));
}

TEST(Slump, WarnsWhenTheRegularisationCannotHoldTheYieldStress) {
  // The bound on the creep over the run, γ̇·H·t with γ̇ = τy/η0: the scene's plateau 1e4 μp gives
  // 1e-3 1/s · 0.3 m · 0.05 s = 0.015 mm (no warning); a plateau of 2 μp gives 5 1/s and 75 mm
  // in the same 0.05 s, past the 10 mm at which the slump would measure the regularisation.
  auto s = virtual_rheometer::slump_scene();
  s.particle_spacing_m = 0.04;
  s.end_time_s = 0.05;
  const std::string warning = "WARNING: the bi-viscosity law holds tau_y";
  ASSERT_EQ(s.material.law.kind, analytic::ModelKind::bi_viscosity);
  const auto stiff = virtual_rheometer::run_slump(s, solver::Backend::cpu, {});
  ASSERT_FALSE(stiff.failed) << stiff.failure;
  EXPECT_FALSE(has_event(stiff, warning));
  s.material.law.mu_max_Pas = 2 * s.material.law.mu;
  const auto weak = virtual_rheometer::run_slump(s, solver::Backend::cpu, {});
  ASSERT_FALSE(weak.failed) << weak.failure;
  EXPECT_TRUE(has_event(weak, warning));
}

TEST(Slump, HeldPlateauBoundsTheCreepOverTheRun) {
  // The default plateau's floor, read back through the analytic creep rate of the law it makes:
  // τy/η0 × cone height × run time is kHeldCreep_m (to rounding) for a run of the seed's 5 s or
  // longer, and a shorter run gets the 5 s plateau, so a short check simulates the paste of a
  // full run. The seed's paste (τy 400 Pa, μp 40) sits exactly at 1e4 μp; 50 kPa needs 5e7.
  for (const double tau_y_Pa : {400.0, 5e4}) {
    for (const double end_time_s : {0.5, 5.0, 20.0}) {
      analytic::RheologyLaw<double> law;
      law.kind = analytic::ModelKind::bi_viscosity;
      law.tau_y_Pa = tau_y_Pa;
      law.mu = 40;
      law.mu_max_Pas = virtual_rheometer::plateau_viscosity_holding_yield_Pas(tau_y_Pa, end_time_s);
      const double bound_m = analytic::creep_shear_rate_at_yield_s(law) *
                             virtual_rheometer::kConeHeight_m * std::max(end_time_s, 5.0);
      EXPECT_NEAR(bound_m, virtual_rheometer::kHeldCreep_m, 1e-12) << tau_y_Pa << " " << end_time_s;
    }
  }
  EXPECT_NEAR(virtual_rheometer::plateau_viscosity_holding_yield_Pas(400, 5), 1e4 * 40, 1e-6);
  EXPECT_NEAR(virtual_rheometer::plateau_viscosity_holding_yield_Pas(5e4, 1), 5e7, 1e-3);
  EXPECT_EQ(virtual_rheometer::plateau_viscosity_holding_yield_Pas(0, 5), 0.0);
}

}  // namespace

namespace {

TEST(Slump, AtRestChangeIsTheHoldsNotTheCollapses) {
  // The cone pulled at 2 m/s (a quick release) at dp = 30 mm: the default paste (τy = 400 Pa)
  // falls ~200 mm and is at rest by ~0.3 s, so the run stops at ~0.56 s and its last second holds
  // the whole collapse. The change reported while at rest starts at the first sample at rest: every
  // paste particle then moves below the rest speed (1 mm/s) for the hold (0.25 s), so the top
  // moves less than 1 mm/s × 0.25 s = 0.25 mm (the centre's top is a particle; one that enters
  // or leaves the centre column at rest could break this, so the bound has no margin to hide it).
  auto s = virtual_rheometer::slump_scene();
  s.particle_spacing_m = 0.03;
  virtual_rheometer::set_lift_speed(s, 2.0);
  const auto r = virtual_rheometer::run_slump(s, solver::Backend::cpu, {});
  ASSERT_FALSE(r.failed) << r.failure;
  ASSERT_TRUE(r.stopped) << r.stop_reason;
  EXPECT_GT(r.rest_since_s, 0);
  EXPECT_GE(r.final_time_s - r.rest_since_s, 0.25 - 1e-9);
  const double bound_mm = 1e3 * 1e-3 * 0.25;
  EXPECT_LT(std::abs(r.at_rest_slump_change_mm), bound_mm);
  EXPECT_GT(r.last_second_slump_change_mm, 100);  // the collapse, from the first sample
  // A run stopped at rest has no extrapolation to arrest: its late samples are the collapse's
  // end and the hold, not an algebraic approach (analytic/arrest.hpp).
  EXPECT_FALSE(r.arrest_slump_mm.valid);
  EXPECT_FALSE(r.arrest_spread_mm.valid);
}

}  // namespace

namespace {

// The built-in scene at a CI spacing, its domain cut to the cone's neighbourhood.
solver::Scene coarse_slump_scene(double dp_m) {
  auto s = virtual_rheometer::slump_scene();
  s.particle_spacing_m = dp_m;
  s.domain_min_m = {-0.25, -0.25, -0.15};
  s.domain_max_m = {0.25, 0.25, 0.6};
  return s;
}

}  // namespace

// On each backend; the GPU's runs where one is present (its float sums bound below).
class WallForcesOn : public ::testing::TestWithParam<solver::Backend> {};

TEST_P(WallForcesOn, TheWallsReturnTheMomentumStagesWallTerms) {
  const solver::Backend backend = GetParam();
  if (backend == solver::Backend::cuda) {
    std::string why;
    if (!solver::built_with_cuda()) GTEST_SKIP() << "this build has no CUDA backend";
    if (solver::cuda_devices(&why).empty()) GTEST_SKIP() << "no GPU visible: " << why;
  }
  // Newton's third law, pair by pair: the fluid-fluid terms of the momentum stage cancel in
  // Σ_fluid m a (pressure and Monaghan α are antisymmetric), so what remains beside the weight is
  // what the walls push with, and the wall-force pass must return it: Σ_fluid m a + Σ_walls F =
  // M g, to rounding. The scene has a slanted wall and a plate, the paste's lowest layer pressed
  // 0.3 dp toward the plate (inside the contact force's 0.8 dp), and a velocity field with α, so
  // that every inviscid wall term of the momentum stage is non-zero (each one left out of the wall
  // pass fails this). The paste is inviscid here: a no-slip wall's viscous force is the traction
  // of the symmetric stress, not the Laplacian term's reaction (stages/wall_force.hpp; checked
  // against Couette by the vane-couette case).
  auto s = coarse_slump_scene(0.03);
  s.material.inviscid = true;
  s.material.artificial_viscosity = 0.05;
  solver::Simulation sim(s, backend);
  auto& p = sim.particles();
  for (int i = 0; i < p.size(); ++i) {
    if (p.kind[i] != std::uint8_t(solver::ParticleKind::fluid)) continue;
    p.vx[i] = std::sin(20 * p.z[i]);
    p.vy[i] = 0.5 * p.x[i];
    p.vz[i] = -0.3 - std::cos(15 * p.y[i]);
    if (p.z[i] < s.particle_spacing_m) p.z[i] -= 0.3 * s.particle_spacing_m;
  }
  const auto walls = sim.measure_body_loads();
  const auto& q = sim.snapshot();
  double fluid[3] = {0, 0, 0}, mass = 0, magnitude = 0;
  for (int i = 0; i < q.size(); ++i) {
    if (q.kind[i] != std::uint8_t(solver::ParticleKind::fluid)) continue;
    fluid[0] += q.mass[i] * q.ax[i];
    fluid[1] += q.mass[i] * q.ay[i];
    fluid[2] += q.mass[i] * q.az[i];
    mass += q.mass[i];
    magnitude += q.mass[i] * std::abs(q.az[i]);
  }
  ASSERT_EQ(walls.size(), 2u);
  double wall[3];
  for (int k = 0; k < 3; ++k) wall[k] = walls[0].force_N[k] + walls[1].force_N[k];
  const double weight[3] = {0, 0, mass * s.gravity_ms2[2]};
  // The sums run over ~10⁵ pair terms: measured, the balance holds to 3e-15 of Σ m|a_z| in double
  // and 3e-8 in float (the CPU's float engine); 1e-9 and 1e-6 leave 300× and 40× for another
  // summation order (the GPU's) and still fail each wall term left out of the pass (the contact
  // force and α were each dropped in turn: both failed in double).
  const bool single = backend != solver::Backend::cpu;
  const double tolerance = (single ? 1e-6 : 1e-9) * magnitude;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(fluid[k] + wall[k], weight[k], tolerance) << "component " << k;
  }
  EXPECT_GT(std::abs(wall[0]) + std::abs(wall[1]), 1.0);  // the velocities act sideways too
}

namespace concal::solver {
// How GoogleTest names the parameter in the test list (ctest's names too).
void PrintTo(Backend backend, std::ostream* os) {
  *os << (backend == Backend::cpu ? "cpu" : backend == Backend::cuda ? "cuda" : "cpu_float");
}
}  // namespace concal::solver

namespace {

std::string backend_name(const ::testing::TestParamInfo<solver::Backend>& backend) {
  return ::testing::PrintToString(backend.param);
}

}  // namespace

INSTANTIATE_TEST_SUITE_P(Backends, WallForcesOn,
                         ::testing::Values(solver::Backend::cpu, solver::Backend::cpu_float,
                                           solver::Backend::cuda),
                         backend_name);

TEST(WallForces, AFilledConePressesThePlateWithItsBaseColumn) {
  // Pascal's paradox: paste at rest in the Abrams cone presses on the plate with ρ g H π R_b²
  // (212.7 N at 2300 kg/m³), more than its weight ρ g Ω (124.0 N): the narrowing cone holds the
  // difference down, which is why the mould is stood on while it is filled. The paste starts
  // hydrostatic, so at t = 0 the wall forces are the SPH integral of that pressure. The error is
  // first order in dp: the highest particle centre is dp/2 below the cone's top, so the column's
  // head is short by ~dp/2 (5 % at 30 mm), and the base's edge is a cell's staircase. Measured
  // −8.4 % at 30 mm and −4.4 % at 20 mm; the bounds are 10 % and 6 %, and the error must shrink.
  const double rho = 2300, g = 9.81, H = 0.3, R_b = 0.1;
  const double pascal = rho * g * H * M_PI * R_b * R_b;
  double error[2];
  const double dps[2] = {0.03, 0.02}, bounds[2] = {0.10, 0.06};
  for (int k = 0; k < 2; ++k) {
    auto s = coarse_slump_scene(dps[k]);
    s.end_time_s = 1e-4;  // a step; the first sample is t = 0
    const auto r = virtual_rheometer::run_slump(s, solver::Backend::cpu, {});
    ASSERT_FALSE(r.series.empty());
    const auto& m = r.series.front();
    error[k] = m.plate_load_N / pascal - 1;
    EXPECT_LT(std::abs(error[k]), bounds[k]) << "dp " << dps[k] << ": " << m.plate_load_N << " N";
    // The cone takes the rest: pushed up by the paste, by the load beyond its weight.
    EXPECT_GT(m.cone_force_z_N, 0.5 * (pascal - rho * g * 5.498e-3));
  }
  EXPECT_LT(std::abs(error[1]), std::abs(error[0]));
}

TEST(WallForces, TheMoistenedConeSlidesOffThePasteAndANoSlipOneCarriesIt) {
  // The standard's cone is moistened: the scene's cone is a free-slip wall, which must not drag
  // the paste up as it rises. Measured at dp 30 mm over the first 0.3 s of the lift: the face's
  // drag on the paste stays within ±7 N (under 6 % of the paste's ~120 N weight, the size of the
  // lattice's tangential share of the wall's push, −30 N against 354 N normal at rest), while a
  // no-slip cone lifts the paste with it (drag 75–83 N, the plate nearly unloaded, slump < 0).
  double worst_drag[2] = {0, 0}, least_drag[2] = {1e300, 1e300};
  for (const bool slip : {true, false}) {
    auto s = coarse_slump_scene(0.03);
    s.end_time_s = 0.3;
    for (auto& w : s.walls) {
      if (w.remove_when_clear) w.slip = slip;
    }
    const auto r = virtual_rheometer::run_slump(s, solver::Backend::cpu, {});
    ASSERT_FALSE(r.failed) << r.failure;
    for (std::size_t k = 1; k < r.series.size(); ++k) {  // t = 0 is before the lift
      const double drag = r.series[k].cone_face_drag_N;
      worst_drag[slip ? 0 : 1] = std::max(worst_drag[slip ? 0 : 1], std::abs(drag));
      least_drag[slip ? 0 : 1] = std::min(least_drag[slip ? 0 : 1], drag);
    }
    if (!slip) {
      EXPECT_LT(r.final.slump_mm, 0.0) << "the no-slip cone lifts the paste";
    }
  }
  EXPECT_LT(worst_drag[0], 10.0) << "free slip";
  EXPECT_GT(least_drag[1], 50.0) << "no slip";
}

TEST(WallForces, MeasuringLeavesTheRunBitForBit) {
  // The measurement recomputes pressures and writes only the walls' accelerations, which no
  // stage reads (the forces pass clears them); before the first step it runs the force
  // evaluation the step would start with. So a run measured at every step is the run unmeasured.
  auto s = coarse_slump_scene(0.03);
  solver::Simulation measured(s, solver::Backend::cpu), plain(s, solver::Backend::cpu);
  for (int k = 0; k < 40; ++k) {
    measured.measure_body_loads();
    measured.step();
    plain.step();
  }
  const auto& a = measured.snapshot();
  const auto& b = plain.snapshot();
  ASSERT_EQ(a.size(), b.size());
  int differ = 0;
  for (int i = 0; i < a.size(); ++i) {
    differ += a.x[i] != b.x[i] || a.z[i] != b.z[i] || a.vz[i] != b.vz[i] || a.rho[i] != b.rho[i];
  }
  EXPECT_EQ(differ, 0);
  EXPECT_EQ(measured.time_s(), plain.time_s());
}
