// The validation suite's checks (virtual_rheometer/slump_validation.hpp) on made-up results: each
// check must pass on a result that meets its reference and fail on one that misses it. The
// references are the published correlations' worked values, not the code under test.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "concal/analytic/errors.hpp"
#include "concal/virtual_rheometer/slump_validation.hpp"

namespace vr = concal::virtual_rheometer;

namespace {

vr::SlumpCase find_case(const std::string& name) {
  for (const auto& c : vr::slump_validation_cases()) {
    if (c.name == name) return c;
  }
  ADD_FAILURE() << "no case " << name;
  return {};
}

// A run of case `name` that came to rest with this slump and area-equivalent spread.
vr::SlumpCaseRun at_rest(const std::string& name, double slump_mm, double spread_area_mm = 300) {
  vr::SlumpCaseRun run{find_case(name), {}};
  run.r.stopped = true;
  run.r.final.slump_mm = slump_mm;
  run.r.final.spread_area_mm = spread_area_mm;
  run.r.final.spread_mm = spread_area_mm;
  run.r.final_time_s = 4;
  run.r.dp_m = 0.01;
  return run;
}

const vr::ValidationCheck& check_named(const std::vector<vr::ValidationCheck>& checks,
                                       const std::string& start) {
  for (const auto& c : checks) {
    if (c.name.rfind(start, 0) == 0) return c;
  }
  static const vr::ValidationCheck none{"missing", "", false};
  ADD_FAILURE() << "no check starting '" << start << "'";
  return none;
}

// How many "slump falls as the yield stress rises" checks there are; each must pass.
int passing_yield_stress_chains(const std::vector<vr::ValidationCheck>& checks) {
  int chains = 0;
  for (const auto& c : checks) {
    if (c.name.rfind("slump falls as the yield stress rises", 0) == 0) {
      ++chains;
      EXPECT_TRUE(c.pass) << c.name << ": " << c.detail;
    }
  }
  return chains;
}

}  // namespace

TEST(SlumpValidation, BandAcceptsTheCorrelationsAndRejectsBelow) {
  // τy = 400 Pa, ρ = 2300: Roussel 2006 255 − 176·400/2300 = 224.4 mm is the lower edge (Hu–de
  // Larrard 300 − 347·188/2300 = 271.6 mm, 242.2 mm at τy + its 195 Pa); the upper edge is Hu–de
  // Larrard at τy − 195 Pa, clamped to the cone's 300 mm (Hu et al. 1996).
  auto inside = vr::check_slump_validation({at_rest("tau400", 250)});
  EXPECT_TRUE(check_named(inside, "tau400: slump inside").pass);
  auto below = vr::check_slump_validation({at_rest("tau400", 220)});
  EXPECT_FALSE(check_named(below, "tau400: slump inside").pass);
  auto top = vr::check_slump_validation({at_rest("tau400", 290)});
  EXPECT_TRUE(check_named(top, "tau400: slump inside").pass);
}

TEST(SlumpValidation, BandJudgesARunStillMovingAtItsArrestEstimate) {
  // The correlations give the arrested slump. τy = 400 Pa (band from 224.4 mm, as above): a run
  // that ended at 40 s still moving at 222.4 mm, with a valid extrapolation to 224.8 mm (the CPU's
  // dp 15 mm run, docs/slump.md), is inside; the same final slump without a
  // valid extrapolation is judged by itself and is below.
  vr::SlumpCaseRun moving = at_rest("tau400", 222.4);
  moving.r.stopped = false;
  moving.r.final_time_s = 40;
  moving.c.end_time_s = 40;
  moving.r.arrest_slump_mm.valid = true;
  moving.r.arrest_slump_mm.arrested = 224.8;
  const auto checks = vr::check_slump_validation({moving});
  const auto& judged = check_named(checks, "tau400: slump inside");
  EXPECT_TRUE(judged.pass) << judged.detail;
  EXPECT_NE(judged.detail.find("at arrest"), std::string::npos) << judged.detail;
  moving.r.arrest_slump_mm.valid = false;
  EXPECT_FALSE(check_named(vr::check_slump_validation({moving}), "tau400: slump inside").pass);
  // An estimate above the band's upper edge (Hu–de Larrard at τy − 195 Pa: 300 − 347·(−7)/2300,
  // clamped to 300 mm) fails like a final slump there.
  moving.r.arrest_slump_mm.valid = true;
  moving.r.arrest_slump_mm.arrested = 300.5;
  EXPECT_FALSE(check_named(vr::check_slump_validation({moving}), "tau400: slump inside").pass);
}

