// A vane rig's dimensions as a TOML file of five flat keys (vane_diameter_m, vane_height_m,
// depth_below_m, depth_above_m, container_diameter_m; data/geometry/seed_icar.toml is the seed's).
// The file is the rig's data, so every key is required: a key left out would silently be the
// seed's value. Errors name the file, the line and the key.
#pragma once

#include <string>

#include "concal/analytic/vane.hpp"

namespace concal::fit {

analytic::VaneGeometry parse_vane_geometry(const std::string& text, const std::string& source);
analytic::VaneGeometry read_vane_geometry(const std::string& path);

}  // namespace concal::fit
