// Rheology laws: limits, continuity, monotonicity and the hard cases of the brief (γ̇ = 0, 1e-300,
// 1e6; n from 0.1 to 3; m up to 1e6 s; τy up to 1e5 Pa): never NaN or inf.
#include <gtest/gtest.h>

#include <ceres/jet.h>
#include <cmath>
#include <vector>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/rheology.hpp"

namespace {

using namespace concal::analytic;

RheologyLaw<double> law(ModelKind kind, double tau_y, double mu, double n = 1, double m = 0,
                        double mu_max = 0, double c = 0) {
  RheologyLaw<double> l;
  l.kind = kind;
  l.tau_y_Pa = tau_y;
  l.mu = mu;
  l.n = n;
  l.m_s = m;
  l.mu_max_Pas = mu_max;
  l.c_Pas2 = c;
  return l;
}

// The hard-case grid of the brief, crossed over every model.
std::vector<RheologyLaw<double>> hard_laws() {
  std::vector<RheologyLaw<double>> out;
  for (double tau_y : {0.0, 1.0, 400.0, 1e5}) {
    for (double n : {0.1, 0.5, 1.0, 2.0, 3.0}) {
      out.push_back(law(ModelKind::herschel_bulkley, tau_y, 10.0, n));
      for (double m : {1e-3, 1.0, 1e3, 1e6}) out.push_back(law(ModelKind::hbp, tau_y, 10.0, n, m));
    }
    out.push_back(law(ModelKind::bingham, tau_y, 50.0));
    out.push_back(law(ModelKind::modified_bingham, tau_y, 50.0, 1, 0, 0, 3.0));
    for (double ratio : {1e2, 1e4, 1e6}) {
      out.push_back(law(ModelKind::bi_viscosity, tau_y, 50.0, 1, 0, 50.0 * ratio));
    }
  }
  out.push_back(law(ModelKind::newtonian, 0, 1e-3));
  return out;
}

const std::vector<double> kHardRates = {0.0, 1e-300, 1e-12, 1e-6, 1e-3, 1.0, 1e3, 1e6};

TEST(Rheology, HardCasesAreFinite) {
  for (const auto& l : hard_laws()) {
    EXPECT_NO_THROW(validate(l)) << to_string(l.kind);
    for (double rate : kHardRates) {
      const double tau = stress(l, rate);
      const double eta = apparent_viscosity(l, rate);
      EXPECT_TRUE(std::isfinite(tau)) << to_string(l.kind) << " tau_y=" << l.tau_y_Pa
                                      << " n=" << l.n << " m=" << l.m_s << " rate=" << rate;
      EXPECT_TRUE(std::isfinite(eta) && eta > 0)
          << to_string(l.kind) << " tau_y=" << l.tau_y_Pa << " n=" << l.n << " m=" << l.m_s
          << " rate=" << rate << " eta=" << eta;
      EXPECT_GE(tau, 0.0);
    }
  }
}

TEST(Rheology, HardCasesAreFiniteInFloat) {
  // The GPU solver evaluates the same templates in float: the floor keeps η within float range.
  RheologyLaw<float> l;
  l.kind = ModelKind::hbp;
  l.tau_y_Pa = 1e5f;
  l.mu = 10.0f;
  l.m_s = 1e6f;
  for (float n : {0.1f, 1.0f, 3.0f}) {
    l.n = n;
    for (float rate : {0.0f, 1e-30f, 1e-6f, 1.0f, 1e6f}) {
      EXPECT_TRUE(std::isfinite(apparent_viscosity(l, rate))) << "n=" << n << " rate=" << rate;
      EXPECT_TRUE(std::isfinite(stress(l, rate))) << "n=" << n << " rate=" << rate;
    }
  }
}

TEST(Rheology, StressIsMonotoneInShearRate) {
  for (const auto& l : hard_laws()) {
    double previous = stress(l, 0.0);
    for (double rate = 1e-9; rate < 1e6; rate *= 1.7) {
      const double tau = stress(l, rate);
      // Non-decreasing up to rounding: 1e-12 relative covers the last bits of exp/pow.
      EXPECT_GE(tau, previous * (1 - 1e-12)) << to_string(l.kind) << " rate=" << rate;
      previous = tau;
    }
  }
}

TEST(Rheology, OneMinusExpOverXMatchesSeriesAndLimit) {
  // seed Eq. 26: (1 − e^{−x})/x → 1 as x → 0; checked against long double direct evaluation.
  EXPECT_EQ(one_minus_exp_neg_over_x(0.0), 1.0);
  for (double x : {1e-300, 1e-12, 1e-6, 9.9e-6, 1.01e-5, 1e-3, 0.5, 3.0, 50.0, 1e12}) {
    const long double xl = x;
    const long double reference =
        xl < 1e-4L ? 1.0L - xl / 2 + xl * xl / 6 - xl * xl * xl / 24 : -std::expm1(-xl) / xl;
    EXPECT_NEAR(one_minus_exp_neg_over_x(x), static_cast<double>(reference),
                4e-16 * static_cast<double>(reference))
        << "x=" << x;
  }
}

TEST(Rheology, PapanastasiouLimits) {
  // η(0) = m τy + μ for n = 1 (seed Eq. 26), and HBP → Herschel–Bulkley as m → ∞
  // (Papanastasiou 1987: relative error τy e^{−mγ̇}/τ_HB).
  const auto hbp = law(ModelKind::hbp, 200.0, 30.0, 1.0, 1e4);
  EXPECT_NEAR(apparent_viscosity(hbp, 0.0), 1e4 * 200.0 + 30.0, 1e-9 * 2e6);
  const auto hb = law(ModelKind::herschel_bulkley, 200.0, 30.0, 0.7);
  for (double rate : {0.01, 0.1, 1.0, 10.0}) {
    for (double m : {10.0, 100.0, 1000.0}) {
      const auto reg = law(ModelKind::hbp, 200.0, 30.0, 0.7, m);
      const double expected_error = 200.0 * std::exp(-m * rate) / stress(hb, rate);
      const double error = (stress(hb, rate) - stress(reg, rate)) / stress(hb, rate);
      EXPECT_NEAR(error, expected_error, 1e-12) << "m=" << m << " rate=" << rate;
    }
  }
}

TEST(Rheology, BiViscosityIsContinuousAtCriticalRate) {
  // O'Donovan & Tanner 1984: γ̇_c = τy/(μ_max − μp), both branches meet there.
  const auto bv = law(ModelKind::bi_viscosity, 300.0, 40.0, 1, 0, 4e4);
  const double critical = 300.0 / (4e4 - 40.0);
  const double below = stress(bv, critical * (1 - 1e-12));
  const double above = stress(bv, critical * (1 + 1e-12));
  EXPECT_NEAR(below, above, 1e-8 * above);
  EXPECT_NEAR(above, 300.0 + 40.0 * critical, 1e-8 * above);
  EXPECT_DOUBLE_EQ(apparent_viscosity(bv, 0.5 * critical), 4e4);
  EXPECT_NEAR(apparent_viscosity(bv, 2 * critical), 40.0 + 300.0 / (2 * critical), 1e-9);
}

TEST(Rheology, CreepRateAtTheYieldStressOfEachLaw) {
  // At rest a regularised law carries τ ≈ τy by its zero-rate viscosity η0, so it creeps at τy/η0:
  // bi-viscosity η0 = μmax (near its exact critical rate τy/(μmax − μp)); HBP n = 1
  // η0 = m τy + μ (seed Eq. 26); no yield stress, no creep; the unregularised Bingham gives its
  // shear-rate floor (η = τy/γ̇_floor + μp).
  const auto bv = law(ModelKind::bi_viscosity, 400.0, 40.0, 1, 0, 4e5);
  EXPECT_DOUBLE_EQ(creep_shear_rate_at_yield_s(bv), 400.0 / 4e5);
  // Below the exact critical rate by the relative μp/(μmax − μp) = 1.0001e-4.
  const double critical = 400.0 / (4e5 - 40.0);
  EXPECT_NEAR(creep_shear_rate_at_yield_s(bv), critical, 1.0002e-4 * critical);
  const auto hbp = law(ModelKind::hbp, 400.0, 40.0, 1, 1000.0);
  EXPECT_NEAR(creep_shear_rate_at_yield_s(hbp), 400.0 / (1000.0 * 400.0 + 40.0), 1e-15);
  EXPECT_EQ(creep_shear_rate_at_yield_s(law(ModelKind::newtonian, 0, 40.0)), 0.0);
  EXPECT_EQ(creep_shear_rate_at_yield_s(law(ModelKind::hbp, 0.0, 40.0, 1, 10.0)), 0.0);
  const double floor = creep_shear_rate_at_yield_s(law(ModelKind::bingham, 400.0, 40.0));
  EXPECT_NEAR(floor, kShearRateFloor_s, 1e-6 * kShearRateFloor_s);
}

TEST(Rheology, InverseFlowCurvesInvertStress) {
  const std::vector<RheologyLaw<double>> laws = {
      law(ModelKind::newtonian, 0, 2.0),
      law(ModelKind::bingham, 100, 20),
      law(ModelKind::herschel_bulkley, 100, 20, 0.4),
      law(ModelKind::herschel_bulkley, 100, 20, 2.5),
      law(ModelKind::modified_bingham, 100, 20, 1, 0, 0, 4.0),
      law(ModelKind::bi_viscosity, 100, 20, 1, 0, 2e4)};
  for (const auto& l : laws) {
    for (double rate : {1e-3, 0.1, 1.0, 30.0}) {
      const double tau = stress(l, rate);
      const double back = visit(l, [&](const auto& model) {
        if constexpr (requires { model.shear_rate(tau); }) {
          return model.shear_rate(tau);
        } else {
          return -1.0;
        }
      });
      // The inverse is ill-conditioned where the flow curve is flat (τ − τy ≪ τ): its rounding
      // error is ε·τ/(dτ/dγ̇), so the tolerance adds that to 1e-9 relative.
      const double slope = (stress(l, rate * (1 + 1e-6)) - tau) / (rate * 1e-6);
      EXPECT_NEAR(back, rate, 1e-9 * rate + 10 * 2.2e-16 * tau / slope) << to_string(l.kind);
    }
  }
}

TEST(Rheology, ApparentViscosityIsStressOverRate) {
  for (const auto& l : hard_laws()) {
    for (double rate : {1e-3, 0.2, 5.0, 400.0}) {
      EXPECT_NEAR(apparent_viscosity(l, rate) * rate, stress(l, rate),
                  1e-10 * stress(l, rate) + 1e-300)
          << to_string(l.kind) << " n=" << l.n << " m=" << l.m_s;
    }
  }
}

TEST(Rheology, ShearRateFloorCapsSingularViscosity) {
  // Documented floor: η of ideal yield-stress laws is τy/γ̇_floor + ... at γ̇ → 0.
  const auto bingham = law(ModelKind::bingham, 1e5, 10);
  EXPECT_DOUBLE_EQ(apparent_viscosity(bingham, 0.0), 1e5 / kShearRateFloor_s + 10);
  const auto hb = law(ModelKind::herschel_bulkley, 0, 10, 0.1);
  EXPECT_NEAR(apparent_viscosity(hb, 1e-300), 10 * std::pow(kShearRateFloor_s, -0.9), 1e-6);
}

TEST(Rheology, WorksWithCeresJets) {
  // The fitter differentiates the same templates: d τ_HB / d n = K γ̇ⁿ ln γ̇.
  using Jet = ceres::Jet<double, 3>;
  HerschelBulkley<Jet> hb{Jet(50.0, 0), Jet(20.0, 1), Jet(0.8, 2)};
  const Jet tau = hb.stress(Jet(2.5));
  EXPECT_NEAR(tau.a, 50.0 + 20.0 * std::pow(2.5, 0.8), 1e-12);
  EXPECT_NEAR(tau.v[0], 1.0, 1e-15);
  EXPECT_NEAR(tau.v[1], std::pow(2.5, 0.8), 1e-12);
  EXPECT_NEAR(tau.v[2], 20.0 * std::pow(2.5, 0.8) * std::log(2.5), 1e-12);
}

TEST(Rheology, RejectsInvalidParameters) {
  const std::vector<RheologyLaw<double>> bad = {
      law(ModelKind::newtonian, 0, -1),
      law(ModelKind::bingham, -1, 10),
      law(ModelKind::bingham, 10, 0),
      law(ModelKind::herschel_bulkley, 10, 5, 0.05),
      law(ModelKind::herschel_bulkley, 10, 5, 3.5),
      law(ModelKind::hbp, 10, 5, 1, 0),
      law(ModelKind::bi_viscosity, 10, 50, 1, 0, 40),
      law(ModelKind::modified_bingham, 10, 5, 1, 0, 0, -1),
      law(ModelKind::bingham, std::nan(""), 10)};
  for (const auto& l : bad) {
    EXPECT_THROW(validate(l), concal::InvalidParameter) << to_string(l.kind);
  }
  try {
    validate(law(ModelKind::herschel_bulkley, 10, 5, 3.5));
  } catch (const concal::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("n = 3.5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("[0.1, 3]"), std::string::npos) << e.what();
  }
}

TEST(Rheology, ParametersSetByKeyRoundTrip) {
  // set_parameter and named_parameters use the same per-model key lists.
  for (ModelKind kind : kAllModelKinds) {
    RheologyLaw<double> l;
    l.kind = kind;
    const auto keys = parameter_list(kind);
    for (std::size_t i = 0; i < keys.size(); ++i)
      set_parameter(l, keys[i].key, 10.0 + static_cast<double>(i));
    int count = 0;
    const auto named = named_parameters(l, &count);
    ASSERT_EQ(count, static_cast<int>(keys.size())) << to_string(kind);
    for (int i = 0; i < count; ++i) {
      EXPECT_EQ(named[i].key, keys[i].key);
      EXPECT_EQ(named[i].value, 10.0 + i) << to_string(kind) << " " << keys[i].key;
    }
  }
  RheologyLaw<double> bingham;
  bingham.kind = ModelKind::bingham;
  EXPECT_THROW(set_parameter(bingham, "n", 0.5), concal::InvalidParameter);
}

TEST(Rheology, NamesRoundTrip) {
  for (ModelKind kind : kAllModelKinds) {
    EXPECT_EQ(model_kind_from_string(to_string(kind)), kind);
  }
  EXPECT_FALSE(model_kind_from_string("casson").has_value());
  int count = 0;
  const auto named = named_parameters(law(ModelKind::herschel_bulkley, 1, 2, 0.5), &count);
  ASSERT_EQ(count, 3);
  EXPECT_EQ(named[0].key, "tau_y_Pa");
  EXPECT_EQ(named[1].key, "K_Pasn");
  EXPECT_EQ(named[2].value, 0.5);
}

}  // namespace
