// Figures of the commands' results. The fit's, the slump's and the calibration's are drawn from
// the JSON their --json writes (and `concal report` reads back), so that what is drawn is what is
// reported; the study's and the vane's from their results.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "concal/fit/calibration.hpp"
#include "concal/fit/model_fit.hpp"
#include "concal/fit/plateaus.hpp"
#include "concal/fit/raw_log.hpp"
#include "concal/plot/figure.hpp"
#include "concal/virtual_rheometer/pump.hpp"
#include "concal/virtual_rheometer/slump.hpp"
#include "concal/virtual_rheometer/slump_spec.hpp"
#include "concal/virtual_rheometer/vane.hpp"

namespace concal::cli {

// `concal fit --plot`: with a raw log, (a) speed and (b) torque against time with the kept
// windows shaded, the breakdown's window in grey and the rejected samples crossed; always (c)
// torque against speed, plateau means ± sd, every converged model's curve and the recommended
// model's 95 % band, and (d) the same in stress against nominal shear rate (the conversion's).
// `fit` is fit_result_json's; `log` the raw log it was fitted from (none: only (c) and (d)).
plot::Figure fit_figure(const nlohmann::json& fit, const fit::RawLog* log);

// The mould the paste was placed in, for the profile's outline (a cone or cylinder's section).
struct MouldOutline {
  double bottom_radius_mm = 0, top_radius_mm = 0, height_mm = 0;
};
std::optional<MouldOutline> mould_outline(const solver::Scene& scene);

// `concal simulate-slump --plot`: (a) slump and (b) spread against time with the correlations'
// band and Roussel–Coussot's pancake (and the 500 mm of T500), the cone's clearing and the
// extrapolation to arrest; (c) the final heap's height against the radius beside the mould.
// `slump` is simulate-slump's --json: its timeseries, theory (with the mould), final_profile.
plot::Figure slump_figure(const std::string& title, const nlohmann::json& slump);

// The theory's part of the slump JSON: the correlations, the pancake and the mould's outline.
nlohmann::json slump_theory_json(const virtual_rheometer::SlumpTheory& theory,
                                 const std::optional<MouldOutline>& mould);

// `concal study slump --plot`: what accuracy costs: each spacing's slump and area-spread
// difference from the finest spacing's against its wall time, log axes, the points labelled by dp.
// `study` is study slump's --json: its runs, each with its sweep (resolution, plateau,
// smoothing).
plot::Figure study_figure(const std::string& title, const nlohmann::json& study);

// Which command's --json `result` is (fit, slump, study, calibration), by the keys it holds; empty
// for none of them.
std::string result_kind(const nlohmann::json& result);

// The title of a result's figure, from the result: the command and what it ran.
std::string result_title(const nlohmann::json& result);

// The figure of any result above (`concal plot`, `concal report`); `log` for a fit's log panels.
plot::Figure result_figure(const nlohmann::json& result, const fit::RawLog* log);

// `concal simulate-vane --plot`: (a) the simulated log's torque against time with each step's
// averaging window shaded, (b) the steps' mean torque ± sd against speed beside the six-region
// and Reiner–Riwlin torques of the same law, (c) how the paste turns at mid-height of the blades
// (u_θ/(ω r_tip) against the radius) at each step's end, the plug where it stays near the blades'.
plot::Figure vane_figure(const std::string& title, const virtual_rheometer::VaneResult& result);

// `concal simulate-pump --plot`: (a) the piston's pressure against time beside the steady flow's
// G·L for the column left, the steady part shaded; (b) the paste's axial speed across the pipe half
// way along the column at the stroke's end beside the steady flow's, the plug's edge marked.
plot::Figure pump_figure(const std::string& title, const virtual_rheometer::PumpResult& result);

// `concal calibrate --plot`: (a) the misfit of each evaluation in the order run, a series per
// fidelity; then per measured quantity, what each evaluation simulated against the measured
// value ± sd.
// A calibration's measured values with their sd, as calibrate's --json pairs them ("slump_mm"
// beside "slump_sd_mm"), in the file's key order.
struct MeasuredValue {
  std::string key;
  double value = 0, sd = 0;
};
std::vector<MeasuredValue> measured_values(const nlohmann::json& calibration);

// `calibration` is calibrate's --json (its measured values and evaluations).
plot::Figure calibration_figure(const std::string& title, const nlohmann::json& calibration);

}  // namespace concal::cli
