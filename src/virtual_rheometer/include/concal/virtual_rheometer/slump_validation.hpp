// The virtual slump's validation suite: named paste-only cases on the built-in scene,
// run together (one host thread and one CUDA stream each, so small scenes share one GPU), and the
// checks their results must pass against slump theory (docs/references.md, "Slump and spread") and
// the seed's yield-stress table. The checks are a pure function of the results.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "concal/solver/engine.hpp"
#include "concal/virtual_rheometer/slump.hpp"

namespace concal::virtual_rheometer {

enum class SlumpRegime { slump, spread, newtonian };

struct SlumpCase {
  std::string name;
  double tau_y_Pa = 400;  // bi-viscosity unless `regime` is newtonian
  double mu_p_Pas = 40;
  double mu_max_Pas = 4e5;  // plateau
  double density_kgm3 = 2300;
  double end_time_s = 5;  // the seed's 5 s
  SlumpRegime regime = SlumpRegime::slump;
  double seed_slump_mm = 0;  // the seed's simulated slump for this τy (with aggregates); 0: none
  double lift_speed_ms = kStandardLiftSpeed_ms;  // the cone's
  bool plate_slip = false;                       // the base plate's condition (scene: no-slip)
  // Whether the run may end at the rest rule (SlumpSettings' speed and hold). The cases judged at
  // arrest run to their end time instead: the rule fires while the paste still creeps towards
  // its arrested shape (τy = 400 Pa: at 4 s on the card, ~10 mm before it).
  bool stop_at_rest = true;
};

// The suite (the yield-stress cases below 5000 Pa with μp = 40 Pa·s judged at arrest, to
// kArrestEndTime_s): the seed's τy = 400/200/100 Pa, τy = 1000/2000 Pa (band, monotony), densities
// 2000 and 2600 kg/m³, τy = 0 (Newtonian collapse) and 5000 Pa (no slump), μp = 2 and 1000 Pa·s,
// three spread-regime cases (Roussel–Coussot; two viscosities at one τy), all with the standard's
// lift on the no-slip plate; τy = 200–2000 Pa again with a quick release of the cone (band,
// monotony); and τy = 200, 400 and 1000 Pa at the standard's lift on a slipping plate (band,
// monotony).
std::vector<SlumpCase> slump_validation_cases();

// Case `c` run on to `end_time_s` (never shortened) for judging it at arrest: its plateau scaled
// by the same factor, so the regularisation's creep bound γ̇·H·T (slump.hpp, kHeldCreep_m) stays
// the case's own, as the built-in scene raises its plateau for a longer run.
SlumpCase run_on_to(const SlumpCase& c, double end_time_s);

// The built-in slump scene with the case's law, density and end time at spacing `dp_m`.
solver::Scene slump_case_scene(const SlumpCase& c, double dp_m);

struct SlumpCaseRun {
  SlumpCase c;
  SlumpResult r;
};

// Runs the cases, `jobs` at a time (each its own engine; on CUDA its own stream), the spread cases
// at `spread_dp_m` and the others at `dp_m`, a case that must not stop at rest with the rest rule
// off. Results come back in the order of `cases`;
// `on_done` (if set) is called as each finishes, from its thread, one call at a time.
std::vector<SlumpCaseRun> run_slump_cases(
    const std::vector<SlumpCase>& cases, double dp_m, double spread_dp_m, solver::Backend backend,
    const SlumpSettings& settings, int jobs,
    const std::function<void(const SlumpCaseRun&)>& on_done = {});

struct ValidationCheck {
  std::string name;    // what is checked
  std::string detail;  // the measured values against the reference and tolerance
  bool pass = false;
};

// Every check whose cases are all present in `runs` (a partial suite checks what it can).
std::vector<ValidationCheck> check_slump_validation(const std::vector<SlumpCaseRun>& runs);

}  // namespace concal::virtual_rheometer
