// `concal validate-slump`: the validation suite of the virtual slump, all cases at once,
// checked against slump theory; the exit status says whether every check passed.
#include <fmt/format.h>
#include <algorithm>
#include <functional>
#include <nlohmann/json.hpp>
#include <utility>

#include "commands.hpp"
#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"
#include "concal/analytic/slump.hpp"
#include "concal/solver/device.hpp"
#include "concal/virtual_rheometer/slump_validation.hpp"
#include "slump_json.hpp"

namespace concal::cli {

using nlohmann::json;
namespace vr = virtual_rheometer;

void add_validate_slump_command(CLI::App& app, ValidateSlumpArgs& a, std::function<int()>& run) {
  CLI::App* cmd = app.add_subcommand(
      "validate-slump",
      "The virtual slump's validation suite (yield-stress table, band, monotony, spread regime, "
      "hard cases); exit status 3 when a check fails");
  cmd->add_option("--dp-m", a.dp_m, "Particle spacing of the slump-regime cases [m]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--spread-dp-m", a.spread_dp_m,
                  "Particle spacing of the spread-regime cases (thin layers) [m]")
      ->check(positive_number())
      ->capture_default_str();
  cmd->add_option("--t-end-s", a.t_end_s,
                  "Run every case on to this end time (never shorter than its own; its plateau "
                  "scaled with it) to judge it nearer arrest [s]")
      ->check(positive_number());
  add_rest_rule_options(cmd, a.rest_speed_ms, a.rest_hold_s);
  cmd->add_option("--cases", a.cases, "Only these cases, comma separated (default: all)")
      ->delimiter(',');
  cmd->add_option("--jobs", a.jobs,
                  "Cases run at a time, one thread and CUDA stream each (0: all on CUDA, 1 on the "
                  "CPU)")
      ->check(non_negative_number())
      ->capture_default_str();
  cmd->add_option("--backend", a.backend, "auto, cpu, cuda, or cpu-float")
      ->check(CLI::IsMember({"auto", "cpu", "cuda", "cpu-float"}))
      ->capture_default_str();
  cmd->add_option("--max-wall-s", a.max_wall_s, "End each case after this much wall time [s]")
      ->check(non_negative_number());
  cmd->add_option("--json", a.json_out, "Write cases and checks as JSON (atomically)");
  cmd->add_flag("--list", a.list, "List the cases and exit");
  cmd->callback([&run, &a] { run = [&a] { return run_validate_slump(a); }; });
}

int run_validate_slump(const ValidateSlumpArgs& a) {
  check_paths({}, {{"--json", a.json_out}});
  std::vector<vr::SlumpCase> cases;
  const auto all = vr::slump_validation_cases();
  // The name column fits the longest case name, so the table stays aligned whatever cases exist.
  const int name_width =
      static_cast<int>(std::max_element(all.begin(), all.end(), [](const auto& x, const auto& y) {
                         return x.name.size() < y.name.size();
                       })->name.size());
  for (const auto& c : all) {
    if (a.cases.empty() || std::find(a.cases.begin(), a.cases.end(), c.name) != a.cases.end()) {
      cases.push_back(a.t_end_s ? vr::run_on_to(c, *a.t_end_s) : c);
    }
  }
  for (const auto& name : a.cases) {
    if (std::none_of(all.begin(), all.end(), [&](const auto& c) { return c.name == name; })) {
      throw InputError(fmt::format("--cases: no case '{}' (see --list)", name));
    }
  }
  if (a.list) {
    for (const auto& c : all) {
      fmt::print(
          "{:<{}} tau_y {:>6.0f} Pa, mu_p {:>6.0f} Pa·s, plateau {:.3g} Pa·s, rho {:.0f}, "
          "cone lifted at {:.2g} m/s, {} plate, {:.0f} s{}{}\n",
          c.name, name_width, c.tau_y_Pa, c.mu_p_Pas, c.mu_max_Pas, c.density_kgm3, c.lift_speed_ms,
          c.plate_slip ? "slip" : "no-slip", c.end_time_s,
          c.stop_at_rest ? "" : " (no rest rule: judged at arrest)",
          c.regime == vr::SlumpRegime::spread      ? ", spread regime"
          : c.regime == vr::SlumpRegime::newtonian ? ", Newtonian"
                                                   : "");
    }
    return 0;
  }
  const solver::Backend backend = solver::choose_backend(a.backend);
  const int jobs =
      a.jobs > 0 ? a.jobs : (backend == solver::Backend::cuda ? static_cast<int>(cases.size()) : 1);
  vr::SlumpSettings settings;
  settings.max_wall_s = a.max_wall_s;
  settings.rest_speed_ms = a.rest_speed_ms;
  settings.rest_hold_s = a.rest_hold_s;
  fmt::print(
      "concal validate-slump: {} cases, {} at a time on {}; dp {:.4g} m (spread cases {:.4g} "
      "m); {}; at rest below {:.3g} m/s for {:.3g} s (cases judged at arrest: no rest rule)\n",
      cases.size(), jobs, solver::to_string(backend), a.dp_m, a.spread_dp_m,
      a.t_end_s ? fmt::format("run on to {:.3g} s, plateaus scaled with it", *a.t_end_s)
                : std::string("each case to its own end time"),
      a.rest_speed_ms, a.rest_hold_s);
  const auto runs = vr::run_slump_cases(
      cases, a.dp_m, a.spread_dp_m, backend, settings, jobs,
      [name_width](const vr::SlumpCaseRun& run) {
        fmt::print("  {:<{}} slump {:6.1f} mm, spread {:6.1f} mm, {} ({:.0f} s)\n", run.c.name,
                   name_width, run.r.final.slump_mm, run.r.final.spread_mm,
                   run.r.stopped ? "at rest" : run.r.stop_reason, run.r.wall_s);
        std::fflush(stdout);
      });
  fmt::print(
      "\n{:<{}} {:>6} {:>6} {:>5} {:>4} {:>5} {:>7} {:>7} {:>7} {:>7} {:>9} {:>6} {:>6} {:>5} "
      "{:>7} {:>7} {:>6}\n",
      "case", name_width, "tau_y", "mu_p", "rho", "lift", "dp", "slump", "arrest", "spread",
      "area_d", "band", "R-C", "seed", "rest", "t [s]", "steps", "wall");
  json cases_json = json::array();
  for (const auto& run : runs) {
    const auto& c = run.c;
    const auto& r = run.r;
    const auto band = analytic::slump_correlation_band(c.tau_y_Pa, c.density_kgm3);
    const double rc_mm = analytic::abrams_pancake_spread_mm(c.tau_y_Pa, c.density_kgm3);
    fmt::print(
        "{:<{}} {:>6.0f} {:>6.4g} {:>5.0f} {:>4.2g} {:>5.1f} {:>7.1f} {:>7} {:>7.1f} {:>7.1f} "
        "{:>4.0f}–{:<4.0f} {:>6.0f} {:>6} {:>5} {:>7.2f} {:>7} {:>6.0f}\n",
        c.name, name_width, c.tau_y_Pa, c.mu_p_Pas, c.density_kgm3, c.lift_speed_ms, 1e3 * r.dp_m,
        r.final.slump_mm,
        r.arrest_slump_mm.valid ? fmt::format("≥{:.1f}", r.arrest_slump_mm.arrested) : "-",
        r.final.spread_mm, r.final.spread_area_mm, band.low_mm, band.high_mm, rc_mm,
        c.seed_slump_mm > 0 ? fmt::format("{:.0f}", c.seed_slump_mm) : "-",
        r.stopped ? "yes" : "no", r.final_time_s, r.steps, r.wall_s);
    json entry = slump_result_json(r);
    entry.update({{"name", c.name},
                  {"tau_y_Pa", c.tau_y_Pa},
                  {"mu_p_Pas", c.mu_p_Pas},
                  {"mu_max_Pas", c.mu_max_Pas},
                  {"density_kgm3", c.density_kgm3},
                  {"lift_speed_ms", c.lift_speed_ms},
                  {"plate", c.plate_slip ? "slip" : "no-slip"},
                  {"band_low_mm", band.low_mm},
                  {"band_high_mm", band.high_mm},
                  {"correlations_low_mm", band.correlations_low_mm},
                  {"correlations_high_mm", band.correlations_high_mm},
                  {"roussel_coussot_spread_mm", rc_mm},
                  {"seed_slump_mm", c.seed_slump_mm}});
    cases_json.push_back(std::move(entry));
  }
  fmt::print(
      "(mm; arrest: a run still moving at its end extrapolated to arrest, a lower estimate "
      "(1/t^n, Matson & Hogg 2007); lift: the cone's speed [m/s]; band: Hu–de Larrard with its "
      "stated 195 Pa and "
      "Roussel 2006; R-C: "
      "Roussel–Coussot pancake diameter; seed: the paper's simulated slump, with "
      "aggregates)\n\nchecks:\n");
  const auto checks = vr::check_slump_validation(runs);
  int passed = 0;
  json checks_json = json::array();
  for (const auto& check : checks) {
    passed += check.pass;
    fmt::print("  {} {}: {}\n", check.pass ? "PASS" : "FAIL", check.name, check.detail);
    checks_json.push_back({{"name", check.name}, {"detail", check.detail}, {"pass", check.pass}});
  }
  fmt::print("{} of {} checks pass\n", passed, checks.size());
  if (!a.json_out.empty()) {
    write_file_atomically(a.json_out, json{{"cases", cases_json},
                                           {"checks", checks_json},
                                           {"all_pass", passed == static_cast<int>(checks.size())}}
                                              .dump(2) +
                                          "\n");
  }
  return passed == static_cast<int>(checks.size()) ? 0 : 3;
}

}  // namespace concal::cli
