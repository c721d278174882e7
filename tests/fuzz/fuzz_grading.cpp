// The grading-curve reader (simulate-slump --aggregates FILE).
#include "concal/virtual_rheometer/aggregate_grading.hpp"
#include "fuzz_target.hpp"

void concal::fuzz::read(const std::string& text) {
  virtual_rheometer::parse_grading(text, "fuzz.toml");
}
