#include "concal/analytic/hertz.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "concal/analytic/errors.hpp"

namespace concal::analytic {

double linear_damping_ratio(double restitution) {
  const double l = std::log(restitution);
  return -l / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
}

double hertz_restitution(double damping_factor) {
  // X'' = −max(0, X^{3/2} + γ X^{1/4} X') from X = 0, X' = 1 until X returns to 0. The elastic
  // contact lasts 3.22 time units; 1e-4 per step gives the γ of a step 5× finer to 1e-6 over
  // the accepted range of e.
  const double gamma = damping_factor;
  auto accel = [gamma](double x, double v) {
    if (x <= 0) return 0.0;
    const double f = std::pow(x, 1.5) + gamma * std::pow(x, 0.25) * v;
    return f > 0 ? -f : 0.0;
  };
  constexpr double kStep = 1e-4;
  double x = 0, v = 1;
  for (long k = 0; k < 100'000'000; ++k) {
    const double k1x = v, k1v = accel(x, v);
    const double k2x = v + 0.5 * kStep * k1v, k2v = accel(x + 0.5 * kStep * k1x, k2x);
    const double k3x = v + 0.5 * kStep * k2v, k3v = accel(x + 0.5 * kStep * k2x, k3x);
    const double k4x = v + kStep * k3v, k4v = accel(x + kStep * k3x, k4x);
    const double x_next = x + kStep / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double v_next = v + kStep / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (k > 0 && x_next <= 0) return -v_next;  // past the zero, the force is 0: v is constant
    x = x_next;
    v = v_next;
  }
  return 0.0;  // never separates (not reached for finite γ: the no-tension rule releases it)
}

double hertz_damping_for_restitution(double restitution) {
  if (!(restitution >= 0.05 && restitution <= 1.0)) {
    throw InvalidParameter(fmt::format(
        "restitution {} is outside [0.05, 1] (the DEM contact's coefficient of restitution)",
        restitution));
  }
  if (restitution == 1.0) return 0.0;
  // e(γ) falls monotonically from 1 at γ = 0: bracket, then regula falsi with the Illinois
  // modification (a handful of integrations instead of bisection's thirty).
  double lo = 0, hi = 1, f_lo = 1 - restitution, f_hi = hertz_restitution(hi) - restitution;
  while (f_hi > 0) {
    lo = hi;
    f_lo = f_hi;
    hi *= 2;
    f_hi = hertz_restitution(hi) - restitution;
  }
  int side = 0;
  for (int k = 0; k < 100; ++k) {
    const double mid = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
    const double f_mid = hertz_restitution(mid) - restitution;
    if (std::abs(f_mid) < 1e-7) return mid;
    if (f_mid > 0) {
      lo = mid;
      f_lo = f_mid;
      if (side == -1) f_hi *= 0.5;
      side = -1;
    } else {
      hi = mid;
      f_hi = f_mid;
      if (side == 1) f_lo *= 0.5;
      side = 1;
    }
  }
  return 0.5 * (lo + hi);
}

HertzImpact hertz_elastic_impact(double effective_mass_kg, double effective_radius_m,
                                 double effective_modulus_Pa, double impact_speed_ms) {
  HertzImpact out;
  const double v = impact_speed_ms;
  out.max_overlap_m = std::pow(
      15 * effective_mass_kg * v * v / (16 * effective_modulus_Pa * std::sqrt(effective_radius_m)),
      0.4);
  out.max_force_N =
      hertz_stiffness(effective_modulus_Pa, effective_radius_m) * std::pow(out.max_overlap_m, 1.5);
  // ∫₀¹ (1 − x^{5/2})^{-1/2} dx = (2/5) B(2/5, 1/2).
  const double integral = 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
  out.contact_time_s = 2 * integral * out.max_overlap_m / v;
  return out;
}

double rayleigh_time_s(double radius_m, double density_kgm3, const ElasticSolid& solid) {
  const double shear_modulus_Pa = solid.youngs_modulus_Pa / (2 * (1 + solid.poisson_ratio));
  return std::numbers::pi * radius_m * std::sqrt(density_kgm3 / shear_modulus_Pa) /
         (0.1631 * solid.poisson_ratio + 0.8766);
}

ObliqueRebound rigid_oblique_rebound(double normal_speed_ms, double tangential_speed_ms,
                                     double friction, double restitution) {
  ObliqueRebound out;
  // The normal impulse per unit mass is (1 + e) v_n; friction takes at most μ of it from the
  // contact point's slip u = v_t (no spin), whose inverse effective mass is 1/m + R²/I = 7/(2m).
  const double sliding_limit = 3.5 * friction * (1 + restitution) * normal_speed_ms;
  out.slides_throughout = tangential_speed_ms > sliding_limit;
  if (out.slides_throughout) {
    const double dv = friction * (1 + restitution) * normal_speed_ms;
    out.tangential_speed_ms = tangential_speed_ms - dv;
    out.spin_times_radius_ms = 2.5 * dv;  // I = (2/5) m R²
  } else {
    out.tangential_speed_ms = 5.0 / 7.0 * tangential_speed_ms;
    out.spin_times_radius_ms = out.tangential_speed_ms;
  }
  return out;
}

}  // namespace concal::analytic
