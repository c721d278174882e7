// Every result file (fit JSON/CSV, VTK frames, time series) is written to a temporary file beside
// the target and renamed over it, so a reader (or a failed run) never sees half a file. It lives
// in the lowest module, so that the fitter (a calibration's cache), the solver and the CLI share
// it.
#pragma once

#include <string>

namespace concal {

// Throws concal::InputError naming the path when the file cannot be written.
void write_file_atomically(const std::string& path, const std::string& contents);

}  // namespace concal
