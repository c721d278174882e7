#include "report.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "concal/analytic/reiner_riwlin.hpp"

namespace concal::cli {

using nlohmann::json;

ConvertedPoint convert_point(const fit::FitSetup& setup, double speed_rps, double torque_Nm) {
  if (setup.conversion == fit::Conversion::six_region) {
    const auto conv = setup.paper_constants ? analytic::paper_conversion()
                                            : analytic::six_region_conversion(setup.geometry);
    return {conv.stress_per_torque_Pa_per_Nm * torque_Nm,
            conv.bingham_rate_per_speed_s * speed_rps};
  }
  const auto g = analytic::coaxial_from_vane(setup.geometry);
  return {analytic::rr_stress_Pa(g, torque_Nm, g.inner_radius_m),
          analytic::rr_newtonian_inner_shear_rate_s(g, 2.0 * std::numbers::pi * speed_rps)};
}

json conversion_json(const fit::FitSetup& setup) {
  const auto& g = setup.geometry;
  json out;
  out["conversion"] = fit::to_string(setup.conversion);
  out["geometry"] = {{"vane_diameter_m", g.vane_diameter_m},
                     {"vane_height_m", g.vane_height_m},
                     {"depth_below_m", g.depth_below_m},
                     {"depth_above_m", g.depth_above_m},
                     {"container_diameter_m", g.container_diameter_m},
                     {"gap_m", g.gap_m()}};
  if (setup.conversion == fit::Conversion::six_region) {
    const auto derived = analytic::six_region_conversion(g);
    const auto paper = analytic::paper_conversion();
    out["paper_constants"] = setup.paper_constants;
    out["shear_stress"] = "shear_stress_Pa = stress_per_torque * torque (seed Eq. 43)";
    out["shear_rate"] = "shear_rate_s = bingham_rate_per_speed * speed (seed Eq. 45)";
    out["stress_per_torque_Pa_per_Nm"] = setup.paper_constants
                                             ? paper.stress_per_torque_Pa_per_Nm
                                             : derived.stress_per_torque_Pa_per_Nm;
    out["bingham_rate_per_speed_s"] =
        setup.paper_constants ? paper.bingham_rate_per_speed_s : derived.bingham_rate_per_speed_s;
    out["derived_stress_per_torque_Pa_per_Nm"] = derived.stress_per_torque_Pa_per_Nm;
    out["derived_bingham_rate_per_speed_s"] = derived.bingham_rate_per_speed_s;
    out["paper_stress_per_torque_Pa_per_Nm"] = paper.stress_per_torque_Pa_per_Nm;
    out["paper_bingham_rate_per_speed_s"] = paper.bingham_rate_per_speed_s;
    out["paper_over_derived_stress"] =
        paper.stress_per_torque_Pa_per_Nm / derived.stress_per_torque_Pa_per_Nm;
  } else {
    const auto c = analytic::coaxial_from_vane(g);
    out["inner_radius_m"] = c.inner_radius_m;
    out["outer_radius_m"] = c.outer_radius_m;
    out["height_m"] = c.height_m;
    out["shear_stress"] = "shear_stress_Pa = torque / (2 pi H R1^2), the stress at the vane";
    out["shear_rate"] = "shear_rate_s = 2 omega R2^2 / (R2^2 - R1^2), Newtonian rate at R1";
  }
  return out;
}

namespace {

std::string& command_line_storage() {
  static std::string line;
  return line;
}

// Speeds at which the fitted curves are drawn: from a twentieth of the slowest plateau to 10 %
// past the fastest.
std::vector<double> curve_speeds(const std::vector<fit::PlateauPoint>& points) {
  double lo = points.front().speed_rps, hi = lo;
  for (const auto& p : points) {
    lo = std::min(lo, p.speed_rps);
    hi = std::max(hi, p.speed_rps);
  }
  const double start = 0.05 * lo, end = 1.1 * hi;
  std::vector<double> speeds;
  constexpr int kSamples = 120;
  for (int i = 0; i <= kSamples; ++i) speeds.push_back(start + (end - start) * i / kSamples);
  return speeds;
}

}  // namespace

void set_command_line(int argc, const char* const* argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) {
    std::string word = argv[i];
    const bool plain = !word.empty() && word.find_first_not_of(
                                            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                            "0123456789-_./=:,+%@") == std::string::npos;
    if (!plain) {
      std::string quoted = "'";
      for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
      word = quoted + "'";
    }
    line += (i ? " " : "") + word;
  }
  command_line_storage() = line;
}

