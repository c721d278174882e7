// The slump specification (virtual_rheometer/slump_spec.hpp) and reading a fit result back
// (fit/fit_result.hpp), called as the library: which law, regularised how, is simulated for what
// a user gives. No simulation runs here except where a case says so.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>

#include "concal/analytic/errors.hpp"
#include "concal/fit/fit_result.hpp"
#include "concal/virtual_rheometer/slump_spec.hpp"
#include "temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
namespace vr = concal::virtual_rheometer;
using concal::InputError;
using concal::analytic::ModelKind;

vr::SlumpSpec with_model(const std::string& model) {
  vr::SlumpSpec spec;
  spec.model = model;
  return spec;
}

// The plateau that holds τy over `end_s` (at least the seed's 5 s) to a creep of 1.5 mm over the
// cone's 0.3 m: τy × 0.3 m × T / 1.5 mm (slump.hpp, kHeldCreep_m).
double held_plateau_Pas(double tau_y_Pa, double end_s = 5.0) {
  return tau_y_Pa * 0.3 * std::max(end_s, 5.0) / 1.5e-3;
}

using TempDir = concal::testing_support::TempDir;

TEST(SlumpSpec, ANonFiniteParameterIsAnErrorNotADefault) {
  // Without the check a NaN plateau read as "not given" and became the default 1e4 μp.
  vr::SlumpSpec spec = with_model("bi-viscosity");
  spec.inputs.mu_max_Pas = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(vr::prepare_slump(spec), InputError);
  spec.inputs.mu_max_Pas.reset();
  spec.inputs.tau_y_Pa = std::numeric_limits<double>::infinity();
  EXPECT_THROW(vr::prepare_slump(spec), InputError);
}

TEST(SlumpSpec, GivenParametersApplyToTheNamedModelBeforeItsRegularisation) {
  // Herschel–Bulkley with its three parameters runs as HBP whose consistency is K and whose
  // default m = 1e4 K / τy follows the given τy and K (not the scene's 400 Pa and 40 Pa·s).
  auto hb = with_model("herschel-bulkley");
  hb.inputs.tau_y_Pa = 200;
  hb.inputs.K_Pasn = 50;
  hb.inputs.n = 0.5;
  const auto law = vr::prepare_slump(hb).scene.material.law;
  EXPECT_EQ(law.kind, ModelKind::hbp);
  EXPECT_DOUBLE_EQ(law.tau_y_Pa, 200);
  EXPECT_DOUBLE_EQ(law.mu, 50);
  EXPECT_DOUBLE_EQ(law.n, 0.5);
  EXPECT_NEAR(law.m_s, 1e4 * 50.0 / 200.0, 1e-9);
  // An HBP law takes K as its consistency and m as its own parameter.
  auto hbp = with_model("hbp");
  hbp.inputs.tau_y_Pa = 300;
  hbp.inputs.K_Pasn = 30;
  hbp.inputs.n = 0.8;
  hbp.inputs.m_s = 100;
  const auto given_m = vr::prepare_slump(hbp).scene.material.law;
  EXPECT_DOUBLE_EQ(given_m.mu, 30);
  EXPECT_DOUBLE_EQ(given_m.m_s, 100);
  // HBP named on the built-in bi-viscosity scene (which has no m) without m: the same default
  // m = 1e4 K / τy as Herschel–Bulkley's, not "m_s = 0 is invalid".
  hbp.inputs.m_s.reset();
  hbp.inputs.n.reset();
  EXPECT_NEAR(vr::prepare_slump(hbp).scene.material.law.m_s, 1e4 * 30.0 / 300.0, 1e-9);
}

