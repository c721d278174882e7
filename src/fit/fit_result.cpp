#include "concal/fit/fit_result.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"

namespace concal::fit {

using nlohmann::json;

namespace {

// A string member, or "" when it is missing or not a string (null: no recommended model).
std::string string_member(const json& object, const char* key) {
  const auto it = object.find(key);
  return it != object.end() && it->is_string() ? it->get<std::string>() : std::string();
}

}  // namespace

FittedLaw read_fitted_law(const std::string& path, const std::string& wanted) {
  return parse_fitted_law(read_file(path, "the fit result"), path, wanted);
}

FittedLaw parse_fitted_law(const std::string& text, const std::string& path,
                           const std::string& wanted) {
  json fit;
  try {
    fit = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(fmt::format("{}: not a JSON fit result ({})", path, e.what()));
  }
  if (!fit.is_object() || !fit.contains("fits") || !fit["fits"].is_array()) {
    throw InputError(
        fmt::format("{}: no \"fits\" array; expected the output of concal fit --json", path));
  }
  const std::string recommended = string_member(fit, "recommended_model");
  const std::string model = wanted.empty() ? recommended : wanted;
  if (model.empty()) {
    throw InputError(fmt::format(
        "{}: the result recommends no model; name the fit to simulate (--fit-model)", path));
  }
  for (const auto& f : fit["fits"]) {
    if (!f.is_object() || string_member(f, "model") != model) continue;
    const auto kind = analytic::model_kind_from_string(model);
    if (!kind) throw InputError(fmt::format("{}: unknown model '{}'", path, model));
    FittedLaw out;
    out.model = model;
    out.recommended = model == recommended;
    out.law.kind = *kind;
    // The model's own parameters; the fit also lists derived values (the bi-viscosity's
    // critical shear rate), which the law does not take.
    const json params =
        f.contains("params") && f["params"].is_object() ? f["params"] : json::object();
    const json ci95 = f.contains("ci95") && f["ci95"].is_object() ? f["ci95"] : json::object();
    for (const auto& p : analytic::parameter_list(*kind)) {
      const std::string key(p.key);
      if (!params.contains(key) || !params[key].is_number()) {
        throw InputError(
            fmt::format("{}: the {} fit has no number \"{}\" in its params", path, model, key));
      }
      analytic::set_parameter(out.law, key, params[key].get<double>());
      if (ci95.contains(key) && ci95[key].is_array() && ci95[key].size() == 2 &&
          ci95[key][0].is_number() && ci95[key][1].is_number()) {
        out.ci95[key] = {ci95[key][0].get<double>(), ci95[key][1].get<double>()};
      }
    }
    try {
      analytic::validate(out.law);
    } catch (const InvalidParameter& e) {
      throw InputError(fmt::format("{}: the {} fit's parameters: {}", path, model, e.what()));
    }
    out.source = fmt::format("{} from {} ({})", model, path,
                             wanted.empty() ? "its recommended model" : "--fit-model");
    return out;
  }
  throw InputError(fmt::format("{}: no fit of model '{}'", path, model));
}

}  // namespace concal::fit
