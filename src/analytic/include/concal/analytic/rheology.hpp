// Rheology laws of fresh concrete: one definition each, used by the fitter and the solver.
//
// Every law is a small value type templated on the number type T (double, float, ceres::Jet) with
//   stress(γ̇)              shear stress τ [Pa] at a shear-rate magnitude γ̇ [1/s], γ̇ ≥ 0;
//   apparent_viscosity(γ̇)  η = τ/γ̇ [Pa·s], finite for every γ̇ ≥ 0 (see "Singular limits");
//   shear_rate(τ)          the inverse flow curve where it has a closed form (Reiner–Riwlin uses
//   it).
// Negative γ̇ is treated as 0: callers pass the magnitude (the second invariant of the strain rate).
//
// Singular limits. The ideal yield-stress laws (Bingham, Herschel–Bulkley, modified Bingham) and
// every power-law term with n < 1 have η → ∞ as γ̇ → 0. Their apparent viscosity is evaluated at
// max(γ̇, γ̇_floor) with γ̇_floor = `shear_rate_floor_s` (default kShearRateFloor_s = 1e-6 1/s: a
// paste moving 1 µm/s across 1 m, i.e. at rest for any test we model). The stress itself needs no
// floor. The regularised laws (Papanastasiou, bi-viscosity) are finite at γ̇ = 0 by construction.
#pragma once

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "concal/analytic/hd.hpp"

namespace concal::analytic {

inline constexpr double kShearRateFloor_s = 1e-6;

// (1 − e^{−x})/x for x ≥ 0 without cancellation: expm1 away from 0, the series 1 − x/2 + x²/6
// below 1e-5 (its truncation error x³/24 < 5e-17 there). seed Eq. 26 is its limit x → 0.
template <class T>
CONCAL_HD T one_minus_exp_neg_over_x(const T& x) {
  using std::expm1;
  if (x < T(1e-5)) return T(1) - x * (T(0.5) - x / T(6));
  return -expm1(-x) / x;
}

template <class T>
CONCAL_HD T clamp_non_negative(const T& x) {
  return x > T(0) ? x : T(0);
}

// γ̇^(n−1) evaluated at max(γ̇, floor): the power-law part of an apparent viscosity.
template <class T>
CONCAL_HD T power_law_viscosity_factor(const T& gamma_dot, const T& n, const T& floor) {
  using std::pow;
  return pow(max_of(gamma_dot, floor), n - T(1));
}

enum class ModelKind { newtonian, bingham, herschel_bulkley, modified_bingham, hbp, bi_viscosity };

inline constexpr std::array<ModelKind, 6> kAllModelKinds = {
    ModelKind::newtonian,        ModelKind::bingham, ModelKind::herschel_bulkley,
    ModelKind::modified_bingham, ModelKind::hbp,     ModelKind::bi_viscosity};

// Names as the command line and JSON spell them ("herschel-bulkley", "bi-viscosity", ...).
std::string_view to_string(ModelKind kind);
std::optional<ModelKind> model_kind_from_string(std::string_view name);

// One parameter of a law: its key (with the unit in the name) and what it means.
struct ParamInfo {
  std::string_view key;
  std::string_view meaning;
};

// τ = μ γ̇.
template <class T>
struct Newtonian {
  using value_type = T;
  static constexpr ModelKind kind = ModelKind::newtonian;
  static constexpr std::array<ParamInfo, 1> params = {{{"mu_Pas", "dynamic viscosity"}}};
  T mu_Pas;

  CONCAL_HD T stress(const T& gamma_dot) const { return mu_Pas * clamp_non_negative(gamma_dot); }
  CONCAL_HD T apparent_viscosity(const T&) const { return mu_Pas; }
  CONCAL_HD T shear_rate(const T& tau) const { return clamp_non_negative(tau) / mu_Pas; }
};

// τ = τy + μp γ̇ for τ ≥ τy (seed Eq. 20). At γ̇ = 0 the stress is its limit τy.
template <class T>
struct Bingham {
  using value_type = T;
  static constexpr ModelKind kind = ModelKind::bingham;
  static constexpr std::array<ParamInfo, 2> params = {
      {{"tau_y_Pa", "yield stress"}, {"mu_p_Pas", "plastic viscosity"}}};
  T tau_y_Pa;
  T mu_p_Pas;
  T shear_rate_floor_s = T(kShearRateFloor_s);

