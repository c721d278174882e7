// `concal simulate-slump`: the virtual slump test from fitted or given rheology.
#include <fmt/format.h>
#include <algorithm>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string_view>

#include "commands.hpp"
#include "concal/analytic/errors.hpp"
#include "concal/analytic/slump.hpp"
#include "concal/solver/device.hpp"
#include "concal/solver/files.hpp"
#include "concal/virtual_rheometer/slump.hpp"
#include "slump_json.hpp"

namespace concal::cli {

using nlohmann::json;

namespace {

// The law of a `concal fit --json` result: the named fit, or the recommended model's.
analytic::RheologyLaw<double> law_from_fit(const std::string& path, const std::string& wanted,
                                           std::string* note) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open the fit result", path));
  json fit;
  try {
    in >> fit;
  } catch (const json::exception& e) {
    throw InputError(fmt::format("{}: not a JSON fit result ({})", path, e.what()));
  }
  if (!fit.contains("fits") || !fit["fits"].is_array()) {
    throw InputError(
        fmt::format("{}: no \"fits\" array; expected the output of concal fit --json", path));
  }
  const std::string model = wanted.empty() ? fit.value("recommended_model", std::string()) : wanted;
  for (const auto& f : fit["fits"]) {
    if (f.value("model", std::string()) != model) continue;
    const auto kind = analytic::model_kind_from_string(model);
    if (!kind) throw InputError(fmt::format("{}: unknown model '{}'", path, model));
    analytic::RheologyLaw<double> law;
    law.kind = *kind;
    // The model's own parameters; the fit also lists derived values (the bi-viscosity's
    // critical shear rate), which the law does not take.
    const auto& params = f.value("params", json::object());
    for (const auto& p : analytic::parameter_list(*kind)) {
      if (!params.contains(p.key) || !params[p.key].is_number()) {
        throw InputError(
            fmt::format("{}: the {} fit has no number \"{}\" in its params", path, model, p.key));
      }
      analytic::set_parameter(law, p.key, params[p.key].get<double>());
    }
    *note = fmt::format("{} from {} ({})", model, path,
                        wanted.empty() ? "its recommended model" : "--fit-model");
    return law;
  }
  throw InputError(fmt::format("{}: no fit of model '{}'", path, model));
}

// The command line's parameters, set on the law of the named (or the scene's) model before it is
// regularised, so that a default plateau follows the final τy and μ. --mu-p-Pas is a Newtonian's
// μ and --K-Pasn an HBP's μ too; --m-s and --mu-max-Pas of a Herschel–Bulkley or Bingham law are
// their regularisation's and are taken by regularise(). An option the model has no parameter for
// is an error that lists the ones it has.
void set_given_parameters(analytic::RheologyLaw<double>* law, const SlumpArgs& a) {
  using analytic::ModelKind;
  const ModelKind kind = law->kind;
  const char* mu_key = kind == ModelKind::newtonian ? "mu_Pas" : "mu_p_Pas";
  const char* k_key = kind == ModelKind::hbp ? "mu_Pasn" : "K_Pasn";
  const char* regularisation = kind == ModelKind::bingham            ? "; --mu-max-Pas its plateau"
                               : kind == ModelKind::herschel_bulkley ? "; --m-s its regularisation"
                                                                     : "";
  const struct {
    const char* option;
    const char* key;
    const std::optional<double>& value;
  } given[] = {{"--tau-y-Pa", "tau_y_Pa", a.tau_y_Pa},
               {"--mu-p-Pas", mu_key, a.mu_p_Pas},
               {"--K-Pasn", k_key, a.K_Pasn},
               {"--n", "n", a.n},
               {"--m-s", kind == ModelKind::herschel_bulkley ? nullptr : "m_s", a.m_s},
               {"--mu-max-Pas", kind == ModelKind::bingham ? nullptr : "mu_max_Pas", a.mu_max_Pas}};
  for (const auto& g : given) {
    if (!g.value || !g.key) continue;
    try {
      analytic::set_parameter(*law, g.key, *g.value);
    } catch (const InvalidParameter&) {
      // Each parameter with the option that sets it: an HBP's μ is --K-Pasn, not --mu-p-Pas.
      std::string keys;
      for (const auto& p : analytic::parameter_list(kind)) {
        const char* option = "";
        for (const auto& o : given) {
          if (o.key && std::string_view(o.key) == p.key) option = o.option;
        }
        keys += fmt::format(" {} ({})", p.key, option);
      }
      throw InputError(fmt::format("{}: the {} model has no such parameter (its parameters:{}{})",
                                   g.option, analytic::to_string(kind), keys, regularisation));
    }
  }
}

// Ideal yield-stress laws have an unbounded viscosity at rest; the solver needs a plateau. Bingham
// goes through the seed's bi-viscosity, Herschel–Bulkley through Papanastasiou (HBP), both with a
// plateau of 1e4 × the plastic viscosity unless --mu-max-Pas / --m-s say otherwise. A law named
// as bi-viscosity or HBP whose plateau is given by neither the option nor its source (e.g.
// `--model hbp` on the built-in bi-viscosity scene, which has no m) gets the same default. True
// when it set a default plateau (hold_yield_stress may then raise it).
bool regularise(analytic::RheologyLaw<double>* law, const SlumpArgs& a, std::string* note) {
  using analytic::ModelKind;
  constexpr double kPlateauRatio = 1e4;
  // Papanastasiou's plateau is μ + τy·m; without a yield stress m has nothing to regularise (a
  // power law) and 1 s keeps the law valid.
  const auto default_m_s = [&] {
    return law->tau_y_Pa > 0 ? kPlateauRatio * law->mu / law->tau_y_Pa : 1.0;
  };
  if (law->kind == ModelKind::bingham) {
    law->kind = ModelKind::bi_viscosity;
    law->mu_max_Pas = a.mu_max_Pas.value_or(kPlateauRatio * law->mu);
    *note += fmt::format("; Bingham simulated as bi-viscosity with mu_max = {:.4g} Pa·s",
                         law->mu_max_Pas);
    return !a.mu_max_Pas;
  }
  if (law->kind == ModelKind::herschel_bulkley) {
    law->kind = ModelKind::hbp;
    law->m_s = a.m_s.value_or(default_m_s());
    *note += fmt::format("; Herschel-Bulkley simulated as HBP (Papanastasiou) with m = {:.4g} s",
                         law->m_s);
    return !a.m_s;
  }
  if (law->kind == ModelKind::hbp && !(law->m_s > 0)) {
    law->m_s = default_m_s();
    *note += fmt::format("; m not given: m = {:.4g} s (plateau 1e4 × K)", law->m_s);
    return true;
  }
  if (law->kind == ModelKind::bi_viscosity && !(law->mu_max_Pas > 0)) {
    law->mu_max_Pas = kPlateauRatio * law->mu;
    *note += fmt::format("; mu_max not given: {:.4g} Pa·s (1e4 × mu_p)", law->mu_max_Pas);
    return true;
  }
  if (law->kind == ModelKind::modified_bingham) {
    throw InputError(
        "modified Bingham has no regularised form in the solver; simulate the Herschel-Bulkley or "
        "Bingham fit (--fit-model)");
  }
  return false;
}

// A default plateau (1e4 μ) is too weak wherever τy/μ > 10 1/s (a stiff or thin paste): at τy
// 50 kPa, μp 40 Pa·s, dp 30 mm it slumped 7.3 mm and crept through 5 s, where the held plateau
// slumped 0.2 mm and was at rest from 3.4 s (docs/benchmarks.md "Session 23 (CPU)"). Raises a
// bi-viscosity's μ_max or an HBP's m that neither --mu-max-Pas nor --m-s gave to the plateau that
// holds τy over a run of `end_time_s` (virtual_rheometer::kHeldCreep_m), and says so.
void hold_yield_stress(analytic::RheologyLaw<double>* law, const SlumpArgs& a, double end_time_s,
                       std::string* note) {
  using analytic::ModelKind;
  const double held_Pas =
      virtual_rheometer::plateau_viscosity_holding_yield_Pas(law->tau_y_Pa, end_time_s);
  const std::string why =
      fmt::format("to hold tau_y (creep under {:.3g} mm)", 1e3 * virtual_rheometer::kHeldCreep_m);
  if (law->kind == ModelKind::bi_viscosity && !a.mu_max_Pas && held_Pas > law->mu_max_Pas) {
    *note += fmt::format("; mu_max raised from {:.4g} to {:.4g} Pa·s {}", law->mu_max_Pas, held_Pas,
                         why);
    law->mu_max_Pas = held_Pas;
  } else if (law->kind == ModelKind::hbp && !a.m_s && law->m_s > 0 && law->tau_y_Pa > 0 &&
             held_Pas > law->tau_y_Pa * law->m_s) {
    *note += fmt::format("; m raised from {:.4g} to {:.4g} s {}", law->m_s,
                         held_Pas / law->tau_y_Pa, why);
    law->m_s = held_Pas / law->tau_y_Pa;
  }
}

// The rest rule's hold: none for a run judged at arrest (the rule fires while a yield-stress
// paste still creeps towards its arrested shape: τy = 400 Pa ~10 mm before it).
double rest_hold_s(const SlumpArgs& a) {
  return a.to_arrest ? std::numeric_limits<double>::infinity() : a.rest_hold_s;
}
}  // namespace