TEST_F(TempDir, ABiViscosityNamedOnANewtonianSceneGetsTheDefaultPlateau) {
  std::ifstream in(std::string(CONCAL_SOURCE_DIR) + "/data/scenes/slump.toml");
  std::string scene((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const std::string line :
       {"model = \"bi-viscosity\"", "tau_y_Pa = 400.0", "mu_p_Pas = 40.0", "mu_max_Pas = 4.0e5"}) {
    const auto at = scene.find(line);
    ASSERT_NE(at, std::string::npos) << line;
    scene.replace(at, line.size(), line == "mu_p_Pas = 40.0" ? "mu_Pas = 40.0" : "");
  }
  scene.replace(scene.find("mu_Pas = 40.0"), 0, "model = \"newtonian\"\n");
  auto spec = with_model("bi-viscosity");
  spec.scene_file = write("newtonian.toml", scene);
  spec.inputs.tau_y_Pa = 200;
  spec.inputs.mu_p_Pas = 20;
  EXPECT_NEAR(vr::prepare_slump(spec).scene.material.law.mu_max_Pas, 1e4 * 20.0, 1e-6);
}

TEST(SlumpSpec, ADefaultPlateauIsRaisedToHoldTheYieldStressAndAGivenOneIsKept) {
  // τy/μp = 1250 1/s: 1e4 μp (4e5 Pa·s) would let the paste creep at up to τy/μ_max × 0.3 m =
  // 37.5 mm/s, so the default plateau is raised to the one whose creep over 5 s is 1.5 mm, and the
  // note says why.
  auto stiff = with_model("bingham");
  stiff.inputs.tau_y_Pa = 50000;
  stiff.inputs.mu_p_Pas = 40;
  const auto prepared = vr::prepare_slump(stiff);
  EXPECT_NEAR(prepared.scene.material.law.mu_max_Pas, held_plateau_Pas(50000), 1e-3);
  EXPECT_NE(prepared.law_note.find("raised"), std::string::npos) << prepared.law_note;
  // Herschel–Bulkley's m likewise: τy·m = max(1e4 K, held plateau), m = 1000 s here.
  auto stiff_hb = with_model("herschel-bulkley");
  stiff_hb.inputs.tau_y_Pa = 3000;
  stiff_hb.inputs.K_Pasn = 40;
  stiff_hb.inputs.n = 0.5;
  EXPECT_NEAR(vr::prepare_slump(stiff_hb).scene.material.law.m_s, held_plateau_Pas(3000) / 3000,
              1e-9);
  // A plateau the user gives is kept.
  stiff.inputs.mu_max_Pas = 1e6;
  EXPECT_DOUBLE_EQ(vr::prepare_slump(stiff).scene.material.law.mu_max_Pas, 1e6);
  // The built-in scene's own plateau (4e5 Pa·s) follows a higher τy the same way, and stays where
  // it already holds τy; a scene file's plateau is data and kept; a longer run needs a stronger
  // plateau for the same creep.
  for (const auto& [tau_y_Pa, plateau_Pas] :
       {std::pair{50000.0, 5e7}, {2000.0, 2e6}, {200.0, 4e5}}) {
    vr::SlumpSpec builtin;
    builtin.inputs.tau_y_Pa = tau_y_Pa;
    EXPECT_NEAR(vr::prepare_slump(builtin).scene.material.law.mu_max_Pas, plateau_Pas,
                1e-6 * plateau_Pas)
        << tau_y_Pa;
  }
  vr::SlumpSpec file;
  file.scene_file = std::string(CONCAL_SOURCE_DIR) + "/data/scenes/slump.toml";
  file.inputs.tau_y_Pa = 50000;
  EXPECT_DOUBLE_EQ(vr::prepare_slump(file).scene.material.law.mu_max_Pas, 4e5);
  vr::SlumpSpec long_run;
  long_run.inputs.tau_y_Pa = 2000;
  long_run.end_time_s = 20;
  EXPECT_NEAR(vr::prepare_slump(long_run).scene.material.law.mu_max_Pas, held_plateau_Pas(2000, 20),
              1e-6);
}

TEST(SlumpSpec, ToArrestRunsOnToFortySecondsWithoutTheRestRule) {
  vr::SlumpSpec spec;
  spec.to_arrest = true;
  const auto p = vr::prepare_slump(spec);
  EXPECT_DOUBLE_EQ(p.scene.end_time_s, vr::kArrestEndTime_s);
  EXPECT_EQ(p.run.rest_hold_s, std::numeric_limits<double>::infinity());
  // ... with the plateau raised for the longer run (400 Pa over 40 s: 3.2e6 Pa·s).
  EXPECT_NEAR(p.scene.material.law.mu_max_Pas, held_plateau_Pas(400, 40), 1e-6);
  spec.end_time_s = 12;
  EXPECT_DOUBLE_EQ(vr::prepare_slump(spec).scene.end_time_s, 12);
}

TEST(SlumpSpec, AnInputTheModelLacksNamesItAndTheModelsParameters) {
  auto spec = with_model("hbp");
  spec.inputs.mu_p_Pas = 40;
  spec.inputs.name = [](const std::string& key) { return "<" + key + ">"; };
  try {
    vr::prepare_slump(spec);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("<mu_p_Pas>: the hbp model has no such parameter"), std::string::npos)
        << what;
    EXPECT_NE(what.find("mu_Pasn (<K_Pasn>)"), std::string::npos) << what;  // HBP's μ is K
  }
  EXPECT_THROW(vr::prepare_slump(with_model("modified-bingham")), InputError);
  EXPECT_THROW(vr::prepare_slump(with_model("no-such-model")), InputError);
  vr::SlumpSpec coarse;
  coarse.dp_m = -0.01;
  EXPECT_THROW(vr::prepare_slump(coarse), InputError);
}