TEST(SlumpValidation, RunningOnScalesThePlateauWithTheEndTime) {
  // A case run on from 5 to 40 s keeps its regularisation's creep bound γ̇·H·T = τy·H·T/η0
  // (slump.hpp) only with an 8× plateau; a shorter end time leaves the case as it is.
  const vr::SlumpCase c{"seed_paste", 400, 40, 4e5, 2300, 5};
  const auto longer = vr::run_on_to(c, 40);
  EXPECT_DOUBLE_EQ(longer.end_time_s, 40);
  EXPECT_DOUBLE_EQ(longer.mu_max_Pas, 8 * c.mu_max_Pas);
  EXPECT_DOUBLE_EQ(longer.tau_y_Pa * 40 / longer.mu_max_Pas, c.tau_y_Pa * 5 / c.mu_max_Pas);
  const auto same = vr::run_on_to(find_case("spread52_mu40"), 5);
  EXPECT_DOUBLE_EQ(same.end_time_s, 8);
  EXPECT_DOUBLE_EQ(same.mu_max_Pas, find_case("spread52_mu40").mu_max_Pas);
  // The Newtonian case has no plateau to scale.
  EXPECT_DOUBLE_EQ(vr::run_on_to(find_case("newtonian"), 40).mu_max_Pas, 0);
}

TEST(SlumpValidation, TheBandsCasesRunOnToArrestWithoutTheRestRule) {
  // Every case the band judges (τy 200–2000 Pa, μp 40 Pa·s, slump regime) runs to 40 s with the
  // rest rule off, at the suite's plateau of 4e5 Pa·s per 5 s of run (the same creep bound as the
  // 5 s cases); the hard and spread cases keep their own end times and the rest rule.
  int judged = 0;
  for (const auto& c : vr::slump_validation_cases()) {
    const bool banded = c.regime == vr::SlumpRegime::slump && c.tau_y_Pa >= 200 &&
                        c.tau_y_Pa <= 2000 && c.mu_p_Pas == 40;
    if (banded) {
      ++judged;
      EXPECT_DOUBLE_EQ(c.end_time_s, vr::kArrestEndTime_s) << c.name;
      EXPECT_FALSE(c.stop_at_rest) << c.name;
      EXPECT_DOUBLE_EQ(c.mu_max_Pas / c.end_time_s, 4e5 / 5) << c.name;
    }
  }
  // τy 200–2000 Pa at the standard lift (4), the two densities, 4 quick releases, 3 slip plates.
  EXPECT_EQ(judged, 13);
  // τy = 100 Pa is below the band but in the monotony chain, which is judged at arrest too.
  EXPECT_FALSE(find_case("tau100").stop_at_rest);
  EXPECT_DOUBLE_EQ(find_case("tau100").end_time_s, vr::kArrestEndTime_s);
  EXPECT_TRUE(find_case("tau5000").stop_at_rest);
  EXPECT_DOUBLE_EQ(find_case("spread52_mu40").end_time_s, 8);
}

TEST(SlumpValidation, QuickReleaseCasesHaveTheirOwnBandAndMonotony) {
  // The quick-release cases are judged against the same band. τy = 1000 Pa: Roussel 2006
  // 255 − 176·1000/2300 = 178.5 mm and Hu–de Larrard 300 − 347·788/2300 = 181.1 mm cross here;
  // with Hu–de Larrard's 195 Pa the band is 300 − 347·983/2300 = 151.7 to 300 − 347·593/2300 =
  // 210.5 mm ...
  auto in = vr::check_slump_validation({at_rest("tau1000_release", 185)});
  EXPECT_TRUE(check_named(in, "tau1000_release: slump inside").pass);
  auto above = vr::check_slump_validation({at_rest("tau1000_release", 212)});
  EXPECT_FALSE(check_named(above, "tau1000_release: slump inside").pass);
  auto below = vr::check_slump_validation({at_rest("tau1000_release", 150)});
  EXPECT_FALSE(check_named(below, "tau1000_release: slump inside").pass);
  // ... and ordered among themselves, not mixed with the standard lift's cases: a quick release
  // slumping more than the standard lift at a higher τy breaks neither group's order.
  auto groups =
      vr::check_slump_validation({at_rest("tau200", 235), at_rest("tau400", 216),
                                  at_rest("tau400_release", 240), at_rest("tau1000_release", 184)});
  EXPECT_EQ(passing_yield_stress_chains(groups), 2);
  auto broken =
      vr::check_slump_validation({at_rest("tau400_release", 180), at_rest("tau1000_release", 184)});
  EXPECT_FALSE(check_named(broken, "slump falls as the yield stress rises").pass);
}

