// Command-line options shared by the subcommands: vane geometry and plateau filtering.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "concal/analytic/rheology.hpp"
#include "concal/analytic/vane.hpp"
#include "concal/fit/plateaus.hpp"
#include "concal/virtual_rheometer/aggregate_grading.hpp"
#include "concal/virtual_rheometer/law_choice.hpp"

namespace concal::cli {

// Checks for numeric options that say the rule and the value given (CLI11's PositiveNumber
// prints the whole range of a double instead).
// The files a command reads and writes, by the option (or argument) that names each, checked
// before any work so that a run cannot end by losing data or after hours on a path it cannot
// write: an output that is one of the inputs or another output, an output in a folder that does not
// exist or where a folder is, and an output folder that is a file are each an InputError naming the
// options. Empty paths are not given.
struct NamedPath {
  std::string option;
  std::string path;
};
void check_paths(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs,
                 const std::vector<NamedPath>& output_folders = {});

// The first option given a value that reads as a number but is not finite ("--mu-max-Pas nan"),
// as "OPTION VALUE", searching the chosen subcommands; none if every value is finite or no number.
std::optional<std::string> non_finite_number(const CLI::App& app);

CLI::Validator positive_number();
CLI::Validator non_negative_number();
CLI::Validator number_above(double bound);

// The slump runs' rest rule: at rest once the fastest particle stays below `rest_speed_ms` for
// `rest_hold_s` (--rest-speed-ms, --rest-hold-s).
void add_rest_rule_options(CLI::App* cmd, double& rest_speed_ms, double& rest_hold_s);

// Coarse aggregate in a scene's paste (--aggregates FILE, --aggregate-fraction, --aggregate-seed)
// placed in `region` ("the mould", "the pipe"); the file is read by read_aggregate_choice.
void add_aggregate_options(CLI::App* cmd, virtual_rheometer::AggregateChoice& choice,
                           const std::string& region);
// Reads the grading file the options name, if any (InputError "file:line: ..." when bad).
void read_aggregate_choice(virtual_rheometer::AggregateChoice* choice);

struct GeometryArgs {
  std::string file;  // --geometry FILE (TOML)
  std::optional<double> vane_diameter_m, vane_height_m, depth_below_m, depth_above_m,
      container_diameter_m;
};

void add_geometry_options(CLI::App& app, GeometryArgs& args);

// The seed's geometry, then the file's values, then single options on top; validated.
analytic::VaneGeometry resolve_geometry(const GeometryArgs& args);

// An input's option: tau_y_Pa is --tau-y-Pa (messages of the library name inputs by their keys).
std::string option_name(const std::string& key);

// The paste of a virtual test (simulate-slump, study slump, simulate-vane): a fit read back, or a
// model and its parameters, and the density.
struct LawArgs {
  std::string rheology_json, fit_model, model;
  virtual_rheometer::LawInputs inputs;
  std::optional<double> density_kgm3;
};
void add_law_options(CLI::App* cmd, LawArgs& args);

// The law's part of a spec: the fit read back (its law and source) where --rheology names one,
// the model, the inputs (named by their options in messages) and the density.
struct ResolvedLaw {
  std::optional<analytic::RheologyLaw<double>> law;
  std::string source, model;
  virtual_rheometer::LawInputs inputs;
  std::optional<double> density_kgm3;
};
ResolvedLaw resolve_law(const LawArgs& args);

// Sets a spec's law fields (law, law_source, model, inputs, density_kgm3: a slump's or a vane's)
// from the options.
template <class Spec>
void set_law(const LawArgs& args, Spec* spec) {
  ResolvedLaw law = resolve_law(args);
  spec->law = std::move(law.law);
  spec->law_source = std::move(law.source);
  spec->model = std::move(law.model);
  spec->inputs = std::move(law.inputs);
  spec->density_kgm3 = law.density_kgm3;
}

struct FilterArgs {
  fit::FilterOptions options;
  std::string breakdown;  // "auto" or seconds
};

void add_filter_options(CLI::App& app, FilterArgs& args);
fit::FilterOptions resolve_filter(const FilterArgs& args);

}  // namespace concal::cli
