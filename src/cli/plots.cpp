#include "plots.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "concal/analytic/pipe_flow.hpp"
#include "concal/analytic/rheology.hpp"

namespace concal::cli {

namespace {

using nlohmann::json;
using plot::Colour;
using plot::Panel;
using plot::Series;
using plot::SeriesStyle;

// A number of a result file, NaN where it is null or missing (a measure never reached).
double number(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>()
                                          : std::numeric_limits<double>::quiet_NaN();
}

std::vector<double> numbers(const json& j, const char* key) {
  std::vector<double> out;
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array()) return out;
  for (const auto& v : *it) {
    out.push_back(v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN());
  }
  return out;
}

// A measure's key as an axis label: "slump_mm" is "slump (mm)", "t500_s" "T500 (s)".
std::string measure_label(const std::string& key) {
  const auto unit = key.rfind('_');
  if (unit == std::string::npos) return key;
  std::string name = key.substr(0, unit);
  if (name == "t500") name = "T500";
  std::replace(name.begin(), name.end(), '_', ' ');
  return fmt::format("{} ({})", name, key.substr(unit + 1));
}

// One colour per model, the same in every figure.
Colour model_colour(const std::string& model) {
  const auto kind = analytic::model_kind_from_string(model);
  if (!kind) return Colour::black;
  switch (*kind) {
    case analytic::ModelKind::bingham:
      return Colour::blue;
    case analytic::ModelKind::herschel_bulkley:
      return Colour::vermillion;
    case analytic::ModelKind::modified_bingham:
      return Colour::green;
    case analytic::ModelKind::hbp:
      return Colour::purple;
    case analytic::ModelKind::bi_viscosity:
      return Colour::orange;
    case analytic::ModelKind::newtonian:
      return Colour::sky;
  }
  return Colour::black;
}

// The kept windows (blue) and the breakdown's (grey) as strips, for the log's two panels.
std::vector<Series> window_strips(const json& fit) {
  Series kept = plot::series(SeriesStyle::spans, Colour::blue, "kept window");
  for (const auto& p : fit.at("points")) {
    kept.x_low.push_back(number(p, "window_start_s"));
    kept.x_high.push_back(number(p, "window_end_s"));
  }
  std::vector<Series> strips{kept};
  if (const auto& b = fit.at("breakdown"); b.is_object()) {
    Series breakdown = plot::series(SeriesStyle::spans, Colour::grey, "breakdown (not used)");
    breakdown.x_low.push_back(number(b, "window_start_s"));
    breakdown.x_high.push_back(number(b, "window_end_s"));
    strips.push_back(breakdown);
  }
  return strips;
}

Panel log_panel(const json& fit, const fit::RawLog& log, bool torque) {
  Panel panel;
  panel.title = torque ? "(b) torque" : "(a) speed";
  panel.x_label = "time (s)";
  panel.y_label = torque ? "torque (N·m)" : "speed (rev/s)";
  panel.y_from_zero = true;
  panel.series = window_strips(fit);
  Series trace =
      plot::series(SeriesStyle::line, Colour::black, torque ? "logged torque" : "logged speed");
  trace.x = log.time_s;
  trace.y = torque ? log.torque_Nm : log.speed_rps;
  panel.series.push_back(trace);
  const json& rejected = fit.at("rejected_samples");
  Series crosses = plot::series(SeriesStyle::crosses, Colour::vermillion, "rejected sample");
  crosses.x = numbers(rejected, "time_s");
  crosses.y = numbers(rejected, torque ? "torque_Nm" : "speed_rps");
  if (!crosses.x.empty()) panel.series.push_back(crosses);
  return panel;
}

// The flow curve in torque (stress = false) or converted stress (stress = true).
Panel flow_panel(const json& fit, bool stress) {
  Panel panel;
  panel.title = stress ? "(d) converted flow curve" : "(c) plateaus and fits";
  panel.x_label = stress ? "nominal shear rate (1/s)" : "speed (rev/s)";
  panel.y_label = stress ? "shear stress (Pa)" : "torque (N·m)";
  const char* x_key = stress ? "shear_rate_s" : "speed_rps";
  for (const auto& c : fit.at("curves")) {
    const auto& band = c.at("band95");
    if (!band.is_object()) continue;
    Series s = plot::series(SeriesStyle::band, model_colour(c.at("model")),
                            fmt::format("{} 95 % band", c.at("model").get<std::string>()));
    s.x = numbers(band, x_key);
    s.y_low = numbers(band, stress ? "low_Pa" : "low_Nm");
    s.y_high = numbers(band, stress ? "high_Pa" : "high_Nm");
    panel.series.push_back(s);
  }
  for (const auto& c : fit.at("curves")) {
    const bool chosen = c.at("recommended").get<bool>();
    Series s = plot::series(
        SeriesStyle::line, model_colour(c.at("model")),
        fmt::format("{}{}", c.at("model").get<std::string>(), chosen ? " (recommended)" : ""));
    s.dashed = !chosen;
    s.x = numbers(c, x_key);
    s.y = numbers(c, stress ? "shear_stress_Pa" : "torque_Nm");
    panel.series.push_back(s);
  }
  Series measured = plot::series(SeriesStyle::error_bars, Colour::black, "plateau mean ± sd");
  for (const auto& p : fit.at("points")) {
    const double y = number(p, stress ? "shear_stress_Pa" : "torque_Nm");
    // The sd in stress: the conversion is linear in the torque at a given speed.
    const double per_torque = stress ? y / number(p, "torque_Nm") : 1.0;
    const double sd = per_torque * number(p, "torque_sd_Nm");
    measured.x.push_back(number(p, x_key));
    measured.y.push_back(y);
    measured.y_low.push_back(y - sd);
    measured.y_high.push_back(y + sd);
  }
  panel.series.push_back(measured);
  return panel;
}

// A level across the whole run: a horizontal line from the first sample to the last.
Series level_line(double t0, double t1, double y, Colour colour, const std::string& label) {
  Series line = plot::series(SeriesStyle::line, colour, label);
  line.dashed = true;
  line.x = {t0, t1};
  line.y = {y, y};
  return line;
}

Panel time_panel(const json& slump, bool spread) {
  Panel panel;
  panel.title = spread ? "(b) spread" : "(a) slump";
  panel.x_label = "time (s)";
  panel.y_label = spread ? "spread (mm)" : "slump (mm)";
  panel.y_from_zero = true;
  Series simulated = plot::series(SeriesStyle::line, Colour::black,
                                  spread ? "spread (mean of two diameters)" : "slump");
  for (const auto& m : slump.at("timeseries")) {
    simulated.x.push_back(number(m, "time_s"));
    simulated.y.push_back(number(m, spread ? "spread_mm" : "slump_mm"));
  }
  panel.series.push_back(simulated);
  if (simulated.x.empty()) return panel;
  const double t0 = simulated.x.front(), t1 = simulated.x.back();
  const double arrest =
      number(slump, spread ? "spread_arrest_estimate_mm" : "slump_arrest_estimate_mm");
  if (std::isfinite(arrest)) {
    panel.series.push_back(
        level_line(t0, t1, arrest, Colour::green, "extrapolated to arrest (lower)"));
  }
  const double clear = number(slump, "cone_clear_s");
  if (clear >= 0) {
    Series line = plot::series(SeriesStyle::vertical_lines, Colour::grey, "cone clear");
    line.x = {clear};
    panel.series.push_back(line);
  }
  const json& theory = slump.at("theory");
  if (!spread && theory.value("abrams_cone", false)) {
    Series band =
        plot::series(SeriesStyle::band, Colour::blue,
                     fmt::format("correlations at τy {:.4g} Pa", number(theory, "tau_y_Pa")));
    band.x = {t0, t1};
    band.y_low = {number(theory, "band_low_mm"), number(theory, "band_low_mm")};
    band.y_high = {number(theory, "band_high_mm"), number(theory, "band_high_mm")};
    panel.series.insert(panel.series.begin(), band);
  }
  if (spread && number(theory, "tau_y_Pa") > 0) {
    panel.series.push_back(level_line(t0, t1, number(theory, "roussel_coussot_spread_mm"),
                                      Colour::vermillion, "Roussel–Coussot pancake"));
  }
  const double t500 = number(slump, "t500_s");
  if (spread && std::isfinite(t500)) {
    Series line = plot::series(SeriesStyle::vertical_lines, Colour::purple,
                               fmt::format("T500 {:.2f} s", t500));
    line.x = {t500};
    panel.series.push_back(line);
  }
  return panel;
}

}  // namespace

