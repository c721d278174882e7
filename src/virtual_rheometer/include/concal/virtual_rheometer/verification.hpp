// Built-in verification cases: scenes with a known answer (docs/validation.md), each
// run through the solver and compared with its analytic solution.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace concal::virtual_rheometer {

struct ProfileSample {
  double y_m;         // distance from the channel centreline
  double u_ms;        // simulated velocity along the flow (row average)
  double u_exact_ms;  // analytic
};

struct VerificationResult {
  std::string name;
  std::string description;
  std::string model;
  std::map<std::string, double> params;  // unit-named keys: rho_kgm3, body_force_ms2, ...
  std::vector<ProfileSample> profile;
  double error = 0;  // the case's error measure (see error_measure)
  std::string error_measure;
  double tolerance = 0;  // what `concal verify` requires at the default resolution
  bool passed = false;
  bool interrupted = false;  // SIGINT/SIGTERM cut the run short: a partial run, never a pass
  int resolution = 0;  // particles across the channel / column
  long steps = 0;
  double wall_s = 0;
  int particles = 0;
  std::vector<std::string> stages;
  std::string viscosity_integration;  // what the run used, and why
  std::string backend;                // the engine that ran it
  std::string notes;
};

// Names in the order `concal verify` runs them.
std::vector<std::string> verification_case_names();

struct VerificationOptions {
  int resolution = 0;  // particles across; 0: the case's default
  // "explicit", "implicit" or "auto"; empty: each case's own (explicit for the channels, auto for
  // the stopped block and the column collapse, whose stiff plateau needs implicit viscosity).
  std::string viscosity_integration;
  double plateau_ratio = 0;  // Bingham cases: plateau viscosity / μp; 0: the case's default (41)
  std::string backend = "cpu";         // "cpu", "cuda" or "auto"
  double picard_tolerance = 0;         // implicit runs; 0: the solver's default
  int picard_max_iterations = 0;       // implicit runs; 0: the solver's default
  double position_jitter = 0;          // fluid start positions off the lattice, fraction of dp
  int force_evaluations_per_step = 0;  // 1 or 2 (solver::Scene); 0: the scene's default
  std::string wall_pressure;           // "extrapolated" or "dynamic"; empty: the scene's default
};

// Runs one case; throws concal::InputError for an unknown name or option.
VerificationResult run_verification(const std::string& name, const VerificationOptions& options);
inline VerificationResult run_verification(const std::string& name, int resolution = 0) {
  VerificationOptions options;
  options.resolution = resolution;
  return run_verification(name, options);
}

}  // namespace concal::virtual_rheometer
