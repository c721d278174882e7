// Hertz contact of elastic spheres (seed Eqs. 10–14): the effective radius and modulus, the
// normal stiffness, the damping that gives a restitution coefficient, and the closed-form elastic
// impact the DEM verification compares with (Chung & Ooi 2011, docs/references.md).
//
// The contact law the solver uses (stages/dem_contact.hpp), with overlap δ ≥ 0 and its rate δ̇
// (positive while the bodies approach):
//   F_n = k_n δ^{3/2} + γ √(m* k_n) δ^{1/4} δ̇,  k_n = (4/3) E* √R*               (seed Eqs. 10–12)
//   F_n ≥ 0: no tension (paste does not glue aggregates together)
//   tangential spring k_t = (2/7) S_n with S_n = dF_n/dδ = 2 E* √(R* δ), dashpot (2/7) of the
//   normal one, Coulomb cap μ F_n                                                  (seed Eqs.
//   13–14)
// The damping is Tsuji's (1992) δ^{1/4} form, not the seed's δ^{1/2}: with it the restitution does
// not depend on the impact speed (in units of δ* = (m* v²/k_n)^{2/5} and δ*/v the contact is one
// equation, X'' = −max(0, X^{3/2} + γ X^{1/4} X')). The seed's γ_n(e) (Eq. 11) is the linear
// spring–dashpot's; the γ that gives e with the no-tension rule comes from that equation
// (hertz_damping_for_restitution), so a requested e is the e the contact gives.
#pragma once

#include <cmath>

#include "concal/analytic/hd.hpp"

namespace concal::analytic {

struct ElasticSolid {
  double youngs_modulus_Pa = 5e10;
  double poisson_ratio = 0.25;
};

// R* = (1/R1 + 1/R2)⁻¹ (seed Eq. 12); a plane has R2 = ∞.
CONCAL_HD inline double effective_radius_m(double r1_m, double r2_m) {
  return 1.0 / (1.0 / r1_m + 1.0 / r2_m);
}

// E* = ((1 − ν1²)/E1 + (1 − ν2²)/E2)⁻¹ (seed Eq. 12).
CONCAL_HD inline double effective_modulus_Pa(const ElasticSolid& a, const ElasticSolid& b) {
  return 1.0 / ((1 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus_Pa +
                (1 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus_Pa);
}

// m* = (1/m1 + 1/m2)⁻¹; a wall has m2 = ∞.
CONCAL_HD inline double effective_mass_kg(double m1_kg, double m2_kg) {
  return 1.0 / (1.0 / m1_kg + 1.0 / m2_kg);
}

// k_n = (4/3) E* √R* [N/m^{3/2}] (seed Eq. 11).
CONCAL_HD inline double hertz_stiffness(double effective_modulus_Pa, double effective_radius_m) {
  using std::sqrt;
  return 4.0 / 3.0 * effective_modulus_Pa * sqrt(effective_radius_m);
}

// The seed's γ_n of Eq. 11, −ln e / √(π² + ln² e): the damping ratio of a linear spring–dashpot
// with restitution e. Kept for comparison (docs/dem.md); the solver's damping is
// hertz_damping_for_restitution.
double linear_damping_ratio(double restitution);

// The Hertz contact's restitution for the damping factor γ (see the header), with the no-tension
// rule: the dimensionless contact equation integrated (RK4) to separation.
double hertz_restitution(double damping_factor);

// Its inverse: the γ ≥ 0 that gives restitution e, for e in [0.05, 1] (bisection on
// hertz_restitution, to 1e-6 in e). Throws InvalidParameter outside that range.
double hertz_damping_for_restitution(double restitution);

// A purely elastic Hertz impact at approach speed v (Hertz 1882; Chung & Ooi 2011, Eqs. for test
// 1): δ_max = (15 m* v² / (16 E* √R*))^{2/5}, F_max = k_n δ_max^{3/2}, and the contact time
// t_c = 2 (δ_max / v) ∫₀¹ dx / √(1 − x^{5/2}) = 2.9432 δ_max / v.
struct HertzImpact {
  double max_overlap_m = 0;
  double max_force_N = 0;
  double contact_time_s = 0;
};
HertzImpact hertz_elastic_impact(double effective_mass_kg, double effective_radius_m,
                                 double effective_modulus_Pa, double impact_speed_ms);

// The Rayleigh time of a sphere, π R √(ρ/G) / (0.1631 ν + 0.8766) with G = E / (2(1 + ν)): the
// period of the surface wave that carries a contact's energy, the usual bound of a DEM step
// (Li, Xu & Thornton 2005).
double rayleigh_time_s(double radius_m, double density_kgm3, const ElasticSolid& solid);

// Rigid-body impulse theory of an oblique impact of a sphere (radius R, solid, no spin) on a plane
// with Coulomb friction μ and normal restitution e (Maw, Barber & Fawcett 1976, the rigid limit):
// the contact slides throughout when v_t / v_n > (7/2) μ (1 + e), and leaves the centre at
// v_t − μ(1 + e) v_n with spin ωR = (5/2) μ (1 + e) v_n; below that it ends rolling, v_t' = (5/7)
// v_t, ωR = v_t'. Tangential elasticity changes the rolling branch (the case reports it); the
// sliding branch is exact for any contact law whose friction stays at μ F_n.
struct ObliqueRebound {
  double tangential_speed_ms = 0;
  double spin_times_radius_ms = 0;  // ωR, positive in the rolling sense
  bool slides_throughout = false;
};
ObliqueRebound rigid_oblique_rebound(double normal_speed_ms, double tangential_speed_ms,
                                     double friction, double restitution);

}  // namespace concal::analytic
