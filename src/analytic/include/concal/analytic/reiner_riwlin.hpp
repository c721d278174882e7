// Reiner–Riwlin: a yield-stress fluid between coaxial cylinders (inner radius R1 turning at ω,
// outer radius R2, height H, no end effects), with the partially sheared (plug) case. The second
// conversion of `concal fit`, as the ICAR instrument uses it (Reiner & Riwlin 1927).
//
// With τ(r) = T/(2πHr²) and γ̇ = −r dω/dr, ω = ∫_{R1}^{R2} γ̇(τ(r))/r dr = ∫_{τ2}^{τ1} γ̇(τ)/(2τ) dτ
// (Krieger's form, τ1 = τ(R1), τ2 = τ(R2)); material with τ ≤ τy does not shear, so the sheared
// gap ends at Rp = √(T/(2πHτy)) when Rp < R2.
#pragma once

#include <array>
#include <limits>
#include <type_traits>

#include "concal/analytic/quadrature.hpp"
#include "concal/analytic/rheology.hpp"
#include "concal/analytic/vane.hpp"

namespace concal::analytic {

struct CoaxialGeometry {
  double inner_radius_m;
  double outer_radius_m;
  double height_m;
};

// The vane treated as the inner cylinder: R1 = D/2, R2 = Dt/2, H = h.
CoaxialGeometry coaxial_from_vane(const VaneGeometry& vane);
void validate(const CoaxialGeometry& geometry);

// Shear stress at radius r for a torque T: T/(2πHr²).
double rr_stress_Pa(const CoaxialGeometry& g, double torque_Nm, double radius_m);

// Bingham in closed form (Reiner & Riwlin 1927): fully sheared while τ(R2) ≥ τy,
// ω = (T/(4πHμp))(1/R1² − 1/R2²) − (τy/μp) ln(R2/R1); otherwise Rp replaces R2.
double rr_bingham_speed_rad_s(const CoaxialGeometry& g, double tau_y_Pa, double mu_p_Pas,
                              double torque_Nm);

// Any law: ω(T) by quadrature of the inverse flow curve (numerical inverse for Papanastasiou).
double rr_speed_rad_s(const CoaxialGeometry& g, const RheologyLaw<double>& law, double torque_Nm);

// T(ω): the torque that turns the inner cylinder at ω, by a safeguarded Newton search of ω(T)
// (converged to 1e-13 in ω). `guess_Nm` > 0 starts the search there.
double rr_torque_Nm(const CoaxialGeometry& g, const RheologyLaw<double>& law, double omega_rad_s,
                    double guess_Nm = 0);

// The shear rates at the inner and the outer cylinder for a torque, γ̇(τ(R1)) and γ̇(τ(R2)) (0 in
// a plug): the limits of ω's integral over the rate, and dω/dT = (γ̇1 − γ̇2)/(2T).
std::array<double, 2> rr_wall_shear_rates_s(const CoaxialGeometry& g,
                                            const RheologyLaw<double>& law, double torque_Nm);

// The shear rate at which τ(γ̇) has a kink (bi-viscosity's γ̇_c), where an integral over the rate
// is split; −1 for a smooth law.
double kink_shear_rate_s(const RheologyLaw<double>& law);

// ∂T/∂θ at a fixed speed for a parameter θ of the law, where T turns the inner cylinder at that
// speed, given ∂τ/∂θ(γ̇) at a fixed rate: the implicit function theorem on ω(T; θ) = ω0. With
// ω = ∫_{γ̇2}^{γ̇1} γ̇ τ'(γ̇)/(2τ) dγ̇, a parameter moves the rate at a fixed stress by −(∂τ/∂θ)/τ',
// so ∂ω/∂θ = −∫_{γ̇2}^{γ̇1} (∂τ/∂θ)/(2τ) dγ̇, and ∂ω/∂T = (γ̇1 − γ̇2)/(2T):
//   ∂T/∂θ = ∫_{γ̇2}^{γ̇1} (∂τ/∂θ)/(2τ) dγ̇ / ((γ̇1 − γ̇2)/(2T)).
// A kink of the law (bi-viscosity's γ̇_c) splits the integral; where nothing is sheared (γ̇1 = γ̇2)
// the torque does not follow the law and the result is NaN.
// `dstress_dtheta` may return a vector of parameters' derivatives (an Eigen vector): they are then
// integrated together, each to the quadrature's tolerance.
template <class StressDerivative>
auto rr_torque_derivative(const CoaxialGeometry& g, const RheologyLaw<double>& law,
                          double torque_Nm, StressDerivative&& dstress_dtheta)
    -> std::decay_t<decltype(dstress_dtheta(1.0))> {
  using R = std::decay_t<decltype(dstress_dtheta(1.0))>;
  const auto [rate1, rate2] = rr_wall_shear_rates_s(g, law, torque_Nm);
  const double domega_dtorque = (rate1 - rate2) / (2.0 * torque_Nm);
  if (!(domega_dtorque > 0))
    return R(dstress_dtheta(1.0) * std::numeric_limits<double>::quiet_NaN());
  auto integrand = [&](double rate) -> R {
    return dstress_dtheta(rate) / (2.0 * stress(law, rate));
  };
  const double kink = kink_shear_rate_s(law);
  R integral = integrate(integrand, rate2, kink > rate2 && kink < rate1 ? kink : rate1);
  if (kink > rate2 && kink < rate1) integral += integrate(integrand, kink, rate1);
  return R(integral / domega_dtorque);
}

// The sheared radius for a torque: min(R2, √(T/(2πHτy))).
double rr_sheared_radius_m(const CoaxialGeometry& g, double tau_y_Pa, double torque_Nm);

// Shear rate at R1 for a Newtonian fluid, 2ωR2²/(R2² − R1²): the conventional rate label of a
// coaxial point when no model is assumed.
double rr_newtonian_inner_shear_rate_s(const CoaxialGeometry& g, double omega_rad_s);

}  // namespace concal::analytic
