// `concal calibrate`: the law's parameters tuned until the simulated slump (or slump flow and
// T500) matches the measured one. The options map onto a SlumpCalibrationRequest; the search is
// fit::calibrate over virtual_rheometer's slump evaluator.
#include <fmt/format.h>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"
#include "concal/fit/calibration.hpp"
#include "concal/fit/fit_result.hpp"
#include "concal/plot/render.hpp"
#include "concal/solver/device.hpp"
#include "concal/virtual_rheometer/slump_calibration.hpp"
#include "plots.hpp"
#include "report.hpp"

namespace concal::cli {

using nlohmann::json;

namespace {

// "key=value" → (key, value), naming the option in the error.
std::pair<std::string, std::string> split_assignment(const std::string& text, const char* option,
                                                     const char* form) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw InputError(fmt::format("{} {}: expected {}", option, text, form));
  }
  return {text.substr(0, eq), text.substr(eq + 1)};
}

double number(const std::string& text, const std::string& what) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(v)) {
    throw InputError(fmt::format("{}: '{}' is not a number", what, text));
  }
  return v;
}

std::string measures_text(const fit::SimulatedMeasures& m, const fit::CalibrationProblem& p) {
  std::string s;
  for (const auto& q : p.measured) {
    const double v = m.values.at(q.key);
    const bool bound = m.lower_bounds.count(q.key) > 0;
    s += fmt::format("{}{} {}{:.4g}", s.empty() ? "" : ", ", q.key, bound ? "> " : "", v);
  }
  return s;
}

std::string params_text(const std::vector<double>& v, const fit::CalibrationProblem& p) {
  std::string s;
  for (std::size_t k = 0; k < v.size(); ++k) {
    s += fmt::format("{}{} = {:.5g}", k ? ", " : "", p.tuned[k].key, v[k]);
  }
  return s;
}

json measures_json(const fit::SimulatedMeasures& m) {
  json out = json::object();
  for (const auto& [key, value] : m.values) {
    out[key] = m.lower_bounds.count(key) ? json() : json(value);
  }
  for (const auto& key : m.lower_bounds) {
    out[key.substr(0, key.rfind('_')) + "_not_reached_by_s"] = m.values.at(key);
  }
  return out;
}

}  // namespace

void add_calibrate_command(CLI::App& app, CalibrateArgs& a, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Tune the yield stress (and the plastic viscosity) until the simulated slump or slump flow "
      "matches the measured one");
  auto& t = a.request.target;
  auto* slump = cmd->add_option("--slump-mm", t.slump_mm, "Measured slump [mm] (EN 12350-2)");
  auto* spread =
      cmd->add_option("--spread-mm", t.spread_mm,
                      "Measured slump flow [mm]: the mean of two diameters (EN 12350-8)");
  slump->excludes(spread);
  cmd->add_option("--t500-s", t.t500_s,
                  "Measured T500 [s]: from lifting until the spread reaches 500 mm")
      ->needs(spread);
  cmd->add_option("--slump-sd-mm", t.slump_sd_mm, "Standard deviation of the slump [mm]")
      ->capture_default_str();
  cmd->add_option("--spread-sd-mm", t.spread_sd_mm, "Standard deviation of the spread [mm]")
      ->capture_default_str();
  cmd->add_option("--t500-sd-s", t.t500_sd_s, "Standard deviation of T500 [s]")
      ->capture_default_str();
  auto& spec = a.request.base;
  cmd->add_option("--scene", spec.scene_file,
                  "Scene file (default: the built-in data/scenes/slump.toml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--density-kgm3", spec.density_kgm3, "Density [kg/m³] (default: 2300)")
      ->check(positive_number());
  cmd->add_option(
      "--model", spec.model,
      "bingham, herschel-bulkley, hbp or bi-viscosity (default: bingham, or the fit's)");
  cmd->add_option("--params", a.request.params,
                  "Parameters to tune, comma separated (default: tau_y_Pa; with --t500-s also "
                  "mu_p_Pas)")
      ->delimiter(',');
  cmd->add_option("--fix", a.fix, "Fixed parameters: key=value, comma separated (mu_p_Pas=40)")
      ->delimiter(',');
  cmd->add_option("--bounds", a.bounds,
                  "Bounds: key=lower:upper, comma separated (default tau_y_Pa=5:5000, "
                  "mu_p_Pas=1:1000)")
      ->delimiter(',');
  cmd->add_option("--rheology", a.rheology_json,
                  "A `concal fit --json` result: its values are the start (and the fixed ones)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--fit-model", a.fit_model, "Which fit of --rheology (default: recommended)");
  cmd->add_option("--prior-weight", a.request.prior_weight,
                  "> 0: the fit is also a prior, its 95 % intervals weighted by this")
      ->check(non_negative_number());
  cmd->add_option(
         "--algorithm", a.options.algorithm,
         "NLopt algorithm where the secant does not apply: bobyqa, cobyla, sbplx, direct-l")
      ->check(CLI::IsMember({"bobyqa", "cobyla", "sbplx", "direct-l"}))
      ->capture_default_str();
  cmd->add_option("--dp-m", a.dp_m, "Particle spacing of the calibration [m]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--coarse-dp-m", a.coarse_dp_m,
                  "Calibrate at this coarser spacing first, then refine at --dp-m")
      ->check(positive_number());
  cmd->add_option("--t-end-s", a.t_end_s,
                  "End time of each run [s]; the measures are extrapolated to arrest from it")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--plate", a.plate, "Base plate: no-slip (default) or slip")
      ->check(CLI::IsMember({"no-slip", "slip"}));
  cmd->add_option("--backend", a.backend, "auto, cpu, cuda, or cpu-float")
      ->check(CLI::IsMember({"auto", "cpu", "cuda", "cpu-float"}))
      ->capture_default_str();
  cmd->add_option("--batch", a.options.batch,
                  "Simulations run together (GPU streams or CPU threads) where the next points "
                  "are known ahead")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--max-simulations", a.options.max_simulations, "Simulations at most")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--tolerance-sd", a.options.tolerance_sd,
                  "Converged when every measure is within this many of its sd")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--cache", a.options.cache_file,
                  "JSON file of the simulations done: a rerun, a refinement or an interrupted "
                  "calibration reuses them");
  cmd->add_option("--json", a.json_out,
                  "Write the result as JSON (atomically); simulate-slump --rheology reads it");
  cmd->add_option("--out", a.out_dir, "Folder for calibration.json and evaluations.csv");
  cmd->add_option("--plot", a.plot_out,
                  "Draw the misfit and the measures of each simulation (.svg, .png or .pdf)");
  cmd->add_flag("-q,--quiet", a.quiet, "Only the result");
  cmd->callback([&run, &a] { run = [&a] { return run_calibrate(a); }; });
}