TEST(SlumpValidation, SlipPlateCasesSlideAndFormTheirOwnChains) {
  // The slip-plate cases run the built-in scene with its plate set to slip, and only the plate.
  const auto slid = vr::slump_case_scene(find_case("tau400_slip_plate"), 0.03);
  const auto held = vr::slump_case_scene(find_case("tau400"), 0.03);
  EXPECT_STREQ(vr::plate_condition(slid), "slip");
  EXPECT_STREQ(vr::plate_condition(held), "no-slip");
  for (std::size_t w = 0; w < held.walls.size(); ++w) {
    if (static_cast<int>(w) != vr::base_plate_index(held)) {
      EXPECT_EQ(slid.walls[w].slip, held.walls[w].slip) << held.walls[w].name;
    }
  }
  // A sliding paste slumps more at every τy; mixed into one chain (sorted by τy) the two plates
  // would break it: 200 Pa held 235, slid 250 > 400 Pa held 216, slid 240.
  auto groups = vr::check_slump_validation({at_rest("tau200", 235), at_rest("tau400", 216),
                                            at_rest("tau200_slip_plate", 250),
                                            at_rest("tau400_slip_plate", 240)});
  EXPECT_EQ(passing_yield_stress_chains(groups), 2);
  EXPECT_TRUE(check_named(groups, "tau400_slip_plate: slump inside").pass);  // 240 in 224–300
  EXPECT_FALSE(check_named(groups, "tau400: slump inside").pass);            // 216 below 224
  // A scene without a plane wall has no plate to set.
  auto no_plate = held;
  no_plate.walls.erase(no_plate.walls.begin() + vr::base_plate_index(held));
  EXPECT_EQ(vr::base_plate_index(no_plate), -1);
  EXPECT_THROW(vr::set_plate_slip(no_plate, true), concal::InputError);
}

TEST(SlumpValidation, MonotonyInYieldStressAndDensity) {
  auto ordered = vr::check_slump_validation(
      {at_rest("tau100", 260), at_rest("tau400", 240), at_rest("tau2000", 80)});
  EXPECT_TRUE(check_named(ordered, "slump falls as the yield stress rises").pass);
  auto swapped = vr::check_slump_validation(
      {at_rest("tau100", 230), at_rest("tau400", 240), at_rest("tau2000", 80)});
  EXPECT_FALSE(check_named(swapped, "slump falls as the yield stress rises").pass);
  auto dense = vr::check_slump_validation(
      {at_rest("rho2000", 230), at_rest("tau400", 240), at_rest("rho2600", 250)});
  EXPECT_TRUE(check_named(dense, "slump rises with the density").pass);
  auto light = vr::check_slump_validation(
      {at_rest("rho2000", 245), at_rest("tau400", 240), at_rest("rho2600", 250)});
  EXPECT_FALSE(check_named(light, "slump rises with the density").pass);
}

TEST(SlumpValidation, SpreadAgainstRousselCoussotAndMuPIndependence) {
  // §11: at ρ = 2400, τy = 129.8 Pa holds the cone's 5.498 L in a 500 mm pancake; the case's
  // 130 Pa gives 499.8 mm. 520 mm is within 10 % in radius, 560 mm (+12 %) is not.
  auto good = vr::check_slump_validation(
      {at_rest("spread130_mu40", 280, 520), at_rest("spread130_mu80", 280, 510)});
  EXPECT_TRUE(check_named(good, "spread130_mu40: spread radius").pass);
  EXPECT_TRUE(check_named(good, "spread independent of").pass);  // 2 % apart
  auto wide = vr::check_slump_validation(
      {at_rest("spread130_mu40", 280, 560), at_rest("spread130_mu80", 280, 500)});
  EXPECT_FALSE(check_named(wide, "spread130_mu40: spread radius").pass);
  EXPECT_TRUE(check_named(wide, "spread130_mu80: spread radius").pass);
  EXPECT_FALSE(check_named(wide, "spread independent of").pass);  // 11 % apart
}

