#include "concal/analytic/reiner_riwlin.hpp"

#include <cmath>
#include <fmt/format.h>
#include <numbers>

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
  const double plug_radius = std::sqrt(torque_Nm / (2.0 * std::numbers::pi * g.height_m * tau_y_Pa));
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

// γ̇(τ) for Papanastasiou: τ(γ̇) is increasing, so a Newton step safeguarded by bisection finds it.
double papanastasiou_shear_rate(const Papanastasiou<double>& model, double tau) {
  if (tau <= 0) return 0.0;
  // τ(γ̇) ≥ μγ̇ⁿ, so γ̇ ≤ (τ/μ)^{1/n} brackets the root from above.
  double lo = 0.0, hi = std::pow(tau / model.mu_Pasn, 1.0 / model.n);
  double x = 0.5 * hi;
  for (int iteration = 0; iteration < 200; ++iteration) {
    const double f = model.stress(x) - tau;
    if (f > 0) hi = x; else lo = x;
    const double slope = model.tau_y_Pa * model.m_s * std::exp(-model.m_s * x) +
                         model.mu_Pasn * model.n * std::pow(x, model.n - 1.0);
    double next = x - f / slope;
    if (!(next > lo && next < hi) || !std::isfinite(next)) next = 0.5 * (lo + hi);
    if (std::abs(next - x) <= 1e-15 * std::max(x, 1e-300) || hi - lo <= 1e-15 * hi) return next;
    x = next;
  }
  return x;
}

template <class Model>
double inverse_flow_curve(const Model& model, double tau) {
  if constexpr (std::is_same_v<Model, Papanastasiou<double>>) {
    return papanastasiou_shear_rate(model, tau);
  } else {
    return model.shear_rate(tau);
  }
}

// Stress at which γ̇(τ) is not smooth (τy where flow starts, τc of bi-viscosity), or −1.
double kink_stress_Pa(const RheologyLaw<double>& law) {
  switch (law.kind) {
    case ModelKind::bingham:
    case ModelKind::herschel_bulkley:
    case ModelKind::modified_bingham:
      return law.tau_y_Pa;
    case ModelKind::bi_viscosity:
      return BiViscosity<double>{law.tau_y_Pa, law.mu, law.mu_max_Pas}.critical_stress_Pa();
    default:
      return -1.0;
  }
}

}  // namespace

double rr_speed_rad_s(const CoaxialGeometry& g, const RheologyLaw<double>& law, double torque_Nm) {
  if (!(torque_Nm > 0)) return 0.0;
  const double tau1 = rr_stress_Pa(g, torque_Nm, g.inner_radius_m);
  const double tau2 = rr_stress_Pa(g, torque_Nm, g.outer_radius_m);
  return visit(law, [&](const auto& model) {
    auto integrand = [&](double tau) { return inverse_flow_curve(model, tau) / (2.0 * tau); };
    const double kink = kink_stress_Pa(law);
    const bool yield_law = law.kind == ModelKind::bingham ||
                           law.kind == ModelKind::herschel_bulkley ||
                           law.kind == ModelKind::modified_bingham;
    double lo = tau2;
    if (yield_law) {
      if (tau1 <= kink) return 0.0;
      lo = std::max(tau2, kink);  // the plug (τ ≤ τy) does not shear
    }
    if (kink > lo && kink < tau1) return integrate(integrand, lo, kink) + integrate(integrand, kink, tau1);
    return integrate(integrand, lo, tau1);
  });
}

double rr_torque_Nm(const CoaxialGeometry& g, const RheologyLaw<double>& law, double omega_rad_s) {
  if (!(omega_rad_s > 0)) return 0.0;
  auto residual = [&](double torque) { return rr_speed_rad_s(g, law, torque) - omega_rad_s; };
  // Lower bracket: the torque at which the inner wall just yields (ω = 0 there).
  const double area_lever = 2.0 * std::numbers::pi * g.height_m * g.inner_radius_m * g.inner_radius_m;
  double lo = yield_stress_Pa(law) * area_lever;
  double hi = std::max(lo, 1e-12) * 2.0 + 1e-9;
  while (residual(hi) < 0) {
    lo = hi;
    hi *= 2.0;
    if (hi > 1e30) throw InvalidParameter("reiner-riwlin: no torque reaches the requested speed");
  }
  // Illinois regula falsi on [lo, hi]: superlinear and never leaves the bracket.
  double f_lo = residual(lo), f_hi = residual(hi);
  int side = 0;
  for (int iteration = 0; iteration < 200 && hi - lo > 1e-14 * hi; ++iteration) {
    const double x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
    const double f = residual(x);
    if (std::abs(f) <= 1e-14 * omega_rad_s) return x;
    if (f < 0) {
      lo = x;
      f_lo = f;
      if (side == -1) f_hi *= 0.5;
      side = -1;
    } else {
      hi = x;
      f_hi = f;
      if (side == 1) f_lo *= 0.5;
      side = 1;
    }
  }
  return 0.5 * (lo + hi);
}

double rr_newtonian_inner_shear_rate_s(const CoaxialGeometry& g, double omega_rad_s) {
  const double r1 = g.inner_radius_m, r2 = g.outer_radius_m;
  return 2.0 * omega_rad_s * r2 * r2 / (r2 * r2 - r1 * r1);
}

}  // namespace concal::analytic
