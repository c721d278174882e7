// The raw-log reader and the plateau filter behind it (concal fit, concal filter).
#include "concal/fit/plateaus.hpp"
#include "concal/fit/raw_log.hpp"
#include "fuzz_target.hpp"

void concal::fuzz::read(const std::string& text) {
  const fit::RawLog log = fit::parse_raw_log(text, "fuzz.csv");
  fit::filter_plateaus(log, fit::FilterOptions{});
}
