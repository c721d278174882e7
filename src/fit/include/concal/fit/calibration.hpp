// Inverse calibration: the parameters of a law tuned until what a simulation measures matches what
// was measured. The driver knows nothing of the simulation: it asks an evaluator for the measures
// at a batch of parameter points (virtual_rheometer supplies one that runs slumps) and keeps a
// cache of the points evaluated, so that a rerun, a refinement or an interrupted calibration
// reuses them.
//
// The objective is the sum of squared misfits, each scaled by the measurement's standard
// deviation, plus the squared log-distance to a prior's centre in units of its sd. Parameters are
// positive and tuned in log space between bounds. One parameter matched to one measure that is
// monotone in it (a slump in τy) is solved for by bracketing and the secant method; anything else
// goes to NLopt (BOBYQA by default, derivative-free and bounded). Intervals come from the local
// sensitivity of the measures at the optimum (a central-difference stencil, run as one batch).
#pragma once

#include <array>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace concal::fit {

// A parameter to tune, by its unit-named key (tau_y_Pa, mu_p_Pas, ...), with its start and
// bounds (all > 0: it is tuned in log space).
struct TunedParameter {
  std::string key;
  double start = 0, lower = 0, upper = 0;
};

// A measured quantity (slump_mm, spread_mm, t500_s) and its standard deviation. `log_slope_hint`:
// d value / d ln(first tuned parameter) as theory expects it (0: unknown), which aims the first
// step of a one-parameter search.
struct Measured {
  std::string key;
  double value = 0, sd = 0;
  double log_slope_hint = 0;
};

// A log-normal prior on a tuned parameter: centred on `value`, with `sd_log` the standard
// deviation of ln(parameter) (a 95 % interval [a, b] gives ln(b/a)/(2·1.96)).
struct Prior {
  std::string key;
  double value = 0, sd_log = 0;
};

struct CalibrationProblem {
  std::vector<TunedParameter> tuned;
  std::vector<Measured> measured;
  std::vector<Prior> priors;
};

// What one simulation measured. A key in `lower_bounds` holds a lower bound only (a T500 the run
// never reached holds the run's end time); `failed` with its message when the run broke down.
struct SimulatedMeasures {
  std::map<std::string, double> values;
  std::set<std::string> lower_bounds;
  double wall_s = 0;
  bool failed = false;
  std::string message;
};

// One finished simulation as a calibration's --cache file keeps it: the fidelity's key, the tuned
// parameters (unit-named) and what it measured.
struct CachedSimulation {
  std::string fidelity;
  std::map<std::string, double> params;
  SimulatedMeasures measures;
};

// A cache file's entries from its text; throws concal::InputError naming `source` (and the entry)
// for a file that is not a cache of this version or an entry that is not whole.
std::vector<CachedSimulation> parse_calibration_cache(const std::string& text,
                                                      const std::string& source);

// One level of fidelity (a particle spacing): its name for the output, the key that names
// everything its simulations depend on besides the tuned parameters (the cache matches on it),
// and the evaluator, which runs a batch of points (each in the tuned parameters' order) together.
struct Fidelity {
  std::string name;
  std::string cache_key;
  std::function<std::vector<SimulatedMeasures>(const std::vector<std::vector<double>>& points)>
      evaluate;
};

struct CalibrationOptions {
  std::string algorithm = "bobyqa";  // bobyqa, cobyla, sbplx, direct-l (NLopt's LN_/GN_ ones)
  int max_simulations = 40;          // simulations run, over all fidelities (cached ones are free)
  int batch = 1;                     // points run together where the driver knows them ahead
  // Converged when every measure is within this many of its sd (the search's error is then small
  // against the interval the sd gives), or when the step in every parameter is below
  // `x_tolerance_rel`.
  double tolerance_sd = 0.25;
  double x_tolerance_rel = 0.005;
  // The relative step of the sensitivity stencil: large enough that the measures' discreteness
  // (a particle lattice) does not dominate the difference, small enough to stay local.
  double sensitivity_step_rel = 0.1;
  std::string cache_file;  // empty: no cache
};

struct Evaluation {
  std::string fidelity;
  std::string purpose;  // "search", "sensitivity"
  std::vector<double> params;
  SimulatedMeasures measures;
  double misfit = 0;  // the objective at this point
  bool cached = false;
};

// Per-level bookkeeping for the output: how many simulations each level ran.
struct FidelityRuns {
  std::string name;
  int simulations = 0;  // run at this level (not from the cache)
  int evaluations = 0;  // points the search looked at, cached ones included
};

struct CalibrationResult {
  std::vector<double> params;                // the optimum, in the tuned parameters' order
  std::vector<std::array<double, 2>> ci95;   // 95 % intervals from the local sensitivity
  std::vector<double> sd_log;                // the standard deviation of each ln(parameter)
  std::vector<std::string> identifiability;  // a sentence per parameter
  double correlation = 0;                    // of the first two parameters' estimates (n ≥ 2)
  SimulatedMeasures simulated;               // at the optimum, at the finest fidelity
  double misfit = 0;
  std::vector<Evaluation> evaluations;
  std::vector<FidelityRuns> levels;
  int simulations = 0;
  bool converged = false;
  std::string message;
  double wall_s = 0;
};

// The objective at a point: Σ ((simulated − measured)/sd)² + Σ ((ln p − ln p_prior)/sd_log)².
double calibration_misfit(const CalibrationProblem& problem, const std::vector<double>& params,
                          const SimulatedMeasures& measures);

// Runs the calibration over the fidelities, coarse to fine, each level starting from the previous
// one's optimum, and the sensitivity stencil at the finest. `on_evaluation` is called as each
// point is done (cached ones too). Throws concal::InputError for a bad problem (a bound that does
// not hold its start, a non-positive sd, an unknown algorithm, a cache file that is not one) and
// for a target no parameter within the bounds reaches (naming the bound and the nearest value
// attainable); std::runtime_error when a simulation fails (the cache keeps the runs done).
CalibrationResult calibrate(const CalibrationProblem& problem,
                            const std::vector<Fidelity>& fidelities,
                            const CalibrationOptions& options,
                            const std::function<void(const Evaluation&)>& on_evaluation = {});

}  // namespace concal::fit