  CONCAL_HD T stress(const T& gamma_dot) const {
    return tau_y_Pa + mu_p_Pas * clamp_non_negative(gamma_dot);
  }
  CONCAL_HD T apparent_viscosity(const T& gamma_dot) const {
    return tau_y_Pa / max_of(gamma_dot, shear_rate_floor_s) + mu_p_Pas;
  }
  CONCAL_HD T shear_rate(const T& tau) const {
    return clamp_non_negative(tau - tau_y_Pa) / mu_p_Pas;
  }
};

// τ = τy + K γ̇ⁿ (seed Eq. 21).
template <class T>
struct HerschelBulkley {
  using value_type = T;
  static constexpr ModelKind kind = ModelKind::herschel_bulkley;
  static constexpr std::array<ParamInfo, 3> params = {
      {{"tau_y_Pa", "yield stress"}, {"K_Pasn", "consistency"}, {"n", "flow index"}}};
  T tau_y_Pa;
  T K_Pasn;
  T n;
  T shear_rate_floor_s = T(kShearRateFloor_s);

  CONCAL_HD T stress(const T& gamma_dot) const {
    using std::pow;
    const T g = clamp_non_negative(gamma_dot);
    return g > T(0) ? tau_y_Pa + K_Pasn * pow(g, n) : tau_y_Pa;
  }
  CONCAL_HD T apparent_viscosity(const T& gamma_dot) const {
    const T g = max_of(gamma_dot, shear_rate_floor_s);
    return tau_y_Pa / g + K_Pasn * power_law_viscosity_factor(g, n, shear_rate_floor_s);
  }
  CONCAL_HD T shear_rate(const T& tau) const {
    using std::pow;
    const T excess = clamp_non_negative(tau - tau_y_Pa);
    return excess > T(0) ? pow(excess / K_Pasn, T(1) / n) : T(0);
  }
};

// τ = τy + μp γ̇ + c γ̇² (Feys et al. 2007; c ≥ 0, the shear-thickening form used for SCC).
template <class T>
struct ModifiedBingham {
  using value_type = T;
  static constexpr ModelKind kind = ModelKind::modified_bingham;
  static constexpr std::array<ParamInfo, 3> params = {{{"tau_y_Pa", "yield stress"},
                                                       {"mu_p_Pas", "linear viscosity term"},
                                                       {"c_Pas2", "second-order term"}}};
  T tau_y_Pa;
  T mu_p_Pas;
  T c_Pas2;
  T shear_rate_floor_s = T(kShearRateFloor_s);

  CONCAL_HD T stress(const T& gamma_dot) const {
    const T g = clamp_non_negative(gamma_dot);
    return tau_y_Pa + (mu_p_Pas + c_Pas2 * g) * g;
  }
  CONCAL_HD T apparent_viscosity(const T& gamma_dot) const {
    const T g = clamp_non_negative(gamma_dot);
    return tau_y_Pa / max_of(g, shear_rate_floor_s) + mu_p_Pas + c_Pas2 * g;
  }
  // Root of c γ̇² + μp γ̇ − (τ − τy) = 0 in the cancellation-free form 2x/(μp + √(μp² + 4cx)).
  CONCAL_HD T shear_rate(const T& tau) const {
    using std::sqrt;
    const T excess = clamp_non_negative(tau - tau_y_Pa);
    return T(2) * excess / (mu_p_Pas + sqrt(mu_p_Pas * mu_p_Pas + T(4) * c_Pas2 * excess));
  }
};

// Herschel–Bulkley–Papanastasiou (seed Eq. 24): τ = τy(1 − e^{−mγ̇}) + μ γ̇ⁿ; η from seed Eq. 25
// with the limit of Eq. 26, so η(0) = m τy + μ·γ̇_floor^{n−1} (the floor matters only for n < 1).
// No closed-form inverse: Reiner–Riwlin inverts it numerically.
template <class T>
struct Papanastasiou {
  using value_type = T;
  static constexpr ModelKind kind = ModelKind::hbp;
  static constexpr std::array<ParamInfo, 4> params = {{{"tau_y_Pa", "yield stress"},
                                                       {"mu_Pasn", "consistency"},
                                                       {"n", "flow index"},
                                                       {"m_s", "regularisation time"}}};
  T tau_y_Pa;
  T mu_Pasn;
  T n;
  T m_s;
  T shear_rate_floor_s = T(kShearRateFloor_s);

