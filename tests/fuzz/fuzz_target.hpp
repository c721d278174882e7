// One fuzz target per reader: `concal_fuzz_one(data, size)` feeds the bytes to the reader as a
// file's text. A reader may refuse its input with concal::InputError or concal::InvalidParameter
// (the user errors of the README's contract); any other exception, a crash or a sanitizer report
// is a bug. The same source builds two ways: with clang's -fsanitize=fuzzer as a libFuzzer target
// (scripts/fuzz.sh), and with replay_main.cpp as a test that runs the seeds and the regressions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "concal/analytic/errors.hpp"

namespace concal::fuzz {

// The target's reader, on the bytes as text.
void read(const std::string& text);

}  // namespace concal::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    concal::fuzz::read(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const concal::InputError&) {
  } catch (const concal::InvalidParameter&) {
  }
  return 0;
}