plot::Figure fit_figure(const json& fit, const fit::RawLog* log) {
  plot::Figure figure;
  figure.title = result_title(fit);
  figure.columns = 2;
  if (log) {
    figure.panels.push_back(log_panel(fit, *log, false));
    figure.panels.push_back(log_panel(fit, *log, true));
  }
  figure.panels.push_back(flow_panel(fit, false));
  figure.panels.push_back(flow_panel(fit, true));
  return figure;
}

std::optional<MouldOutline> mould_outline(const solver::Scene& scene) {
  if (scene.fluid.empty()) return std::nullopt;
  const auto& f = scene.fluid.front();
  if (f.kind != solver::ShapeKind::cone && f.kind != solver::ShapeKind::cylinder) {
    return std::nullopt;
  }
  return MouldOutline{1e3 * f.radius_bottom_m, 1e3 * f.radius_top_m, 1e3 * (f.z_max_m - f.z_min_m)};
}

json slump_theory_json(const virtual_rheometer::SlumpTheory& theory,
                       const std::optional<MouldOutline>& mould) {
  const bool abrams = theory.abrams_cone;
  const auto& band = theory.band;
  return {{"abrams_cone", abrams},
          {"tau_y_Pa", theory.tau_y_Pa},
          {"paste_volume_m3", theory.paste_volume_m3},
          {"hu_de_larrard_slump_mm", abrams ? json(theory.hu_de_larrard_slump_mm) : json()},
          {"roussel_2006_slump_mm", abrams ? json(theory.roussel_2006_slump_mm) : json()},
          {"band_low_mm", abrams ? json(band.low_mm) : json()},
          {"band_high_mm", abrams ? json(band.high_mm) : json()},
          {"correlations_in_range", abrams && band.in_range},
          {"roussel_coussot_spread_mm", theory.roussel_coussot_spread_mm},
          {"mould", mould ? json{{"bottom_radius_mm", mould->bottom_radius_mm},
                                 {"top_radius_mm", mould->top_radius_mm},
                                 {"height_mm", mould->height_mm}}
                          : json()}};
}

