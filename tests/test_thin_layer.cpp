// The thin-layer (lubrication) spreading model against its independent limits: the Newtonian
// gravity current's similarity solution (Huppert 1982) and the static pancake a yield-stress layer
// comes to rest in (planar: the static thin-layer length; axisymmetric: Roussel & Coussot 2005).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <stdexcept>

#include "concal/analytic/slump.hpp"
#include "concal/analytic/thin_layer.hpp"

namespace concal::analytic {
namespace {

// Huppert 1982: a planar current of area A per unit width against a symmetry wall reaches
// x = 1.411 (ρ g A³ t/(3μ))^(1/5); the prefactor follows from the similarity solution
// (Barenblatt's, for ∂h/∂t = (ρg/(12μ)) ∂²h⁴/∂x²).
double huppert_planar_front_m(double rho, double mu, double area_m2, double t_s) {
  return 1.411 * std::pow(rho * kStandardGravity_ms2 * std::pow(area_m2, 3) * t_s / (3 * mu), 0.2);
}

ThinLayerRelease column(double tau_y_Pa, double mu_p_Pas) {
  ThinLayerRelease r;
  r.tau_y_Pa = tau_y_Pa;
  r.mu_p_Pas = mu_p_Pas;
  r.density_kgm3 = 2400;
  r.base_half_width_m = r.top_half_width_m = 0.1;
  r.height_m = 0.2;
  return r;
}

ThinLayerRelease abrams_cone(double tau_y_Pa, double mu_p_Pas) {
  ThinLayerRelease r = column(tau_y_Pa, mu_p_Pas);
  r.geometry = LayerGeometry::axisymmetric;
  const AbramsCone cone;
  r.base_half_width_m = cone.radius_bottom_m;
  r.top_half_width_m = cone.radius_top_m;
  r.height_m = cone.height_m;
  r.plate_m = 0.6;
  r.cells = 300;
  return r;
}

TEST(ThinLayer, NewtonianPlanarCurrentFollowsHuppert) {
  ThinLayerRelease r = column(0, 100);
  r.plate_m = 1.6;
  r.cells = 400;
  const std::array<double, 2> t_s = {200.0, 800.0};
  const auto spread = thin_layer_spread(r, t_s);
  for (std::size_t k = 0; k < t_s.size(); ++k) {
    const double huppert = huppert_planar_front_m(r.density_kgm3, r.mu_p_Pas, 0.02, t_s[k]);
    // The similarity solution is the late-time limit: the released column's shape is forgotten
    // once the front is many widths out (here 9–12), to O((W/x)²) ≈ 1 %; the front is resolved to
    // one cell (4 mm, 0.4 %). 1 % (measured: 0.1 %).
    EXPECT_NEAR(spread.front_m[k] / huppert, 1.0, 0.01) << "t = " << t_s[k] << " s";
  }
}

TEST(ThinLayer, NewtonianAxisymmetricCurrentFollowsHuppert) {
  ThinLayerRelease r = abrams_cone(0, 100);
  r.plate_m = 1.0;
  r.cells = 500;
  const std::array<double, 1> t_s = {400.0};
  const auto spread = thin_layer_spread(r, t_s);
  const double huppert =
      huppert_spread_radius_m(r.density_kgm3, r.mu_p_Pas, AbramsCone{}.volume_m3(), t_s[0]);
  // As above, the front 4.6 cone radii out, one 2 mm cell 0.4 %; 1 % (measured: 0.1 %).
  EXPECT_NEAR(spread.front_m[0] / huppert, 1.0, 0.01);
}

TEST(ThinLayer, BinghamColumnComesToRestInTheStaticPancake) {
  ThinLayerRelease r = column(50, 80);
  r.cells = 200;
  const std::array<double, 3> t_s = {12.0, 500.0, 2000.0};
  const auto spread = thin_layer_spread(r, t_s);
  const double length_m = planar_pancake_length_m(50, 2400, 0.02);  // 596 mm
  // The approach is from below and slow (as 1/t, Matson & Hogg 2007): 20 % short at 12 s, within
  // one 5 mm cell (0.8 %) plus the 1/t remainder at 2000 s. 1 % (measured: 0.2 %).
  EXPECT_LT(spread.front_m[0], 0.85 * length_m);
  EXPECT_LE(spread.front_m[1], spread.front_m[2]);
  EXPECT_NEAR(spread.front_m[2] / length_m, 1.0, 0.01);
  // The height at the wall: the static profile's √(2τy L/(ρg)), 50.3 mm (measured: 0.05 %).
  EXPECT_NEAR(spread.height_m[0] / planar_pancake_height_m(50, 2400, length_m), 1.0, 0.01);
}

TEST(ThinLayer, BinghamConeComesToRestInRousselCoussotsPancake) {
  const ThinLayerRelease r = abrams_cone(130, 40);
  const std::array<double, 1> t_s = {100.0};
  const auto spread = thin_layer_spread(r, t_s);
  const double radius_m = roussel_coussot_spread_radius_m(130, 2400, AbramsCone{}.volume_m3());
  // One 2 mm cell (0.8 % of 250 mm) and the 1/t remainder: 1.5 % (measured: 0.04 %).
  EXPECT_NEAR(spread.front_m[0] / radius_m, 1.0, 0.015);
}

TEST(ThinLayer, FrontConvergesWithTheGrid) {
  ThinLayerRelease coarse = column(50, 80), fine = column(50, 80);
  coarse.cells = 200;
  fine.cells = 800;
  const std::array<double, 1> t_s = {12.0};
  const double a = thin_layer_spread(coarse, t_s).front_m[0];
  const double b = thin_layer_spread(fine, t_s).front_m[0];
  // 5 mm against 1.25 mm cells: the front moves by at most a coarse cell (1 % of 478 mm;
  // measured 0.5 %).
  EXPECT_NEAR(a / b, 1.0, 0.01);
}

TEST(ThinLayer, ConservesTheVolume) {
  const ThinLayerRelease r = abrams_cone(130, 40);
  const std::array<double, 1> t_s = {8.0};
  const auto spread = thin_layer_spread(r, t_s);
  const double dx = r.plate_m / r.cells;
  double volume = 0;
  for (std::size_t i = 0; i < spread.x_m.size(); ++i) {
    volume += 2 * 3.141592653589793 * spread.x_m[i] * dx * spread.height_m[i];
  }
  // Finite volumes conserve it to rounding; the frustum's start on the grid is off by O(Δx²).
  EXPECT_NEAR(volume / AbramsCone{}.volume_m3(), 1.0, 1e-3);
}

TEST(ThinLayer, RefusesWhatItCannotModel) {
  ThinLayerRelease r = column(50, 0);
  const std::array<double, 1> t_s = {1.0};
  EXPECT_THROW(thin_layer_spread(r, t_s), std::invalid_argument);
  r = column(0, 1);
  r.plate_m = 0.3;  // a Newtonian layer of low viscosity runs off a short plate
  EXPECT_THROW(thin_layer_spread(r, t_s), std::invalid_argument);
  const std::array<double, 2> backwards = {2.0, 1.0};
  EXPECT_THROW(thin_layer_spread(column(50, 80), backwards), std::invalid_argument);
}

}  // namespace
}  // namespace concal::analytic
