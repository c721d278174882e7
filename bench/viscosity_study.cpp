// Study (not a test): what accuracy costs for a yield-stress channel flow. Runs the Bingham
// Poiseuille verification case over the regularisation strength (plateau viscosity / μp), the
// resolution and the viscosity integration, and prints error against the analytic profile,
// steps and wall time. Explicit runs whose predicted step count exceeds --max-explicit-steps are
// not run; their cost is extrapolated from the explicit limit and printed as such.
// Usage: viscosity_study [max_explicit_steps] (default 60000)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "concal/virtual_rheometer/verification.hpp"

using concal::virtual_rheometer::run_verification;
using concal::virtual_rheometer::VerificationOptions;

int main(int argc, char** argv) {
  const long max_explicit_steps = argc > 1 ? std::stol(argv[1]) : 60000;
  std::printf("%-8s %6s %10s %10s %9s %10s %s\n", "rows", "model", "plateau", "integration",
              "error", "steps", "wall [s]");
  for (int rows : {10, 20}) {
    for (double ratio : {41.0, 1e2, 1e3, 1e4}) {
      for (const char* integration : {"explicit", "implicit"}) {
        // Explicit dt = 0.125 h² ρ/η0 with h = 1.2·√2·(1/rows) m, ρ = 1000, η0 = ratio Pa·s,
        // for 500 s of flow.
        const double h = 1.2 * std::sqrt(2.0) / rows;
        const double steps_estimate = 500.0 / (0.125 * h * h * 1000.0 / ratio);
        if (std::string(integration) == "explicit" &&
            steps_estimate > static_cast<double>(max_explicit_steps)) {
          std::printf("%-8d %6s %10.0f %10s %9s %10.0f %s\n", rows, "hbp", ratio, integration, "-",
                      steps_estimate, "not run (steps from the explicit limit)");
          continue;
        }
        VerificationOptions options;
        options.resolution = rows;
        options.viscosity_integration = integration;
        options.plateau_ratio = ratio;
        const auto r = run_verification("poiseuille-bingham-hbp", options);
        std::printf("%-8d %6s %10.0f %10s %9.4f %10ld %.1f\n", rows, "hbp", ratio, integration,
                    r.error, r.steps, r.wall_s);
        std::fflush(stdout);
      }
    }
  }
  return 0;
}
