// The point-table reader (concal convert, concal fit --points).
#include "concal/fit/raw_log.hpp"
#include "fuzz_target.hpp"

void concal::fuzz::read(const std::string& text) {
  fit::parse_point_table(text, "fuzz.csv");
}
