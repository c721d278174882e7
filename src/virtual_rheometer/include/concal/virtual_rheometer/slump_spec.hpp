// A virtual slump test as a user asks for it, in their terms: which scene, which paste and where
// its law comes from, which of its parameters are given, the mould's lift, the plate, the
// resolution, the end and the rest rule. prepare_slump() makes the scene that runs (the law
// regularised with a plateau that holds its yield stress over the run) and the run's settings;
// run_slump() runs it and puts the theory beside the result. `concal simulate-slump` and
// `concal study slump` map their options onto a SlumpSpec; calibration evaluates many.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "concal/analytic/rheology.hpp"
#include "concal/analytic/slump.hpp"
#include "concal/solver/engine.hpp"
#include "concal/solver/scene.hpp"
#include "concal/virtual_rheometer/aggregate_grading.hpp"
#include "concal/virtual_rheometer/law_choice.hpp"
#include "concal/virtual_rheometer/slump.hpp"

namespace concal::virtual_rheometer {

struct SlumpSpec {
  std::string scene_file;  // empty: the built-in scene (data/scenes/slump.toml)
  // The paste's law when not the scene's: a fit read back (fit::read_fitted_law) with its source
  // for the output, and/or another model whose parameters `inputs` give.
  std::optional<analytic::RheologyLaw<double>> law;
  std::string law_source;
  std::string model;  // empty: the law's (or the scene's) model
  LawInputs inputs;
  std::optional<double> density_kgm3, dp_m, smoothing_factor, cfl, end_time_s, lift_speed_ms;
  std::optional<bool> plate_slip;
  // Judged at arrest, as the slump correlations are: on to kArrestEndTime_s (or end_time_s)
  // without the rest rule (the run's result extrapolates to arrest).
  bool to_arrest = false;
  SlumpSettings run;  // output, the rest rule, the wall-time limit
  // Coarse aggregate from a grading curve placed in the mould to a volume fraction (seeded;
  // aggregate_grading.hpp, docs/dem.md); none: paste only.
  AggregateChoice aggregate;
};

struct PreparedSlump {
  solver::Scene scene;
  std::string law_note;                // where the law came from and how it is regularised
  SlumpSettings run;                   // the rest rule off when judged at arrest
  std::optional<Placement> aggregate;  // the placed stones, with a grading
};

// The spec's scene and settings, validated. Throws concal::InputError naming the input at fault
// (an input the model has no parameter for lists the ones it has).
PreparedSlump prepare_slump(const SlumpSpec& spec);

// What decides the runs a spec makes, as text (the scene file's contents by hash, the law, every
// input, the resolution, the end, the lift, the plate, the judging and the rest rule), without its
// output: a calibration cache's key and a restart's run key are built on it.
std::string slump_spec_key(const SlumpSpec& spec);

// What slump theory says beside a run (analytic/slump.hpp): the Hu–de Larrard and Roussel 2006
// correlations and their band (the Abrams cone only) and the Roussel–Coussot pancake spread of the
// paste's volume.
struct SlumpTheory {
  double tau_y_Pa = 0;
  double density_kgm3 = 0;
  bool abrams_cone = false;
  double paste_volume_m3 = 0;
  analytic::SlumpBand band;  // valid for the Abrams cone
  double hu_de_larrard_slump_mm = 0;
  double roussel_2006_slump_mm = 0;
  double roussel_coussot_spread_mm = 0;
};
SlumpTheory slump_theory(const solver::Scene& scene);

struct SpecifiedSlumpResult {
  PreparedSlump prepared;
  SlumpResult result;
  SlumpTheory theory;
};

SpecifiedSlumpResult run_slump(const SlumpSpec& spec, solver::Backend backend);

// A bi-viscosity's plateau μ_max or an HBP's regularised plateau τy·m + μ set to `ratio` × the
// plastic viscosity (the regularisation sweep of `study slump`); other laws are left as they are.
void set_plateau_ratio(analytic::RheologyLaw<double>& law, double ratio);

// What accuracy costs (`concal study slump`): the spec at each spacing (coarse to fine) and, at
// the finest, at each plateau ratio and each smoothing factor.
struct SlumpStudyPlan {
  std::vector<double> dp_m;
  std::vector<double> plateau_ratios;
  std::vector<double> smoothing_factors;
};
struct SlumpStudyRun {
  double dp_m = 0, plateau_over_mu_p = 0, smoothing_factor = 0, smoothing_length_m = 0;
  SlumpResult result;
};
// Runs the plan, calling on_done(run) as each finishes; throws InputError for an empty or
// non-positive list of spacings.
std::vector<SlumpStudyRun> study_slump(const SlumpSpec& spec, const SlumpStudyPlan& plan,
                                       solver::Backend backend,
                                       const std::function<void(const SlumpStudyRun&)>& on_done);

}  // namespace concal::virtual_rheometer