const std::string& command_line() {
  return command_line_storage();
}

json curves_json(const std::vector<fit::PlateauPoint>& points, const fit::FitReport& report,
                 const fit::FitSetup& setup) {
  json out = json::array();
  if (points.empty()) return out;
  const std::vector<double> speeds = curve_speeds(points);
  for (const auto& f : report.fits) {
    if (!f.converged) continue;
    const bool recommended = report.recommended && *report.recommended == f.model;
    json curve = {{"model", analytic::to_string(f.model)},
                  {"recommended", recommended},
                  {"speed_rps", json::array()},
                  {"torque_Nm", json::array()},
                  {"shear_rate_s", json::array()},
                  {"shear_stress_Pa", json::array()}};
    json band = {{"speed_rps", json::array()}, {"low_Nm", json::array()},
                 {"high_Nm", json::array()},   {"shear_rate_s", json::array()},
                 {"low_Pa", json::array()},    {"high_Pa", json::array()}};
    for (double n : speeds) {
      const double t = fit::predicted_torque_Nm(setup, f.law, n);
      const ConvertedPoint c = convert_point(setup, n, t);
      curve["speed_rps"].push_back(n);
      curve["torque_Nm"].push_back(t);
      curve["shear_rate_s"].push_back(c.shear_rate_s);
      curve["shear_stress_Pa"].push_back(c.shear_stress_Pa);
      if (!recommended) continue;
      const auto b = fit::torque_band95_Nm(setup, f, n);
      if (!b) continue;
      band["speed_rps"].push_back(n);
      band["low_Nm"].push_back((*b)[0]);
      band["high_Nm"].push_back((*b)[1]);
      band["shear_rate_s"].push_back(c.shear_rate_s);
      band["low_Pa"].push_back(convert_point(setup, n, (*b)[0]).shear_stress_Pa);
      band["high_Pa"].push_back(convert_point(setup, n, (*b)[1]).shear_stress_Pa);
    }
    curve["band95"] = band["speed_rps"].empty() ? json(nullptr) : band;
    out.push_back(curve);
  }
  return out;
}

json fit_result_json(const FitOutputs& o, const fit::FitSetup& setup) {
  const fit::FilterOptions& filter = *o.filter;
  const fit::FitReport& report = *o.report;
  json out;
  out["concal_version"] = CONCAL_VERSION;
  out["command"] = command_line();
  out["input"] = o.input;
  // Where the log was, whatever folder a later reader (concal plot, report) runs in.
  out["input_absolute"] = o.input.empty()
                              ? std::string()
                              : std::filesystem::absolute(o.input).lexically_normal().string();
  out["conversion"] = conversion_json(setup);
  out["filter"] = {{"window_s", filter.window_s},
                   {"min_plateau_s", filter.min_plateau_s},
                   {"settle_s", filter.settle_s},
                   {"speed_tolerance_rps", filter.speed_tolerance_rps},
                   {"speed_tolerance_rel", filter.speed_tolerance_rel},
                   {"min_speed_rps", filter.min_speed_rps},
                   {"spike_threshold", filter.spike_threshold},
                   {"drift_t_limit", filter.drift_t_limit},
                   {"drift_rel_limit", filter.drift_rel_limit},
                   {"breakdown_s", filter.breakdown_s ? json(*filter.breakdown_s) : json("auto")},
                   {"transient_samples", o.transient_samples}};
  out["points"] = points_json(*o.points, setup);
  out["breakdown"] = o.breakdown ? points_json({*o.breakdown}, setup)[0] : json(nullptr);
  json rejected = {{"time_s", json::array()},
                   {"speed_rps", json::array()},
                   {"torque_Nm", json::array()},
                   {"line", json::array()}};
  if (o.log && o.filtered) {
    for (std::size_t i : o.filtered->rejected_samples) {
      rejected["time_s"].push_back(o.log->time_s[i]);
      rejected["speed_rps"].push_back(o.log->speed_rps[i]);
      rejected["torque_Nm"].push_back(o.log->torque_Nm[i]);
      rejected["line"].push_back(o.log->line[i]);
    }
  }
  out["rejected_samples"] = rejected;
  out["fits"] = json::array();
  for (const auto& f : report.fits) out["fits"].push_back(fit_json(f));
  out["curves"] = curves_json(*o.points, report, setup);
  out["recommended_model"] =
      report.recommended ? json(analytic::to_string(*report.recommended)) : json(nullptr);
  out["recommendation_reason"] = report.recommendation_reason;
  if (report.apparent) {
    const auto& a = *report.apparent;
    out["apparent"] = {{"paper_constants", a.paper_constants},
                       {"stress_per_torque_Pa_per_Nm", a.stress_per_torque_Pa_per_Nm},
                       {"tau0_Pa", a.tau0_Pa},
                       {"K_app_Pa_per_rpsn", a.K_app_Pa_per_rpsn},
                       {"n", a.n},
                       {"bingham_rate_per_speed_s", a.bingham_rate_per_speed_s},
                       {"bingham_tau0_Pa", a.bingham_tau0_Pa},
                       {"bingham_mu_Pas", a.bingham_mu_Pas},
                       {"valid", a.valid}};
  }
  out["warnings"] = o.warnings;
  return out;
}