namespace {

// The options simulate-slump and study slump share.
void add_slump_options(CLI::App* cmd, SlumpArgs& a) {
  cmd->add_option("--scene", a.scene, "Scene file (default: the built-in data/scenes/slump.toml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--rheology", a.rheology_json, "A `concal fit --json` result to simulate")
      ->check(CLI::ExistingFile);
  cmd->add_option("--fit-model", a.fit_model, "Which fit of --rheology (default: recommended)");
  cmd->add_option("--model", a.model,
                  "newtonian, bingham, herschel-bulkley, hbp or bi-viscosity (default: scene's)");
  cmd->add_option("--tau-y-Pa", a.tau_y_Pa, "Yield stress [Pa]");
  cmd->add_option("--mu-p-Pas", a.mu_p_Pas, "Plastic viscosity [Pa·s]");
  cmd->add_option("--K-Pasn", a.K_Pasn, "Consistency K [Pa·s^n]");
  cmd->add_option("--n", a.n, "Flow index n");
  cmd->add_option("--m-s", a.m_s, "Papanastasiou m [s]");
  cmd->add_option("--mu-max-Pas", a.mu_max_Pas, "Bi-viscosity plateau [Pa·s]");
  cmd->add_option("--density-kgm3", a.density_kgm3, "Density [kg/m³]")->check(positive_number());
  cmd->add_option("--dp-m", a.dp_m, "Particle spacing [m] (default: scene's, 0.01)")
      ->check(positive_number());
  cmd->add_option("--smoothing-factor", a.smoothing_factor,
                  "Smoothing length h = F·√3·dp (default: the scene's, 1.0)")
      ->check(positive_number());
  cmd->add_option("--cfl", a.cfl,
                  "Time step dt = CFL·h/(c0 + signal) (default: the scene's, 0.3; above 0.4 the "
                  "run warns: 0.5 starts to go unstable)")
      ->check(positive_number());
  cmd->add_option("--t-end-s", a.t_end_s, "End time [s] (default 5)")->check(positive_number());
  cmd->add_option("--lift-speed-ms", a.lift_speed_ms, "Cone lift speed [m/s] (default 0.12)")
      ->check(positive_number());
  cmd->add_option("--plate", a.plate,
                  "Base plate: no-slip (the scene's default, a damp plate holding the paste's "
                  "foot) or slip (the paste slides on it)")
      ->check(CLI::IsMember({"no-slip", "slip"}));
  add_rest_rule_options(cmd, a.rest_speed_ms, a.rest_hold_s);
  cmd->add_flag("--to-arrest", a.to_arrest,
                "Judge the run at arrest, as the slump correlations do: on to 40 s (or --t-end-s) "
                "without the rest rule, reporting the extrapolation to arrest");
  cmd->add_option("--max-wall-s", a.max_wall_s,
                  "End each run after this much wall time [s] and report it (0: no limit)")
      ->check(non_negative_number());
  cmd->add_option("--backend", a.backend,
                  "auto, cpu, cuda, or cpu-float (the CPU in the GPU's float)")
      ->check(CLI::IsMember({"auto", "cpu", "cuda", "cpu-float"}))
      ->capture_default_str();
  cmd->add_option("--out", a.out_dir, "Folder for slump_timeseries.csv and VTK frames");
  cmd->add_option("--vtk-every-s", a.vtk_every_s, "Seconds between VTK frames (with --out)")
      ->check(positive_number());
  cmd->add_option("--json", a.json_out, "Write the result as JSON (atomically)");
  cmd->add_flag("-q,--quiet", a.quiet, "Only the summary");
  cmd->add_flag("--profile", a.profile,
                "Time each phase of the step and print the breakdown (synchronises the GPU)");
}

}  // namespace