plot::Figure slump_figure(const std::string& title, const json& slump) {
  plot::Figure figure;
  figure.title = title;
  figure.columns = 3;
  figure.width_px = 1380;
  figure.panel_height_px = 440;
  Panel profile;
  profile.title = fmt::format("(c) final profile, t = {:.3g} s", number(slump, "final_time_s"));
  profile.x_label = "radius (mm)";
  profile.y_label = "height (mm)";
  profile.y_from_zero = true;
  if (const auto& mould = slump.at("theory").at("mould"); mould.is_object()) {
    Series outline = plot::series(SeriesStyle::line, Colour::grey, "mould");
    outline.dashed = true;
    outline.x = {0, number(mould, "top_radius_mm"), number(mould, "bottom_radius_mm")};
    outline.y = {number(mould, "height_mm"), number(mould, "height_mm"), 0};
    profile.series.push_back(outline);
  }
  Series heap = plot::series(SeriesStyle::line, Colour::blue, "paste top (ring of width dp)");
  heap.x = numbers(slump.at("final_profile"), "radius_mm");
  heap.y = numbers(slump.at("final_profile"), "height_mm");
  profile.series.push_back(heap);
  figure.panels = {time_panel(slump, false), time_panel(slump, true), profile};
  return figure;
}

plot::Figure study_figure(const std::string& title, const json& study) {
  plot::Figure figure;
  figure.title = title;
  std::vector<const json*> resolution;
  for (const auto& row : study.at("runs")) {
    if (row.value("sweep", "") == "resolution") resolution.push_back(&row);
  }
  Panel panel;
  panel.x_label = "wall time (s)";
  panel.y_label = "|difference| (mm)";
  panel.log_x = panel.log_y = true;
  if (!resolution.empty()) {
    const json& finest = *resolution.back();
    panel.title =
        fmt::format("difference from the finest spacing, dp = {:.4g} mm (slump {:.1f} mm)",
                    1e3 * number(finest, "dp_m"), number(finest, "slump_mm"));
    Series slump = plot::series(SeriesStyle::points, Colour::blue, "slump");
    Series area = plot::series(SeriesStyle::points, Colour::vermillion, "area-equivalent spread");
    for (std::size_t i = 0; i + 1 < resolution.size(); ++i) {
      const json& row = *resolution[i];
      const std::string label = fmt::format("dp {:.3g} mm", 1e3 * number(row, "dp_m"));
      slump.x.push_back(number(row, "wall_s"));
      slump.y.push_back(std::abs(number(row, "slump_mm") - number(finest, "slump_mm")));
      slump.point_labels.push_back(label);
      area.x.push_back(number(row, "wall_s"));
      area.y.push_back(std::abs(number(row, "spread_area_mm") - number(finest, "spread_area_mm")));
      area.point_labels.push_back(label);
    }
    panel.series = {slump, area};
  }
  figure.panels = {panel};
  return figure;
}

