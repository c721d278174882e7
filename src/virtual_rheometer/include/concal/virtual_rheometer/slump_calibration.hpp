// The slump as a calibration's evaluator and its forward uncertainty: many slumps of one spec that
// differ in the law's parameters, run `jobs` at a time (each its own engine, on CUDA its own
// stream), judged at arrest. `concal calibrate` hands slump_fidelity() to fit::calibrate;
// `simulate-slump --uncertainty` runs the corners of a fit's intervals.
#pragma once

#include <array>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "concal/fit/calibration.hpp"
#include "concal/virtual_rheometer/slump_spec.hpp"

namespace concal::virtual_rheometer {

// The input that sets a law parameter by its key (tau_y_Pa, mu_p_Pas, K_Pasn, n, m_s,
// mu_max_Pas). Throws InputError naming `what` and listing the keys for any other.
std::optional<double>& law_input(LawInputs& inputs, std::string_view key, std::string_view what);

// The specs run together, `jobs` at a time, the results in their order; `on_done(k, result)` as
// each finishes (serialised). A spec that cannot run (a bad parameter) comes back failed with its
// message, the others go on.
std::vector<SlumpResult> run_slumps(
    const std::vector<SlumpSpec>& specs, solver::Backend backend, int jobs,
    const std::function<void(std::size_t, const SlumpResult&)>& on_done = {});

// The measures a calibration reads from a slump run, by the fit driver's keys: slump_mm and
// spread_mm at arrest (slump_at_arrest_mm), t500_s (EN 12350-8; a run that never reached 500 mm
// gives its end time as a lower bound).
fit::SimulatedMeasures calibration_measures(const SlumpResult& r);

// One fidelity of a slump calibration: `base` at spacing `dp_m`, judged at arrest, with the
// `tuned` inputs set from each point. The cache key names everything else the runs depend on
// (the scene, the law's model and fixed inputs, density, spacing, end time, lift, plate, backend).
fit::Fidelity slump_fidelity(const SlumpSpec& base, const std::vector<std::string>& tuned,
                             double dp_m, solver::Backend backend, int jobs,
                             const std::function<void(const SlumpResult&)>& on_run = {});

// Where theory puts a calibration's start (analytic/slump.hpp): τy from the slump (the mean of
// Hu–de Larrard and Roussel 2006 solved for it) or from the final spread (Roussel–Coussot for the
// paste's volume), μp from T500 (Huppert's viscous current reaching 250 mm then, an upper
// estimate), and the slopes d measure / d ln τy they imply, which aim a first step.
struct CalibrationTheory {
  std::optional<double> tau_y_from_slump_Pa, tau_y_from_spread_Pa, mu_p_from_t500_Pas;
  double slump_log_slope_mm = 0, spread_log_slope_mm = 0;
};
CalibrationTheory calibration_theory(std::optional<double> slump_mm,
                                     std::optional<double> spread_mm, std::optional<double> t500_s,
                                     double density_kgm3, double paste_volume_m3);

// What a technician measured: a slump (EN 12350-2) or a slump flow with its T500 (EN 12350-8),
// each with its standard deviation.
struct SlumpTarget {
  std::optional<double> slump_mm, spread_mm, t500_s;
  double slump_sd_mm = 5, spread_sd_mm = 15, t500_sd_s = 0.5;
};

// A calibration as the user asks for it: the target, the slump to run (its model and fixed
// inputs, density, scene, plate), which law parameters to tune (empty: τy, and μp too with a
// T500), bounds replacing the defaults, and a rheometer fit as the start and, with a weight > 0, a
// prior.
struct SlumpCalibrationRequest {
  SlumpTarget target;
  SlumpSpec base;
  std::vector<std::string> params;
  std::map<std::string, std::array<double, 2>> bounds;
  std::optional<analytic::RheologyLaw<double>> fitted_law;
  std::map<std::string, std::array<double, 2>> fitted_ci95;
  double prior_weight = 0;
};

// The problem for fit::calibrate and what it was built from: the spec every run shares (the
// fixed inputs set), the law's other parameters as the runs get them, theory's values, and the
// decisions taken (a parameter the measures cannot identify kept fixed) in sentences.
struct SlumpCalibrationPlan {
  fit::CalibrationProblem problem;
  SlumpSpec base;
  std::string model;
  std::map<std::string, double> fixed;
  CalibrationTheory theory;
  std::vector<std::string> notes;
};

// Default bounds of the tuned parameters.
std::array<double, 2> default_calibration_bounds(const std::string& key);

// Validates the request and builds the plan. Throws InputError for contradictory or impossible
// measures (both a slump and a slump flow, a slump above the cone's 300 mm, a spread below its
// 200 mm base, a T500 with a spread short of 500 mm), a non-positive sd, a parameter the model
// does not have, bounds that do not hold the start, or more parameters than measures.
SlumpCalibrationPlan plan_slump_calibration(const SlumpCalibrationRequest& request);

// The forward uncertainty of a fitted law: its parameters at every corner of their 95 % intervals
// (2^k runs for k parameters with an interval) and at the centre, run together.
struct UncertaintyRun {
  std::map<std::string, double> params;  // the law's parameters at this corner
  SlumpResult result;
};
std::vector<UncertaintyRun> slump_uncertainty(
    const SlumpSpec& spec, const std::map<std::string, std::array<double, 2>>& ci95,
    solver::Backend backend, int jobs,
    const std::function<void(const UncertaintyRun&)>& on_done = {});

}  // namespace concal::virtual_rheometer
