// Ceres fits: exact recovery from noise-free data (as Ceres' nist.cc scores digits), interval
// coverage on noisy replicates, identifiability, the sample logs against their stated truth.
#include <gtest/gtest.h>

#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <vector>

#include "concal/analytic/errors.hpp"
#include "concal/fit/model_fit.hpp"
#include "concal/fit/plateaus.hpp"
#include "concal/fit/raw_log.hpp"
#include "reference_models.hpp"

namespace {

using namespace concal::fit;
using concal::analytic::ModelKind;
using concal::analytic::RheologyLaw;

const std::vector<double> kPaperSpeeds = {0.55, 0.475, 0.40, 0.325, 0.25, 0.175};

std::vector<PlateauPoint> points_from(const FitSetup& setup, const RheologyLaw<double>& law,
                                      const std::vector<double>& speeds) {
  std::vector<PlateauPoint> points;
  for (double s : speeds) {
    PlateauPoint p;
    p.speed_rps = s;
    p.torque_Nm = predicted_torque_Nm(setup, law, s);
    points.push_back(p);
  }
  return points;
}

const FittedParameter& param(const ModelFit& fit, const std::string& key) {
  for (const auto& p : fit.params) {
    if (p.key == key) return p;
  }
  throw std::runtime_error("no parameter " + key);
}

RheologyLaw<double> law(ModelKind kind, double tau_y, double mu, double third = 1.0) {
  RheologyLaw<double> l;
  l.kind = kind;
  l.tau_y_Pa = tau_y;
  l.mu = mu;
  if (kind == ModelKind::herschel_bulkley || kind == ModelKind::hbp) l.n = third;
  if (kind == ModelKind::modified_bingham) l.c_Pas2 = third;
  return l;
}

TEST(Fit, RecoversExactParametersFromNoiseFreeData) {
  // Noise-free torques from the forward model: every digit that matters must come back (1e-6
  // relative; LM stops at 1e-14 cost changes, the conditioning of these 6-point problems is ~1e4).
  struct Case {
    ModelKind kind;
    RheologyLaw<double> truth;
    std::vector<std::string> keys;
    std::vector<double> values;
  };
  RheologyLaw<double> hbp = law(ModelKind::hbp, 300, 25, 0.8);
  hbp.m_s = 80;
  RheologyLaw<double> bv = law(ModelKind::bi_viscosity, 300, 25);
  bv.mu_max_Pas = 25 + (300 + 1e-9) / 0.004;
  const std::vector<Case> cases = {
      {ModelKind::bingham, law(ModelKind::bingham, 400, 40), {"tau_y_Pa", "mu_p_Pas"}, {400, 40}},
      {ModelKind::herschel_bulkley,
       law(ModelKind::herschel_bulkley, 250, 60, 0.6),
       {"tau_y_Pa", "K_Pasn", "n"},
       {250, 60, 0.6}},
      {ModelKind::herschel_bulkley,
       law(ModelKind::herschel_bulkley, 100, 15, 1.8),
       {"tau_y_Pa", "K_Pasn", "n"},
       {100, 15, 1.8}},
      {ModelKind::modified_bingham,
       law(ModelKind::modified_bingham, 150, 20, 12),
       {"tau_y_Pa", "mu_p_Pas", "c_Pas2"},
       {150, 20, 12}},
      {ModelKind::hbp, hbp, {"tau_y_Pa", "mu_Pasn", "n"}, {300, 25, 0.8}},
      {ModelKind::bi_viscosity, bv, {"tau_y_Pa", "mu_p_Pas"}, {300, 25}},
  };
  for (Conversion conversion : {Conversion::six_region, Conversion::reiner_riwlin}) {
    for (const Case& c : cases) {
      FitSetup setup;
      setup.conversion = conversion;
      setup.hbp_m_s = 80;
      setup.bi_viscosity_critical_rate_s = 0.004;
      const auto points = points_from(setup, c.truth, kPaperSpeeds);
      const FitReport report = fit_models(points, {c.kind}, setup);
      ASSERT_EQ(report.fits.size(), 1u);
      const ModelFit& fit = report.fits[0];
      EXPECT_TRUE(fit.converged) << to_string(c.kind) << ": " << fit.message;
      for (std::size_t i = 0; i < c.keys.size(); ++i) {
        EXPECT_NEAR(param(fit, c.keys[i]).value, c.values[i], 1e-6 * c.values[i])
            << to_string(conversion) << " " << to_string(c.kind) << " " << c.keys[i];
      }
      EXPECT_LT(fit.rmse_Nm, 1e-8);
    }
  }
}

TEST(Fit, AnOptimumOnABoundIsReachedThere) {
  // A concave torque curve (a Bingham line bent down at the fast plateaus) asks modified Bingham
  // for c < 0, so its optimum sits on the bound c = 0, where the law is Bingham: the fit must land
  // on the Bingham fit of the same points. 1e-7 of each parameter: both converge to LM's 1e-14
  // (1e-10 for Reiner–Riwlin's root search) on a problem conditioned ~1e4. A solve that lets each
  // step be cut back onto the bound crawls along it and stops up to 20 % away (τy 353 for 437).
  for (Conversion conversion : {Conversion::six_region, Conversion::reiner_riwlin}) {
    FitSetup setup;
    setup.conversion = conversion;
    auto points = points_from(setup, law(ModelKind::bingham, 400, 40), kPaperSpeeds);
    for (auto& p : points) p.torque_Nm *= 1.0 - 0.05 * (p.speed_rps / 0.55) * (p.speed_rps / 0.55);
    const auto report =
        fit_models(points, {ModelKind::bingham, ModelKind::modified_bingham}, setup);
    ASSERT_EQ(report.fits.size(), 2u);
    const ModelFit& bingham = report.fits[0];
    const ModelFit& modified = report.fits[1];
    EXPECT_TRUE(modified.converged) << modified.message;
    EXPECT_TRUE(param(modified, "c_Pas2").at_bound);
    EXPECT_EQ(param(modified, "c_Pas2").value, 0.0);
    for (const char* key : {"tau_y_Pa", "mu_p_Pas"}) {
      EXPECT_NEAR(param(modified, key).value, param(bingham, key).value,
                  1e-7 * param(bingham, key).value)
          << to_string(conversion) << " " << key;
    }
  }
}

TEST(Fit, IndependentForwardModelAgrees) {
  // Torques from the test's own transcription of seed Eq. 39: recovered to 1e-6.
  std::vector<PlateauPoint> points;
  for (double s : kPaperSpeeds) {
    PlateauPoint p;
    p.speed_rps = s;
    p.torque_Nm = concal::testing_reference::seed_vane_torque_hb(180, 35, 1.3, s);
    points.push_back(p);
  }
  const auto report = fit_models(points, {ModelKind::herschel_bulkley}, FitSetup{});
  EXPECT_NEAR(param(report.fits[0], "tau_y_Pa").value, 180, 1e-4);
  EXPECT_NEAR(param(report.fits[0], "K_Pasn").value, 35, 1e-5);
  EXPECT_NEAR(param(report.fits[0], "n").value, 1.3, 1e-7);
}

// Fraction of replicates whose 95 % interval holds the truth, for Gaussian point noise.
double coverage(ModelKind kind, const RheologyLaw<double>& truth, const std::string& key,
                double true_value, int replicates, double noise_rel) {
  std::mt19937 rng(2024);
  std::normal_distribution<double> gauss(0.0, 1.0);
  FitSetup setup;
  const auto clean = points_from(setup, truth, kPaperSpeeds);
  int hits = 0, total = 0;
  for (int r = 0; r < replicates; ++r) {
    auto points = clean;
    for (auto& p : points) p.torque_Nm *= 1 + noise_rel * gauss(rng);
    const auto report = fit_models(points, {kind}, setup);
    const auto& p = param(report.fits[0], key);
    if (!p.ci95) continue;
    ++total;
    hits += (*p.ci95)[0] <= true_value && true_value <= (*p.ci95)[1];
  }
  return total > 0 ? static_cast<double>(hits) / total : 0.0;
}

TEST(Fit, IntervalsCoverTheTruth) {
  // Bingham is linear in (τy, μp): the t-interval is exact, coverage 95 %. With 300 replicates the
  // binomial standard deviation is 1.3 %, so [0.91, 0.99] is a ±3σ acceptance band.
  const auto bingham = law(ModelKind::bingham, 400, 40);
  EXPECT_NEAR(coverage(ModelKind::bingham, bingham, "tau_y_Pa", 400, 300, 0.003), 0.95, 0.04);
  EXPECT_NEAR(coverage(ModelKind::bingham, bingham, "mu_p_Pas", 40, 300, 0.003), 0.95, 0.04);
  // Herschel–Bulkley is nonlinear in n; the linearised interval is approximate: accept ≥ 0.88
  // over 150 replicates (3σ below 0.95 is 0.90; a further margin for the linearisation).
  const auto hb = law(ModelKind::herschel_bulkley, 250, 60, 0.75);
  EXPECT_GE(coverage(ModelKind::herschel_bulkley, hb, "n", 0.75, 150, 0.002), 0.88);
}

TEST(Fit, RankDeficientFitNamesUnidentifiableParameters) {
  // Every plateau at one speed: τy and μp act only through one combination A·τy + C·ω·μp.
  std::vector<PlateauPoint> points;
  for (double torque : {4.30, 4.31, 4.29, 4.305, 4.295}) {
    PlateauPoint p;
    p.speed_rps = 0.3;
    p.torque_Nm = torque;
    points.push_back(p);
  }
  const auto report = fit_models(points, {ModelKind::bingham}, FitSetup{});
  ASSERT_EQ(report.fits.size(), 1u);
  const auto& fit = report.fits[0];
  EXPECT_EQ(fit.unidentifiable, (std::vector<std::string>{"tau_y_Pa", "mu_p_Pas"}));
  EXPECT_FALSE(param(fit, "tau_y_Pa").ci95.has_value());
  EXPECT_FALSE(param(fit, "mu_p_Pas").identifiable);
  // The fit itself still reproduces the mean torque.
  EXPECT_NEAR(fit.predicted_torque_Nm[0], 4.30, 1e-3);
}

TEST(Fit, RobustLossResistsAnOutlyingPlateau) {
  // Eight exact Bingham points and one plateau 8 % high (an unremoved aggregate jam). Plain
  // least squares is pulled towards it; the Cauchy loss (scale: robust spread of the first line)
  // keeps τy within 0.5 % of the truth.
  const std::vector<double> speeds = {0.6, 0.55, 0.5, 0.4, 0.3, 0.25, 0.2, 0.15, 0.1};
  auto points = points_from(FitSetup{}, law(ModelKind::bingham, 400, 40), speeds);
  std::mt19937 rng(3);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (auto& p : points) p.torque_Nm *= 1 + 0.001 * gauss(rng);
  points[6].torque_Nm *= 1.08;
  FitSetup plain, robust;
  robust.robust_loss = true;
  const double tau_plain =
      param(fit_models(points, {ModelKind::bingham}, plain).fits[0], "tau_y_Pa").value;
  const double tau_robust =
      param(fit_models(points, {ModelKind::bingham}, robust).fits[0], "tau_y_Pa").value;
  EXPECT_GT(std::abs(tau_plain - 400), 5.0);
  EXPECT_LT(std::abs(tau_robust - 400), 2.0);
}

TEST(Fit, TooFewPointsIsAnInputError) {
  const auto points = points_from(FitSetup{}, law(ModelKind::bingham, 400, 40), {0.5, 0.3});
  EXPECT_THROW(fit_models(points, {ModelKind::bingham}, FitSetup{}), concal::InputError);
  // With three points Bingham fits, the three-parameter models are skipped with a warning.
  const auto three = points_from(FitSetup{}, law(ModelKind::bingham, 400, 40), {0.5, 0.4, 0.3});
  const auto report = fit_models(three, fittable_models(), FitSetup{});
  EXPECT_EQ(report.fits.size(), 2u);  // bingham and bi-viscosity
  EXPECT_EQ(report.warnings.size(), 3u);
}

TEST(Fit, RecommendsBinghamUnlessTheExtraParameterIsSignificant) {
  std::mt19937 rng(5);
  std::normal_distribution<double> gauss(0.0, 1.0);
  auto noisy = [&](const RheologyLaw<double>& truth) {
    auto points = points_from(FitSetup{}, truth, kPaperSpeeds);
    for (auto& p : points) p.torque_Nm *= 1 + 0.001 * gauss(rng);
    return points;
  };
  const auto linear =
      fit_models(noisy(law(ModelKind::bingham, 400, 40)), fittable_models(), FitSetup{});
  ASSERT_TRUE(linear.recommended.has_value());
  EXPECT_EQ(*linear.recommended, ModelKind::bingham) << linear.recommendation_reason;
  const auto thinning = fit_models(noisy(law(ModelKind::herschel_bulkley, 100, 80, 0.5)),
                                   fittable_models(), FitSetup{});
  ASSERT_TRUE(thinning.recommended.has_value());
  EXPECT_EQ(*thinning.recommended, ModelKind::herschel_bulkley) << thinning.recommendation_reason;
}

TEST(Fit, ApparentParametersFollowSeedEq42) {
  // For exact HB data, τ = T/A = τy + (C(n)/A)(2π)ⁿ K Nⁿ: τ0 = τy, K(n) = C(n)(2π)ⁿK/A, same n.
  const auto truth = law(ModelKind::herschel_bulkley, 200, 30, 0.7);
  FitSetup setup;
  const auto report =
      fit_models(points_from(setup, truth, kPaperSpeeds), {ModelKind::bingham}, setup);
  ASSERT_TRUE(report.apparent && report.apparent->valid);
  const double A = concal::analytic::yield_torque_coefficient_m3(setup.geometry);
  const double C = concal::analytic::consistency_torque_coefficient(setup.geometry, 0.7);
  EXPECT_NEAR(report.apparent->tau0_Pa, 200, 1e-4);
  EXPECT_NEAR(report.apparent->n, 0.7, 1e-6);
  EXPECT_NEAR(report.apparent->K_app_Pa_per_rpsn, C * std::pow(2 * M_PI, 0.7) * 30 / A, 1e-4);
  // The paper's constants scale every apparent stress by 2.0038 (docs/references.md).
  setup.paper_constants = true;
  const auto paper =
      fit_models(points_from(setup, truth, kPaperSpeeds), {ModelKind::bingham}, setup);
  EXPECT_NEAR(paper.apparent->tau0_Pa / report.apparent->tau0_Pa, 2.0038, 1e-4);
  // ... and leave the material parameters alone.
  EXPECT_NEAR(param(paper.fits[0], "tau_y_Pa").value, param(report.fits[0], "tau_y_Pa").value,
              1e-9);
}

// The bundled sample logs (data/generate_logs.py) against their stated truth.
class SampleLog : public testing::TestWithParam<const char*> {};

TEST_P(SampleLog, RecoversTheStatedParameters) {
  const std::string name = GetParam();
  std::ifstream truth_file(std::string(CONCAL_SOURCE_DIR) + "/data/logs/truth.json");
  ASSERT_TRUE(truth_file) << "data/logs/truth.json missing";
  const auto truth = nlohmann::json::parse(truth_file)[name];
  const RawLog log = read_raw_log(std::string(CONCAL_SOURCE_DIR) + "/data/logs/" + name + ".csv");
  const auto filtered = filter_plateaus(log, FilterOptions{});
  ASSERT_EQ(filtered.points.size(), truth["steps_rps"].size());
  const ModelKind kind =
      *concal::analytic::model_kind_from_string(truth["model"].get<std::string>());
  const auto report = fit_models(filtered.points, {kind}, FitSetup{});
  const auto& fit = report.fits[0];
  EXPECT_TRUE(fit.converged);
  // One fixed data set, ~3 parameters per log: demanding every truth inside its 95 % interval
  // would fail by chance about one log in seven. The check is the 99.9 % interval, the 95 %
  // half-width scaled by t(0.9995)/t(0.975) for the fit's degrees of freedom.
  const int dof = fit.points - fit.free_params;
  const double widen = boost::math::quantile(boost::math::students_t(dof), 0.9995) /
                       boost::math::quantile(boost::math::students_t(dof), 0.975);
  std::vector<std::pair<std::string, double>> expected = {{"tau_y_Pa", truth["tau_y_Pa"]}};
  if (kind == ModelKind::bingham) {
    expected.push_back({"mu_p_Pas", truth["mu_p_Pas"]});
  } else {
    expected.push_back({"K_Pasn", truth["K_Pasn"]});
    expected.push_back({"n", truth["n"]});
  }
  for (const auto& [key, value] : expected) {
    const auto& p = param(fit, key);
    ASSERT_TRUE(p.ci95.has_value()) << key;
    const double half = 0.5 * ((*p.ci95)[1] - (*p.ci95)[0]);
    EXPECT_NEAR(p.value, value, widen * half) << name << " " << key << " = " << p.value << " ["
                                              << (*p.ci95)[0] << ", " << (*p.ci95)[1] << "]";
  }
}

INSTANTIATE_TEST_SUITE_P(Bundled, SampleLog, testing::Values("E1", "E2", "E3", "E4"));

}  // namespace
