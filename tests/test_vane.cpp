// The six-region vane model against independent figures: the corrected closed form recomputed
// (docs/references.md), quadrature of each region, and Nguyen & Boger 1985's yield torque.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/vane.hpp"
#include "reference_models.hpp"

namespace {

using namespace concal::analytic;
constexpr double kPi = std::numbers::pi;

double errata_closed_form(double tau_y, double k, double n, double N) {
  return concal::testing_reference::seed_vane_torque_hb(tau_y, k, n, N);
}

TEST(Vane, SeedGeometryConstants) {
  const VaneGeometry g = seed_vane_geometry();
  const VaneConversion c = six_region_conversion(g);
  // From the geometry: 1/A = 99.34 Pa per N·m; Bingham factor 2.193 1/s per rev/s (4 digits given).
  EXPECT_NEAR(c.stress_per_torque_Pa_per_Nm, 99.34, 0.005);
  EXPECT_NEAR(c.bingham_rate_per_speed_s, 2.193, 0.0005);
  // The paper's constants are 2.0038 × ours, and 4.3938 = 199.0551·C(1)·2π.
  const VaneConversion p = paper_conversion();
  EXPECT_NEAR(p.stress_per_torque_Pa_per_Nm / c.stress_per_torque_Pa_per_Nm, 2.0038, 0.0001);
  EXPECT_NEAR(p.bingham_rate_per_speed_s / c.bingham_rate_per_speed_s, 2.0038, 0.0001);
  // Eq. 43's printed denominator πD³((h+2z)/D + 1/3) is 2A: 49.67 Pa/(N·m), not 199.0551.
  const double D = g.vane_diameter_m;
  const double printed = kPi * D * D * D * ((g.vane_height_m + 2 * g.depth_above_m) / D + 1.0 / 3);
  EXPECT_NEAR(printed, 2 * yield_torque_coefficient_m3(g), 1e-15);
  EXPECT_NEAR(1 / printed, 49.67, 0.005);
}

TEST(Vane, ClosedFormEqualsQuadraturePerRegion) {
  // Each region's closed form against quadrature of its integral,
  // n ∈ {0.3, 0.7, 1, 1.5, 2}; 1e-8 relative (the tanh–sinh rule reaches ~1e-14 here).
  VaneGeometry asymmetric = seed_vane_geometry();
  asymmetric.depth_below_m = 0.05;
  asymmetric.depth_above_m = 0.20;
  for (const VaneGeometry& g : {seed_vane_geometry(), asymmetric}) {
    for (double n : {0.3, 0.7, 1.0, 1.5, 2.0}) {
      for (double tau_y : {0.0, 150.0}) {
        for (double N : {0.05, 0.3, 0.55}) {
          const auto closed = six_region_torques_herschel_bulkley(g, tau_y, 35.0, n, N);
          const HerschelBulkley<double> model{tau_y, 35.0, n};
          const auto quad = six_region_torques(g, model, N);
          auto near = [](double a, double b) { return std::abs(a - b) <= 1e-8 * std::abs(b); };
          EXPECT_EQ(closed.blade_core_Nm, 0.0);
          EXPECT_TRUE(near(quad.lateral_annulus_Nm, closed.lateral_annulus_Nm));
          EXPECT_TRUE(near(quad.top_disc_Nm, closed.top_disc_Nm))
              << quad.top_disc_Nm << " vs " << closed.top_disc_Nm << " n=" << n;
          EXPECT_TRUE(near(quad.bottom_disc_Nm, closed.bottom_disc_Nm)) << "n=" << n;
          EXPECT_TRUE(near(quad.layer_above_Nm, closed.layer_above_Nm))
              << quad.layer_above_Nm << " vs " << closed.layer_above_Nm << " n=" << n;
          EXPECT_TRUE(near(quad.layer_below_Nm, closed.layer_below_Nm)) << "n=" << n;
          EXPECT_TRUE(near(quad.total_Nm(), closed.total_Nm()));
        }
      }
    }
  }
}

TEST(Vane, Eq39IsT2PlusTwoT4PlusTwoT5) {
  const VaneGeometry g = seed_vane_geometry();
  for (double n : {0.3, 1.0, 2.0}) {
    const auto t = six_region_torques_herschel_bulkley(g, 200.0, 20.0, n, 0.4);
    EXPECT_NEAR(t.top_disc_Nm, t.bottom_disc_Nm, 1e-14);     // T3 = T4 for z1 = z2
    EXPECT_NEAR(t.layer_above_Nm, t.layer_below_Nm, 1e-14);  // T5 = T6
    const double eq39 = t.lateral_annulus_Nm + 2 * t.bottom_disc_Nm + 2 * t.layer_above_Nm;
    EXPECT_NEAR(t.total_Nm(), eq39, 1e-13);
    EXPECT_NEAR(t.total_Nm(), errata_closed_form(200.0, 20.0, n, 0.4), 1e-12 * eq39);
    // A·τy + C(n)·K·ωⁿ with the library's coefficients.
    const double coefficients =
        yield_torque_coefficient_m3(g) * 200.0 +
        consistency_torque_coefficient(g, n) * 20.0 * std::pow(2 * kPi * 0.4, n);
    EXPECT_NEAR(t.total_Nm(), coefficients, 1e-12 * eq39);
  }
}

TEST(Vane, NguyenBogerYieldTorque) {
  // Nguyen & Boger 1985: T = (πD³/2)(H/D + 1/3)τy = 0.4290 N·m for D = H = 127 mm,
  // τy = 100 Pa — the vane's own surfaces: lateral annulus T2 plus the two end discs T3 + T4.
  VaneGeometry g = seed_vane_geometry();
  const auto t = six_region_torques_herschel_bulkley(g, 100.0, 0.0, 1.0, 0.3);
  EXPECT_NEAR(t.lateral_annulus_Nm + t.top_disc_Nm + t.bottom_disc_Nm, 0.4290, 0.00005);
}

TEST(Vane, AnyLawByQuadrature) {
  // Bi-viscosity has a kink; the split quadrature must agree with a brute-force midpoint rule of
  // the same integrals (2e5 cells: error ~1e-9 relative for a piecewise-smooth integrand).
  const VaneGeometry g = seed_vane_geometry();
  const BiViscosity<double> bv{300.0, 40.0, 300.0 / 0.05 + 40.0};  // γ̇_c = 0.05 1/s
  const double N = 0.2, omega = 2 * kPi * N, R = g.vane_diameter_m / 2, e = g.gap_m();
  const int cells = 200000;
  double layer = 0, disc = 0;
  for (int i = 0; i < cells; ++i) {
    const double s = (i + 0.5) / cells;
    layer += bv.stress(omega * R / e * s) / cells;
    disc += bv.stress(omega * R / g.depth_above_m * s) * s * s / cells;
  }
  const auto quad = six_region_torques(g, bv, N);
  EXPECT_NEAR(quad.layer_above_Nm,
              0.5 * kPi * g.vane_diameter_m * g.vane_diameter_m * g.depth_above_m * layer,
              1e-7 * quad.layer_above_Nm);
  EXPECT_NEAR(quad.top_disc_Nm, 2 * kPi * R * R * R * disc, 1e-7 * quad.top_disc_Nm);
  // Papanastasiou with large m tends to Herschel–Bulkley (1/(mγ̇) in the end layers).
  const Papanastasiou<double> hbp{300.0, 40.0, 1.0, 1e5};
  const double hb = six_region_torques_herschel_bulkley(g, 300.0, 40.0, 1.0, N).total_Nm();
  EXPECT_NEAR(six_region_torques(g, hbp, N).total_Nm(), hb, 1e-3 * hb);
}

TEST(Vane, TorqueOfTaggedLawMatchesModels) {
  const VaneGeometry g = seed_vane_geometry();
  RheologyLaw<double> law;
  law.kind = ModelKind::modified_bingham;
  law.tau_y_Pa = 100;
  law.mu = 20;
  law.c_Pas2 = 0;
  RheologyLaw<double> bingham = law;
  bingham.kind = ModelKind::bingham;
  // Modified Bingham with c = 0 is Bingham: quadrature path vs closed form path.
  EXPECT_NEAR(vane_torque_Nm(g, law, 0.33), vane_torque_Nm(g, bingham, 0.33),
              1e-12 * vane_torque_Nm(g, bingham, 0.33));
}

TEST(Vane, GeometryValidation) {
  VaneGeometry g = seed_vane_geometry();
  EXPECT_NO_THROW(validate(g));
  g.container_diameter_m = 0.1;
  EXPECT_THROW(validate(g), concal::InvalidParameter);
  g = seed_vane_geometry();
  g.depth_above_m = 0;
  EXPECT_THROW(validate(g), concal::InvalidParameter);
}

}  // namespace
