// Study (not a test): what accuracy costs for a yield-stress channel flow. Runs the Bingham
// Poiseuille verification case over the regularisation strength (plateau viscosity / μp), the
// resolution and the viscosity integration, and prints error against the analytic profile,
// steps and wall time. Explicit runs whose predicted step count exceeds --max-explicit-steps are
// not run; their cost is extrapolated from the explicit limit and printed as such.
// Usage: viscosity_study [--backend cpu|cuda|cpu-float] [--rows 10,20] [--ratios 41,100,1000,1e4]
//                        [--max-explicit-steps 60000]
// (a bare number as the only argument is --max-explicit-steps, as before).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "concal/virtual_rheometer/verification.hpp"

using concal::virtual_rheometer::run_verification;
using concal::virtual_rheometer::VerificationOptions;

namespace {

std::vector<double> number_list(const std::string& text) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::stod(item));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  long max_explicit_steps = 60000;
  std::string backend = "cpu";
  std::vector<double> rows_list{10, 20}, ratios{41, 1e2, 1e3, 1e4};
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    const bool has_value = a + 1 < argc;
    if (arg == "--backend" && has_value) {
      backend = argv[++a];
    } else if (arg == "--rows" && has_value) {
      rows_list = number_list(argv[++a]);
    } else if (arg == "--ratios" && has_value) {
      ratios = number_list(argv[++a]);
    } else if (arg == "--max-explicit-steps" && has_value) {
      max_explicit_steps = std::stol(argv[++a]);
    } else if (argc == 2 && !arg.empty() && arg[0] != '-') {
      max_explicit_steps = std::stol(arg);
    } else {
      std::fprintf(stderr, "viscosity_study: unknown argument '%s'\n", arg.c_str());
      return 2;
    }
  }
  std::printf("backend %s\n%-8s %6s %10s %10s %9s %10s %s\n", backend.c_str(), "rows", "model",
              "plateau", "integration", "error", "steps", "wall [s]");
  for (double rows_value : rows_list) {
    const int rows = static_cast<int>(rows_value);
    for (double ratio : ratios) {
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
        options.backend = backend;
        const auto r = run_verification("poiseuille-bingham-hbp", options);
        std::printf("%-8d %6s %10.0f %10s %9.4f %10ld %.1f\n", rows, "hbp", ratio, integration,
                    r.error, r.steps, r.wall_s);
        std::fflush(stdout);
      }
    }
  }
  return 0;
}