plot::Figure vane_figure(const std::string& title, const virtual_rheometer::VaneResult& r) {
  plot::Figure figure;
  figure.title = title;
  figure.columns = 3;
  figure.width_px = 1380;
  figure.panel_height_px = 440;
  Panel log;
  log.title = "(a) simulated log";
  log.x_label = "time (s)";
  log.y_label = "torque (N·m)";
  log.y_from_zero = true;
  Series windows = plot::series(SeriesStyle::spans, Colour::blue, "averaging window");
  for (const auto& s : r.steps) {
    windows.x_low.push_back(s.from_s);
    windows.x_high.push_back(s.to_s);
  }
  Series torque = plot::series(SeriesStyle::line, Colour::black, "torque");
  for (const auto& sample : r.log) {
    torque.x.push_back(sample.time_s);
    torque.y.push_back(sample.torque_Nm);
  }
  log.series = {windows, torque};

  Panel flow;
  flow.title = "(b) steps against the models";
  flow.x_label = "speed (rev/s)";
  flow.y_label = "torque (N·m)";
  flow.y_from_zero = true;
  Series simulated = plot::series(SeriesStyle::error_bars, Colour::black, "simulated ± sd");
  Series six = plot::series(SeriesStyle::line, Colour::blue, "six-region model");
  Series rr = plot::series(SeriesStyle::line, Colour::vermillion, "Reiner–Riwlin");
  six.dashed = rr.dashed = true;
  std::vector<const virtual_rheometer::VaneStep*> by_speed;
  for (const auto& s : r.steps) by_speed.push_back(&s);
  std::sort(by_speed.begin(), by_speed.end(),
            [](const auto* a, const auto* b) { return a->speed_rps < b->speed_rps; });
  for (const auto* s : by_speed) {
    simulated.x.push_back(s->speed_rps);
    simulated.y.push_back(s->torque_Nm);
    simulated.y_low.push_back(s->torque_Nm - s->torque_sd_Nm);
    simulated.y_high.push_back(s->torque_Nm + s->torque_sd_Nm);
    if (std::isfinite(s->six_region_torque_Nm)) {
      six.x.push_back(s->speed_rps);
      six.y.push_back(s->six_region_torque_Nm);
    }
    rr.x.push_back(s->speed_rps);
    rr.y.push_back(s->reiner_riwlin_torque_Nm);
  }
  flow.series = {six, rr, simulated};

  Panel turning;
  turning.title = "(c) turning at mid-height";
  turning.x_label = "radius (mm)";
  turning.y_label = "u_θ / (ω r_tip)";
  turning.y_from_zero = true;
  constexpr std::array<Colour, 7> kStepColours = {Colour::blue,   Colour::vermillion, Colour::green,
                                                  Colour::purple, Colour::orange,     Colour::sky,
                                                  Colour::black};
  for (std::size_t k = 0; k < r.steps.size(); ++k) {
    Series ring = plot::series(SeriesStyle::line, kStepColours[k % kStepColours.size()],
                               fmt::format("{:.3g} rev/s", r.steps[k].speed_rps));
    for (const auto& p : r.steps[k].profile) {
      ring.x.push_back(1e3 * p.radius_m);
      ring.y.push_back(p.turning);
    }
    turning.series.push_back(ring);
  }
  Series tip = plot::series(SeriesStyle::vertical_lines, Colour::grey, "blade tip");
  tip.x = {1e3 * 0.5 * r.geometry.vane_diameter_m};
  turning.series.push_back(tip);
  figure.panels = {log, flow, turning};
  return figure;
}

