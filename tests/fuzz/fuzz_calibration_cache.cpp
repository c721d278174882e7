// The calibration cache reader (calibrate --cache FILE).
#include "concal/fit/calibration.hpp"
#include "fuzz_target.hpp"

void concal::fuzz::read(const std::string& text) {
  fit::parse_calibration_cache(text, "fuzz.json");
}
