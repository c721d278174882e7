// Slump-test theory for the Abrams cone (EN 12350-2 / ASTM C143: top 100 mm, bottom 200 mm,
// height 300 mm): the formulas a simulated slump is judged against (docs/references.md,
// "Slump and spread"). Pure functions, SI units unless the name says otherwise.
//
//   - Roussel & Coussot 2005 (J. Rheol. 49:705), spread ("pancake") regime: the static thin-layer
//     profile h(r) = √(2τy(R − r)/(ρg)) holding the volume Ω gives τy = 225ρgΩ²/(128π²R⁵). Valid
//     for large spreads (slumps above ~200 mm on the Abrams cone) and τy above ~10 Pa (surface
//     tension); μp does not enter.
//   - Pashias et al. 1996 (cylinder layer model): s′ = 1 − 2τ′(1 − ln 2τ′) for τ′ = τy/(ρgH) < 0.5,
//     no slump above. Disagrees with 3-D results on the Abrams cone by a factor 2–3 in τy: a
//     formula check, not a solver test.
//   - Correlations for the Abrams cone: Hu & de Larrard (FEM based) s = 300 − 347(τy − 212)/ρ
//     [mm, Pa, kg/m³], 100–2000 Pa; Roussel 2006 (FLOW-3D, Mater. Struct. 39:501) S = 25.5 −
//     17.6τy/ρ [cm, Pa, kg/m³] for 5 < S < 25 cm. Used together as a band.
#pragma once

namespace concal::analytic {

struct AbramsCone {
  double radius_top_m = 0.05;
  double radius_bottom_m = 0.1;
  double height_m = 0.3;
  // Frustum volume πH(R² + Rr + r²)/3: 5.498 L for the standard cone.
  double volume_m3() const;
};

constexpr double kStandardGravity_ms2 = 9.80665;

// Roussel & Coussot 2005: the yield stress that holds `volume_m3` in a pancake of final spread
// radius R, and its inverse.
double roussel_coussot_yield_stress_Pa(double spread_radius_m, double density_kgm3,
                                       double volume_m3, double g_ms2 = kStandardGravity_ms2);
double roussel_coussot_spread_radius_m(double tau_y_Pa, double density_kgm3, double volume_m3,
                                       double g_ms2 = kStandardGravity_ms2);
// The same as the final spread diameter of `volume_m3` of paste [mm]; 0 for τy ≤ 0 (a paste
// without yield stress has no final spread). Any mould: the pancake forgets its initial shape.
double pancake_spread_mm(double tau_y_Pa, double density_kgm3, double volume_m3);
// ... of the Abrams cone's paste.
double abrams_pancake_spread_mm(double tau_y_Pa, double density_kgm3);
// A frustum's volume πH(R² + Rr + r²)/3 (a cylinder for R = r) [m³].
double frustum_volume_m3(double radius_bottom_m, double radius_top_m, double height_m);

// The same static thin-layer profile in a plane (2-D) flow: a layer h(x) = √(2τy(L − x)/(ρg))
// behind a front at x = L on a no-slip plate holds the area A = (2/3)√(2τy/(ρg)) L^(3/2) per unit
// width, so a column of area A released against a symmetry wall at x = 0 comes to rest with its
// front at L = (3A/(2√(2τy/(ρg))))^(2/3) and a height √(2τy L/(ρg)) at the wall. Valid while
// that height is small against L (the shallow-layer assumption, as for Roussel–Coussot).
double planar_pancake_length_m(double tau_y_Pa, double density_kgm3, double area_m2,
                               double g_ms2 = kStandardGravity_ms2);
double planar_pancake_height_m(double tau_y_Pa, double density_kgm3, double length_m,
                               double g_ms2 = kStandardGravity_ms2);

// Huppert 1982 (J. Fluid Mech. 121:43), axisymmetric viscous gravity current of a fixed volume
// released at t = 0: front radius R = 0.894 (ρ g V³ t / (3 μ))^(1/8), once the current is thin
// (late times). 0 for t ≤ 0.
double huppert_spread_radius_m(double density_kgm3, double mu_Pas, double volume_m3, double t_s,
                               double g_ms2 = kStandardGravity_ms2);

// Pashias et al. 1996: dimensionless slump s/H at τ′ = τy/(ρgH); 0 for τ′ ≥ 0.5.
double pashias_dimensionless_slump(double tau_prime);

// Hu & de Larrard, clamped to [0, 300] mm; and its stated range of validity in τy.
double hu_de_larrard_slump_mm(double tau_y_Pa, double density_kgm3);
constexpr double kHuDeLarrardMinTauY_Pa = 100, kHuDeLarrardMaxTauY_Pa = 2000;

// Roussel 2006, clamped to [0, 300] mm; valid where it gives 50–250 mm.
double roussel_2006_slump_mm(double tau_y_Pa, double density_kgm3);

// The correlations solved for τy: the yield stress each gives for a measured slump (unclamped,
// so a slump outside a correlation's range gives a τy outside its range, possibly ≤ 0 for
// Hu–de Larrard above 300 mm + its intercept; callers clamp to their bounds). The start of a
// calibration.
double hu_de_larrard_yield_stress_Pa(double slump_mm, double density_kgm3);
double roussel_2006_yield_stress_Pa(double slump_mm, double density_kgm3);

// Huppert 1982 solved for the viscosity: the μ whose viscous current of `volume_m3` reaches
// radius R at time t (μ = 0.894⁸ ρ g V³ t / (3 R⁸)). With R = 250 mm and t = T500 the plastic
// viscosity a slump flow's T500 implies for a paste without yield stress; a yield stress slows
// the flow, so for a real paste it is an upper estimate, the start of a calibration.
double huppert_viscosity_Pas(double density_kgm3, double volume_m3, double radius_m, double t_s,
                             double g_ms2 = kStandardGravity_ms2);

// Hu & de Larrard's stated average error in τy over 100–2000 Pa (Hu et al. 1996).
constexpr double kHuDeLarrardAverageError_Pa = 195;

// The band the correlations span at (τy, ρ), and whether τy lies where both were fitted.
// low/high: the two correlations with Hu–de Larrard's stated error, i.e. from the lower of
// Roussel 2006 and Hu–de Larrard at τy + 195 Pa to the higher of Roussel 2006 and Hu–de Larrard at
// τy − 195 Pa. Where the two lines cross (τy ≈ 1000 Pa at ρ = 2300) their values alone are 3 mm
// apart, a tolerance tighter than either correlation claims (§13: "a band, not a tight
// tolerance"); with the error it is ±29 mm about Hu–de Larrard at ρ = 2300. The correlations'
// own values are kept beside it.
struct SlumpBand {
  double low_mm = 0, high_mm = 0;
  double correlations_low_mm = 0, correlations_high_mm = 0;
  bool in_range = false;
};
SlumpBand slump_correlation_band(double tau_y_Pa, double density_kgm3);

}  // namespace concal::analytic
