#include "concal/analytic/rheology.hpp"

#include <fmt/format.h>
#include <cmath>
#include <type_traits>

#include "concal/analytic/errors.hpp"

namespace concal::analytic {

std::string_view to_string(ModelKind kind) {
  switch (kind) {
    case ModelKind::newtonian:
      return "newtonian";
    case ModelKind::bingham:
      return "bingham";
    case ModelKind::herschel_bulkley:
      return "herschel-bulkley";
    case ModelKind::modified_bingham:
      return "modified-bingham";
    case ModelKind::hbp:
      return "hbp";
    case ModelKind::bi_viscosity:
      return "bi-viscosity";
  }
  return "unknown";
}

std::optional<ModelKind> model_kind_from_string(std::string_view name) {
  for (ModelKind kind : kAllModelKinds) {
    if (to_string(kind) == name) return kind;
  }
  if (name == "hb") return ModelKind::herschel_bulkley;
  if (name == "papanastasiou") return ModelKind::hbp;
  return std::nullopt;
}

std::array<NamedValue, 4> named_parameters(const RheologyLaw<double>& law, int* count) {
  // Values in the order of each model's `params` list.
  std::array<double, 4> values{};
  switch (law.kind) {
    case ModelKind::newtonian:
      values = {law.mu, 0, 0, 0};
      break;
    case ModelKind::bingham:
      values = {law.tau_y_Pa, law.mu, 0, 0};
      break;
    case ModelKind::herschel_bulkley:
      values = {law.tau_y_Pa, law.mu, law.n, 0};
      break;
    case ModelKind::modified_bingham:
      values = {law.tau_y_Pa, law.mu, law.c_Pas2, 0};
      break;
    case ModelKind::hbp:
      values = {law.tau_y_Pa, law.mu, law.n, law.m_s};
      break;
    case ModelKind::bi_viscosity:
      values = {law.tau_y_Pa, law.mu, law.mu_max_Pas, 0};
      break;
  }
  std::array<NamedValue, 4> out{};
  visit(law, [&](const auto& model) {
    const auto& params = std::decay_t<decltype(model)>::params;
    *count = static_cast<int>(params.size());
    for (std::size_t i = 0; i < params.size(); ++i) out[i] = {params[i].key, values[i]};
    return 0;
  });
  return out;
}

std::vector<ParamInfo> parameter_list(ModelKind kind) {
  RheologyLaw<double> law;
  law.kind = kind;
  return visit(law, [](const auto& model) {
    const auto& params = std::decay_t<decltype(model)>::params;
    return std::vector<ParamInfo>(params.begin(), params.end());
  });
}

namespace {

// The field a key names on `law`'s model; throws InvalidParameter for a key it does not have.
double& parameter_field(RheologyLaw<double>& law, std::string_view key) {
  bool known = false;
  for (const ParamInfo& p : parameter_list(law.kind)) known = known || p.key == key;
  if (!known) {
    throw InvalidParameter(fmt::format("{} has no parameter '{}'", to_string(law.kind), key));
  }
  if (key == "tau_y_Pa") return law.tau_y_Pa;
  if (key == "n") return law.n;
  if (key == "m_s") return law.m_s;
  if (key == "mu_max_Pas") return law.mu_max_Pas;
  if (key == "c_Pas2") return law.c_Pas2;
  return law.mu;  // mu_Pas, mu_p_Pas, K_Pasn, mu_Pasn: the law's viscosity-like coefficient
}

}  // namespace

void set_parameter(RheologyLaw<double>& law, std::string_view key, double value) {
  parameter_field(law, key) = value;
}

double get_parameter(const RheologyLaw<double>& law, std::string_view key) {
  RheologyLaw<double> copy = law;
  return parameter_field(copy, key);
}

namespace {

void require(bool ok, ModelKind kind, std::string_view key, double value, std::string_view rule) {
  if (ok) return;
  throw InvalidParameter(
      fmt::format("{}: {} = {} is invalid: it must be {}", to_string(kind), key, value, rule));
}

bool finite(double x) {
  return std::isfinite(x);
}

}  // namespace

void validate(const RheologyLaw<double>& law) {
  const ModelKind k = law.kind;
  if (k == ModelKind::newtonian) {
    require(finite(law.mu) && law.mu > 0, k, "mu_Pas", law.mu, "finite and > 0");
    return;
  }
  require(finite(law.tau_y_Pa) && law.tau_y_Pa >= 0, k, "tau_y_Pa", law.tau_y_Pa,
          "finite and >= 0");
  require(finite(law.shear_rate_floor_s) && law.shear_rate_floor_s > 0, k, "shear_rate_floor_s",
          law.shear_rate_floor_s, "finite and > 0");
  switch (k) {
    case ModelKind::bingham:
      require(finite(law.mu) && law.mu > 0, k, "mu_p_Pas", law.mu, "finite and > 0");
      break;
    case ModelKind::herschel_bulkley:
      require(finite(law.mu) && law.mu > 0, k, "K_Pasn", law.mu, "finite and > 0");
      require(finite(law.n) && law.n >= 0.1 && law.n <= 3, k, "n", law.n, "in [0.1, 3]");
      break;
    case ModelKind::modified_bingham:
      require(finite(law.mu) && law.mu > 0, k, "mu_p_Pas", law.mu, "finite and > 0");
      require(finite(law.c_Pas2) && law.c_Pas2 >= 0, k, "c_Pas2", law.c_Pas2,
              "finite and >= 0 (use herschel-bulkley for shear thinning)");
      break;
    case ModelKind::hbp:
      require(finite(law.mu) && law.mu > 0, k, "mu_Pasn", law.mu, "finite and > 0");
      require(finite(law.n) && law.n >= 0.1 && law.n <= 3, k, "n", law.n, "in [0.1, 3]");
      require(finite(law.m_s) && law.m_s > 0, k, "m_s", law.m_s, "finite and > 0");
      break;
    case ModelKind::bi_viscosity:
      require(finite(law.mu) && law.mu > 0, k, "mu_p_Pas", law.mu, "finite and > 0");
      require(finite(law.mu_max_Pas) && law.mu_max_Pas > law.mu, k, "mu_max_Pas", law.mu_max_Pas,
              fmt::format("finite and > mu_p_Pas ({})", law.mu));
      break;
    case ModelKind::newtonian:
      break;
  }
}

double yield_stress_Pa(const RheologyLaw<double>& law) {
  return law.kind == ModelKind::newtonian ? 0.0 : law.tau_y_Pa;
}

double creep_shear_rate_at_yield_s(const RheologyLaw<double>& law) {
  const double tau_y = yield_stress_Pa(law);
  return tau_y > 0 ? tau_y / apparent_viscosity(law, 0.0) : 0.0;
}

namespace {

// γ̇(τ) for Papanastasiou: τ(γ̇) is increasing, so a Newton step safeguarded by bisection finds it.
double papanastasiou_shear_rate(const Papanastasiou<double>& model, double tau) {
  if (tau <= 0) return 0.0;
  // τ(γ̇) ≥ μγ̇ⁿ, so γ̇ ≤ (τ/μ)^{1/n} brackets the root from above.
  double lo = 0.0, hi = std::pow(tau / model.mu_Pasn, 1.0 / model.n);
  // Start from the branch that dominates: the power law above τy, the exponential below it.
  double x = tau > model.tau_y_Pa ? std::pow((tau - model.tau_y_Pa) / model.mu_Pasn, 1.0 / model.n)
                                  : -std::log1p(-tau / model.tau_y_Pa) / model.m_s;
  if (!(x > lo && x < hi)) x = 0.5 * hi;
  for (int iteration = 0; iteration < 200; ++iteration) {
    const double f = model.stress(x) - tau;
    if (f > 0)
      hi = x;
    else
      lo = x;
    const double slope = model.tau_y_Pa * model.m_s * std::exp(-model.m_s * x) +
                         model.mu_Pasn * model.n * std::pow(x, model.n - 1.0);
    double next = x - f / slope;
    if (!(next > lo && next < hi) || !std::isfinite(next)) next = 0.5 * (lo + hi);
    if (std::abs(next - x) <= 1e-14 * std::max(x, 1e-300) || hi - lo <= 1e-14 * hi) return next;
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

}  // namespace

bool rests_below_yield(const RheologyLaw<double>& law) {
  return law.kind == ModelKind::bingham || law.kind == ModelKind::herschel_bulkley ||
         law.kind == ModelKind::modified_bingham;
}

double shear_rate_at_stress_s(const RheologyLaw<double>& law, double tau_Pa) {
  return visit(law, [&](const auto& model) { return inverse_flow_curve(model, tau_Pa); });
}

}  // namespace concal::analytic
