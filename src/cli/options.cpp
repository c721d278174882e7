#include "options.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>

#include "concal/analytic/errors.hpp"
#include "concal/fit/fit_result.hpp"
#include "concal/fit/vane_geometry_file.hpp"

namespace concal::cli {

namespace {

CLI::Validator number_check(std::function<bool(double)> ok, const std::string& rule) {
  return CLI::Validator(
      [ok, rule](std::string& text) -> std::string {
        double value = 0;
        if (!CLI::detail::lexical_cast(text, value)) return "'" + text + "' is not a number";
        return std::isfinite(value) && ok(value) ? "" : text + " must be " + rule;
      },
      rule);
}

}  // namespace

std::optional<std::string> non_finite_number(const CLI::App& app) {
  for (const CLI::Option* option : app.get_options()) {
    for (const std::string& text : option->results()) {
      char* end = nullptr;
      const double value = std::strtod(text.c_str(), &end);
      if (!text.empty() && end == text.c_str() + text.size() && !std::isfinite(value)) {
        return fmt::format("{} {}", option->get_name(), text);
      }
    }
  }
  for (const CLI::App* sub : app.get_subcommands()) {
    if (auto bad = non_finite_number(*sub)) return bad;
  }
  return std::nullopt;
}

void check_paths(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs,
                 const std::vector<NamedPath>& output_folders) {
  namespace fs = std::filesystem;
  // The same file however it is spelt (./a.csv, a.csv, a link to it).
  const auto same = [](const std::string& a, const std::string& b) {
    std::error_code ec;
    return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
  };
  for (std::size_t k = 0; k < outputs.size(); ++k) {
    const auto& out = outputs[k];
    if (out.path.empty()) continue;
    for (const auto& in : inputs) {
      if (!in.path.empty() && same(in.path, out.path)) {
        throw InputError(fmt::format(
            "{} {} is also the input ({}): it would be overwritten; write the output elsewhere",
            out.option, out.path, in.option));
      }
    }
    for (std::size_t j = 0; j < k; ++j) {
      if (!outputs[j].path.empty() && same(outputs[j].path, out.path)) {
        throw InputError(fmt::format("{} and {} name the same file ({}): give each its own",
                                     outputs[j].option, out.option, out.path));
      }
    }
    if (fs::is_directory(out.path)) {
      throw InputError(fmt::format("{} {}: is a folder; give a file name", out.option, out.path));
    }
    const fs::path folder = fs::path(out.path).parent_path();
    // A file inside an output folder the command creates is fine.
    const bool created = std::any_of(
        output_folders.begin(), output_folders.end(),
        [&](const NamedPath& dir) { return !dir.path.empty() && same(dir.path, folder.string()); });
    if (!folder.empty() && !created && !fs::is_directory(folder)) {
      throw InputError(fmt::format("{} {}: the folder {} does not exist; create it first",
                                   out.option, out.path, folder.string()));
    }
  }
  for (const auto& dir : output_folders) {
    if (!dir.path.empty() && fs::exists(dir.path) && !fs::is_directory(dir.path)) {
      throw InputError(fmt::format("{} {}: is a file, not a folder; give a folder for the outputs",
                                   dir.option, dir.path));
    }
  }
}

CLI::Validator positive_number() {
  return number_above(0);
}

CLI::Validator non_negative_number() {
  return number_check([](double v) { return v >= 0; }, ">= 0");
}

CLI::Validator number_above(double bound) {
  return number_check([bound](double v) { return v > bound; }, fmt::format("> {}", bound));
}

void add_rest_rule_options(CLI::App* cmd, double& rest_speed_ms, double& rest_hold_s) {
  cmd->add_option("--rest-speed-ms", rest_speed_ms, "At rest below this speed [m/s]")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--rest-hold-s", rest_hold_s, "... for this long [s]")
      ->check(non_negative_number())
      ->capture_default_str();
}

void add_aggregate_options(CLI::App* cmd, virtual_rheometer::AggregateChoice& choice,
                           const std::string& region) {
  CLI::Option* file = cmd->add_option("--aggregates", choice.grading_file,
                                      "Coarse aggregate from this grading file (sieves and % "
                                      "passing; data/aggregates/), placed at random in " +
                                          region + " (docs/dem.md)")
                          ->check(CLI::ExistingFile);
  cmd->add_option("--aggregate-fraction", choice.volume_fraction,
                  "With --aggregates: its volume fraction of " + region + " (default 0.4)")
      ->check(CLI::Range(0.01, 0.7))
      ->needs(file);
  cmd->add_option("--aggregate-seed", choice.seed,
                  "With --aggregates: the placement's random seed (default 1)")
      ->needs(file);
}

void read_aggregate_choice(virtual_rheometer::AggregateChoice* choice) {
  if (!choice->grading_file.empty()) {
    choice->grading = virtual_rheometer::read_grading(choice->grading_file);
  }
}

std::string option_name(const std::string& key) {
  std::string option = "--" + key;
  std::replace(option.begin(), option.end(), '_', '-');
  return option;
}

void add_law_options(CLI::App* cmd, LawArgs& a) {
  cmd->add_option("--rheology", a.rheology_json, "A `concal fit --json` result to simulate")
      ->check(CLI::ExistingFile);
  cmd->add_option("--fit-model", a.fit_model, "Which fit of --rheology (default: recommended)");
  cmd->add_option("--model", a.model,
                  "newtonian, bingham, herschel-bulkley, hbp or bi-viscosity (default: scene's)");
  cmd->add_option("--tau-y-Pa", a.inputs.tau_y_Pa, "Yield stress [Pa]");
  cmd->add_option("--mu-p-Pas", a.inputs.mu_p_Pas, "Plastic viscosity [Pa·s]");
  cmd->add_option("--K-Pasn", a.inputs.K_Pasn, "Consistency K [Pa·s^n]");
  cmd->add_option("--n", a.inputs.n, "Flow index n");
  cmd->add_option("--m-s", a.inputs.m_s, "Papanastasiou m [s]");
  cmd->add_option("--mu-max-Pas", a.inputs.mu_max_Pas, "Bi-viscosity plateau [Pa·s]");
  cmd->add_option("--density-kgm3", a.density_kgm3, "Density [kg/m³]")->check(positive_number());
}

ResolvedLaw resolve_law(const LawArgs& a) {
  ResolvedLaw out;
  out.model = a.model;
  out.inputs = a.inputs;
  out.inputs.name = option_name;
  out.density_kgm3 = a.density_kgm3;
  if (!a.rheology_json.empty()) {
    const fit::FittedLaw fitted = fit::read_fitted_law(a.rheology_json, a.fit_model);
    out.law = fitted.law;
    out.source = fitted.source;
  }
  return out;
}

void add_geometry_options(CLI::App& app, GeometryArgs& args) {
  app.add_option("--geometry", args.file, "Vane geometry file (TOML, keys as the options below)")
      ->check(CLI::ExistingFile);
  app.add_option("--vane-diameter-m", args.vane_diameter_m, "Vane diameter D [m] (seed: 0.127)");
  app.add_option("--vane-height-m", args.vane_height_m, "Vane height h [m] (seed: 0.127)");
  app.add_option("--depth-below-m", args.depth_below_m,
                 "Material depth below the vane z1 [m] (seed: 0.114)");
  app.add_option("--depth-above-m", args.depth_above_m,
                 "Material depth above the vane z2 [m] (seed: 0.114)");
  app.add_option("--container-diameter-m", args.container_diameter_m,
                 "Container diameter Dt [m] (seed: 0.38)");
}

analytic::VaneGeometry resolve_geometry(const GeometryArgs& args) {
  analytic::VaneGeometry g = analytic::seed_vane_geometry();
  if (!args.file.empty()) g = fit::read_vane_geometry(args.file);
  if (args.vane_diameter_m) g.vane_diameter_m = *args.vane_diameter_m;
  if (args.vane_height_m) g.vane_height_m = *args.vane_height_m;
  if (args.depth_below_m) g.depth_below_m = *args.depth_below_m;
  if (args.depth_above_m) g.depth_above_m = *args.depth_above_m;
  if (args.container_diameter_m) g.container_diameter_m = *args.container_diameter_m;
  analytic::validate(g);
  return g;
}

void add_filter_options(CLI::App& app, FilterArgs& args) {
  fit::FilterOptions& o = args.options;
  app.add_option("--window-s", o.window_s, "Seconds kept at the end of each plateau")
      ->capture_default_str();
  app.add_option("--min-plateau-s", o.min_plateau_s,
                 "Shortest constant-speed stretch counted as a plateau [s]")
      ->capture_default_str();
  app.add_option("--settle-s", o.settle_s, "Seconds always skipped at the start of a short plateau")
      ->capture_default_str();
  app.add_option("--speed-tolerance-rps", o.speed_tolerance_rps,
                 "Absolute speed band of a plateau [rev/s]")
      ->capture_default_str();
  app.add_option("--spike-threshold", o.spike_threshold,
                 "Hampel threshold k: reject |T - median| > k*1.4826*MAD")
      ->capture_default_str();
  args.breakdown = "auto";
  app.add_option("--breakdown-s", args.breakdown,
                 "Pre-shear to exclude: seconds from the start of rotation, or 'auto'")
      ->capture_default_str();
}

fit::FilterOptions resolve_filter(const FilterArgs& args) {
  fit::FilterOptions o = args.options;
  if (args.breakdown != "auto") {
    try {
      std::size_t used = 0;
      o.breakdown_s = std::stod(args.breakdown, &used);
      if (used != args.breakdown.size()) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throw InputError(fmt::format("--breakdown-s: '{}' is neither 'auto' nor a number of seconds",
                                   args.breakdown));
    }
  }
  try {
    fit::validate(o);
  } catch (const InvalidParameter& e) {
    throw InputError(e.what());
  }
  return o;
}

}  // namespace concal::cli
