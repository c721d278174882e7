#include "commands.hpp"

#include <fmt/format.h>
#include <numbers>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"
#include "concal/fit/raw_log.hpp"
#include "concal/plot/render.hpp"
#include "concal/solver/device.hpp"
#include "concal/solver/scene_schema.hpp"
#include "plots.hpp"
#include "report.hpp"

namespace concal::cli {

using nlohmann::json;

namespace {

void print_warnings(const std::vector<std::string>& warnings) {
  for (const auto& w : warnings) fmt::print(stderr, "concal: warning: {}\n", w);
}

// Plateau points from a raw log, or straight from a point table with --points.
struct Points {
  std::vector<fit::PlateauPoint> points;
  std::optional<fit::PlateauPoint> breakdown;
  int transient_samples = 0;
  std::vector<std::string> warnings;
  std::optional<fit::RawLog> log;  // the raw log and what the filter made of it (not --points)
  std::optional<fit::FilterResult> filtered;
};

Points load_points(const std::string& path, bool already_points, const fit::FilterOptions& filter) {
  Points out;
  if (already_points) {
    const fit::RawLog table = fit::read_point_table(path);
    out.warnings = table.warnings;
    for (std::size_t i = 0; i < table.size(); ++i) {
      fit::PlateauPoint p;
      p.speed_rps = table.speed_rps[i];
      p.torque_Nm = table.torque_Nm[i];
      p.samples_kept = 1;
      p.first_line = p.last_line = table.line[i];
      out.points.push_back(p);
    }
    return out;
  }
  out.log = fit::read_raw_log(path);
  out.filtered = fit::filter_plateaus(*out.log, filter);
  out.points = out.filtered->points;
  out.breakdown = out.filtered->breakdown;
  out.transient_samples = out.filtered->transient_samples;
  out.warnings = out.log->warnings;
  out.warnings.insert(out.warnings.end(), out.filtered->warnings.begin(),
                      out.filtered->warnings.end());
  if (out.points.empty()) {
    throw InputError(fmt::format(
        "{}: no speed plateau found (a plateau is at least {} s at a constant speed above {} "
        "rev/s); check the speed column or --min-plateau-s",
        path, filter.min_plateau_s, filter.min_speed_rps));
  }
  return out;
}

fit::FitSetup make_setup(const FitArgs& args) {
  fit::FitSetup setup;
  setup.conversion = *fit::conversion_from_string(args.conversion);
  setup.geometry = resolve_geometry(args.geometry);
  setup.paper_constants = args.paper_constants;
  setup.robust_loss = args.robust;
  setup.hbp_m_s = args.hbp_m_s;
  setup.bi_viscosity_critical_rate_s = args.critical_rate_s;
  if (setup.paper_constants && setup.conversion != fit::Conversion::six_region) {
    throw InputError("--paper-constants applies to the six-region conversion only");
  }
  return setup;
}

std::vector<analytic::ModelKind> requested_models(const std::string& name) {
  if (name == "all") return fit::fittable_models();
  return {*analytic::model_kind_from_string(name)};
}

}  // namespace

void add_fit_command(CLI::App& app, FitArgs& args, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand(
      "fit", "Fit rheology models to a raw vane-rheometer log (time, speed, torque)");
  cmd->add_option("log", args.log, "Raw log CSV (or a point table with --points)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_flag("--points", args.points_only,
                "The input is already plateau points (speed, torque per row): skip filtering");
  cmd->add_option("--model", args.model, "Model to fit")
      ->check(CLI::IsMember(
          {"all", "bingham", "herschel-bulkley", "modified-bingham", "hbp", "bi-viscosity"}))
      ->capture_default_str();
  cmd->add_option("--conversion", args.conversion, "Torque model of the geometry")
      ->check(CLI::IsMember({"six-region", "reiner-riwlin"}))
      ->capture_default_str();
  cmd->add_flag("--paper-constants", args.paper_constants,
                "Convert stresses with the paper's printed 199.0551 Pa/N·m and 4.3938 1/s per "
                "rev/s (to reproduce its tables; the fits are unaffected)");
  cmd->add_flag("--robust", args.robust, "Cauchy loss: down-weight outlying plateau points");
  cmd->add_option("--hbp-m-s", args.hbp_m_s,
                  "Papanastasiou m [s] held fixed (default: ln(100)/slowest nominal rate)")
      ->check(positive_number());
  cmd->add_option("--critical-rate-s", args.critical_rate_s,
                  "Bi-viscosity critical shear rate [1/s] (default: 1 % of the slowest rate)")
      ->check(positive_number());
  cmd->add_option("--json", args.json_out, "Write the full result as JSON (atomically)");
  cmd->add_option("--csv", args.csv_out, "Write the points and model predictions as CSV");
  cmd->add_option("--plot", args.plot_out,
                  "Draw the log, its plateaus and the fits (.svg, .png or .pdf by the extension)");
  cmd->add_flag("-q,--quiet", args.quiet, "Print nothing but warnings and errors");
  add_geometry_options(*cmd, args.geometry);
  add_filter_options(*cmd, args.filter);
  cmd->callback([&run, &args] { run = [&args] { return run_fit(args); }; });
}

int run_fit(const FitArgs& args) {
  check_paths({{"the log", args.log}, {"--geometry", args.geometry.file}},
              {{"--json", args.json_out}, {"--csv", args.csv_out}, {"--plot", args.plot_out}});
  if (!args.plot_out.empty()) plot::check_plot_path("--plot", args.plot_out);
  const fit::FitSetup setup = make_setup(args);
  const fit::FilterOptions filter = resolve_filter(args.filter);
  Points loaded = load_points(args.log, args.points_only, filter);
  // The fitter knows points, not files: its input errors get the log's name here.
  fit::FitReport report = [&] {
    try {
      return fit::fit_models(loaded.points, requested_models(args.model), setup);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}: {}", args.log, e.what()));
    }
  }();