TEST(SlumpSpec, TheTheoryIsTheCorrelationsForTheAbramsConeAndThePancakeForAnyMould) {
  const auto t = vr::slump_theory(vr::prepare_slump({}).scene);
  EXPECT_TRUE(t.abrams_cone);
  EXPECT_DOUBLE_EQ(t.tau_y_Pa, 400);
  // Roussel 2006 and Hu–de Larrard at 400 Pa, 2300 kg/m³ (analytic/slump.hpp): 224 and 272 mm.
  EXPECT_NEAR(t.roussel_2006_slump_mm, 224, 1);
  EXPECT_NEAR(t.hu_de_larrard_slump_mm, 272, 1);
  EXPECT_NEAR(t.band.low_mm, 224, 1);
  // The Abrams cone holds π h (R² + R r + r²)/3 = 5.50 L.
  EXPECT_NEAR(t.paste_volume_m3, 3.14159265358979 * 0.3 * (0.01 + 0.005 + 0.0025) / 3, 1e-9);
}

TEST_F(TempDir, AFitResultIsReadBackWithItsIntervals) {
  const std::string fit = write("fit.json", R"({
    "recommended_model": "bingham",
    "fits": [
      {"model": "bingham", "params": {"tau_y_Pa": 401.5, "mu_p_Pas": 38.6},
       "ci95": {"tau_y_Pa": [395.0, 408.0], "mu_p_Pas": null}},
      {"model": "bi-viscosity",
       "params": {"tau_y_Pa": 400.0, "mu_p_Pas": 39.0, "mu_max_Pas": 7.3e4,
                  "critical_shear_rate_s": 0.005}}
    ]})");
  const auto f = concal::fit::read_fitted_law(fit);
  EXPECT_EQ(f.model, "bingham");
  EXPECT_TRUE(f.recommended);
  EXPECT_DOUBLE_EQ(f.law.tau_y_Pa, 401.5);
  EXPECT_DOUBLE_EQ(f.law.mu, 38.6);
  ASSERT_EQ(f.ci95.count("tau_y_Pa"), 1u);
  EXPECT_DOUBLE_EQ(f.ci95.at("tau_y_Pa")[1], 408.0);
  EXPECT_EQ(f.ci95.count("mu_p_Pas"), 0u);  // null: no interval
  // A named fit, whose derived values (the critical rate) are no parameter of the law.
  const auto bv = concal::fit::read_fitted_law(fit, "bi-viscosity");
  EXPECT_FALSE(bv.recommended);
  EXPECT_DOUBLE_EQ(bv.law.mu_max_Pas, 7.3e4);
  // Simulated, the fit's plateau (chosen for the rheometer's slowest plateau) is raised to hold
  // τy at rest, its τy kept.
  vr::SlumpSpec spec;
  spec.law = bv.law;
  spec.law_source = bv.source;
  const auto law = vr::prepare_slump(spec).scene.material.law;
  EXPECT_DOUBLE_EQ(law.tau_y_Pa, 400.0);
  EXPECT_NEAR(law.mu_max_Pas, held_plateau_Pas(400), 1e-6);
}

TEST_F(TempDir, ABadFitResultIsAnErrorNamingTheFile) {
  const auto message = [&](const std::string& text, const std::string& model = "") {
    const std::string path = write("f.json", text);
    try {
      concal::fit::read_fitted_law(path, model);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("not json").find("f.json: not a JSON fit result"), std::string::npos);
  EXPECT_NE(message(R"({"fits": 3})").find("no \"fits\" array"), std::string::npos);
  EXPECT_NE(message(R"({"recommended_model": null, "fits": []})").find("recommends no model"),
            std::string::npos);
  EXPECT_NE(message(R"({"fits": []})", "hbp").find("no fit of model 'hbp'"), std::string::npos);
  EXPECT_NE(message(R"({"fits": [{"model": "bingham", "params": {"tau_y_Pa": "x"}}]})", "bingham")
                .find("no number \"tau_y_Pa\""),
            std::string::npos);
  EXPECT_THROW(concal::fit::read_fitted_law((dir_ / "missing.json").string()), InputError);
}

}  // namespace