int run_calibrate(const CalibrateArgs& a) {
  namespace fs = std::filesystem;
  const auto in_out = [&](const char* name) {
    return a.out_dir.empty() ? std::string() : (fs::path(a.out_dir) / name).string();
  };
  // The cache is read and rewritten: it may not be any other input or output.
  check_paths({{"--scene", a.request.base.scene_file}, {"--rheology", a.rheology_json}},
              {{"--json", a.json_out},
               {"--cache", a.options.cache_file},
               {"--out's calibration.json", in_out("calibration.json")},
               {"--out's evaluations.csv", in_out("evaluations.csv")},
               {"--plot", a.plot_out}},
              {{"--out", a.out_dir}});
  if (!a.plot_out.empty()) plot::check_plot_path("--plot", a.plot_out);
  virtual_rheometer::SlumpCalibrationRequest request = a.request;
  auto& spec = request.base;
  spec.inputs.name = option_name;
  spec.end_time_s = a.t_end_s;
  if (!a.plate.empty()) spec.plate_slip = a.plate == "slip";
  for (const auto& text : a.fix) {
    const auto [key, value] = split_assignment(text, "--fix", "key=value, e.g. mu_p_Pas=40");
    virtual_rheometer::law_input(spec.inputs, key, "--fix") = number(value, "--fix " + key);
  }
  for (const auto& text : a.bounds) {
    const auto [key, range] =
        split_assignment(text, "--bounds", "key=lower:upper, e.g. tau_y_Pa=5:5000");
    const auto colon = range.find(':');
    if (colon == std::string::npos) {
      throw InputError(fmt::format("--bounds {}: expected key=lower:upper", text));
    }
    virtual_rheometer::law_input(spec.inputs, key, "--bounds");
    request.bounds[key] = {number(range.substr(0, colon), "--bounds " + key),
                           number(range.substr(colon + 1), "--bounds " + key)};
  }
  for (const auto& key : request.params) {
    if (virtual_rheometer::law_input(spec.inputs, key, "--params")) {
      throw InputError(fmt::format("--params {} and --fix {}: tune it or fix it", key, key));
    }
  }
  std::string source;
  if (!a.rheology_json.empty()) {
    const fit::FittedLaw fitted = fit::read_fitted_law(a.rheology_json, a.fit_model);
    request.fitted_law = fitted.law;
    request.fitted_ci95 = fitted.ci95;
    source = fitted.source;
  } else if (request.prior_weight > 0) {
    throw InputError("--prior-weight needs the fit it weighs (--rheology FIT.json)");
  }
  if (a.coarse_dp_m && !(*a.coarse_dp_m > a.dp_m)) {
    throw InputError(fmt::format("--coarse-dp-m {} must be coarser (larger) than --dp-m {}",
                                 *a.coarse_dp_m, a.dp_m));
  }
  const virtual_rheometer::SlumpCalibrationPlan plan =
      virtual_rheometer::plan_slump_calibration(request);
  const solver::Backend backend = solver::choose_backend(a.backend);
  std::vector<double> levels;
  if (a.coarse_dp_m) levels.push_back(*a.coarse_dp_m);
  levels.push_back(a.dp_m);
  std::vector<fit::Fidelity> fidelities;
  for (double dp : levels) {
    fidelities.push_back(virtual_rheometer::slump_fidelity(
        plan.base,
        [&] {
          std::vector<std::string> keys;
          for (const auto& t : plan.problem.tuned) keys.push_back(t.key);
          return keys;
        }(),
        dp, backend, a.options.batch));
  }
  // Nothing is written unless the outputs can be: check the folder first.
  if (!a.out_dir.empty()) std::filesystem::create_directories(a.out_dir);
  const auto& theory = plan.theory;
  if (!a.quiet) {
    fmt::print("concal calibrate: {} ({}), fixed", plan.model,
               source.empty() ? "no rheometer fit" : source);
    for (const auto& [key, value] : plan.fixed) fmt::print(" {} = {:.4g}", key, value);
    fmt::print("; backend {}, batch {}\n", solver::to_string(backend), a.options.batch);
    for (const auto& m : plan.problem.measured) {
      fmt::print("  measured {} = {:.4g} ± {:.3g} (sd)\n", m.key, m.value, m.sd);
    }
    for (const auto& t : plan.problem.tuned) {
      fmt::print("  tune {} from {:.4g} within [{:.4g}, {:.4g}]\n", t.key, t.start, t.lower,
                 t.upper);
    }
    for (const auto& p : plan.problem.priors) {
      fmt::print("  prior {} = {:.4g} (ln sd {:.3g})\n", p.key, p.value, p.sd_log);
    }
    for (const auto& note : plan.notes) fmt::print("  note: {}\n", note);
  }
  int count = 0;
  fit::CalibrationResult result;
  try {
    result = fit::calibrate(plan.problem, fidelities, a.options, [&](const fit::Evaluation& e) {
      ++count;
      fmt::print("  [{:2}] {} {}: {} -> {}; misfit {:.3g}; {}\n", count, e.fidelity, e.purpose,
                 params_text(e.params, plan.problem), measures_text(e.measures, plan.problem),
                 e.misfit, e.cached ? "cached" : fmt::format("{:.1f} s", e.measures.wall_s));
      std::fflush(stdout);
    });
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {
    // A simulation that broke down: what ran is in the cache.
    fmt::print(stderr, "concal: error: {}\n", e.what());
    return 2;
  }
  const auto& problem = plan.problem;
  if (result.params.empty()) {
    fmt::print(stderr, "concal: error: {}\n", result.message);
    return 2;
  }
  fmt::print("\n{}: {} after {} simulations ({:.1f} s)\n",
             result.converged ? "converged" : "NOT CONVERGED", result.message, result.simulations,
             result.wall_s);
  for (std::size_t k = 0; k < problem.tuned.size(); ++k) {
    const std::string interval =
        k < result.ci95.size()
            ? fmt::format(" (95 %: {:.4g} – {:.4g})", result.ci95[k][0], result.ci95[k][1])
            : std::string();
    fmt::print("  {} = {:.4g}{}\n", problem.tuned[k].key, result.params[k], interval);
  }
  for (const auto& line : result.identifiability) fmt::print("  {}\n", line);
  if (problem.tuned.size() >= 2 && !result.ci95.empty()) {
    fmt::print("  correlation of {} and {}: {:+.2f}\n", problem.tuned[0].key, problem.tuned[1].key,
               result.correlation);
  }
  fmt::print("  simulated at {}: {}\n", fidelities.back().name,
             measures_text(result.simulated, problem));
  if (theory.tau_y_from_slump_Pa) {
    fmt::print(
        "  theory: tau_y_Pa = {:.4g} from the slump (the mean of Hu–de Larrard and Roussel "
        "2006)\n",
        *theory.tau_y_from_slump_Pa);
  }
  if (theory.tau_y_from_spread_Pa) {
    fmt::print("  theory: tau_y_Pa = {:.4g} from the spread (Roussel–Coussot)\n",
               *theory.tau_y_from_spread_Pa);
  }
  if (theory.mu_p_from_t500_Pas) {
    fmt::print(
        "  theory: mu_p_Pas <= {:.4g} from T500 (Huppert's viscous current; a yield stress "
        "lowers it)\n",
        *theory.mu_p_from_t500_Pas);
  }
  if (result.levels.size() > 1) {
    const auto& coarse = result.levels.front();
    const auto& fine = result.levels.back();
    // What the coarse level saved, taking its own search from theory's start as what the fine
    // level would have needed from there (the two measure the same slump at different spacings).
    const int saved = coarse.simulations - fine.simulations;
    fmt::print(
        "  multi-fidelity: {} simulations at {} from theory's start, then {} at {} from the coarse "
        "optimum; fine runs saved against a fine search from theory (about {} runs): {}\n",
        coarse.simulations, coarse.name, fine.simulations, fine.name, coarse.simulations,
        saved > 0 ? fmt::format("about {}", saved) : std::string("none"));
  }
  for (const auto& note : plan.notes) fmt::print("  note: {}\n", note);
  json params = json::object(), ci95 = json::object(), fixed = json::object();
  for (std::size_t k = 0; k < problem.tuned.size(); ++k) {
    params[problem.tuned[k].key] = result.params[k];
    if (k < result.ci95.size()) ci95[problem.tuned[k].key] = result.ci95[k];
  }
  for (const auto& [key, value] : plan.fixed) fixed[key] = value;
  json measured = json::object();
  for (const auto& m : problem.measured) {
    measured[m.key] = m.value;
    measured[m.key.substr(0, m.key.rfind('_')) + "_sd" + m.key.substr(m.key.rfind('_'))] = m.sd;
  }
  json evaluations = json::array();
  std::string csv = "fidelity,purpose,cached,misfit,wall_s";
  for (const auto& t : problem.tuned) csv += "," + t.key;
  for (const auto& m : problem.measured) csv += "," + m.key;
  csv += "\n";
  for (const auto& e : result.evaluations) {
    json p = json::object();
    for (std::size_t k = 0; k < problem.tuned.size(); ++k) p[problem.tuned[k].key] = e.params[k];
    evaluations.push_back({{"fidelity", e.fidelity},
                           {"purpose", e.purpose},
                           {"params", p},
                           {"simulated", measures_json(e.measures)},
                           {"misfit", e.misfit},
                           {"cached", e.cached},
                           {"wall_s", e.measures.wall_s}});
    csv += fmt::format("{},{},{},{:.6g},{:.3f}", e.fidelity, e.purpose, e.cached, e.misfit,
                       e.measures.wall_s);
    for (double v : e.params) csv += fmt::format(",{:.8g}", v);
    for (const auto& m : problem.measured) {
      csv += e.measures.lower_bounds.count(m.key)
                 ? ","
                 : fmt::format(",{:.6g}", e.measures.values.at(m.key));
    }
    csv += "\n";
  }
  // The law as simulate-slump --rheology reads it back: the fitted model's parameters (tuned and
  // fixed), with the intervals of the tuned ones.
  json law_params = fixed;
  law_params.update(params);
  json out = {
      {"command", command_line()},
      {"concal_version", CONCAL_VERSION},
      {"params", params},
      {"ci95", ci95},
      {"fixed", fixed},
      {"model", plan.model},
      {"measured", measured},
      {"simulated", measures_json(result.simulated)},
      {"misfit", result.misfit},
      {"identifiability", result.identifiability},
      {"notes", plan.notes},
      {"theory",
       {{"tau_y_from_slump_Pa",
         theory.tau_y_from_slump_Pa ? json(*theory.tau_y_from_slump_Pa) : json()},
        {"tau_y_from_spread_Pa",
         theory.tau_y_from_spread_Pa ? json(*theory.tau_y_from_spread_Pa) : json()},
        {"mu_p_from_t500_Pas",
         theory.mu_p_from_t500_Pas ? json(*theory.mu_p_from_t500_Pas) : json()}}},
      {"evaluations", evaluations},
      {"simulations", result.simulations},
      {"converged", result.converged},
      {"message", result.message},
      {"wall_s", result.wall_s},
      {"dp_m", a.dp_m},
      {"coarse_dp_m", a.coarse_dp_m ? json(*a.coarse_dp_m) : json()},
      {"t_end_s", a.t_end_s},
      {"backend", solver::to_string(backend)},
      {"recommended_model", plan.model},
      {"fits", json::array({{{"model", plan.model}, {"params", law_params}, {"ci95", ci95}}})}};
  const std::string text = out.dump(2) + "\n";
  if (!a.json_out.empty()) write_file_atomically(a.json_out, text);
  if (!a.out_dir.empty()) {
    write_file_atomically((std::filesystem::path(a.out_dir) / "calibration.json").string(), text);
    write_file_atomically((std::filesystem::path(a.out_dir) / "evaluations.csv").string(), csv);
  }
  if (!a.plot_out.empty()) {
    plot::render(calibration_figure(result_title(out), out), a.plot_out);
  }
  return result.converged ? 0 : 2;
}

}  // namespace concal::cli
