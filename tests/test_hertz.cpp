// Hertz contact theory (analytic/hertz.hpp) against the published benchmark values.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/hertz.hpp"

using namespace concal::analytic;

// Chung & Ooi 2011, test 1: two glass spheres (E 48 GPa, ν 0.2, ρ 2800 kg/m³, R 10 mm) meeting at
// 20 m/s. Their table gives δ_max 2.741e-4 m, F_max 1.0697e4 N and t_c 4.034e-5 s (4–5 digits:
// tolerance half a unit of the last one).
TEST(Hertz, ElasticImpactMatchesChungAndOoiTestOne) {
  const ElasticSolid glass{4.8e10, 0.2};
  const double R = 0.01, m = 2800 * 4.0 / 3.0 * std::numbers::pi * R * R * R;
  const HertzImpact h = hertz_elastic_impact(effective_mass_kg(m, m), effective_radius_m(R, R),
                                             effective_modulus_Pa(glass, glass), 20.0);
  EXPECT_NEAR(h.max_overlap_m, 2.741e-4, 0.0005e-4);
  EXPECT_NEAR(h.max_force_N, 1.0697e4, 0.00005e4);
  EXPECT_NEAR(h.contact_time_s, 4.034e-5, 0.0005e-5);
}

TEST(Hertz, EffectiveRadiusOfAPlaneIsTheSpheres) {
  EXPECT_DOUBLE_EQ(effective_radius_m(0.01, INFINITY), 0.01);
  EXPECT_DOUBLE_EQ(effective_mass_kg(2.0, INFINITY), 2.0);
}

// The damping found for e gives e back, and falls monotonically with it.
TEST(Hertz, DampingForRestitutionGivesThatRestitution) {
  double previous = INFINITY;
  for (const double e : {0.05, 0.2, 0.5, 0.9, 0.99}) {
    const double gamma = hertz_damping_for_restitution(e);
    EXPECT_NEAR(hertz_restitution(gamma), e, 1e-6) << e;
    EXPECT_LT(gamma, previous);
    previous = gamma;
  }
  EXPECT_EQ(hertz_damping_for_restitution(1.0), 0.0);
  EXPECT_THROW(hertz_damping_for_restitution(0.01), concal::InvalidParameter);
  EXPECT_THROW(hertz_damping_for_restitution(1.2), concal::InvalidParameter);
}

// An independent check of the contact integration: the EDEM / Tsuji damping set from the linear
// formula, F_d = 2√(5/6) β √(S_n m*) v_n (= √5 β √(m* k_n) δ^{1/4} v_n), under a no-tension rule
// turns a requested e = 0.2 into 0.325 (validation reference: the DEM literature's known result;
// three digits quoted, tolerance 0.001).
TEST(Hertz, LinearDampingFormulaWithNoTensionGivesTheKnownRestitution) {
  EXPECT_NEAR(hertz_restitution(std::sqrt(5.0) * linear_damping_ratio(0.2)), 0.325, 0.001);
  // The seed's γ_n (Eq. 11) is the linear spring–dashpot's damping ratio.
  EXPECT_NEAR(linear_damping_ratio(0.5), 0.2155, 1e-4);
}

// The rigid-body oblique impact: sliding throughout above (7/2) μ (1 + e), rolling below.
TEST(Hertz, RigidObliqueReboundHasItsTwoBranches) {
  const auto sliding = rigid_oblique_rebound(1.0, 5.0, 0.3, 0.5);
  EXPECT_TRUE(sliding.slides_throughout);
  EXPECT_NEAR(sliding.tangential_speed_ms, 5.0 - 0.45, 1e-12);
  EXPECT_NEAR(sliding.spin_times_radius_ms, 2.5 * 0.45, 1e-12);
  const auto rolling = rigid_oblique_rebound(1.0, 1.0, 0.3, 0.5);
  EXPECT_FALSE(rolling.slides_throughout);
  EXPECT_NEAR(rolling.tangential_speed_ms, 5.0 / 7.0, 1e-12);
  // At the threshold both branches give the same rebound.
  const double at = 3.5 * 0.3 * 1.5;
  EXPECT_NEAR(rigid_oblique_rebound(1.0, at * (1 + 1e-12), 0.3, 0.5).tangential_speed_ms,
              rigid_oblique_rebound(1.0, at, 0.3, 0.5).tangential_speed_ms, 1e-9);
}
