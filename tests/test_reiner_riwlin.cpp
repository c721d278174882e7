// Reiner–Riwlin (1927) against its closed form for Bingham.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "concal/analytic/reiner_riwlin.hpp"

namespace {

using namespace concal::analytic;
constexpr double kPi = std::numbers::pi;

// ICAR-like geometry of the reference: R1 = 63.5 mm, R2 ≈ 143 mm (H does not change the ratios).
const CoaxialGeometry kIcar{0.0635, 0.143, 0.127};

RheologyLaw<double> bingham(double tau_y, double mu) {
  RheologyLaw<double> l;
  l.kind = ModelKind::bingham;
  l.tau_y_Pa = tau_y;
  l.mu = mu;
  return l;
}

TEST(ReinerRiwlin, BranchesAreContinuousAtFullShear) {
  // The plug radius reaches R2 at T* = 2πH R2² τy: both formulas must agree there.
  const double tau_y = 500, mu = 50;
  const double t_star =
      2 * kPi * kIcar.height_m * kIcar.outer_radius_m * kIcar.outer_radius_m * tau_y;
  const double below = rr_bingham_speed_rad_s(kIcar, tau_y, mu, t_star * (1 - 1e-10));
  const double above = rr_bingham_speed_rad_s(kIcar, tau_y, mu, t_star * (1 + 1e-10));
  EXPECT_NEAR(below, above, 1e-8 * above);
  // Fully sheared formula written out independently (Reiner & Riwlin 1927).
  const double T = 1.5 * t_star;
  const double fully =
      T / (4 * kPi * kIcar.height_m * mu) *
          (1 / std::pow(kIcar.inner_radius_m, 2) - 1 / std::pow(kIcar.outer_radius_m, 2)) -
      tau_y / mu * std::log(kIcar.outer_radius_m / kIcar.inner_radius_m);
  EXPECT_NEAR(rr_bingham_speed_rad_s(kIcar, tau_y, mu, T), fully, 1e-12 * fully);
  // The derivative dω/dT is continuous too (the plug edge enters with zero shear rate).
  const double h = 1e-6 * t_star;
  const double slope_below = (rr_bingham_speed_rad_s(kIcar, tau_y, mu, t_star - h) -
                              rr_bingham_speed_rad_s(kIcar, tau_y, mu, t_star - 2 * h)) /
                             h;
  const double slope_above = (rr_bingham_speed_rad_s(kIcar, tau_y, mu, t_star + 2 * h) -
                              rr_bingham_speed_rad_s(kIcar, tau_y, mu, t_star + h)) /
                             h;
  EXPECT_NEAR(slope_below, slope_above, 1e-4 * slope_above);
}

TEST(ReinerRiwlin, QuadratureReducesToBinghamAtNEqualsOne) {
  RheologyLaw<double> hb = bingham(500, 50);
  hb.kind = ModelKind::herschel_bulkley;
  hb.n = 1.0;
  for (double T : {20.0, 35.0, 60.0, 200.0}) {
    const double exact = rr_bingham_speed_rad_s(kIcar, 500, 50, T);
    EXPECT_NEAR(rr_speed_rad_s(kIcar, hb, T), exact, 1e-10 * std::max(exact, 1e-3)) << "T=" << T;
    EXPECT_NEAR(rr_speed_rad_s(kIcar, bingham(500, 50), T), exact, 1e-10 * std::max(exact, 1e-3));
  }
}

TEST(ReinerRiwlin, TorqueInvertsSpeed) {
  std::vector<RheologyLaw<double>> laws = {bingham(500, 50), bingham(0, 10)};
  RheologyLaw<double> hbp = bingham(300, 20);
  hbp.kind = ModelKind::hbp;
  hbp.n = 0.8;
  hbp.m_s = 200;
  laws.push_back(hbp);
  RheologyLaw<double> bv = bingham(300, 20);
  bv.kind = ModelKind::bi_viscosity;
  bv.mu_max_Pas = 2e4;
  laws.push_back(bv);
  for (const auto& law : laws) {
    for (double N : {0.02, 0.1, 0.5}) {
      const double omega = 2 * kPi * N;
      const double T = rr_torque_Nm(kIcar, law, omega);
      EXPECT_NEAR(rr_speed_rad_s(kIcar, law, T), omega, 1e-10 * omega) << to_string(law.kind);
    }
  }
}

TEST(ReinerRiwlin, FullyShearedInversionOfPlugFlowIsBiased) {
  // An ICAR-like gap: τy = 500 Pa, μp = 50 Pa·s, 0.05–0.5 rev/s is plug flow all along;
  // inverting with the fully sheared formula gives τy about −35 % and μp about +65 %.
  const double tau_y = 500, mu = 50;
  const double alpha =
      (1 / std::pow(kIcar.inner_radius_m, 2) - 1 / std::pow(kIcar.outer_radius_m, 2)) /
      (4 * kPi * kIcar.height_m);
  const double beta = std::log(kIcar.outer_radius_m / kIcar.inner_radius_m);
  std::vector<double> omega, torque;
  for (double N = 0.05; N <= 0.5 + 1e-9; N += 0.05) {
    omega.push_back(2 * kPi * N);
    torque.push_back(rr_torque_Nm(kIcar, bingham(tau_y, mu), omega.back()));
    EXPECT_LT(rr_sheared_radius_m(kIcar, tau_y, torque.back()), kIcar.outer_radius_m) << "N=" << N;
  }
  // ω = (α/μ) T − (β/μ) τy is linear in T: regress ω on T.
  const double n = static_cast<double>(omega.size());
  double mt = 0, mw = 0;
  for (std::size_t i = 0; i < omega.size(); ++i) {
    mt += torque[i] / n;
    mw += omega[i] / n;
  }
  double stt = 0, stw = 0;
  for (std::size_t i = 0; i < omega.size(); ++i) {
    stt += (torque[i] - mt) * (torque[i] - mt);
    stw += (torque[i] - mt) * (omega[i] - mw);
  }
  const double slope = stw / stt, intercept = mw - slope * mt;
  const double mu_fit = alpha / slope;
  const double tau_fit = -intercept * mu_fit / beta;
  // The reference quotes rounded figures for an unstated speed set: ±6 points of percentage.
  EXPECT_NEAR(tau_fit / tau_y - 1, -0.35, 0.06);
  EXPECT_NEAR(mu_fit / mu - 1, 0.65, 0.06);
}

// The torque's derivative by the implicit function theorem against central differences of the
// root search itself, for parameters whose ∂τ/∂θ is written out by hand: Bingham's τy (1) and μp
// (γ̇) in a partly and a fully sheared gap, Herschel–Bulkley's n (K γ̇ⁿ ln γ̇), bi-viscosity's τy
// across its kink (μ_max held: γ̇ > γ̇c only). The root is converged to 1e-13 in ω and the step is
// 1e-4 of the parameter, so the differences are good to ~1e-8 relative (rounding 1e-13/1e-4,
// truncation 1e-8): 1e-6.
TEST(ReinerRiwlin, TheTorquesImplicitDerivativeIsTheRootSearchsSlope) {
  auto central = [](RheologyLaw<double> law, double RheologyLaw<double>::*field, double omega) {
    const double h = 1e-4 * law.*field;
    RheologyLaw<double> up = law, down = law;
    up.*field += h;
    down.*field -= h;
    return (rr_torque_Nm(kIcar, up, omega) - rr_torque_Nm(kIcar, down, omega)) / (2 * h);
  };
  for (double omega : {0.3, 5.0}) {  // a plug inside the gap, and the gap fully sheared
    const RheologyLaw<double> b = bingham(300, 20);
    const double torque = rr_torque_Nm(kIcar, b, omega);
    const double d_tau = rr_torque_derivative(kIcar, b, torque, [](double) { return 1.0; });
    const double d_mu = rr_torque_derivative(kIcar, b, torque, [](double rate) { return rate; });
    EXPECT_NEAR(d_tau, central(b, &RheologyLaw<double>::tau_y_Pa, omega), 1e-6 * std::abs(d_tau));
    EXPECT_NEAR(d_mu, central(b, &RheologyLaw<double>::mu, omega), 1e-6 * std::abs(d_mu));
  }
  RheologyLaw<double> hb = bingham(200, 30);
  hb.kind = ModelKind::herschel_bulkley;
  hb.n = 0.6;
  const double omega = 2.0;
  const double hb_torque = rr_torque_Nm(kIcar, hb, omega);
  const double d_n = rr_torque_derivative(kIcar, hb, hb_torque, [&](double rate) {
    return hb.mu * std::pow(rate, hb.n) * std::log(rate);
  });
  EXPECT_NEAR(d_n, central(hb, &RheologyLaw<double>::n, omega), 1e-6 * std::abs(d_n));
  RheologyLaw<double> bv = bingham(300, 20);
  bv.kind = ModelKind::bi_viscosity;
  bv.mu_max_Pas = 20 + 300 / 0.05;  // critical rate 0.05 1/s, inside the gap at this speed
  const double bv_torque = rr_torque_Nm(kIcar, bv, omega);
  const double critical = 300 / (bv.mu_max_Pas - bv.mu);
  const double d_bv = rr_torque_derivative(
      kIcar, bv, bv_torque, [&](double rate) { return rate > critical ? 1.0 : 0.0; });
  EXPECT_NEAR(d_bv, central(bv, &RheologyLaw<double>::tau_y_Pa, omega), 1e-6 * std::abs(d_bv));
  // Below the yield torque nothing is sheared and the torque does not follow the law: NaN.
  const double below_yield =
      0.5 * 2 * kPi * kIcar.height_m * std::pow(kIcar.inner_radius_m, 2) * 300;
  EXPECT_TRUE(std::isnan(
      rr_torque_derivative(kIcar, bingham(300, 20), below_yield, [](double) { return 1.0; })));
}

}  // namespace