TEST(SlumpValidation, HardCases) {
  // τy = 5000 Pa at ρ = 2300: τ′ = 0.74 > 0.5, no slump; within one spacing (10 mm here).
  EXPECT_TRUE(
      check_named(vr::check_slump_validation({at_rest("tau5000", 4, 205)}), "tau5000: no slump")
          .pass);
  EXPECT_FALSE(
      check_named(vr::check_slump_validation({at_rest("tau5000", 30, 205)}), "tau5000: no slump")
          .pass);
  // A Newtonian paste must not be declared at rest.
  auto newtonian = at_rest("newtonian", 270, 600);
  EXPECT_FALSE(check_named(vr::check_slump_validation({newtonian}), "newtonian: collapses").pass);
  newtonian.r.stopped = false;
  newtonian.r.final_time_s = 5;
  EXPECT_TRUE(check_named(vr::check_slump_validation({newtonian}), "newtonian: collapses").pass);
  auto failed = at_rest("mu_p2", 200);
  failed.r.failed = true;
  failed.r.failure = "NaN";
  EXPECT_FALSE(check_named(vr::check_slump_validation({failed}), "mu_p2: finite").pass);
}

TEST(SlumpValidation, AnIncompleteRunFailsEveryCheckItIsIn) {
  auto cut = at_rest("tau1000", 180);
  cut.r.stopped = false;
  cut.r.final_time_s = 3;  // a wall-time limit before the 5 s end
  const auto checks = vr::check_slump_validation({at_rest("tau100", 260), cut});
  EXPECT_FALSE(check_named(checks, "tau1000: slump inside").pass);
  EXPECT_FALSE(check_named(checks, "slump falls as the yield stress rises").pass);
  // "tau100" is a prefix of "tau1000" but a different case: its own check is unaffected.
  EXPECT_TRUE(check_named(checks, "tau100: finite").pass);
}

TEST(SlumpValidation, AStifferPasteSlumpsLessAtCiSize) {
  // Seed Fig. 24 at CI size: two suite cases run together (two threads, the suite's own runner),
  // cut to the first 0.8 s at dp = 30 mm. By then a τy = 100 Pa paste has fallen far below the
  // 2000 Pa one (149.8 vs 61.8 mm measured at the scene's smoothing factor 1.0, 119.5 vs 57.6 at
  // 1.2; 241 vs 80 mm at rest in the 15 mm GPU runs): the margin of 30 mm is a third of the gap.
  // The suite's monotony check must pass on them, and both runs stay finite with no paste through
  // the plate.
  std::vector<vr::SlumpCase> cases = {find_case("tau100"), find_case("tau2000")};
  for (auto& c : cases) c.end_time_s = 0.8;
  const auto runs =
      vr::run_slump_cases(cases, 0.03, 0.03, concal::solver::Backend::cpu, {}, /*jobs=*/2);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].c.name, "tau100");  // results in the order of the cases
  const auto checks = vr::check_slump_validation(runs);
  EXPECT_TRUE(check_named(checks, "tau100: finite").pass);
  EXPECT_TRUE(check_named(checks, "tau2000: finite").pass);
  const auto& monotony = check_named(checks, "slump falls as the yield stress rises");
  std::printf("%s\n", monotony.detail.c_str());
  EXPECT_TRUE(monotony.pass) << monotony.detail;
  EXPECT_GT(runs[0].r.final.slump_mm, runs[1].r.final.slump_mm + 30) << monotony.detail;
}

TEST(SlumpValidation, ACaseThatCannotRunIsReportedFailedAndTheOthersFinish) {
  // One case with an invalid law (τy < 0: the scene is refused before it runs) beside a good one,
  // run together: the good one finishes, the bad one comes back failed with the law's message,
  // and every check that names it fails.
  std::vector<vr::SlumpCase> cases = {find_case("tau400"), find_case("tau2000")};
  for (auto& c : cases) {
    c.end_time_s = 0.02;
    c.stop_at_rest = true;
  }
  cases[1].tau_y_Pa = -5;
  const auto runs =
      vr::run_slump_cases(cases, 0.04, 0.04, concal::solver::Backend::cpu, {}, /*jobs=*/2);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_FALSE(runs[0].r.failed) << runs[0].r.failure;
  EXPECT_GT(runs[0].r.steps, 0);
  EXPECT_TRUE(runs[1].r.failed);
  EXPECT_NE(runs[1].r.failure.find("tau_y_Pa = -5"), std::string::npos) << runs[1].r.failure;
  const auto checks = vr::check_slump_validation(runs);
  EXPECT_TRUE(check_named(checks, "tau400: finite").pass);
  const auto& own = check_named(checks, "tau2000: finite");
  EXPECT_FALSE(own.pass);
  EXPECT_EQ(own.detail, runs[1].r.failure);
  EXPECT_FALSE(check_named(checks, "slump falls as the yield stress rises").pass);
}
