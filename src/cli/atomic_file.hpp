// Results are written to a temporary file beside the target and renamed over it, so a reader (or
// a failed run) never sees half a file.
#pragma once

#include <string>

namespace concal::cli {

// Throws concal::InputError naming the path when the file cannot be written.
void write_file_atomically(const std::string& path, const std::string& contents);

}  // namespace concal::cli
