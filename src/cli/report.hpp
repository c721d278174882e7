// Turning filter and fit results into what users read: terminal tables, JSON and CSV.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "concal/fit/model_fit.hpp"
#include "concal/fit/plateaus.hpp"

namespace concal::cli {

// Stress and shear rate of a plateau point under the setup's conversion: six-region τ = T/A
// (or the paper's constant) and γ̇_B = k·N (seed Eqs. 43, 45); Reiner–Riwlin τ(R1) and the
// Newtonian rate at R1.
struct ConvertedPoint {
  double shear_stress_Pa;
  double shear_rate_s;
};
ConvertedPoint convert_point(const fit::FitSetup& setup, double speed_rps, double torque_Nm);

// What the conversion constants are, with the paper's beside ours (docs/references.md).
nlohmann::json conversion_json(const fit::FitSetup& setup);

nlohmann::json points_json(const std::vector<fit::PlateauPoint>& points,
                           const fit::FitSetup& setup);
nlohmann::json fit_json(const fit::ModelFit& fit);

std::string points_csv(const std::vector<fit::PlateauPoint>& points, const fit::FitSetup& setup,
                       const std::vector<fit::ModelFit>& fits);

void print_points_table(const std::vector<fit::PlateauPoint>& points, const fit::FitSetup& setup);
void print_fit_table(const fit::FitReport& report, const fit::FitSetup& setup);

}  // namespace concal::cli
