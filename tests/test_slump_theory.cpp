// Slump-test theory (src/analytic/slump.hpp) against the worked values of
// the published slump correlations and the pancake (docs/references.md).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "concal/analytic/slump.hpp"

namespace concal::analytic {
namespace {

TEST(SlumpTheory, AbramsConeVolume) {
  // §"Slump test": Ω = 5.498 L, quoted to 4 digits.
  EXPECT_NEAR(AbramsCone{}.volume_m3(), 5.498e-3, 0.5e-6);
}

TEST(SlumpTheory, RousselCoussotMatchesTheWorkedExamples) {
  // §11, ρ = 2400 kg/m³: spread 600 mm ⇔ 52.2 Pa, 500 mm ⇔ 129.8 Pa, 800 mm ⇔ 12.4 Pa. The values
  // are rounded to the last digit shown (±0.05 Pa) and do not say which g they used (9.81 vs
  // 9.80665: 3.5e-4 relative); the tolerance covers both.
  const double volume = AbramsCone{}.volume_m3();
  struct Example {
    double spread_m, tau_y_Pa;
  };
  for (const Example e : {Example{0.6, 52.2}, Example{0.5, 129.8}, Example{0.8, 12.4}}) {
    const double tau = roussel_coussot_yield_stress_Pa(e.spread_m / 2, 2400, volume);
    EXPECT_NEAR(tau, e.tau_y_Pa, 0.05 + 3.5e-4 * e.tau_y_Pa) << "spread " << e.spread_m;
    EXPECT_NEAR(roussel_coussot_spread_radius_m(tau, 2400, volume), e.spread_m / 2, 1e-12);
  }
  // Only τy/ρ enters: doubling both keeps the radius.
  EXPECT_NEAR(roussel_coussot_spread_radius_m(100, 2000, volume),
              roussel_coussot_spread_radius_m(200, 4000, volume), 1e-12);
}

TEST(SlumpTheory, PashiasMatchesTheWorkedExamples) {
  // §12: s′ = 0.4781 at τ′ = 0.10 and 0.2335 at 0.20 (4 digits); no slump from τ′ = 0.5, reached
  // continuously.
  EXPECT_NEAR(pashias_dimensionless_slump(0.10), 0.4781, 0.5e-4);
  EXPECT_NEAR(pashias_dimensionless_slump(0.20), 0.2335, 0.5e-4);
  EXPECT_EQ(pashias_dimensionless_slump(0.5), 0.0);
  EXPECT_EQ(pashias_dimensionless_slump(2.0), 0.0);
  EXPECT_NEAR(pashias_dimensionless_slump(0.5 - 1e-6), 0.0, 1e-5);
  EXPECT_EQ(pashias_dimensionless_slump(0.0), 1.0);
}

TEST(SlumpTheory, CorrelationBandForTheAbramsCone) {
  // §13 by hand: τy = 1000 Pa, ρ = 2400 kg/m³: Hu–de Larrard 300 − 347·788/2400 = 186.07 mm,
  // Roussel 2006 10·(25.5 − 17.6·1000/2400) = 181.67 mm.
  EXPECT_NEAR(hu_de_larrard_slump_mm(1000, 2400), 186.07, 0.01);
  EXPECT_NEAR(roussel_2006_slump_mm(1000, 2400), 181.67, 0.01);
  const SlumpBand band = slump_correlation_band(1000, 2400);
  EXPECT_NEAR(band.correlations_low_mm, 181.67, 0.01);
  EXPECT_NEAR(band.correlations_high_mm, 186.07, 0.01);
  // With Hu–de Larrard's stated 195 Pa: 300 − 347·983/2400 = 157.87 mm and 300 − 347·593/2400 =
  // 214.26 mm, both beyond Roussel's 181.67 mm.
  EXPECT_NEAR(band.low_mm, 157.87, 0.01);
  EXPECT_NEAR(band.high_mm, 214.26, 0.01);
  EXPECT_TRUE(band.in_range);
  // τy = 400 Pa, ρ = 2300: Roussel 10·(25.5 − 17.6·400/2300) = 224.39 mm stays the lower edge
  // (Hu–de Larrard at 595 Pa: 242.22 mm); at 205 Pa Hu–de Larrard is clamped to 300 mm.
  const SlumpBand b400 = slump_correlation_band(400, 2300);
  EXPECT_NEAR(b400.low_mm, 224.39, 0.01);
  EXPECT_DOUBLE_EQ(b400.high_mm, 300.0);
  // Hu–de Larrard gives the full 300 mm at 212 Pa; both are clamped to the cone's height and fall
  // with τy and rise with ρ (seed Figs. 24 and 27).
  EXPECT_DOUBLE_EQ(hu_de_larrard_slump_mm(212, 2300), 300.0);
  EXPECT_DOUBLE_EQ(hu_de_larrard_slump_mm(0, 2300), 300.0);
  EXPECT_DOUBLE_EQ(roussel_2006_slump_mm(1e5, 2300), 0.0);
  EXPECT_GT(hu_de_larrard_slump_mm(400, 2300), hu_de_larrard_slump_mm(800, 2300));
  EXPECT_LT(roussel_2006_slump_mm(800, 2000), roussel_2006_slump_mm(800, 2500));
  EXPECT_FALSE(slump_correlation_band(50, 2300).in_range);
  EXPECT_FALSE(slump_correlation_band(5000, 2300).in_range);
}

TEST(SlumpTheory, AbramsPancakeAndHuppertSpread) {
  // §11's worked example through the Abrams-cone form: τy = 129.8 Pa at ρ = 2400 ⇔ 500 mm; no
  // yield stress, no final spread.
  EXPECT_NEAR(abrams_pancake_spread_mm(129.8, 2400), 500.0, 0.5);
  EXPECT_EQ(abrams_pancake_spread_mm(0, 2400), 0.0);
  // Huppert 1982, R = 0.894 (ρgV³t/(3μ))^(1/8), evaluated by hand for the cone's 5.498 L of a
  // 40 Pa·s, 2300 kg/m³ paste 5 s after release: 0.2989 m; and R ∝ t^(1/8).
  const double V = AbramsCone{}.volume_m3();
  EXPECT_NEAR(huppert_spread_radius_m(2300, 40, V, 5), 0.2989, 1e-4);
  EXPECT_NEAR(
      huppert_spread_radius_m(2300, 40, V, 5 * 256) / huppert_spread_radius_m(2300, 40, V, 5), 2.0,
      1e-12);
  EXPECT_EQ(huppert_spread_radius_m(2300, 40, V, 0), 0.0);
}

TEST(SlumpTheory, CorrelationsAndHuppertInvertedRoundTrip) {
  // By hand: a 186.07 mm slump at 2400 kg/m³ is Hu–de Larrard's 1000 Pa (212 + 113.93·2400/347
  // = 999.98) and 181.67 mm Roussel 2006's ((25.5 − 18.167)·2400/17.6 = 999.95).
  EXPECT_NEAR(hu_de_larrard_yield_stress_Pa(186.07, 2400), 1000, 0.05);
  EXPECT_NEAR(roussel_2006_yield_stress_Pa(181.67, 2400), 1000, 0.05);
  // (Hu–de Larrard is clamped at 300 mm below 212 Pa: round trips start above it.)
  for (double tau : {250.0, 400.0, 900.0, 1300.0}) {
    EXPECT_NEAR(hu_de_larrard_yield_stress_Pa(hu_de_larrard_slump_mm(tau, 2300), 2300), tau, 1e-9);
    EXPECT_NEAR(roussel_2006_yield_stress_Pa(roussel_2006_slump_mm(tau, 2300), 2300), tau, 1e-9);
  }
  // Huppert's μ for the radius it gives (the 0.2989 m of 40 Pa·s at 5 s above), and μ ∝ t/R⁸.
  const double V = AbramsCone{}.volume_m3();
  EXPECT_NEAR(huppert_viscosity_Pas(2300, V, huppert_spread_radius_m(2300, 40, V, 5), 5), 40, 1e-9);
  EXPECT_NEAR(huppert_viscosity_Pas(2300, V, 0.25, 4) / huppert_viscosity_Pas(2300, V, 0.25, 2),
              2.0, 1e-12);
}

TEST(SlumpTheory, PlanarPancakeHoldsItsAreaUnderTheStaticProfile) {
  // Independent of the closed form: integrate the static thin-layer profile
  // h(x) = √(2τy(L − x)/(ρg)) over the predicted length by the midpoint rule (the integrand's
  // square-root end makes the rule's error ~N^(-3/2): 1e6 intervals give ~1e-9 relative), and the
  // same profile revolved (2π r h(r)) for Roussel–Coussot's radius, from which both formulas come.
  const double tau = 50, rho = 2400, g = 9.81, area = 0.1 * 0.2;
  const double L = planar_pancake_length_m(tau, rho, area, g);
  const double R = roussel_coussot_spread_radius_m(tau, rho, AbramsCone{}.volume_m3(), g);
  const int n = 1000000;
  double planar = 0, revolved = 0;
  for (int k = 0; k < n; ++k) {
    const double x = (k + 0.5) * L / n, r = (k + 0.5) * R / n;
    planar += std::sqrt(2 * tau * (L - x) / (rho * g)) * L / n;
    revolved += 2 * std::numbers::pi * r * std::sqrt(2 * tau * (R - r) / (rho * g)) * R / n;
  }
  EXPECT_NEAR(planar / area, 1.0, 1e-6);
  EXPECT_NEAR(revolved / AbramsCone{}.volume_m3(), 1.0, 1e-6);
  // Hand value: √(2·50/(2400·9.81)) = 0.065172 m^½, L = (1.5·0.02/0.065172)^(2/3) = 0.596176 m;
  // the wall height is the profile at x = 0.
  EXPECT_NEAR(L, 0.596176, 1e-6);
  EXPECT_NEAR(planar_pancake_height_m(tau, rho, L, g), std::sqrt(2 * tau * L / (rho * g)), 1e-15);
}

}  // namespace
}  // namespace concal::analytic
