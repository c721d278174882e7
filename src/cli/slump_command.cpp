// `concal simulate-slump`: the virtual slump test from fitted or given rheology.
#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "concal/analytic/errors.hpp"
#include "concal/solver/device.hpp"
#include "concal/solver/files.hpp"
#include "concal/virtual_rheometer/slump.hpp"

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
    for (const auto& [key, value] : f.at("params").items()) {
      analytic::set_parameter(law, key, value.get<double>());
    }
    *note = fmt::format("{} from {} ({})", model, path,
                        wanted.empty() ? "its recommended model" : "--fit-model");
    return law;
  }
  throw InputError(fmt::format("{}: no fit of model '{}'", path, model));
}

// Ideal yield-stress laws have an unbounded viscosity at rest; the solver needs a plateau. Bingham
// goes through the seed's bi-viscosity, Herschel–Bulkley through Papanastasiou (HBP), both with a
// plateau of 1e4 × the plastic viscosity unless --mu-max-Pas / --m-s say otherwise.
void regularise(analytic::RheologyLaw<double>* law, const SlumpArgs& a, std::string* note) {
  using analytic::ModelKind;
  constexpr double kPlateauRatio = 1e4;
  if (law->kind == ModelKind::bingham) {
    law->kind = ModelKind::bi_viscosity;
    law->mu_max_Pas = a.mu_max_Pas.value_or(kPlateauRatio * law->mu);
    *note += fmt::format("; Bingham simulated as bi-viscosity with mu_max = {:.4g} Pa·s",
                         law->mu_max_Pas);
  } else if (law->kind == ModelKind::herschel_bulkley) {
    law->kind = ModelKind::hbp;
    law->m_s = a.m_s.value_or(law->tau_y_Pa > 0 ? kPlateauRatio * law->mu / law->tau_y_Pa : 0.0);
    *note += fmt::format("; Herschel-Bulkley simulated as HBP (Papanastasiou) with m = {:.4g} s",
                         law->m_s);
  } else if (law->kind == ModelKind::modified_bingham) {
    throw InputError(
        "modified Bingham has no regularised form in the solver; simulate the Herschel-Bulkley or "
        "Bingham fit (--fit-model)");
  }
}

}  // namespace

void add_slump_command(CLI::App& app, SlumpArgs& a, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand("simulate-slump",
                                     "Virtual slump test on the Abrams cone (slump and spread)");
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
  cmd->add_option("--density-kgm3", a.density_kgm3, "Density [kg/m³]");
  cmd->add_option("--dp-m", a.dp_m, "Particle spacing [m] (default: scene's, 0.01)");
  cmd->add_option("--t-end-s", a.t_end_s, "End time [s] (default 5)");
  cmd->add_option("--lift-speed-ms", a.lift_speed_ms, "Cone lift speed [m/s] (default 0.12)");
  cmd->add_option("--rest-speed-ms", a.rest_speed_ms, "At rest below this speed [m/s]")
      ->capture_default_str();
  cmd->add_option("--rest-hold-s", a.rest_hold_s, "... for this long [s]")->capture_default_str();
  cmd->add_option("--backend", a.backend, "auto, cpu or cuda")
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}))
      ->capture_default_str();
  cmd->add_option("--out", a.out_dir, "Folder for slump_timeseries.csv and VTK frames");
  cmd->add_option("--vtk-every-s", a.vtk_every_s, "Seconds between VTK frames (with --out)");
  cmd->add_option("--json", a.json_out, "Write the result as JSON (atomically)");
  cmd->add_flag("-q,--quiet", a.quiet, "Only the summary");
  cmd->callback([&run, &a] { run = [&a] { return run_slump(a); }; });
}

