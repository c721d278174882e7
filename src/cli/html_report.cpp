#include "html_report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <regex>

#include "concal/analytic/errors.hpp"
#include "concal/plot/render.hpp"
#include "plots.hpp"
#include "report.hpp"

namespace concal::cli {

namespace {

using nlohmann::json;

// What each result must hold for its section (and its figure) to be drawn.
const std::vector<std::string>& required_keys(const std::string& kind) {
  static const std::vector<std::string> fit = {
      "input", "conversion", "points", "fits", "curves", "rejected_samples", "recommended_model"};
  static const std::vector<std::string> slump = {"slump_mm",    "spread_mm",     "timeseries",
                                                 "theory",      "final_profile", "stop_reason",
                                                 "final_time_s"};
  static const std::vector<std::string> calibration = {"measured", "simulated", "evaluations",
                                                       "params", "converged"};
  return kind == "fit" ? fit : kind == "slump" ? slump : calibration;
}

std::string number_text(const json& v, const char* format = "{:.4g}") {
  if (!v.is_number()) return "–";
  return fmt::format(fmt::runtime(format), v.get<double>());
}

std::string text_of(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return "";
  return it->is_string() ? it->get<std::string>() : it->dump();
}

// The SVG document as an element of the page: its XML prologue dropped, scaled to the column.
std::string inline_svg(const plot::Figure& figure) {
  std::string svg = plot::render_svg(figure);
  const auto start = svg.find("<svg");
  if (start != std::string::npos) svg.erase(0, start);
  svg = std::regex_replace(svg, std::regex(R"(<svg\s)"), "<svg class=\"figure\" ",
                           std::regex_constants::format_first_only);
  svg = std::regex_replace(svg, std::regex(R"(width="[0-9.]+pt"\s*height="[0-9.]+pt")"),
                           "width=\"100%\"", std::regex_constants::format_first_only);
  return svg;
}

std::string provenance_row(const char* what, const ReportSource& s) {
  return fmt::format(
      "<tr><td>{}</td><td><code>{}</code></td><td><code>{}</code></td><td>{}</td></tr>\n", what,
      html_escape(s.path), html_escape(text_of(s.result, "command")),
      html_escape(text_of(s.result, "concal_version")));
}

std::string fit_section(const ReportInputs& in, std::vector<std::string>* warnings) {
  const json& f = in.fit->result;
  std::string h = "<section><h2>Flow curve from the vane log</h2>\n";
  const json& conversion = f.at("conversion");
  const json g = conversion.value("geometry", json::object());
  const auto mm = [&](const char* key) {
    const json& v = g.value(key, json());
    return v.is_number() ? fmt::format("{:.4g}", 1e3 * v.get<double>()) : std::string("–");
  };
  h += fmt::format(
      "<p>Log <code>{}</code>, converted with the <b>{}</b> model; vane {} × {} mm in a "
      "container of {} mm ({} mm below, {} mm above).</p>\n",
      html_escape(text_of(f, "input")), html_escape(text_of(conversion, "conversion")),
      mm("vane_diameter_m"), mm("vane_height_m"), mm("container_diameter_m"), mm("depth_below_m"),
      mm("depth_above_m"));
  h += "<h3>Plateaus</h3>\n<table class=\"plateaus\"><thead><tr><th>#</th><th>speed (rev/s)</th>"
       "<th>torque (N·m)</th><th>sd (N·m)</th><th>shear stress (Pa)</th><th>nominal rate "
       "(1/s)</th><th>kept / rejected samples</th><th>window (s)</th><th>steady</th></tr>"
       "</thead><tbody>\n";
  int k = 0;
  for (const auto& p : f.at("points")) {
    h += fmt::format(
        "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} / "
        "{}</td><td>{} – {}</td><td>{}</td></tr>\n",
        ++k, number_text(p.at("speed_rps"), "{:.4f}"), number_text(p.at("torque_Nm"), "{:.4f}"),
        number_text(p.at("torque_sd_Nm"), "{:.4f}"), number_text(p.at("shear_stress_Pa"), "{:.1f}"),
        number_text(p.at("shear_rate_s"), "{:.3f}"), text_of(p, "samples_kept"),
        text_of(p, "samples_rejected"), number_text(p.at("window_start_s"), "{:.1f}"),
        number_text(p.at("window_end_s"), "{:.1f}"),
        p.value("steady", true) ? "yes" : "<b>no (drift)</b>");
  }
  h += "</tbody></table>\n";
  if (const auto& b = f.value("breakdown", json()); b.is_object()) {
    h +=
        fmt::format("<p>The first plateau ({} rev/s) is the breakdown (pre-shear), not used.</p>\n",
                    number_text(b.at("speed_rps"), "{:.3f}"));
  }
  const std::string recommended = text_of(f, "recommended_model");
  h += "<h3>Fits (in torque, through the forward model; 95 % intervals)</h3>\n<table "
       "class=\"fits\"><thead><tr><th>model</th><th>parameters</th><th>RMSE (N·m)</th>"
       "<th>R²</th><th>AICc</th></tr></thead><tbody>\n";
  for (const auto& fit : f.at("fits")) {
    const std::string model = fit.at("model");
    std::string params;
    for (const auto& [key, value] : fit.at("params").items()) {
      const json ci = fit.at("ci95").value(key, json());
      params += fmt::format(
          "<div><code>{}</code> = {}{}</div>", html_escape(key), number_text(value, "{:.4g}"),
          ci.is_array()
              ? fmt::format(" [{}, {}]", number_text(ci[0], "{:.4g}"), number_text(ci[1], "{:.4g}"))
              : std::string());
    }
    const bool chosen = model == recommended;
    h += fmt::format(
        "<tr{}><td>{}{}{}</td><td class=\"params\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
        chosen ? " class=\"recommended\"" : "", html_escape(model), chosen ? " (recommended)" : "",
        fit.value("converged", false) ? "" : " <b>not converged</b>", params,
        number_text(fit.at("rmse_Nm"), "{:.4g}"), number_text(fit.at("r2"), "{:.5f}"),
        number_text(fit.value("aicc", json()), "{:.2f}"));
  }
  h += "</tbody></table>\n";
  if (!recommended.empty()) {
    h += fmt::format("<p><b>Recommended: {}.</b> {}</p>\n", html_escape(recommended),
                     html_escape(text_of(f, "recommendation_reason")));
  }
  for (const auto& w : f.value("warnings", json::array()))
    warnings->push_back(w.get<std::string>());
  h += inline_svg(fit_figure(f, in.log ? &*in.log : nullptr));
  if (!in.log) {
    h += fmt::format(
        "<p class=\"note\">The log <code>{}</code> could not be read from here, so "
        "the log's own panels are not drawn.</p>\n",
        html_escape(text_of(f, "input")));
  }
  return h + "</section>\n";
}

std::string slump_section(const ReportInputs& in, std::vector<std::string>* warnings) {
  const json& s = in.slump->result;
  const json& theory = s.at("theory");
  std::string params;
  const json given = s.value("params", json::object());
  for (const auto& [key, value] : given.items()) {
    params += fmt::format(" <code>{}</code> = {}", html_escape(key), number_text(value));
  }
  std::string h = "<section><h2>Slump test, simulated</h2>\n";
  h += fmt::format(
      "<p>{} paste ({}):{}; density {} kg/m³; particle spacing {} mm; plate {}; {}.</p>\n",
      html_escape(text_of(s, "model")), html_escape(text_of(s, "model_source")), params,
      number_text(s.value("density_kgm3", json())),
      s.contains("dp_m") ? number_text(json(1e3 * s.at("dp_m").get<double>())) : "–",
      html_escape(text_of(s, "plate")), html_escape(text_of(s, "stop_reason")));
  h += "<table class=\"slump\"><thead><tr><th></th><th>simulated</th><th>at arrest (lower "
       "estimate)</th><th>theory</th></tr></thead><tbody>\n";
  h += fmt::format("<tr><td>slump (mm)</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                   number_text(s.at("slump_mm"), "{:.1f}"),
                   number_text(s.value("slump_arrest_estimate_mm", json()), "{:.1f}"),
                   theory.value("abrams_cone", false)
                       ? fmt::format("{} – {} (Roussel 2006 {}, Hu–de Larrard {})",
                                     number_text(theory.at("band_low_mm"), "{:.0f}"),
                                     number_text(theory.at("band_high_mm"), "{:.0f}"),
                                     number_text(theory.at("roussel_2006_slump_mm"), "{:.0f}"),
                                     number_text(theory.at("hu_de_larrard_slump_mm"), "{:.0f}"))
                       : std::string("no correlation for this mould"));
  h += fmt::format(
      "<tr><td>spread (mm)</td><td>{}</td><td>{}</td><td>{} (Roussel–Coussot)</td></tr>\n",
      number_text(s.at("spread_mm"), "{:.1f}"),
      number_text(s.value("spread_arrest_estimate_mm", json()), "{:.1f}"),
      number_text(theory.value("roussel_coussot_spread_mm", json()), "{:.0f}"));
  h += fmt::format("<tr><td>T500 (s)</td><td>{}</td><td></td><td></td></tr>\n",
                   s.value("t500_s", json()).is_number() ? number_text(s.at("t500_s"), "{:.2f}")
                                                         : std::string("not reached"));
  h += "</tbody></table>\n";
  h += fmt::format("<p>{} particles, {} steps, {} s of wall time on {}.</p>\n",
                   text_of(s, "particles"), text_of(s, "steps"),
                   number_text(s.value("wall_s", json()), "{:.1f}"),
                   html_escape(text_of(s, "backend")));
  for (const auto& e : s.value("events", json::array())) {
    const std::string event = e.get<std::string>();
    if (event.rfind("WARNING", 0) == 0) warnings->push_back("slump: " + event);
  }
  h += inline_svg(slump_figure("the slump over time and its final heap", s));
  return h + "</section>\n";
}

std::string calibration_section(const ReportInputs& in) {
  const json& c = in.calibration->result;
  std::string h = "<section><h2>Calibration against the measured slump</h2>\n";
  h += fmt::format("<p>{}: {}.</p>\n",
                   c.value("converged", false) ? "Converged" : "<b>Not converged</b>",
                   html_escape(text_of(c, "message")));
  h += "<table class=\"calibration\"><thead><tr><th>parameter</th><th>value</th><th>95 %"
       "</th></tr></thead><tbody>\n";
  for (const auto& [key, value] : c.at("params").items()) {
    const json ci = c.value("ci95", json::object()).value(key, json());
    h += fmt::format("<tr><td><code>{}</code></td><td>{}</td><td>{}</td></tr>\n", html_escape(key),
                     number_text(value),
                     ci.is_array() ? fmt::format("{} – {}", number_text(ci[0]), number_text(ci[1]))
                                   : std::string("–"));
  }
  const json fixed = c.value("fixed", json::object());
  for (const auto& [key, value] : fixed.items()) {
    h += fmt::format("<tr><td><code>{}</code></td><td>{}</td><td>fixed</td></tr>\n",
                     html_escape(key), number_text(value));
  }
  h += "</tbody></table>\n<table class=\"measures\"><thead><tr><th>measure</th><th>measured"
       "</th><th>sd</th><th>simulated at the optimum</th></tr></thead><tbody>\n";
  for (const auto& m : measured_values(c)) {
    h += fmt::format("<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                     html_escape(m.key), number_text(json(m.value)),
                     number_text(std::isfinite(m.sd) ? json(m.sd) : json()),
                     number_text(c.at("simulated").value(m.key, json())));
  }
  h += "</tbody></table>\n";
  for (const auto& line : c.value("identifiability", json::array())) {
    h += fmt::format("<p>{}</p>\n", html_escape(line.get<std::string>()));
  }
  h += fmt::format("<p>{} simulations; misfit {}.</p>\n", c.at("evaluations").size(),
                   number_text(c.value("misfit", json()), "{:.3g}"));
  h += inline_svg(calibration_figure("the search", c));
  return h + "</section>\n";
}

}  // namespace

std::string html_escape(const std::string& text) {
  std::string out;
  for (char ch : text) {
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += ch;
    }
  }
  return out;
}

