// The checkpoint reader (simulate --restart FILE).
#include "concal/solver/checkpoint.hpp"
#include "fuzz_target.hpp"

void concal::fuzz::read(const std::string& text) {
  solver::parse_checkpoint(text, "fuzz.bin");
}
