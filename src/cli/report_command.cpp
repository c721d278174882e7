// `concal report` and `concal plot`: the options (or a mix file naming the results) mapped onto
// html_report, and a result file redrawn.
#include <fmt/format.h>

#include <chrono>
#include <ctime>
#include <filesystem>

#include "commands.hpp"
#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"
#include "concal/analytic/toml_text.hpp"
#include "concal/plot/render.hpp"
#include "html_report.hpp"
#include "plots.hpp"

namespace concal::cli {

namespace {

// A mix file: the mix's name, notes, and the results to report, paths relative to the file.
//   name = "C30/37, batch 12"
//   notes = "vane ICAR, 20 °C"
//   fit = "out/E1_fit.json"
//   slump = "out/E1_slump.json"
//   calibration = "out/E1_calibration.json"
struct MixFile {
  std::string name, notes, fit, slump, calibration;
};

MixFile read_mix(const std::string& path) {
  const toml::table table = parse_toml(read_file(path, "the mix file"), path);
  MixFile mix;
  struct Key {
    const char* name;
    std::string* target;
    bool is_path;
  };
  const Key keys[] = {{"name", &mix.name, false},
                      {"notes", &mix.notes, false},
                      {"fit", &mix.fit, true},
                      {"slump", &mix.slump, true},
                      {"calibration", &mix.calibration, true}};
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  for (auto&& [key, node] : table) {
    const auto line = node.source().begin.line;
    const Key* match = find_key(keys, key.str());
    if (!match) {
      throw InputError(fmt::format(
          "{}:{}: unknown key '{}'; a mix file knows name, notes, fit, slump, calibration", path,
          line, key.str()));
    }
    const auto value = node.value<std::string>();
    if (!value) throw InputError(fmt::format("{}:{}: {} must be a string", path, line, key.str()));
    *match->target =
        match->is_path && !value->empty() && std::filesystem::path(*value).is_relative()
            ? (folder / *value).string()
            : *value;
  }
  return mix;
}

std::optional<ReportSource> load_source(const std::string& path, const char* kind) {
  if (path.empty()) return std::nullopt;
  ReportSource source{path, {}};
  const std::string text = read_file(path, fmt::format("the {} result", kind));
  try {
    source.result = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(fmt::format("{}: not JSON ({}); give the file concal {} --json wrote", path,
                                 e.what(), kind));
  }
  check_report_source(source, kind);
  return source;
}

// The raw log a fit result names, where it can still be read from here (its log panels).
std::optional<fit::RawLog> fit_log(const nlohmann::json& fit) {
  for (const char* key : {"input", "input_absolute"}) {
    const std::string log = fit.value(key, "");
    try {
      if (!log.empty() && std::filesystem::is_regular_file(log)) return fit::read_raw_log(log);
    } catch (const InputError&) {
      // A log changed into something unreadable since: drawn without its panels.
    }
  }
  return std::nullopt;
}

std::string now_utc() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M UTC", &utc);
  return text;
}

}  // namespace

void add_report_command(CLI::App& app, ReportArgs& a, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand(
      "report",
      "One self-contained HTML page per mix: the fit, the slump and the calibration "
      "with their figures");
  cmd->add_option("mix", a.mix_file,
                  "A mix file (TOML: name, notes, fit, slump, calibration; paths relative to it)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--fit", a.fit_json, "A `concal fit --json` result")->check(CLI::ExistingFile);
  cmd->add_option("--slump", a.slump_json, "A `concal simulate-slump --json` result")
      ->check(CLI::ExistingFile);
  cmd->add_option("--calibration", a.calibration_json, "A `concal calibrate --json` result")
      ->check(CLI::ExistingFile);
  cmd->add_option("--title", a.title, "The page's title (default: the mix's name, or the log's)");
  cmd->add_option("-o,--output", a.output, "The HTML page to write")->required();
  cmd->callback([&run, &a] { run = [&a] { return run_report(a); }; });
}

int run_report(const ReportArgs& a) {
  MixFile mix;
  if (!a.mix_file.empty()) mix = read_mix(a.mix_file);
  // An option names the result over the mix file's.
  const std::string fit = a.fit_json.empty() ? mix.fit : a.fit_json;
  const std::string slump = a.slump_json.empty() ? mix.slump : a.slump_json;
  const std::string calibration = a.calibration_json.empty() ? mix.calibration : a.calibration_json;
  check_paths({{"the mix file", a.mix_file},
               {"--fit", fit},
               {"--slump", slump},
               {"--calibration", calibration}},
              {{"--output", a.output}});
  if (fit.empty() && slump.empty() && calibration.empty()) {
    throw InputError(
        "nothing to report: give --fit, --slump or --calibration (or a mix file naming them)");
  }
  ReportInputs in;
  in.fit = load_source(fit, "fit");
  in.slump = load_source(slump, "slump");
  in.calibration = load_source(calibration, "calibration");
  in.notes = mix.notes;
  in.generated_utc = now_utc();
  in.title = !a.title.empty()    ? a.title
             : !mix.name.empty() ? mix.name
             : in.fit            ? "Mix of " + in.fit->result.at("input").get<std::string>()
                                 : "concal report";
  // The log's own panels need the log, named as the fit was run (relative to where it ran).
  if (in.fit) in.log = fit_log(in.fit->result);
  write_file_atomically(a.output, html_report(in));
  fmt::print("concal report: wrote {}\n", a.output);
  return 0;
}

void add_plot_command(CLI::App& app, PlotArgs& a, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand(
      "plot",
      "Draw a result file again: the JSON of fit, simulate-slump, study slump or calibrate");
  cmd->add_option("result", a.result_json, "The result (JSON)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", a.output, "The figure (.svg, .png or .pdf by the extension)")
      ->required();
  cmd->callback([&run, &a] { run = [&a] { return run_plot(a); }; });
}

int run_plot(const PlotArgs& a) {
  check_paths({{"the result", a.result_json}}, {{"--output", a.output}});
  plot::check_plot_path("--output", a.output);
  nlohmann::json result;
  try {
    result = nlohmann::json::parse(read_file(a.result_json, "the result"));
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(fmt::format("{}: not JSON ({})", a.result_json, e.what()));
  }
  const std::string kind = result_kind(result);
  if (kind.empty()) {
    throw InputError(fmt::format(
        "{}: not a result concal plot draws (the --json of fit, simulate-slump, study slump or "
        "calibrate, of this version)",
        a.result_json));
  }
  ReportSource source{a.result_json, result};
  if (kind != "study") check_report_source(source, kind.c_str());
  const auto log = kind == "fit" ? fit_log(result) : std::nullopt;
  plot::render(result_figure(result, log ? &*log : nullptr), a.output);
  fmt::print("concal plot: drew the {} of {} into {}\n", kind, a.result_json, a.output);
  return 0;
}

}  // namespace concal::cli