plot::Figure pump_figure(const std::string& title, const virtual_rheometer::PumpResult& r) {
  plot::Figure figure;
  figure.title = title;
  figure.columns = 2;
  figure.width_px = 1100;
  figure.panel_height_px = 440;
  Panel pressure;
  pressure.title = "(a) pressure on the piston";
  pressure.x_label = "time (s)";
  pressure.y_label = "pressure (kPa)";
  pressure.y_from_zero = true;
  Series steady = plot::series(SeriesStyle::spans, Colour::blue, "steady part");
  if (!r.series.empty()) {
    steady.x_low = {r.steady_from_s};
    steady.x_high = {r.series.back().time_s};
  }
  Series simulated = plot::series(SeriesStyle::line, Colour::black, "simulated");
  Series reference = plot::series(SeriesStyle::line, Colour::vermillion, "steady flow's G·L");
  reference.dashed = true;
  for (const auto& s : r.series) {
    simulated.x.push_back(s.time_s);
    simulated.y.push_back(1e-3 * s.pressure_Pa);
    if (s.time_s >= r.ramp_s) {
      reference.x.push_back(s.time_s);
      reference.y.push_back(1e-3 * r.reference_gradient_Pa_m * s.column_m);
    }
  }
  pressure.series = {steady, reference, simulated};

  Panel profile;
  profile.title = "(b) speed across the pipe, half way along";
  profile.x_label = "radius (mm)";
  profile.y_label = "u_z / piston speed";
  profile.y_from_zero = true;
  Series rings = plot::series(SeriesStyle::points, Colour::black, "simulated");
  Series flow = plot::series(SeriesStyle::line, Colour::vermillion, "steady flow");
  flow.dashed = true;
  for (const auto& ring : r.profile) {
    if (ring.particles == 0) continue;
    rings.x.push_back(1e3 * ring.radius_m);
    rings.y.push_back(ring.speed_over_piston);
  }
  constexpr int kCurvePoints = 101;
  const double R = 0.5 * r.pipe_diameter_m;
  for (int k = 0; k < kCurvePoints; ++k) {
    const double radius = R * k / (kCurvePoints - 1);
    flow.x.push_back(1e3 * radius);
    flow.y.push_back(analytic::pipe_speed_ms(r.law, R, r.reference_gradient_Pa_m, radius) /
                     r.piston_speed_ms);
  }
  profile.series = {flow, rings};
  if (r.plug_radius_m > 0 && analytic::yield_stress_Pa(r.law) > 0) {
    Series plug = plot::series(SeriesStyle::vertical_lines, Colour::grey, "plug's edge");
    plug.x = {1e3 * r.plug_radius_m};
    profile.series.push_back(plug);
  }
  figure.panels = {pressure, profile};
  return figure;
}

std::vector<MeasuredValue> measured_values(const json& calibration) {
  std::vector<MeasuredValue> out;
  const json& measured = calibration.at("measured");
  for (const auto& [key, value] : measured.items()) {
    const auto unit = key.rfind('_');
    if (unit == std::string::npos || key.find("_sd_") != std::string::npos) continue;
    const std::string sd_key = key.substr(0, unit) + "_sd" + key.substr(unit);
    out.push_back({key, value.get<double>(), number(measured, sd_key.c_str())});
  }
  return out;
}

