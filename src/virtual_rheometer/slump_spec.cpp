#include "concal/virtual_rheometer/slump_spec.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string_view>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"
#include "concal/solver/scene.hpp"
#include "concal/virtual_rheometer/law_choice.hpp"

namespace concal::virtual_rheometer {

namespace {

using analytic::ModelKind;

// A default plateau (1e4 μ) is too weak wherever τy/μ > 10 1/s (a stiff or thin paste): at τy
// 50 kPa, μp 40 Pa·s, dp 30 mm it slumped 7.3 mm and crept through 5 s, where the held plateau
// slumped 0.2 mm and was at rest from 3.4 s (docs/slump.md, "Regularisation"). Raises a
// bi-viscosity's μ_max or an HBP's m that no input gave to the plateau that holds τy over a run of
// `end_time_s` (kHeldCreep_m), and says so.
void hold_yield_stress(analytic::RheologyLaw<double>* law, const LawInputs& in, double end_time_s,
                       std::string* note) {
  const double held_Pas = plateau_viscosity_holding_yield_Pas(law->tau_y_Pa, end_time_s);
  const std::string why = fmt::format("to hold tau_y (creep under {:.3g} mm)", 1e3 * kHeldCreep_m);
  if (law->kind == ModelKind::bi_viscosity && !in.mu_max_Pas && held_Pas > law->mu_max_Pas) {
    *note += fmt::format("; mu_max raised from {:.4g} to {:.4g} Pa·s {}", law->mu_max_Pas, held_Pas,
                         why);
    law->mu_max_Pas = held_Pas;
  } else if (law->kind == ModelKind::hbp && !in.m_s && law->m_s > 0 && law->tau_y_Pa > 0 &&
             held_Pas > law->tau_y_Pa * law->m_s) {
    *note += fmt::format("; m raised from {:.4g} to {:.4g} s {}", law->m_s,
                         held_Pas / law->tau_y_Pa, why);
    law->m_s = held_Pas / law->tau_y_Pa;
  }
}

// The scene file's contents (a changed file is another run), or the built-in scene's.
std::string scene_text(const SlumpSpec& spec) {
  return spec.scene_file.empty() ? std::string(slump_scene_toml())
                                 : read_file(spec.scene_file, "the scene file");
}

std::string optional_text(const std::optional<double>& v) {
  return v ? fmt::format("{}", *v) : std::string("-");
}

}  // namespace

std::string slump_spec_key(const SlumpSpec& spec) {
  std::string key = fmt::format("scene {:x}", std::hash<std::string>{}(scene_text(spec)));
  if (spec.law) {
    int count = 0;
    const auto params = analytic::named_parameters(*spec.law, &count);
    key += fmt::format("; law {}", analytic::to_string(spec.law->kind));
    for (int k = 0; k < count; ++k) key += fmt::format(" {}={}", params[k].key, params[k].value);
  }
  const auto& in = spec.inputs;
  key += fmt::format(
      "; model {}; tau_y {} mu_p {} K {} n {} m {} mu_max {}; density {}; dp {}; smoothing {}; "
      "cfl {}; t_end {}; lift {}; plate {}; to_arrest {}; rest {} m/s for {} s",
      spec.model.empty() ? "-" : spec.model, optional_text(in.tau_y_Pa), optional_text(in.mu_p_Pas),
      optional_text(in.K_Pasn), optional_text(in.n), optional_text(in.m_s),
      optional_text(in.mu_max_Pas), optional_text(spec.density_kgm3), optional_text(spec.dp_m),
      optional_text(spec.smoothing_factor), optional_text(spec.cfl), optional_text(spec.end_time_s),
      optional_text(spec.lift_speed_ms),
      spec.plate_slip ? (*spec.plate_slip ? "slip" : "no-slip") : "-", spec.to_arrest,
      spec.run.rest_speed_ms, spec.run.rest_hold_s);
  if (const AggregateChoice& a = spec.aggregate; a.grading) {
    key += fmt::format("; aggregate {:x} fraction {:a} seed {}",
                       std::hash<std::string>{}(read_file(a.grading_file, "the grading file")),
                       a.volume_fraction, a.seed);
  }
  return key;
}

PreparedSlump prepare_slump(const SlumpSpec& spec) {
  PreparedSlump out;
  solver::Scene& scene = out.scene;
  scene = spec.scene_file.empty() ? slump_scene() : solver::load_scene(spec.scene_file);
  // The measurements are of a 3-D heap on a plate (heights at the axis, two diameters): a plane
  // flow has neither.
  if (scene.dimension != 3) {
    throw InputError(fmt::format(
        "{}: a {}-D scene; the slump test needs a 3-D mould on a plate (concal simulate runs "
        "plane flows)",
        spec.scene_file, scene.dimension));
  }
  auto& law = scene.material.law;
  std::string& note = out.law_note;
  note = spec.scene_file.empty() ? "the built-in scene's law" : "the scene's law";
  const double end_time_s =
      spec.end_time_s.value_or(spec.to_arrest ? kArrestEndTime_s : scene.end_time_s);
  // A plateau that is a default rather than the user's data is raised to hold τy over the run:
  // regularise()'s, the built-in scene's 4e5 Pa·s (the default rule's for its own paste, holding
  // its 400 Pa) and a fit's μ_max or m (chosen for a 1 % torque error at the rheometer's slowest
  // plateau, not for a paste at rest: E1's bi-viscosity and HBP fits would let it creep 8 and 10
  // mm over 5 s). A scene file's plateau is data and stays as written (the run warns when it is
  // too weak).
  const bool default_plateau =
      choose_law(&law, &note, spec.law, spec.law_source, spec.model, spec.inputs);
  if (default_plateau || spec.scene_file.empty() || spec.law) {
    hold_yield_stress(&law, spec.inputs, end_time_s, &note);
  }
  analytic::validate(law);
  if (spec.density_kgm3) scene.material.density_kgm3 = *spec.density_kgm3;
  if (spec.dp_m) scene.particle_spacing_m = *spec.dp_m;
  if (spec.smoothing_factor) scene.smoothing_factor = *spec.smoothing_factor;
  if (spec.cfl) scene.cfl = *spec.cfl;
  scene.end_time_s = end_time_s;
  if (spec.lift_speed_ms) set_lift_speed(scene, *spec.lift_speed_ms);
  if (spec.plate_slip) set_plate_slip(scene, *spec.plate_slip);
  // The stones fill the paste's region (the mould).
  out.aggregate = place_in_scene(spec.aggregate, scene, scene.fluid.front());
  if (out.aggregate) scene.aggregates = out.aggregate->pieces;
  solver::validate(scene);
  out.run = spec.run;
  // The rest rule fires while a yield-stress paste still creeps towards its arrested shape
  // (τy = 400 Pa: ~10 mm before it), so a run judged at arrest has none.
  if (spec.to_arrest) out.run.rest_hold_s = std::numeric_limits<double>::infinity();
  return out;
}

SlumpTheory slump_theory(const solver::Scene& scene) {
  SlumpTheory t;
  t.tau_y_Pa = analytic::yield_stress_Pa(scene.material.law);
  t.density_kgm3 = scene.material.density_kgm3;
  t.abrams_cone = paste_is_abrams_cone(scene);
  t.paste_volume_m3 = paste_volume_m3(scene);
  t.band = analytic::slump_correlation_band(t.tau_y_Pa, t.density_kgm3);
  t.hu_de_larrard_slump_mm = analytic::hu_de_larrard_slump_mm(t.tau_y_Pa, t.density_kgm3);
  t.roussel_2006_slump_mm = analytic::roussel_2006_slump_mm(t.tau_y_Pa, t.density_kgm3);
  t.roussel_coussot_spread_mm =
      analytic::pancake_spread_mm(t.tau_y_Pa, t.density_kgm3, t.paste_volume_m3);
  return t;
}

SpecifiedSlumpResult run_slump(const SlumpSpec& spec, solver::Backend backend) {
  SpecifiedSlumpResult out;
  out.prepared = prepare_slump(spec);
  out.theory = slump_theory(out.prepared.scene);
  out.result = run_slump(out.prepared.scene, backend, out.prepared.run);
  return out;
}

void set_plateau_ratio(analytic::RheologyLaw<double>& law, double ratio) {
  if (law.kind == ModelKind::bi_viscosity) law.mu_max_Pas = ratio * law.mu;
  if (law.kind == ModelKind::hbp && law.tau_y_Pa > 0) law.m_s = ratio * law.mu / law.tau_y_Pa;
  analytic::validate(law);  // a plateau below μp is no regularisation
}

std::vector<SlumpStudyRun> study_slump(const SlumpSpec& spec, const SlumpStudyPlan& plan,
                                       solver::Backend backend,
                                       const std::function<void(const SlumpStudyRun&)>& on_done) {
  std::vector<double> dps = plan.dp_m;
  if (dps.empty()) throw InputError("study slump: give at least one particle spacing");
  for (double dp : dps) {
    if (!(dp > 0)) throw InputError(fmt::format("study slump: spacing {} m must be > 0", dp));
  }
  std::sort(dps.begin(), dps.end(), std::greater<>());
  std::vector<SlumpStudyRun> runs;
  // ratio, smoothing: 0 keeps the spec's value.
  auto run_one = [&](double dp, double ratio, double smoothing) {
    SlumpSpec s = spec;
    s.dp_m = dp;
    if (smoothing > 0) s.smoothing_factor = smoothing;
    PreparedSlump prepared = prepare_slump(s);
    auto& law = prepared.scene.material.law;
    if (ratio > 0) set_plateau_ratio(law, ratio);
    SlumpStudyRun run;
    run.dp_m = dp;
    run.plateau_over_mu_p = analytic::apparent_viscosity(law, 0.0) / law.mu;
    run.smoothing_factor = prepared.scene.smoothing_factor;
    run.smoothing_length_m = prepared.scene.smoothing_length_m();
    run.result = run_slump(prepared.scene, backend, prepared.run);
    runs.push_back(std::move(run));
    if (on_done) on_done(runs.back());
  };
  for (double dp : dps) run_one(dp, 0, 0);
  for (double ratio : plan.plateau_ratios) run_one(dps.back(), ratio, 0);
  for (double smoothing : plan.smoothing_factors) run_one(dps.back(), 0, smoothing);
  return runs;
}

}  // namespace concal::virtual_rheometer
