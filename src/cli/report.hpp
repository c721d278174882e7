// Turning filter and fit results into what users read: terminal tables, JSON and CSV.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "concal/fit/model_fit.hpp"
#include "concal/fit/plateaus.hpp"
#include "concal/fit/raw_log.hpp"
#include "concal/virtual_rheometer/aggregate_grading.hpp"
#include "concal/virtual_rheometer/scene_run.hpp"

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

// The fitted curves as drawn and reported: for each converged model, the torque (and converted
// stress) at 121 speeds from a twentieth of the slowest plateau to 10 % past the fastest; for the
// recommended one its 95 % band (fit::torque_band95_Nm) as well.
nlohmann::json curves_json(const std::vector<fit::PlateauPoint>& points,
                           const fit::FitReport& report, const fit::FitSetup& setup);

// The whole result of `concal fit` as its --json writes it (and as --plot and `concal report`
// draw it): inputs, conversion, filter, points, fits, curves, the rejected samples, warnings.
struct FitOutputs {
  std::string input;
  const fit::FilterOptions* filter = nullptr;
  const std::vector<fit::PlateauPoint>* points = nullptr;
  std::optional<fit::PlateauPoint> breakdown;
  int transient_samples = 0;
  const fit::RawLog* log = nullptr;             // with the filter's result, for the rejected
  const fit::FilterResult* filtered = nullptr;  // samples (none with --points)
  const fit::FitReport* report = nullptr;
  std::vector<std::string> warnings;
};
nlohmann::json fit_result_json(const FitOutputs& outputs, const fit::FitSetup& setup);

// A virtual test's run as its JSON says it: spacing, particles, time and steps, wall time,
// backend, stages, events and how it stopped.
nlohmann::json scene_run_json(const virtual_rheometer::SceneRun& run);

// What a grading's placement put in `region` ("the mould", "the pipe"), per sieve interval
// against the curve: printed, and as a result's JSON "aggregate" object.
void print_placement(const virtual_rheometer::Placement& p,
                     const virtual_rheometer::AggregateChoice& choice, const std::string& region);
nlohmann::json placement_json(const virtual_rheometer::Placement& p,
                              const virtual_rheometer::AggregateChoice& choice);

// A simulated law as a virtual test's JSON gives it: its model, where it came from and its
// parameters by their keys (tau_y_Pa, mu_p_Pas, ...).
nlohmann::json law_json(const analytic::RheologyLaw<double>& law, const std::string& source);

// How a virtual test's run ended, as its summary line starts: "done", or STOPPED (it failed),
// INTERRUPTED or CUT SHORT (out of wall time).
const char* scene_run_status(const virtual_rheometer::SceneRun& run);

// What every virtual test prints after its measurements (the implicit solve's iterations, the
// phases with --profile, the events) and its exit: the failure as the one error line and 2, else 0.
void print_scene_run_tail(const virtual_rheometer::SceneRun& run);
int scene_run_exit(const virtual_rheometer::SceneRun& run);

// The command line that made a result (set once by main), shell-quoted where a word needs it:
// every result file says how to make it again.
void set_command_line(int argc, const char* const* argv);
const std::string& command_line();

std::string points_csv(const std::vector<fit::PlateauPoint>& points, const fit::FitSetup& setup,
                       const std::vector<fit::ModelFit>& fits);

void print_points_table(const std::vector<fit::PlateauPoint>& points, const fit::FitSetup& setup);
void print_fit_table(const fit::FitReport& report, const fit::FitSetup& setup);

}  // namespace concal::cli