int run_slump(const SlumpArgs& a) {
  solver::Scene scene =
      a.scene.empty() ? virtual_rheometer::slump_scene() : solver::load_scene(a.scene);
  auto& law = scene.material.law;
  std::string note = a.scene.empty() ? "the built-in scene's law" : "the scene's law";
  if (!a.rheology_json.empty()) law = law_from_fit(a.rheology_json, a.fit_model, &note);
  if (!a.model.empty()) {
    const auto kind = analytic::model_kind_from_string(a.model);
    if (!kind) throw InputError(fmt::format("--model: unknown model '{}'", a.model));
    law.kind = *kind;
    note = fmt::format("--model {}", a.model);
  }
  const std::pair<const char*, const std::optional<double>*> given[] = {
      {"tau_y_Pa", &a.tau_y_Pa},
      {"K_Pasn", &a.K_Pasn},
      {"n", &a.n},
      {"m_s", &a.m_s},
      {"mu_max_Pas", &a.mu_max_Pas}};
  if (a.mu_p_Pas) {
    analytic::set_parameter(law, law.kind == analytic::ModelKind::newtonian ? "mu_Pas" : "mu_p_Pas",
                            *a.mu_p_Pas);
  }
  regularise(&law, a, &note);
  for (const auto& [key, value] : given) {
    if (*value) analytic::set_parameter(law, key, **value);
  }
  analytic::validate(law);
  if (a.density_kgm3) scene.material.density_kgm3 = *a.density_kgm3;
  if (a.dp_m) scene.particle_spacing_m = *a.dp_m;
  if (a.t_end_s) scene.end_time_s = *a.t_end_s;
  if (a.lift_speed_ms) {
    for (auto& w : scene.walls) {
      if (w.remove_when_clear && w.motion.kind == solver::MotionKind::translate) {
        w.motion.velocity_ms = {0, 0, *a.lift_speed_ms};
      }
    }
  }
  solver::validate(scene);
  virtual_rheometer::SlumpSettings settings;
  settings.out_dir = a.out_dir;
  settings.vtk_every_s = a.vtk_every_s;
  settings.progress = !a.quiet;
  settings.rest_speed_ms = a.rest_speed_ms;
  settings.rest_hold_s = a.rest_hold_s;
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
  fmt::print(
      "{}: slump {:.1f} mm, spread {:.1f} mm (x {:.1f}, y {:.1f}; area-equivalent {:.1f}) at t "
      "= {:.3g} s\n  {}\n  last second: slump {:+.2f} mm, spread {:+.2f} mm\n  {} particles, "
      "{} steps, {:.1f} s wall on {}; viscosity {}\n",
      r.failed ? "STOPPED" : "done", r.final.slump_mm, r.final.spread_mm, r.final.spread_x_mm,
      r.final.spread_y_mm, r.final.spread_area_mm, r.final_time_s, r.stop_reason,
      r.last_second_slump_change_mm, r.last_second_spread_change_mm, r.particles, r.steps, r.wall_s,
      r.backend, r.viscosity_integration);
  for (const auto& e : r.events) fmt::print("  {}\n", e);
  if (!a.json_out.empty()) {
    json series = json::array();
    for (const auto& s : r.series) {
      series.push_back({{"time_s", s.time_s},
                        {"slump_mm", s.slump_mm},
                        {"spread_mm", s.spread_mm},
                        {"spread_x_mm", s.spread_x_mm},
                        {"spread_y_mm", s.spread_y_mm},
                        {"spread_area_mm", s.spread_area_mm},
                        {"max_speed_ms", s.max_speed_ms}});
    }
    const json out = {{"slump_mm", r.final.slump_mm},
                      {"spread_mm", r.final.spread_mm},
                      {"spread_x_mm", r.final.spread_x_mm},
                      {"spread_y_mm", r.final.spread_y_mm},
                      {"spread_area_mm", r.final.spread_area_mm},
                      {"stopped", r.stopped},
                      {"stop_reason", r.stop_reason},
                      {"final_time_s", r.final_time_s},
                      {"cone_clear_s", r.cone_clear_s},
                      {"last_second_slump_change_mm", r.last_second_slump_change_mm},
                      {"last_second_spread_change_mm", r.last_second_spread_change_mm},
                      {"steps", r.steps},
                      {"wall_s", r.wall_s},
                      {"particles", r.particles},
                      {"dp_m", r.dp_m},
                      {"density_kgm3", scene.material.density_kgm3},
                      {"backend", r.backend},
                      {"model", analytic::to_string(law.kind)},
                      {"model_source", note},
                      {"params", params_json},
                      {"viscosity_integration", r.viscosity_integration},
                      {"stages", r.stages},
                      {"events", r.events},
                      {"failed", r.failed},
                      {"failure", r.failure},
                      {"timeseries", series}};
    solver::write_file_atomically(a.json_out, out.dump(2) + "\n");
  }
  if (r.failed) {
    fmt::print(stderr, "concal: error: the run stopped: {}\n", r.failure);
    return 2;
  }
  return 0;
}

}  // namespace concal::cli
