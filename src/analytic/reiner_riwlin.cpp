#include "concal/analytic/reiner_riwlin.hpp"

#include <fmt/format.h>
#include <cmath>
#include <numbers>

#include "concal/analytic/dual.hpp"
#include "concal/analytic/errors.hpp"
#include "concal/analytic/quadrature.hpp"

namespace concal::analytic {

CoaxialGeometry coaxial_from_vane(const VaneGeometry& vane) {
  return {0.5 * vane.vane_diameter_m, 0.5 * vane.container_diameter_m, vane.vane_height_m};
}

void validate(const CoaxialGeometry& g) {
  auto positive = [](double value, const char* key) {
    if (!(std::isfinite(value) && value > 0)) {
      throw InvalidParameter(fmt::format(
          "coaxial geometry: {} = {} is invalid: it must be finite and > 0", key, value));
    }
  };
  positive(g.inner_radius_m, "inner_radius_m");
  positive(g.outer_radius_m, "outer_radius_m");
  positive(g.height_m, "height_m");
  if (!(g.outer_radius_m > g.inner_radius_m)) {
    throw InvalidParameter(
        fmt::format("coaxial geometry: outer_radius_m = {} must exceed inner_radius_m = {}",
                    g.outer_radius_m, g.inner_radius_m));
  }
}

double rr_stress_Pa(const CoaxialGeometry& g, double torque_Nm, double radius_m) {
  return torque_Nm / (2.0 * std::numbers::pi * g.height_m * radius_m * radius_m);
}

double rr_sheared_radius_m(const CoaxialGeometry& g, double tau_y_Pa, double torque_Nm) {
  if (tau_y_Pa <= 0) return g.outer_radius_m;
  const double plug_radius =
      std::sqrt(torque_Nm / (2.0 * std::numbers::pi * g.height_m * tau_y_Pa));
  return std::min(plug_radius, g.outer_radius_m);
}

double rr_bingham_speed_rad_s(const CoaxialGeometry& g, double tau_y_Pa, double mu_p_Pas,
                              double torque_Nm) {
  const double R1 = g.inner_radius_m;
  if (rr_stress_Pa(g, torque_Nm, R1) <= tau_y_Pa) return 0.0;  // nothing sheared
  const double Rs = rr_sheared_radius_m(g, tau_y_Pa, torque_Nm);
  return torque_Nm / (4.0 * std::numbers::pi * g.height_m * mu_p_Pas) *
             (1.0 / (R1 * R1) - 1.0 / (Rs * Rs)) -
         tau_y_Pa / mu_p_Pas * std::log(Rs / R1);
}

namespace {

// The law in dual numbers, so one evaluation of its stress template gives τ and dτ/dγ̇.
RheologyLaw<Dual> to_dual(const RheologyLaw<double>& law) {
  RheologyLaw<Dual> out;
  out.kind = law.kind;
  out.tau_y_Pa = Dual(law.tau_y_Pa);
  out.mu = Dual(law.mu);
  out.n = Dual(law.n);
  out.m_s = Dual(law.m_s);
  out.mu_max_Pas = Dual(law.mu_max_Pas);
  out.c_Pas2 = Dual(law.c_Pas2);
  out.shear_rate_floor_s = Dual(law.shear_rate_floor_s);
  return out;
}

}  // namespace

double kink_shear_rate_s(const RheologyLaw<double>& law) {
  if (law.kind != ModelKind::bi_viscosity) return -1.0;
  return BiViscosity<double>{law.tau_y_Pa, law.mu, law.mu_max_Pas}.critical_shear_rate_s();
}

std::array<double, 2> rr_wall_shear_rates_s(const CoaxialGeometry& g,
                                            const RheologyLaw<double>& law, double torque_Nm) {
  return std::array<double, 2>{
      shear_rate_at_stress_s(law, rr_stress_Pa(g, torque_Nm, g.inner_radius_m)),
      shear_rate_at_stress_s(law, rr_stress_Pa(g, torque_Nm, g.outer_radius_m))};
}

// ω = ∫_{τ2}^{τ1} γ̇(τ)/(2τ) dτ, integrated over the shear rate instead (τ = τ(γ̇), dτ = τ'dγ̇):
// ω = ∫_{γ̇(τ2)}^{γ̇(τ1)} γ̇·τ'(γ̇)/(2τ(γ̇)) dγ̇. Only the two end rates need the inverse flow curve
// (a Newton solve for Papanastasiou), and the plug (γ̇ = 0 where τ ≤ τy) is the lower limit 0.
double rr_speed_rad_s(const CoaxialGeometry& g, const RheologyLaw<double>& law, double torque_Nm) {
  if (!(torque_Nm > 0)) return 0.0;
  const auto [rate1, rate2] = rr_wall_shear_rates_s(g, law, torque_Nm);
  if (!(rate1 > rate2)) return 0.0;
  const RheologyLaw<Dual> dual_law = to_dual(law);
  auto integrand = [&](double rate) {
    const Dual tau = stress(dual_law, Dual(rate, 1.0));
    return rate * tau.d / (2.0 * tau.v);
  };
  const double kink = kink_shear_rate_s(law);
  if (kink > rate2 && kink < rate1) {
    return integrate(integrand, rate2, kink) + integrate(integrand, kink, rate1);
  }
  return integrate(integrand, rate2, rate1);
}

double rr_torque_Nm(const CoaxialGeometry& g, const RheologyLaw<double>& law, double omega_rad_s,
                    double guess_Nm) {
  if (!(omega_rad_s > 0)) return 0.0;
  const double lever = 2.0 * std::numbers::pi * g.height_m;
  const double r1 = g.inner_radius_m;
  // Yield laws do not turn below T = 2πH R1² τy, so ω(floor) = 0 ≤ ω target: the bracket's lower
  // end from the start. Its upper end is the first torque found to turn the cylinder too fast.
  const double floor = rests_below_yield(law) ? yield_stress_Pa(law) * lever * r1 * r1 : 0.0;
  double lo = floor;
  double hi = std::numeric_limits<double>::infinity();
  // Newton on T from the guess (in a fit, the measured torque or the previous evaluation's root:
  // one to three steps), each evaluation narrowing the bracket; a step that leaves the bracket is
  // replaced by bisection, or by doubling while no upper end is known.
  double torque = guess_Nm > floor ? guess_Nm : std::max(2.0 * floor, 1e-6);
  for (int iteration = 0; iteration < 200; ++iteration) {
    const double f = rr_speed_rad_s(g, law, torque) - omega_rad_s;
    if (std::abs(f) <= 1e-13 * omega_rad_s) return torque;
    if (f < 0)
      lo = torque;
    else
      hi = torque;
    // dω/dT = (γ̇(τ1) − γ̇(τ2))/(2T): the Leibniz rule on the τ-form of ω(T).
    const auto [rate1, rate2] = rr_wall_shear_rates_s(g, law, torque);
    const double slope = (rate1 - rate2) / (2.0 * torque);
    double next = slope > 0 ? torque - f / slope : std::numeric_limits<double>::quiet_NaN();
    if (!(next > lo && next < hi)) next = std::isfinite(hi) ? 0.5 * (lo + hi) : 2.0 * lo;
    if (std::isfinite(hi) && hi - lo <= 1e-15 * hi) return next;
    if (next > 1e30) throw InvalidParameter("reiner-riwlin: no torque reaches the requested speed");
    torque = next;
  }
  return torque;
}

double rr_newtonian_inner_shear_rate_s(const CoaxialGeometry& g, double omega_rad_s) {
  const double r1 = g.inner_radius_m, r2 = g.outer_radius_m;
  return 2.0 * omega_rad_s * r2 * r2 / (r2 * r2 - r1 * r1);
}

}  // namespace concal::analytic