json points_json(const std::vector<fit::PlateauPoint>& points, const fit::FitSetup& setup) {
  json out = json::array();
  for (const auto& p : points) {
    const ConvertedPoint c = convert_point(setup, p.speed_rps, p.torque_Nm);
    out.push_back({{"speed_rps", p.speed_rps},
                   {"speed_sd_rps", p.speed_sd_rps},
                   {"torque_Nm", p.torque_Nm},
                   {"torque_sd_Nm", p.torque_sd_Nm},
                   {"torque_se_Nm", p.torque_se_Nm},
                   {"samples_kept", p.samples_kept},
                   {"samples_rejected", p.samples_rejected},
                   {"shear_stress_Pa", c.shear_stress_Pa},
                   {"shear_rate_s", c.shear_rate_s},
                   {"steady", p.steady},
                   {"drift_Nm", p.drift_Nm},
                   {"plateau_start_s", p.plateau_start_s},
                   {"window_start_s", p.window_start_s},
                   {"window_end_s", p.plateau_end_s},
                   {"first_line", p.first_line},
                   {"last_line", p.last_line}});
  }
  return out;
}

json fit_json(const fit::ModelFit& f) {
  json params = json::object(), ci = json::object(), fixed = json::array(), derived = json::array(),
       at_bound = json::array();
  for (const auto& p : f.params) {
    params[p.key] = p.value;
    ci[p.key] = p.ci95 ? json::array({(*p.ci95)[0], (*p.ci95)[1]}) : json(nullptr);
    if (p.fixed) fixed.push_back(p.key);
    if (p.derived) derived.push_back(p.key);
    if (p.at_bound) at_bound.push_back(p.key);
  }
  json out = {{"model", analytic::to_string(f.model)},
              {"params", params},
              {"ci95", ci},
              {"fixed", fixed},
              {"derived", derived},
              {"at_bound", at_bound},
              {"unidentifiable", f.unidentifiable},
              {"rmse_Nm", f.rmse_Nm},
              {"r2", f.r2},
              {"aic", f.aic},
              {"aicc", f.aicc ? json(*f.aicc) : json(nullptr)},
              {"points", f.points},
              {"free_params", f.free_params},
              {"converged", f.converged},
              {"message", f.message},
              {"notes", f.notes},
              {"predicted_torque_Nm", f.predicted_torque_Nm}};
  return out;
}