  CONCAL_HD T stress(const T& gamma_dot) const {
    using std::expm1;
    using std::pow;
    const T g = clamp_non_negative(gamma_dot);
    if (!(g > T(0))) return T(0);
    return -tau_y_Pa * expm1(-m_s * g) + mu_Pasn * pow(g, n);
  }
  CONCAL_HD T apparent_viscosity(const T& gamma_dot) const {
    const T g = clamp_non_negative(gamma_dot);
    return tau_y_Pa * m_s * one_minus_exp_neg_over_x(m_s * g) +
           mu_Pasn * power_law_viscosity_factor(g, n, shear_rate_floor_s);
  }
};

// Bi-viscosity (O'Donovan & Tanner 1984; seed "Bi-viscosity", defined precisely here):
//   η = μ_max            for γ̇ < γ̇_c = τy / (μ_max − μp)   (a stiff Newtonian "unyielded" branch)
//   η = μp + τy/γ̇        for γ̇ ≥ γ̇_c                        (Bingham)
// Stress is continuous at γ̇_c (both branches give μ_max γ̇_c). Requires μ_max > μp.
template <class T>
struct BiViscosity {
  using value_type = T;
  static constexpr ModelKind kind = ModelKind::bi_viscosity;
  static constexpr std::array<ParamInfo, 3> params = {{{"tau_y_Pa", "yield stress"},
                                                       {"mu_p_Pas", "plastic viscosity"},
                                                       {"mu_max_Pas", "unyielded viscosity"}}};
  T tau_y_Pa;
  T mu_p_Pas;
  T mu_max_Pas;

  CONCAL_HD T critical_shear_rate_s() const { return tau_y_Pa / (mu_max_Pas - mu_p_Pas); }
  CONCAL_HD T critical_stress_Pa() const { return mu_max_Pas * critical_shear_rate_s(); }

