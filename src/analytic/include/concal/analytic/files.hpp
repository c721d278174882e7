// Every result file (fit JSON/CSV, VTK frames, time series) is written to a temporary file beside
// the target and renamed over it, so a reader (or a failed run) never sees half a file; every
// input file is read whole, and its readers parse the text (which is what their fuzzers feed
// them). It lives in the lowest module, so that the fitter, the solver and the CLI share it.
#pragma once

#include <string>

namespace concal {

// Throws concal::InputError naming the path when the file cannot be written.
void write_file_atomically(const std::string& path, const std::string& contents);

// The whole file; throws concal::InputError naming the path and `what` it was to be (e.g. "the
// scene file") when it cannot be read.
std::string read_file(const std::string& path, const std::string& what);

}  // namespace concal