void add_slump_command(CLI::App& app, SlumpArgs& a, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand("simulate-slump",
                                     "Virtual slump test on the Abrams cone (slump and spread)");
  add_slump_options(cmd, a);
  cmd->callback([&run, &a] { run = [&a] { return run_slump(a); }; });
}

void add_study_command(CLI::App& app, StudyArgs& a, std::function<int()>& run) {
  CLI::App* study =
      app.add_subcommand("study", "What accuracy costs: resolution and regularisation sweeps");
  CLI::App* cmd = study->add_subcommand(
      "slump",
      "The slump over resolutions (--dp-list-m), plateau ratios (--plateau-ratios) and "
      "smoothing lengths (--smoothing-factors)");
  add_slump_options(cmd, a.slump);
  cmd->add_option("--dp-list-m", a.dps, "Particle spacings [m], comma separated")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--plateau-ratios", a.plateau_ratios,
                  "Regularisation sweep at the finest dp: plateau viscosity / mu_p, comma "
                  "separated (bi-viscosity and HBP)")
      ->delimiter(',')
      ->check(number_above(1));
  cmd->add_option("--smoothing-factors", a.smoothing_factors,
                  "Smoothing sweep at the finest dp: F in h = F·√3·dp, comma separated (the "
                  "slump follows h: docs/benchmarks.md)")
      ->delimiter(',')
      ->check(positive_number());
  study->require_subcommand(1);
  cmd->callback([&run, &a] { run = [&a] { return run_study_slump(a); }; });
}

