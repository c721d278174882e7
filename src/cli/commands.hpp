// The subcommands of `concal`. Each registers its options on the CLI11 app and, when chosen,
// sets `run` to its body; main() calls it inside one error handler.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "concal/fit/calibration.hpp"
#include "concal/virtual_rheometer/pump.hpp"
#include "concal/virtual_rheometer/slump.hpp"
#include "concal/virtual_rheometer/slump_calibration.hpp"
#include "concal/virtual_rheometer/slump_spec.hpp"
#include "concal/virtual_rheometer/vane.hpp"
#include "concal/virtual_rheometer/verification.hpp"
#include "options.hpp"

namespace concal::cli {

struct FitArgs {
  std::string log;
  bool points_only = false;
  std::string model = "all";
  std::string conversion = "six-region";
  bool paper_constants = false;
  bool robust = false;
  double hbp_m_s = 0;
  double critical_rate_s = 0;
  std::string json_out, csv_out, plot_out;
  bool quiet = false;
  GeometryArgs geometry;
  FilterArgs filter;
};

struct FilterCommandArgs {
  std::string log, output, json_out;
  std::string conversion = "six-region";
  bool paper_constants = false;
  GeometryArgs geometry;
  FilterArgs filter;
};

struct ConvertArgs {
  std::string table, output;
  std::optional<double> torque_Nm, speed_rps;
  std::string conversion = "six-region";
  bool paper_constants = false;
  GeometryArgs geometry;
};

struct SimulateArgs {
  std::string scene, out_dir = "out/simulate", backend = "auto", json_out, restart;
  double vtk_every_s = 0, checkpoint_every_s = 0;
  bool quiet = false;
};

struct VerifyArgs {
  std::vector<std::string> cases;
  virtual_rheometer::VerificationOptions options;
  std::string json_out;
  VerifyArgs() { options.backend = "auto"; }  // the command picks the GPU where there is one
};

// simulate-slump and study slump: the options map onto a slump spec (virtual_rheometer/
// slump_spec.hpp); what is read at run time (the fit, the plate's word) beside it.
struct SlumpArgs {
  virtual_rheometer::SlumpSpec spec;
  LawArgs law;  // onto spec's law, model, inputs and density
  std::string plate, backend = "auto", json_out, plot_out;
  std::string restart;  // simulate-slump: a checkpoint to continue
  bool quiet = false;
  bool uncertainty = false;  // simulate-slump: the corners of the fit's 95 % intervals
  int jobs = 0;              // ... run this many at once (0: all on CUDA, one on the CPU)
};

void add_fit_command(CLI::App& app, FitArgs& args, std::function<int()>& run);
void add_filter_command(CLI::App& app, FilterCommandArgs& args, std::function<int()>& run);
void add_convert_command(CLI::App& app, ConvertArgs& args, std::function<int()>& run);
void add_info_command(CLI::App& app, std::function<int()>& run);
void add_scene_keys_command(CLI::App& app, std::function<int()>& run);
void add_simulate_command(CLI::App& app, SimulateArgs& args, std::function<int()>& run);
void add_verify_command(CLI::App& app, VerifyArgs& args, std::function<int()>& run);

int run_fit(const FitArgs& args);
int run_filter(const FilterCommandArgs& args);
int run_convert(const ConvertArgs& args);
int run_simulate(const SimulateArgs& args);
int run_verify(const VerifyArgs& args);
void add_slump_command(CLI::App& app, SlumpArgs& args, std::function<int()>& run);

struct StudyArgs {
  SlumpArgs slump;
  std::vector<double> dps = {0.02, 0.01, 0.0075, 0.005};
  std::vector<double> plateau_ratios;
  std::vector<double> smoothing_factors;
};
void add_study_command(CLI::App& app, StudyArgs& args, std::function<int()>& run);
int run_study_slump(const StudyArgs& args);
int run_slump(const SlumpArgs& args);
int run_slump_uncertainty(const SlumpArgs& args);

struct ValidateSlumpArgs {
  double dp_m = 0.0075, spread_dp_m = 0.0075, max_wall_s = 0;
  std::optional<double> t_end_s;
  double rest_speed_ms = virtual_rheometer::SlumpSettings{}.rest_speed_ms;
  double rest_hold_s = virtual_rheometer::SlumpSettings{}.rest_hold_s;
  std::vector<std::string> cases;
  int jobs = 0;
  std::string backend = "auto", json_out;
  bool list = false;
};
// calibrate: the options map onto a slump calibration request (virtual_rheometer/
// slump_calibration.hpp) and the driver's options.
struct CalibrateArgs {
  virtual_rheometer::SlumpCalibrationRequest request;
  fit::CalibrationOptions options;
  std::vector<std::string> fix, bounds;
  std::string rheology_json, fit_model, plate, backend = "auto", json_out, out_dir, plot_out;
  double dp_m = 0.015;
  std::optional<double> coarse_dp_m;
  // Each run's end: the measures are extrapolated to arrest from it (docs/calibration.md).
  double t_end_s = 10;
  bool quiet = false;
};
void add_calibrate_command(CLI::App& app, CalibrateArgs& args, std::function<int()>& run);
int run_calibrate(const CalibrateArgs& args);

// simulate-vane: the options map onto a vane spec (virtual_rheometer/vane.hpp).
struct VaneArgs {
  virtual_rheometer::VaneSpec spec;
  GeometryArgs geometry;
  LawArgs law;
  std::string backend = "auto", log_out, json_out, plot_out;
  bool quiet = false;
};
void add_vane_command(CLI::App& app, VaneArgs& args, std::function<int()>& run);
int run_vane(const VaneArgs& args);

// simulate-pump: the options map onto a pump spec (virtual_rheometer/pump.hpp).
struct PumpArgs {
  virtual_rheometer::PumpSpec spec;
  LawArgs law;
  std::string wall = "no-slip", backend = "auto", series_out, json_out, plot_out;
  bool quiet = false;
};
void add_pump_command(CLI::App& app, PumpArgs& args, std::function<int()>& run);
int run_pump(const PumpArgs& args);

// report: one HTML page from the results (cli/html_report.hpp).
struct ReportArgs {
  std::string mix_file, fit_json, slump_json, calibration_json, title, output;
};
void add_report_command(CLI::App& app, ReportArgs& args, std::function<int()>& run);
int run_report(const ReportArgs& args);

// plot: a result file drawn again.
struct PlotArgs {
  std::string result_json, output;
};
void add_plot_command(CLI::App& app, PlotArgs& args, std::function<int()>& run);
int run_plot(const PlotArgs& args);

void add_validate_slump_command(CLI::App& app, ValidateSlumpArgs& args, std::function<int()>& run);
int run_validate_slump(const ValidateSlumpArgs& args);

}  // namespace concal::cli