  std::vector<std::string> warnings = loaded.warnings;
  warnings.insert(warnings.end(), report.warnings.begin(), report.warnings.end());
  if (!args.quiet) {
    fmt::print("concal fit {}: {} plateau point(s){}\n\n", args.log, loaded.points.size(),
               loaded.breakdown ? fmt::format(", breakdown at {:.3f} rev/s excluded",
                                              loaded.breakdown->speed_rps)
                                : "");
    print_points_table(loaded.points, setup);
    print_fit_table(report, setup);
  }
  print_warnings(warnings);

  FitOutputs outputs;
  outputs.input = args.log;
  outputs.filter = &filter;
  outputs.points = &loaded.points;
  outputs.breakdown = loaded.breakdown;
  outputs.transient_samples = loaded.transient_samples;
  outputs.log = loaded.log ? &*loaded.log : nullptr;
  outputs.filtered = loaded.filtered ? &*loaded.filtered : nullptr;
  outputs.report = &report;
  outputs.warnings = warnings;
  const json out = fit_result_json(outputs, setup);
  if (!args.json_out.empty()) write_file_atomically(args.json_out, out.dump(2) + "\n");
  if (!args.csv_out.empty()) {
    write_file_atomically(args.csv_out, points_csv(loaded.points, setup, report.fits));
  }
  if (!args.plot_out.empty()) plot::render(fit_figure(out, outputs.log), args.plot_out);
  return 0;
}

void add_filter_command(CLI::App& app, FilterCommandArgs& args, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand(
      "filter", "Find the speed plateaus of a raw log and write one point per plateau");
  cmd->add_option("log", args.log, "Raw log CSV")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", args.output, "Points CSV to write (atomically)");
  cmd->add_option("--json", args.json_out, "Write the points as JSON (atomically)");
  cmd->add_option("--conversion", args.conversion, "Conversion for the stress column")
      ->check(CLI::IsMember({"six-region", "reiner-riwlin"}))
      ->capture_default_str();
  cmd->add_flag("--paper-constants", args.paper_constants, "Use the paper's printed constants");
  add_geometry_options(*cmd, args.geometry);
  add_filter_options(*cmd, args.filter);
  cmd->callback([&run, &args] { run = [&args] { return run_filter(args); }; });
}

int run_filter(const FilterCommandArgs& args) {
  check_paths({{"the log", args.log}, {"--geometry", args.geometry.file}},
              {{"--output", args.output}, {"--json", args.json_out}});
  fit::FitSetup setup;
  setup.conversion = *fit::conversion_from_string(args.conversion);
  setup.geometry = resolve_geometry(args.geometry);
  setup.paper_constants = args.paper_constants;
  const Points loaded = load_points(args.log, false, resolve_filter(args.filter));
  print_points_table(loaded.points, setup);
  if (loaded.breakdown) {
    fmt::print("  breakdown (excluded): {:.4f} rev/s, {:.5f} N·m\n", loaded.breakdown->speed_rps,
               loaded.breakdown->torque_Nm);
  }
  print_warnings(loaded.warnings);
  if (!args.output.empty())
    write_file_atomically(args.output, points_csv(loaded.points, setup, {}));
  if (!args.json_out.empty()) {
    json out = {{"input", args.log},
                {"conversion", conversion_json(setup)},
                {"points", points_json(loaded.points, setup)},
                {"warnings", loaded.warnings}};
    write_file_atomically(args.json_out, out.dump(2) + "\n");
  }
  return 0;
}