  // `!(g > γ̇_c)` rather than `g < γ̇_c`: with τy = 0, γ̇_c = 0 and γ̇ = 0 must not reach τy/γ̇.
  CONCAL_HD T stress(const T& gamma_dot) const {
    const T g = clamp_non_negative(gamma_dot);
    return !(g > critical_shear_rate_s()) ? mu_max_Pas * g : tau_y_Pa + mu_p_Pas * g;
  }
  CONCAL_HD T apparent_viscosity(const T& gamma_dot) const {
    const T g = clamp_non_negative(gamma_dot);
    return !(g > critical_shear_rate_s()) ? mu_max_Pas : mu_p_Pas + tau_y_Pa / g;
  }
  CONCAL_HD T shear_rate(const T& tau) const {
    const T t = clamp_non_negative(tau);
    return t < critical_stress_Pa() ? t / mu_max_Pas : (t - tau_y_Pa) / mu_p_Pas;
  }
};

// Any law, as a plain tagged struct that device code can hold (no std::variant in kernels).
// Fields a kind does not use are ignored. `mu` is μ (Newtonian), μp (Bingham, modified Bingham,
// bi-viscosity), K (Herschel–Bulkley) or μ (Papanastasiou).
template <class T>
struct RheologyLaw {
  ModelKind kind = ModelKind::newtonian;
  T tau_y_Pa = T(0);
  T mu = T(0);
  T n = T(1);
  T m_s = T(0);
  T mu_max_Pas = T(0);
  T c_Pas2 = T(0);
  T shear_rate_floor_s = T(kShearRateFloor_s);
};

// Calls fn(law-as-its-model-type): the single dispatch from the tagged struct to a model.
template <class T, class Fn>
CONCAL_HD auto visit(const RheologyLaw<T>& law, Fn&& fn) {
  switch (law.kind) {
    case ModelKind::bingham:
      return fn(Bingham<T>{law.tau_y_Pa, law.mu, law.shear_rate_floor_s});
    case ModelKind::herschel_bulkley:
      return fn(HerschelBulkley<T>{law.tau_y_Pa, law.mu, law.n, law.shear_rate_floor_s});
    case ModelKind::modified_bingham:
      return fn(ModifiedBingham<T>{law.tau_y_Pa, law.mu, law.c_Pas2, law.shear_rate_floor_s});
    case ModelKind::hbp:
      return fn(Papanastasiou<T>{law.tau_y_Pa, law.mu, law.n, law.m_s, law.shear_rate_floor_s});
    case ModelKind::bi_viscosity:
      return fn(BiViscosity<T>{law.tau_y_Pa, law.mu, law.mu_max_Pas});
    case ModelKind::newtonian:
    default:
      return fn(Newtonian<T>{law.mu});
  }
}

template <class T>
CONCAL_HD T stress(const RheologyLaw<T>& law, const T& gamma_dot) {
  return visit(law, [&](const auto& model) { return model.stress(gamma_dot); });
}

template <class T>
CONCAL_HD T apparent_viscosity(const RheologyLaw<T>& law, const T& gamma_dot) {
  return visit(law, [&](const auto& model) { return model.apparent_viscosity(gamma_dot); });
}

// Parameters of a law in the order of its `params` list (value of each key), for printing.
struct NamedValue {
  std::string_view key;
  double value;
};
std::array<NamedValue, 4> named_parameters(const RheologyLaw<double>& law, int* count);

// The parameter list of a model (keys with units, as in `params` of its type).
std::vector<ParamInfo> parameter_list(ModelKind kind);

// Sets the field a key names (tau_y_Pa, mu_Pas, mu_p_Pas, K_Pasn, mu_Pasn, n, m_s, mu_max_Pas,
// c_Pas2); throws InvalidParameter for a key the law's model does not have.
void set_parameter(RheologyLaw<double>& law, std::string_view key, double value);
// The value of the field a key names; the same keys and errors.
double get_parameter(const RheologyLaw<double>& law, std::string_view key);

// Throws InvalidParameter with a message naming the model, key, value and the accepted range.
void validate(const RheologyLaw<double>& law);

// Whether the law does not flow at all below its yield stress (Bingham, Herschel–Bulkley, modified
// Bingham): γ̇(τ) = 0 up to τy, a kink there. The regularised laws (HBP, bi-viscosity) creep.
bool rests_below_yield(const RheologyLaw<double>& law);

// γ̇(τ), the inverse flow curve: closed form where the law has one, a safeguarded Newton solve
// for Papanastasiou; 0 where τ ≤ 0 or the law does not flow (τ ≤ τy of a yield law).
double shear_rate_at_stress_s(const RheologyLaw<double>& law, double tau_Pa);

// The lowest stress at which the law flows visibly: τy for yield-stress laws, 0 for Newtonian.
double yield_stress_Pa(const RheologyLaw<double>& law);

// The shear rate at which a law holds the yield stress while the paste should be at rest: a
// regularised law (HBP, bi-viscosity) carries stresses below τy as a viscous fluid of its
// zero-rate viscosity η0 instead of stopping, so at τ ≈ τy it creeps at γ̇ ≈ τy/η0 (bi-viscosity:
// τy/μmax, below its exact critical rate τy/(μmax − μp) by μp/(μmax − μp)). 0 for a law without a
// yield stress; the unregularised Bingham and Herschel–Bulkley give about their shear-rate floor.
double creep_shear_rate_at_yield_s(const RheologyLaw<double>& law);

}  // namespace concal::analytic