// The scene of a slump run: the built-in or given scene with the command line's rheology,
// density, resolution and lift applied and validated; `note` says where the law came from.
solver::Scene prepare_slump(const SlumpArgs& a, std::string* note_out) {
  solver::Scene scene =
      a.scene.empty() ? virtual_rheometer::slump_scene() : solver::load_scene(a.scene);
  auto& law = scene.material.law;
  std::string& note = *note_out;
  note = a.scene.empty() ? "the built-in scene's law" : "the scene's law";
  if (!a.rheology_json.empty()) law = law_from_fit(a.rheology_json, a.fit_model, &note);
  if (!a.model.empty()) {
    const auto kind = analytic::model_kind_from_string(a.model);
    if (!kind) throw InputError(fmt::format("--model: unknown model '{}'", a.model));
    law.kind = *kind;
    note = fmt::format("--model {}", a.model);
  }
  set_given_parameters(&law, a);
  const double end_time_s =
      a.t_end_s.value_or(a.to_arrest ? virtual_rheometer::kArrestEndTime_s : scene.end_time_s);
  // A plateau that is a default rather than the user's data is raised to hold τy over the run:
  // regularise()'s, the built-in scene's 4e5 Pa·s (the default rule's for its own paste, holding
  // its 400 Pa) and a fit's μ_max or m (chosen for a 1 % torque error at the rheometer's slowest
  // plateau, not for a paste at rest: E1's bi-viscosity and HBP fits would let it creep 8 and 10 mm
  // over 5 s). A scene file's plateau is data and stays as written (the run warns when it is too
  // weak).
  const bool default_plateau = regularise(&law, a, &note);
  if (default_plateau || a.scene.empty() || !a.rheology_json.empty()) {
    hold_yield_stress(&law, a, end_time_s, &note);
  }
  analytic::validate(law);
  if (a.density_kgm3) scene.material.density_kgm3 = *a.density_kgm3;
  if (a.dp_m) scene.particle_spacing_m = *a.dp_m;
  if (a.smoothing_factor) scene.smoothing_factor = *a.smoothing_factor;
  if (a.cfl) scene.cfl = *a.cfl;
  scene.end_time_s = end_time_s;
  if (a.lift_speed_ms) virtual_rheometer::set_lift_speed(scene, *a.lift_speed_ms);
  if (!a.plate.empty()) virtual_rheometer::set_plate_slip(scene, a.plate == "slip");
  solver::validate(scene);
  return scene;
}

