#include "concal/fit/vane_geometry_file.hpp"

#include <fmt/format.h>
#include "concal/analytic/toml_text.hpp"

#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"

namespace concal::fit {

analytic::VaneGeometry parse_vane_geometry(const std::string& text, const std::string& source) {
  const toml::table table = parse_toml(text, source);
  analytic::VaneGeometry g;
  struct Key {
    const char* name;
    double* target;
  };
  const Key keys[] = {{"vane_diameter_m", &g.vane_diameter_m},
                      {"vane_height_m", &g.vane_height_m},
                      {"depth_below_m", &g.depth_below_m},
                      {"depth_above_m", &g.depth_above_m},
                      {"container_diameter_m", &g.container_diameter_m}};
  for (auto&& [key, node] : table) {
    const auto line = node.source().begin.line;
    const Key* match = find_key(keys, key.str());
    if (!match) {
      std::string known;
      for (const Key& k : keys) known += (known.empty() ? "" : ", ") + std::string(k.name);
      throw InputError(
          fmt::format("{}:{}: unknown key '{}'; known keys: {}", source, line, key.str(), known));
    }
    const auto value = node.value<double>();
    if (!value) {
      throw InputError(fmt::format("{}:{}: {} must be a number (metres)", source, line, key.str()));
    }
    *match->target = *value;
  }
  std::string missing;
  for (const Key& k : keys) {
    if (!table.contains(k.name)) missing += (missing.empty() ? "" : ", ") + std::string(k.name);
  }
  if (!missing.empty()) {
    throw InputError(fmt::format(
        "{}: missing {}; a geometry file gives all five dimensions (data/geometry/seed_icar.toml "
        "has the seed's), and an option such as --vane-diameter-m overrides one",
        source, missing));
  }
  try {
    analytic::validate(g);
  } catch (const InvalidParameter& e) {
    throw InputError(fmt::format("{}: {}", source, e.what()));
  }
  return g;
}

analytic::VaneGeometry read_vane_geometry(const std::string& path) {
  return parse_vane_geometry(read_file(path, "the geometry file"), path);
}

}  // namespace concal::fit