void check_report_source(const ReportSource& source, const char* kind) {
  const std::string k = kind;
  const char* command = k == "fit" ? "fit" : k == "slump" ? "simulate-slump" : "calibrate";
  if (!source.result.is_object()) {
    throw InputError(fmt::format("{}: not a result of concal {} --json", source.path, command));
  }
  for (const auto& key : required_keys(k)) {
    if (!source.result.contains(key)) {
      throw InputError(fmt::format(
          "{}: not a concal {} --json result of this version (it has no '{}'); make it again "
          "with concal {} ... --json FILE",
          source.path, command, key, command));
    }
  }
}

std::string html_report(const ReportInputs& in) {
  std::vector<std::string> warnings;
  std::string body;
  if (in.fit) body += fit_section(in, &warnings);
  if (in.slump) body += slump_section(in, &warnings);
  if (in.calibration) body += calibration_section(in);
  std::string warning_box;
  if (!warnings.empty()) {
    warning_box = "<section class=\"warnings\"><h2>Warnings</h2><ul>\n";
    for (const auto& w : warnings) warning_box += "<li>" + html_escape(w) + "</li>\n";
    warning_box += "</ul></section>\n";
  }
  std::string provenance =
      "<section><h2>How this was made</h2>\n<table class=\"provenance\"><thead><tr><th></th>"
      "<th>file</th><th>command</th><th>concal</th></tr></thead><tbody>\n";
  if (in.fit) provenance += provenance_row("fit", *in.fit);
  if (in.slump) provenance += provenance_row("slump", *in.slump);
  if (in.calibration) provenance += provenance_row("calibration", *in.calibration);
  provenance += fmt::format(
      "<tr><td>this page</td><td></td><td><code>{}</code></td><td>{}</td></tr>\n</tbody></table>"
      "<p>Made {}.</p></section>\n",
      html_escape(command_line()), CONCAL_VERSION, html_escape(in.generated_utc));
  const std::string notes =
      in.notes.empty() ? "" : "<p class=\"notes\">" + html_escape(in.notes) + "</p>\n";
  return fmt::format(R"(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{0} — concal report</title>
<style>
body {{ font-family: sans-serif; max-width: 1400px; margin: 2em auto; padding: 0 1em; color: #222; }}
h1 {{ margin-bottom: 0.2em; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1em; }}
th, td {{ border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; vertical-align: top; }}
th {{ background: #f0f0f0; }}
td:first-child, th:first-child, td.params {{ text-align: left; }}
tr.recommended {{ background: #e6f2fa; font-weight: bold; }}
.warnings {{ background: #fff4e5; border-left: 4px solid #d55e00; padding: 0.5em 1em; }}
.note {{ color: #555; }}
svg.figure {{ display: block; margin: 1em 0; height: auto; }}
code {{ font-size: 0.95em; }}
</style>
</head>
<body>
<h1>{0}</h1>
<p class="subtitle">concal {1} report, {2}</p>
{3}{4}{5}{6}</body>
</html>
)",
                     html_escape(in.title), CONCAL_VERSION, html_escape(in.generated_utc), notes,
                     warning_box, body, provenance);
}

}  // namespace concal::cli
