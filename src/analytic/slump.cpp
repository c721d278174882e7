#include "concal/analytic/slump.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace concal::analytic {

double frustum_volume_m3(double radius_bottom_m, double radius_top_m, double height_m) {
  const double R = radius_bottom_m, r = radius_top_m;
  return std::numbers::pi * height_m * (R * R + R * r + r * r) / 3.0;
}

double AbramsCone::volume_m3() const {
  return frustum_volume_m3(radius_bottom_m, radius_top_m, height_m);
}

// Roussel & Coussot 2005, Eq. for the spread regime (docs/references.md).
double roussel_coussot_yield_stress_Pa(double spread_radius_m, double density_kgm3,
                                       double volume_m3, double g_ms2) {
  const double pi2 = std::numbers::pi * std::numbers::pi;
  return 225.0 * density_kgm3 * g_ms2 * volume_m3 * volume_m3 /
         (128.0 * pi2 * std::pow(spread_radius_m, 5));
}

double roussel_coussot_spread_radius_m(double tau_y_Pa, double density_kgm3, double volume_m3,
                                       double g_ms2) {
  const double pi2 = std::numbers::pi * std::numbers::pi;
  return std::pow(225.0 * density_kgm3 * g_ms2 * volume_m3 * volume_m3 / (128.0 * pi2 * tau_y_Pa),
                  0.2);
}

double pancake_spread_mm(double tau_y_Pa, double density_kgm3, double volume_m3) {
  if (!(tau_y_Pa > 0)) return 0.0;
  return 2e3 * roussel_coussot_spread_radius_m(tau_y_Pa, density_kgm3, volume_m3);
}

double abrams_pancake_spread_mm(double tau_y_Pa, double density_kgm3) {
  return pancake_spread_mm(tau_y_Pa, density_kgm3, AbramsCone{}.volume_m3());
}

double planar_pancake_length_m(double tau_y_Pa, double density_kgm3, double area_m2, double g_ms2) {
  const double scale = std::sqrt(2 * tau_y_Pa / (density_kgm3 * g_ms2));  // h² = scale²·(L − x)
  return std::pow(1.5 * area_m2 / scale, 2.0 / 3.0);
}

double planar_pancake_height_m(double tau_y_Pa, double density_kgm3, double length_m,
                               double g_ms2) {
  return std::sqrt(2 * tau_y_Pa * length_m / (density_kgm3 * g_ms2));
}

double huppert_spread_radius_m(double density_kgm3, double mu_Pas, double volume_m3, double t_s,
                               double g_ms2) {
  if (!(t_s > 0)) return 0.0;
  return 0.894 *
         std::pow(density_kgm3 * g_ms2 * std::pow(volume_m3, 3) * t_s / (3 * mu_Pas), 0.125);
}

// Pashias et al. 1996.
double pashias_dimensionless_slump(double tau_prime) {
  if (tau_prime >= 0.5) return 0.0;
  if (tau_prime <= 0.0) return 1.0;
  const double t2 = 2.0 * tau_prime;
  return 1.0 - t2 * (1.0 - std::log(t2));
}

double hu_de_larrard_slump_mm(double tau_y_Pa, double density_kgm3) {
  return std::clamp(300.0 - 347.0 * (tau_y_Pa - 212.0) / density_kgm3, 0.0, 300.0);
}

double roussel_2006_slump_mm(double tau_y_Pa, double density_kgm3) {
  return std::clamp(10.0 * (25.5 - 17.6 * tau_y_Pa / density_kgm3), 0.0, 300.0);
}

double hu_de_larrard_yield_stress_Pa(double slump_mm, double density_kgm3) {
  return 212.0 + (300.0 - slump_mm) * density_kgm3 / 347.0;
}

double roussel_2006_yield_stress_Pa(double slump_mm, double density_kgm3) {
  return (25.5 - 0.1 * slump_mm) * density_kgm3 / 17.6;
}

double huppert_viscosity_Pas(double density_kgm3, double volume_m3, double radius_m, double t_s,
                             double g_ms2) {
  return std::pow(0.894, 8) * density_kgm3 * g_ms2 * std::pow(volume_m3, 3) * t_s /
         (3 * std::pow(radius_m, 8));
}

SlumpBand slump_correlation_band(double tau_y_Pa, double density_kgm3) {
  const double a = hu_de_larrard_slump_mm(tau_y_Pa, density_kgm3);
  const double b = roussel_2006_slump_mm(tau_y_Pa, density_kgm3);
  SlumpBand band;
  band.correlations_low_mm = std::min(a, b);
  band.correlations_high_mm = std::max(a, b);
  band.low_mm =
      std::min(b, hu_de_larrard_slump_mm(tau_y_Pa + kHuDeLarrardAverageError_Pa, density_kgm3));
  band.high_mm =
      std::max(b, hu_de_larrard_slump_mm(tau_y_Pa - kHuDeLarrardAverageError_Pa, density_kgm3));
  band.in_range = tau_y_Pa >= kHuDeLarrardMinTauY_Pa && tau_y_Pa <= kHuDeLarrardMaxTauY_Pa &&
                  b >= 50.0 && b <= 250.0;
  return band;
}

}  // namespace concal::analytic