std::string points_csv(const std::vector<fit::PlateauPoint>& points, const fit::FitSetup& setup,
                       const std::vector<fit::ModelFit>& fits) {
  std::string out =
      "speed_rps,torque_Nm,torque_sd_Nm,samples_kept,samples_rejected,steady,shear_stress_Pa,"
      "shear_rate_s,window_start_s,window_end_s";
  for (const auto& f : fits) out += fmt::format(",predicted_{}_Nm", analytic::to_string(f.model));
  out += "\n";
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    const ConvertedPoint c = convert_point(setup, p.speed_rps, p.torque_Nm);
    out += fmt::format("{:.6g},{:.8g},{:.6g},{},{},{},{:.8g},{:.6g},{:.6g},{:.6g}", p.speed_rps,
                       p.torque_Nm, p.torque_sd_Nm, p.samples_kept, p.samples_rejected,
                       p.steady ? "true" : "false", c.shear_stress_Pa, c.shear_rate_s,
                       p.window_start_s, p.plateau_end_s);
    for (const auto& f : fits) {
      out += i < f.predicted_torque_Nm.size() ? fmt::format(",{:.8g}", f.predicted_torque_Nm[i])
                                              : std::string(",");
    }
    out += "\n";
  }
  return out;
}

void print_points_table(const std::vector<fit::PlateauPoint>& points, const fit::FitSetup& setup) {
  fmt::print("Plateau points ({} conversion{}):\n", fit::to_string(setup.conversion),
             setup.paper_constants ? ", paper's constants" : "");
  fmt::print("  {:>9} {:>22} {:>6} {:>8} {:>11} {:>10}  {}\n", "speed", "torque ± sd", "kept",
             "rejected", "stress", "rate", "steady");
  fmt::print("  {:>9} {:>22} {:>6} {:>8} {:>11} {:>10}\n", "[rev/s]", "[N·m]", "", "", "[Pa]",
             "[1/s]");
  for (const auto& p : points) {
    const ConvertedPoint c = convert_point(setup, p.speed_rps, p.torque_Nm);
    fmt::print("  {:>9.4f} {:>12.5f} ± {:<7.5f} {:>6} {:>8} {:>11.2f} {:>10.4f}  {}\n", p.speed_rps,
               p.torque_Nm, p.torque_sd_Nm, p.samples_kept, p.samples_rejected, c.shear_stress_Pa,
               c.shear_rate_s, p.steady ? "yes" : "NO (drift)");
  }
}

void print_fit_table(const fit::FitReport& report, const fit::FitSetup& setup) {
  fmt::print("\nFits in torque space through the {} forward model (95 % intervals):\n",
             fit::to_string(setup.conversion));
  for (const auto& f : report.fits) {
    const bool recommended = report.recommended && *report.recommended == f.model;
    fmt::print("  {}{}  RMSE {:.4g} N·m  R² {:.5f}  AIC {:.2f}{}{}\n", analytic::to_string(f.model),
               recommended ? " (recommended)" : "", f.rmse_Nm, f.r2, f.aic,
               f.aicc ? fmt::format("  AICc {:.2f}", *f.aicc) : "",
               f.converged ? "" : "  NOT CONVERGED");
    for (const auto& p : f.params) {
      std::string interval = p.fixed     ? "(fixed)"
                             : p.derived ? "(derived)"
                             : p.ci95 ? fmt::format("[{:.4g}, {:.4g}]", (*p.ci95)[0], (*p.ci95)[1])
                             : p.identifiable ? "(no interval)"
                                              : "(not identifiable)";
      fmt::print("      {:<22} {:>12.5g}  {}{}\n", p.key, p.value, interval,
                 p.at_bound ? "  at bound" : "");
    }
    for (const auto& note : f.notes) fmt::print("      note: {}\n", note);
  }
  if (report.recommended) fmt::print("\nRecommended: {}\n", report.recommendation_reason);
  if (report.apparent && report.apparent->valid) {
    const auto& a = *report.apparent;
    fmt::print(
        "\nPaper-style apparent parameters (seed Eq. 42, tau = T * {:.4f} Pa/N·m{}):\n"
        "  tau = tau0 + K(n)·N^n:     tau0 {:.4g} Pa, K(n) {:.4g} Pa/(rev/s)^n, n {:.4g}\n"
        "  tau = tau0 + mu·gamma_B:   tau0 {:.4g} Pa, mu {:.4g} Pa·s (gamma_B = {:.4f}·N)\n",
        a.stress_per_torque_Pa_per_Nm, a.paper_constants ? ", the paper's constant" : "", a.tau0_Pa,
        a.K_app_Pa_per_rpsn, a.n, a.bingham_tau0_Pa, a.bingham_mu_Pas, a.bingham_rate_per_speed_s);
  }
}

