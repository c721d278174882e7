// The fit-result reader (--rheology FIT.json): the recommended model's law, then each model's.
#include "concal/analytic/rheology.hpp"
#include "concal/fit/fit_result.hpp"
#include "fuzz_target.hpp"

void concal::fuzz::read(const std::string& text) {
  try {
    fit::parse_fitted_law(text, "fuzz.json");
  } catch (const InputError&) {
  }
  for (const char* model : {"bingham", "herschel-bulkley", "hbp", "bi-viscosity"}) {
    try {
      fit::parse_fitted_law(text, "fuzz.json", model);
    } catch (const InputError&) {
    }
  }
}