int run_slump(const SlumpArgs& a) {
  std::string note;
  solver::Scene scene = prepare_slump(a, &note);
  auto& law = scene.material.law;
  virtual_rheometer::SlumpSettings settings;
  settings.out_dir = a.out_dir;
  settings.vtk_every_s = a.vtk_every_s;
  settings.progress = !a.quiet;
  settings.profile = a.profile;
  settings.rest_speed_ms = a.rest_speed_ms;
  settings.rest_hold_s = rest_hold_s(a);
  settings.max_wall_s = a.max_wall_s;
  const solver::Backend backend = solver::choose_backend(a.backend);
  int count = 0;
  const auto params = analytic::named_parameters(law, &count);
  json params_json = json::object();
  std::string params_text;
  for (int k = 0; k < count; ++k) {
    params_json[std::string(params[k].key)] = params[k].value;
    params_text += fmt::format(" {} = {:.4g}", params[k].key, params[k].value);
  }
  if (!a.quiet) {
    fmt::print("concal simulate-slump: {} ({}),{}; density {:.4g} kg/m³, dp = {:.4g} m\n",
               analytic::to_string(law.kind), note, params_text, scene.material.density_kgm3,
               scene.particle_spacing_m);
  }
  const auto r = virtual_rheometer::run_slump(scene, backend, settings);
  // Still changing? At rest, the change while at rest; the last second then may hold the flow.
  const std::string change =
      r.stopped ? fmt::format(
                      "while at rest: slump {:+.2f} mm, spread {:+.2f} mm (the last "
                      "second, flow included: {:+.2f} / {:+.2f} mm)",
                      r.at_rest_slump_change_mm, r.at_rest_spread_change_mm,
                      r.last_second_slump_change_mm, r.last_second_spread_change_mm)
                : fmt::format("last second: slump {:+.2f} mm, spread {:+.2f} mm",
                              r.last_second_slump_change_mm, r.last_second_spread_change_mm);
  fmt::print(
      "{}: slump {:.1f} mm, spread {:.1f} mm (x {:.1f}, y {:.1f}; area-equivalent {:.1f}) at t "
      "= {:.3g} s\n  {}\n  {}\n  {} particles, {} steps, {:.1f} s wall on {}; viscosity {}\n",
      r.failed ? "STOPPED" : "done", r.final.slump_mm, r.final.spread_mm, r.final.spread_x_mm,
      r.final.spread_y_mm, r.final.spread_area_mm, r.final_time_s, r.stop_reason, change,
      r.particles, r.steps, r.wall_s, r.backend, r.viscosity_integration);
  if (r.arrest_slump_mm.valid) {
    // Matson & Hogg 2007: a yield-stress paste reaches its arrested shape only as 1/tⁿ.
    fmt::print(
        "  still moving: extrapolated to arrest (1/t^n from t = {:.3g} s, a lower estimate) slump "
        "≥ {:.1f} mm{}\n",
        r.arrest_slump_mm.window_start_s, r.arrest_slump_mm.arrested,
        r.arrest_spread_mm.valid ? fmt::format(", spread ≥ {:.1f} mm", r.arrest_spread_mm.arrested)
                                 : std::string());
  }
  // The theory beside the simulation (validation-references.md §11–13): the correlation band for
  // this τy and ρ, and the Roussel–Coussot pancake spread (meaningful for slumps above ~200 mm).
  // The correlations were fitted to the Abrams cone only; the pancake holds for any mould's
  // volume. A scene with another mould (a mini-cone, a cylinder) gets the pancake alone.
  const double density = scene.material.density_kgm3, tau_y = analytic::yield_stress_Pa(law);
  const bool abrams = virtual_rheometer::paste_is_abrams_cone(scene);
  const double volume_m3 = virtual_rheometer::paste_volume_m3(scene);
  const analytic::SlumpBand band = analytic::slump_correlation_band(tau_y, density);
  const double pancake_mm = analytic::pancake_spread_mm(tau_y, density, volume_m3);
  if (abrams) {
    fmt::print(
        "  theory at tau_y = {:.4g} Pa: slump {:.0f}–{:.0f} mm (Hu–de Larrard {:.0f} ± its 195 "
        "Pa, Roussel 2006 {:.0f}{})",
        tau_y, band.low_mm, band.high_mm, analytic::hu_de_larrard_slump_mm(tau_y, density),
        analytic::roussel_2006_slump_mm(tau_y, density),
        band.in_range ? "" : "; outside their range");
  } else {
    fmt::print(
        "  theory at tau_y = {:.4g} Pa: no slump correlation (they hold for the Abrams cone, 100/"
        "200/300 mm; this paste is {:.3g} L of another shape)",
        tau_y, 1e3 * volume_m3);
  }
  if (tau_y > 0) {
    fmt::print(", Roussel–Coussot spread {:.0f} mm{}", pancake_mm,
               r.final.slump_mm > 200 ? "" : " (spread regime only: slump > 200 mm)");
  }
  fmt::print("\n");
  if (r.picard_iterations > 0) {
    fmt::print("  implicit viscosity: {:.1f} Picard and {:.1f} CG iterations per step\n",
               double(r.picard_iterations) / double(std::max(1L, r.steps)),
               double(r.cg_iterations) / double(std::max(1L, r.steps)));
  }
  fmt::print("  base plate: {}\n", virtual_rheometer::plate_condition(scene));
  for (const auto& e : r.events) fmt::print("  {}\n", e);
  if (r.leaked_through_plate) fmt::print("  WARNING: paste went through the base plate\n");
  if (r.paste_lost > 0) {
    fmt::print("  {} paste particles left the domain (ran off the plate)\n", r.paste_lost);
  }
  if (a.profile) {
    fmt::print("  time per phase [s]:");
    for (const auto& [phase, seconds] : r.phase_seconds) fmt::print(" | {} {:.3g}", phase, seconds);
    fmt::print("\n");
  }
  if (!a.json_out.empty()) {
    json series = json::array();
    for (const auto& s : r.series) {
      series.push_back({{"time_s", s.time_s},
                        {"slump_mm", s.slump_mm},
                        {"spread_mm", s.spread_mm},
                        {"spread_x_mm", s.spread_x_mm},
                        {"spread_y_mm", s.spread_y_mm},
                        {"spread_area_mm", s.spread_area_mm},
                        {"max_speed_ms", s.max_speed_ms},
                        {"steps", s.steps},
                        {"picard_iterations", s.picard_iterations},
                        {"cg_iterations", s.cg_iterations},
                        {"plate_load_N", s.plate_load_N},
                        {"cone_force_z_N", s.cone_force_z_N},
                        {"cone_face_normal_N", s.cone_face_normal_N},
                        {"cone_face_drag_N", s.cone_face_drag_N}});
    }
    json out = slump_result_json(r);
    out.update({{"density_kgm3", scene.material.density_kgm3},
                {"model", analytic::to_string(law.kind)},
                {"model_source", note},
                {"params", params_json},
                {"viscosity_integration", r.viscosity_integration},
                {"plate", virtual_rheometer::plate_condition(scene)},
                {"to_arrest", a.to_arrest},
                {"rest_speed_ms", a.rest_speed_ms},
                {"rest_hold_s", a.to_arrest ? json() : json(a.rest_hold_s)},
                {"theory",
                 {{"abrams_cone", abrams},
                  {"paste_volume_m3", volume_m3},
                  {"hu_de_larrard_slump_mm",
                   abrams ? json(analytic::hu_de_larrard_slump_mm(tau_y, density)) : json()},
                  {"roussel_2006_slump_mm",
                   abrams ? json(analytic::roussel_2006_slump_mm(tau_y, density)) : json()},
                  {"band_low_mm", abrams ? json(band.low_mm) : json()},
                  {"band_high_mm", abrams ? json(band.high_mm) : json()},
                  {"correlations_in_range", abrams && band.in_range},
                  {"roussel_coussot_spread_mm", pancake_mm}}},
                {"stages", r.stages},
                {"events", r.events},
                {"timeseries", series}});
    solver::write_file_atomically(a.json_out, out.dump(2) + "\n");
  }
  if (r.failed) {
    fmt::print(stderr, "concal: error: the run stopped: {}\n", r.failure);
    return 2;
  }
  return 0;
}

}  // namespace concal::cli