void print_placement(const virtual_rheometer::Placement& p,
                     const virtual_rheometer::AggregateChoice& choice, const std::string& region) {
  fmt::print(
      "aggregate ({}): {} stones, {:.1f} % of {} by volume (asked {:.1f} %; {:.1f} % in stones "
      "under {} spacings of radius stays in the paste); seed {}\n",
      choice.grading_file, p.pieces.size(), 100 * p.placed_fraction, region,
      100 * p.target_fraction, 100 * p.fraction_in_paste, solver::kSmallestAggregateRadiusDp,
      choice.seed);
  for (const auto& c : p.classes) {
    fmt::print(
        "  {:5.2f}–{:5.2f} mm: {:5.1f} % of the aggregate by the curve, {:5.1f} % placed ({} "
        "stones){}\n",
        c.from_mm, c.to_mm, c.target_percent, c.placed_percent, c.pieces,
        c.below_resolution ? ", below the resolution" : "");
  }
}

nlohmann::json placement_json(const virtual_rheometer::Placement& p,
                              const virtual_rheometer::AggregateChoice& choice) {
  nlohmann::json classes = nlohmann::json::array();
  for (const auto& c : p.classes) {
    classes.push_back({{"from_mm", c.from_mm},
                       {"to_mm", c.to_mm},
                       {"target_percent", c.target_percent},
                       {"placed_percent", c.placed_percent},
                       {"stones", c.pieces},
                       {"below_resolution", c.below_resolution}});
  }
  return {{"grading_file", choice.grading_file},
          {"seed", choice.seed},
          {"stones", p.pieces.size()},
          {"target_volume_fraction", p.target_fraction},
          {"placed_volume_fraction", p.placed_fraction},
          {"volume_fraction_left_in_paste", p.fraction_in_paste},
          {"region_volume_m3", p.region_volume_m3},
          {"classes", classes}};
}

nlohmann::json scene_run_json(const virtual_rheometer::SceneRun& r) {
  return {{"dp_m", r.dp_m},
          {"particles", r.particles},
          {"time_s", r.final_time_s},
          {"time_steps", r.steps_taken},
          {"wall_s", r.wall_s},
          {"backend", r.backend},
          {"viscosity_integration", r.viscosity_integration},
          {"stages", r.stages},
          {"dem_sub_steps", r.dem_sub_steps},
          {"phase_wall_s", r.phase_seconds},
          {"events", r.events},
          {"stop_reason", r.stop_reason},
          {"failed", r.failed},
          {"failure", r.failure},
          {"interrupted", r.interrupted},
          {"wall_time_limited", r.wall_time_limited}};
}

nlohmann::json law_json(const analytic::RheologyLaw<double>& law, const std::string& source) {
  int count = 0;
  const auto params = analytic::named_parameters(law, &count);
  nlohmann::json out = {{"model", analytic::to_string(law.kind)}, {"source", source}};
  for (int k = 0; k < count; ++k) out[std::string(params[k].key)] = params[k].value;
  return out;
}

const char* scene_run_status(const virtual_rheometer::SceneRun& r) {
  return r.failed              ? "STOPPED"
         : r.interrupted       ? "INTERRUPTED"
         : r.wall_time_limited ? "CUT SHORT"
                               : "done";
}

void print_scene_run_tail(const virtual_rheometer::SceneRun& r) {
  fmt::print("  implicit viscosity: {} Picard, {} CG iterations\n", r.picard_iterations,
             r.cg_iterations);
  if (r.dem_sub_steps > 0) {
    fmt::print("  aggregate: {} DEM sub-steps ({:.1f} per step)\n", r.dem_sub_steps,
               double(r.dem_sub_steps) / double(std::max(1L, r.steps_taken)));
  }
  for (const auto& [phase, seconds] : r.phase_seconds) {
    fmt::print("  {:<24} {:8.2f} s\n", phase, seconds);
  }
  for (const auto& e : r.events) fmt::print("  {}\n", e);
}

int scene_run_exit(const virtual_rheometer::SceneRun& r) {
  if (!r.failed) return 0;
  fmt::print(stderr, "concal: error: the run failed: {}\n", r.failure);
  return 2;
}

}  // namespace concal::cli
