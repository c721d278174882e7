// Reference formulas written out in the tests from the corrected seed equations
// (docs/references.md), independently of src/analytic, so a slip in the library's forward model
// cannot cancel in a test.
#pragma once

#include <cmath>
#include <numbers>

namespace concal::testing_reference {

// Corrected seed Eq. 39 for the seed geometry (D = h = 0.127 m, z = 0.114 m, Dt = 0.38 m):
// T = A·τy + C(n)·k·(2πN)ⁿ.
inline double seed_vane_torque_hb(double tau_y, double k, double n, double speed_rps) {
  constexpr double kPi = std::numbers::pi;
  const double D = 0.127, h = 0.127, z = 0.114, e = (0.38 - 0.127) / 2;
  const double A = kPi * D * D * (z + h / 2 + D / 6);
  const double C = (kPi * D * D / 2) * ((h + 2 * z / (n + 1)) * std::pow(D / (2 * e), n) +
                                        2 * std::pow(D / 2, n + 1) / ((n + 3) * std::pow(z, n)));
  return A * tau_y + C * k * std::pow(2 * kPi * speed_rps, n);
}

}  // namespace concal::testing_reference
