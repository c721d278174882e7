#include "concal/analytic/vane.hpp"

#include <fmt/format.h>

#include "concal/analytic/errors.hpp"

namespace concal::analytic {

void validate(const VaneGeometry& g) {
  auto positive = [](double value, const char* key) {
    if (!(std::isfinite(value) && value > 0)) {
      throw InvalidParameter(
          fmt::format("vane geometry: {} = {} is invalid: it must be finite and > 0", key, value));
    }
  };
  positive(g.vane_diameter_m, "vane_diameter_m");
  positive(g.vane_height_m, "vane_height_m");
  positive(g.depth_below_m, "depth_below_m");
  positive(g.depth_above_m, "depth_above_m");
  positive(g.container_diameter_m, "container_diameter_m");
  if (!(g.container_diameter_m > g.vane_diameter_m)) {
    throw InvalidParameter(fmt::format(
        "vane geometry: container_diameter_m = {} must be larger than vane_diameter_m = {}",
        g.container_diameter_m, g.vane_diameter_m));
  }
}

double yield_torque_coefficient_m3(const VaneGeometry& g) {
  const double pi = std::numbers::pi;
  const double D = g.vane_diameter_m;
  // T2: πD²h/2; T3 + T4: 2·πD³/12; T5 + T6: πD²(z1 + z2)/2.
  return 0.5 * pi * D * D * g.vane_height_m + pi * D * D * D / 6.0 +
         0.5 * pi * D * D * (g.depth_below_m + g.depth_above_m);
}

VaneConversion six_region_conversion(const VaneGeometry& g) {
  const double A = yield_torque_coefficient_m3(g);
  const double C1 = consistency_torque_coefficient(g, 1.0);
  return {1.0 / A, 2.0 * std::numbers::pi * C1 / A, false};
}

VaneConversion paper_conversion() {
  return {kPaperStressPerTorque_Pa_per_Nm, kPaperBinghamRatePerSpeed_s, true};
}

}  // namespace concal::analytic