namespace concal::cli {

int run_study_slump(const StudyArgs& args) {
  std::string note;
  const solver::Backend backend = solver::choose_backend(args.slump.backend);
  struct Row {
    double dp_m, ratio, smoothing_factor, h_m;
    virtual_rheometer::SlumpResult r;
  };
  std::vector<Row> rows;
  virtual_rheometer::SlumpSettings settings;
  settings.rest_speed_ms = args.slump.rest_speed_ms;
  settings.rest_hold_s = rest_hold_s(args.slump);
  settings.max_wall_s = args.slump.max_wall_s;
  // ratio, smoothing: 0 keeps the scene's (or the command line's) value.
  auto run_one = [&](double dp, double ratio, double smoothing) {
    SlumpArgs a = args.slump;
    a.dp_m = dp;
    if (smoothing > 0) a.smoothing_factor = smoothing;
    solver::Scene scene = prepare_slump(a, &note);
    auto& law = scene.material.law;
    if (ratio > 0) {
      if (law.kind == analytic::ModelKind::bi_viscosity) law.mu_max_Pas = ratio * law.mu;
      if (law.kind == analytic::ModelKind::hbp && law.tau_y_Pa > 0) {
        law.m_s = ratio * law.mu / law.tau_y_Pa;
      }
      analytic::validate(law);  // a plateau below μp is no regularisation
    }
    const double plateau = analytic::apparent_viscosity(law, 0.0) / law.mu;
    rows.push_back({dp, plateau, scene.smoothing_factor, scene.smoothing_length_m(),
                    virtual_rheometer::run_slump(scene, backend, settings)});
    const auto& r = rows.back().r;
    fmt::print(
        "  dp {:.4g} m, plateau {:.3g} mu_p, h {:.3g} m: slump {:.1f} mm, spread {:.1f} mm, {} "
        "particles, {} steps, {:.1f} s ({})\n",
        dp, plateau, rows.back().h_m, r.final.slump_mm, r.final.spread_mm, r.particles, r.steps,
        r.wall_s,
        r.stopped                                  ? "at rest"
        : r.failed                                 ? "FAILED"
        : r.stop_reason.rfind("wall-time", 0) == 0 ? "wall-time limit"
                                                   : "end time");
  };
  std::vector<double> dps = args.dps;
  if (dps.empty()) throw InputError("--dp-list-m: give at least one particle spacing");
  for (double dp : dps) {
    if (!(dp > 0)) throw InputError(fmt::format("--dp-list-m: spacing {} must be > 0", dp));
  }
  std::sort(dps.begin(), dps.end(), std::greater<>());
  for (double dp : dps) run_one(dp, 0, 0);
  for (double ratio : args.plateau_ratios) run_one(dps.back(), ratio, 0);
  for (double smoothing : args.smoothing_factors) run_one(dps.back(), 0, smoothing);
  const auto& finest = rows[dps.size() - 1].r.final;
  fmt::print("\n{}; backend {}\n", note, rows.front().r.backend);
  fmt::print("{:>8} {:>10} {:>6} {:>10} {:>8} {:>9} {:>10} {:>10} {:>10} {:>11} {:>11} {:>8}\n",
             "dp [m]", "plateau", "F", "particles", "steps", "wall [s]", "slump [mm]", "spread[mm]",
             "area [mm]", "d slump", "d area", "at rest");
  for (const auto& row : rows) {
    const auto& m = row.r.final;
    fmt::print(
        "{:>8.4g} {:>10.3g} {:>6.3g} {:>10} {:>8} {:>9.1f} {:>10.1f} {:>10.1f} {:>10.1f} "
        "{:>+11.1f} {:>+11.1f} {:>8}\n",
        row.dp_m, row.ratio, row.smoothing_factor, row.r.particles, row.r.steps, row.r.wall_s,
        m.slump_mm, m.spread_mm, m.spread_area_mm, m.slump_mm - finest.slump_mm,
        m.spread_area_mm - finest.spread_area_mm, row.r.stopped ? "yes" : "no");
  }
  fmt::print(
      "(spread: mean of two orthogonal diameters; area: the area-equivalent diameter, which a "
      "lopsided or fingered spread does not inflate; d: difference from the finest resolution at "
      "the default plateau and smoothing; F: h = F·√3·dp)\n");
  if (!args.slump.json_out.empty()) {
    json out = json::array();
    for (const auto& row : rows) {
      out.push_back({{"dp_m", row.dp_m},
                     {"plateau_over_mu_p", row.ratio},
                     {"smoothing_factor", row.smoothing_factor},
                     {"smoothing_length_m", row.h_m},
                     {"particles", row.r.particles},
                     {"steps", row.r.steps},
                     {"wall_s", row.r.wall_s},
                     {"slump_mm", row.r.final.slump_mm},
                     {"spread_mm", row.r.final.spread_mm},
                     {"spread_area_mm", row.r.final.spread_area_mm},
                     {"stopped", row.r.stopped},
                     {"final_time_s", row.r.final_time_s},
                     {"backend", row.r.backend}});
    }
    solver::write_file_atomically(args.slump.json_out,
                                  json{{"model_source", note}, {"runs", out}}.dump(2) + "\n");
  }
  return 0;
}

}  // namespace concal::cli
