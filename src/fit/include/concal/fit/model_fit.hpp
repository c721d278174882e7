// Fitting rheology laws to plateau points, in torque space, with Ceres.
//
// The residual of plateau i is T_model(N_i; θ) − T_i [N·m], where T_model is the forward model of
// the chosen conversion (six-region vane model, or Reiner–Riwlin for a coaxial gap). Fitted values
// are therefore material parameters, not the apparent coefficients of a linearised conversion.
// Uncertainty: the covariance of θ from ceres::Covariance, scaled by the residual variance
// s² = SSR/(n − p) (the noise level is estimated from the fit itself); 95 % intervals are
// θ ± t(0.975, n − p)·σ_θ. A fit whose Jacobian is rank deficient reports which parameters are not
// identifiable instead of an interval.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "concal/analytic/reiner_riwlin.hpp"
#include "concal/analytic/rheology.hpp"
#include "concal/analytic/vane.hpp"
#include "concal/fit/plateaus.hpp"

namespace concal::fit {

enum class Conversion { six_region, reiner_riwlin };
std::string_view to_string(Conversion c);
std::optional<Conversion> conversion_from_string(std::string_view name);

struct FitSetup {
  Conversion conversion = Conversion::six_region;
  analytic::VaneGeometry geometry = analytic::seed_vane_geometry();
  bool paper_constants = false;  // only for the converted stresses and apparent parameters
  bool robust_loss = false;      // Cauchy loss at the robust scale of a first linear fit
  // Papanastasiou m [s]; 0 = automatic: ln(100)/γ̇_min, so e^{−mγ̇} < 1 % at the slowest plateau.
  double hbp_m_s = 0;
  // Bi-viscosity critical shear rate [1/s]; 0 = automatic: γ̇_min/100, below every plateau.
  double bi_viscosity_critical_rate_s = 0;
};

struct FittedParameter {
  std::string key;  // with the unit: tau_y_Pa, mu_p_Pas, K_Pasn, n, ...
  double value = 0;
  std::optional<std::array<double, 2>> ci95;  // [low, high], clipped to the parameter's bounds
  bool fixed = false;                         // held at a chosen value (m_s of HBP, ...)
  bool derived = false;                       // computed from the others (mu_max_Pas, ...)
  bool at_bound = false;
  bool identifiable = true;
};

struct ModelFit {
  analytic::ModelKind model;
  std::vector<FittedParameter> params;
  analytic::RheologyLaw<double> law;
  std::vector<double> predicted_torque_Nm;
  int points = 0;
  int free_params = 0;
  double rmse_Nm = 0;
  double r2 = 0;
  double aic = 0;
  std::optional<double> aicc;  // small-sample AIC; needs n > p + 1
  bool converged = false;
  std::string message;                      // Ceres' summary message, or why no fit
  std::vector<std::string> notes;           // fixed choices and their consequences
  std::vector<std::string> unidentifiable;  // parameter keys
  // Covariance of the free parameters (the first free_params of params), row-major, scaled by
  // the residual variance; empty when the fit has no interval (rank deficient, no dof).
  std::vector<double> covariance;
};

// Seed Eq. 42 on the converted points: τ = τ0 + K(n)·Nⁿ (K(n) absorbs C(n)/A and (2π)ⁿ, so it is an
// apparent coefficient, not the material K), and the Bingham form τ = τ0 + μ_B·γ̇_B (seed Eq. 45).
struct ApparentParameters {
  bool paper_constants = false;
  double stress_per_torque_Pa_per_Nm = 0;
  double bingham_rate_per_speed_s = 0;
  double tau0_Pa = 0;
  double K_app_Pa_per_rpsn = 0;
  double n = 1;
  double bingham_tau0_Pa = 0;
  double bingham_mu_Pas = 0;
  bool valid = false;
};

struct FitReport {
  std::vector<ModelFit> fits;
  std::optional<analytic::ModelKind> recommended;
  std::string recommendation_reason;
  std::optional<ApparentParameters> apparent;  // six-region conversion only
  std::vector<std::string> warnings;
};

// Number of free parameters the fit of `model` has.
int free_parameter_count(analytic::ModelKind model);

// The models `--model all` fits.
std::vector<analytic::ModelKind> fittable_models();

// Fits each model; throws concal::InputError when there are fewer points than the simplest
// requested model needs, and skips (with a warning) models that need more than there are.
FitReport fit_models(const std::vector<PlateauPoint>& points,
                     const std::vector<analytic::ModelKind>& models, const FitSetup& setup);

// Forward model of the setup's conversion: torque at a speed for a law.
double predicted_torque_Nm(const FitSetup& setup, const analytic::RheologyLaw<double>& law,
                           double speed_rps);

// The 95 % confidence band of the fitted torque curve at a speed (the delta method on the
// parameters' covariance: T ± t(0.975, n − p)·√(gᵀ C g), g = ∂T/∂θ by central differences);
// none when the fit has no covariance.
std::optional<std::array<double, 2>> torque_band95_Nm(const FitSetup& setup, const ModelFit& fit,
                                                      double speed_rps);

// Nominal shear rate of a plateau under the conversion: V/e (six-region) or the Newtonian rate at
// the inner cylinder (Reiner–Riwlin) [1/s].
double nominal_shear_rate_s(const FitSetup& setup, double speed_rps);

// Student's t quantile, two-sided 95 %: t(0.975, dof).
double student_t_975(int dof);

}  // namespace concal::fit
