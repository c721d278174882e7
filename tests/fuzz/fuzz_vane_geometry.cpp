// The vane-geometry reader (--geometry FILE).
#include "concal/fit/vane_geometry_file.hpp"
#include "fuzz_target.hpp"

void concal::fuzz::read(const std::string& text) {
  fit::parse_vane_geometry(text, "fuzz.toml");
}