plot::Figure calibration_figure(const std::string& title, const json& calibration) {
  plot::Figure figure;
  figure.title = title;
  figure.columns = 2;
  const json& evaluations = calibration.at("evaluations");
  Panel misfit;
  misfit.title = "(a) misfit of each simulation";
  misfit.x_label = "evaluation";
  misfit.y_label = "misfit (sum of squared sd)";
  misfit.log_y = true;
  std::vector<std::string> levels;
  for (const auto& e : evaluations) {
    const std::string level = e.at("fidelity");
    if (std::find(levels.begin(), levels.end(), level) == levels.end()) levels.push_back(level);
  }
  constexpr std::array<Colour, 4> kLevelColours = {Colour::sky, Colour::blue, Colour::green,
                                                   Colour::purple};
  for (std::size_t l = 0; l < levels.size(); ++l) {
    Series points =
        plot::series(SeriesStyle::points, kLevelColours[l % kLevelColours.size()], levels[l]);
    for (std::size_t i = 0; i < evaluations.size(); ++i) {
      if (evaluations[i].at("fidelity") != levels[l]) continue;
      points.x.push_back(static_cast<double>(i + 1));
      // A misfit of 0 has no place on a log axis: floored at 1e-6 sd².
      points.y.push_back(std::max(number(evaluations[i], "misfit"), 1e-6));
    }
    misfit.series.push_back(points);
  }
  figure.panels.push_back(misfit);
  char letter = 'b';
  for (const auto& [key, measured, sd] : measured_values(calibration)) {
    const auto unit = key.rfind('_');
    Panel panel;
    panel.title = fmt::format("({}) {}", letter++, measure_label(key));
    panel.x_label = "evaluation";
    panel.y_label = measure_label(key);
    Series band = plot::series(SeriesStyle::band, Colour::vermillion,
                               fmt::format("measured {:.4g} ± {:.3g}", measured, sd));
    band.x = {1.0, static_cast<double>(std::max<std::size_t>(evaluations.size(), 2))};
    band.y_low = {measured - sd, measured - sd};
    band.y_high = {measured + sd, measured + sd};
    Series simulated = plot::series(SeriesStyle::points, Colour::blue, "simulated");
    Series bounded = plot::series(SeriesStyle::crosses, Colour::grey, "not reached by (s)");
    const std::string bound_key = key.substr(0, unit) + "_not_reached_by_s";
    for (std::size_t i = 0; i < evaluations.size(); ++i) {
      const json& sim = evaluations[i].at("simulated");
      const double v = number(sim, key.c_str());
      const double b = number(sim, bound_key.c_str());
      if (std::isfinite(v)) {
        simulated.x.push_back(static_cast<double>(i + 1));
        simulated.y.push_back(v);
      } else if (std::isfinite(b)) {
        bounded.x.push_back(static_cast<double>(i + 1));
        bounded.y.push_back(b);
      }
    }
    panel.series = {band, simulated};
    if (!bounded.x.empty()) panel.series.push_back(bounded);
    figure.panels.push_back(panel);
  }
  return figure;
}

std::string result_kind(const json& result) {
  if (!result.is_object()) return "";
  if (result.contains("curves") && result.contains("points")) return "fit";
  if (result.contains("timeseries") && result.contains("final_profile")) return "slump";
  if (result.contains("evaluations") && result.contains("measured")) return "calibration";
  if (result.contains("runs") && result.contains("model_source")) return "study";
  return "";
}

std::string result_title(const json& result) {
  const std::string kind = result_kind(result);
  if (kind == "fit") return fmt::format("concal fit {}", result.value("input", ""));
  if (kind == "slump") {
    std::string params;
    const json given = result.value("params", json::object());
    for (const auto& [key, value] : given.items()) {
      params += fmt::format(" {} = {:.4g}", key, value.get<double>());
    }
    return fmt::format("concal simulate-slump: {}{}", result.value("model", "the scene's law"),
                       params);
  }
  if (kind == "calibration") {
    return fmt::format("concal calibrate: {} ({})", result.value("model", ""),
                       result.value("converged", false) ? "converged" : "not converged");
  }
  // The backend up to its device, "cuda (float, NVIDIA H100 80GB HBM3)", not its tuning.
  const json& runs = result.at("runs");
  std::string backend = runs.empty() ? "" : runs.front().value("backend", "");
  backend = backend.substr(
      0, backend.find(')') == std::string::npos ? backend.size() : backend.find(')') + 1);
  return fmt::format("concal study slump: {}{}", result.value("model_source", ""),
                     backend.empty() ? "" : " on " + backend);
}

plot::Figure result_figure(const json& result, const fit::RawLog* log) {
  const std::string kind = result_kind(result);
  const std::string title = result_title(result);
  if (kind == "fit") return fit_figure(result, log);
  if (kind == "slump") return slump_figure(title, result);
  if (kind == "calibration") return calibration_figure(title, result);
  return study_figure(title, result);
}

}  // namespace concal::cli