void add_convert_command(CLI::App& app, ConvertArgs& args, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand(
      "convert", "Convert torque and speed to shear stress and shear rate for a geometry");
  cmd->add_option("table", args.table, "CSV with speed and torque columns (e.g. `filter` output)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--torque-Nm", args.torque_Nm, "A single torque [N·m]");
  cmd->add_option("--speed-rps", args.speed_rps, "A single speed [rev/s]");
  cmd->add_option("--conversion", args.conversion, "Conversion")
      ->check(CLI::IsMember({"six-region", "reiner-riwlin"}))
      ->capture_default_str();
  cmd->add_flag("--paper-constants", args.paper_constants, "Use the paper's printed constants");
  cmd->add_option("-o,--output", args.output, "CSV to write (atomically)");
  add_geometry_options(*cmd, args.geometry);
  cmd->callback([&run, &args] { run = [&args] { return run_convert(args); }; });
}

int run_convert(const ConvertArgs& args) {
  check_paths({{"the table", args.table}, {"--geometry", args.geometry.file}},
              {{"--output", args.output}});
  fit::FitSetup setup;
  setup.conversion = *fit::conversion_from_string(args.conversion);
  setup.geometry = resolve_geometry(args.geometry);
  setup.paper_constants = args.paper_constants;
  if (setup.paper_constants && setup.conversion != fit::Conversion::six_region) {
    throw InputError("--paper-constants applies to the six-region conversion only");
  }
  std::vector<double> speed, torque;
  if (!args.table.empty()) {
    const fit::RawLog table = fit::read_point_table(args.table);
    speed = table.speed_rps;
    torque = table.torque_Nm;
    print_warnings(table.warnings);
  } else if (args.torque_Nm && args.speed_rps) {
    speed = {*args.speed_rps};
    torque = {*args.torque_Nm};
  } else {
    throw InputError("convert: give a table file, or both --torque-Nm and --speed-rps");
  }
  const json constants = conversion_json(setup);
  fmt::print("{}\n", constants.dump(2));
  std::string csv = "speed_rps,torque_Nm,shear_stress_Pa,shear_rate_s\n";
  fmt::print("{:>10} {:>12} {:>14} {:>12}\n", "speed_rps", "torque_Nm", "shear_stress_Pa",
             "shear_rate_s");
  for (std::size_t i = 0; i < speed.size(); ++i) {
    const ConvertedPoint c = convert_point(setup, speed[i], torque[i]);
    fmt::print("{:>10.4f} {:>12.6f} {:>14.4f} {:>12.5f}\n", speed[i], torque[i], c.shear_stress_Pa,
               c.shear_rate_s);
    csv += fmt::format("{:.8g},{:.8g},{:.8g},{:.8g}\n", speed[i], torque[i], c.shear_stress_Pa,
                       c.shear_rate_s);
  }
  if (!args.output.empty()) write_file_atomically(args.output, csv);
  return 0;
}

void add_info_command(CLI::App& app, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand("info", "Version, build configuration and visible GPUs");
  cmd->callback([&run] {
    run = [] {
      fmt::print("concal {}\n", CONCAL_VERSION);
      fmt::print("CUDA backend built: {}\n", solver::built_with_cuda() ? "yes" : "no");
      std::string why;
      const auto devices = solver::cuda_devices(&why);
      if (devices.empty()) fmt::print("GPUs: none ({})\n", why.empty() ? "no device" : why);
      for (const auto& d : devices) {
        fmt::print("GPU: {} (compute {}.{}, {:.1f} GiB, {} SMs)\n", d.name, d.compute_major,
                   d.compute_minor, d.memory_GiB, d.multiprocessors);
      }
      return 0;
    };
  });
}

void add_scene_keys_command(CLI::App& app, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand(
      "scene-keys",
      "Every table and key a scene file may hold (Markdown: docs/scene-reference.md)");
  cmd->callback([&run] {
    run = [] {
      fmt::print("{}", solver::scene_reference_markdown());
      return 0;
    };
  });
}

}  // namespace concal::cli
