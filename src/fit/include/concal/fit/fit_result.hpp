// A `concal fit --json` result read back: the law of one of its fits (the recommended model's
// unless another is named) with the fit's 95 % intervals, for the commands that simulate a fitted
// paste (simulate-slump --rheology; later the vane, the pump and calibration's prior).
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>

#include "concal/analytic/rheology.hpp"

namespace concal::fit {

struct FittedLaw {
  analytic::RheologyLaw<double> law;  // the model's own parameters (not the derived ones)
  std::string model;
  bool recommended = false;  // the result's recommended model
  // Each parameter's 95 % interval where the fit gave one (unit-named keys, as in `params`).
  std::map<std::string, std::array<double, 2>> ci95;
  std::string source;  // "bingham from FILE (its recommended model)", for the output
};

// Reads the fit of `model` (empty: the recommended one) from the JSON file at `path`. Throws
// concal::InputError naming the file and what is missing: not JSON, no "fits" array, no such
// fit, a model the solver does not know, a parameter that is not a number.
FittedLaw read_fitted_law(const std::string& path, const std::string& model = "");
// The same from the file's text; `source` names it in errors.
FittedLaw parse_fitted_law(const std::string& text, const std::string& source,
                           const std::string& model = "");

}  // namespace concal::fit
