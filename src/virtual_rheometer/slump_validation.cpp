#include "concal/virtual_rheometer/slump_validation.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <thread>
#include <tuple>

#include "concal/analytic/slump.hpp"

namespace concal::virtual_rheometer {

std::vector<SlumpCase> slump_validation_cases() {
  using R = SlumpRegime;
  constexpr double kQuickRelease_ms = 2.0;
  // The correlations give the slump once the flow has stopped (a stoppage test: Roussel et al.
  // 2005, Cem. Concr. Res. 35:817), and at the seed's 5 s the standard lift's paste is still
  // 7–15 mm short of it. So the cases the band and the monotony chains judge run on to
  // kArrestEndTime_s, with their plateaus scaled to the same creep bound, without the rest rule,
  // and are judged by their extrapolation to arrest (check_slump_validation).
  auto at_arrest = [](SlumpCase c) {
    c = run_on_to(c, kArrestEndTime_s);
    c.stop_at_rest = false;
    return c;
  };
  // The plateau is 4e5 Pa·s (1e4 × the default μp) for each 5 s of run across the suite (3.2e6
  // for the 40 s of the cases run to arrest), so the regularisation's creep bound is the same
  // everywhere and only the named parameter changes (docs/slump.md, "The law and its plateau");
  // 5000 Pa needs 4e6 to hold its shape against a stress of order τy.
  return {
      at_arrest({"tau100", 100, 40, 4e5, 2300, 5, R::slump, 237}),
      at_arrest({"tau200", 200, 40, 4e5, 2300, 5, R::slump, 231}),
      at_arrest({"tau400", 400, 40, 4e5, 2300, 5, R::slump, 230}),
      at_arrest({"tau1000", 1000, 40, 4e5, 2300, 5, R::slump, 0}),
      at_arrest({"tau2000", 2000, 40, 4e5, 2300, 5, R::slump, 0}),
      {"tau5000", 5000, 40, 4e6, 2300, 5, R::slump, 0},
      at_arrest({"rho2000", 400, 40, 4e5, 2000, 5, R::slump, 0}),
      at_arrest({"rho2600", 400, 40, 4e5, 2600, 5, R::slump, 0}),
      {"newtonian", 0, 40, 0, 2300, 5, R::newtonian, 0},
      {"mu_p2", 400, 2, 4e5, 2300, 5, R::slump, 0},
      {"mu_p1000", 400, 1000, 1e7, 2300, 5, R::slump, 0},
      // Spread regime (Roussel–Coussot): 500 and 600 mm pancakes at ρ = 2400 (§11's examples).
      // The pancake neglects inertia, and §11's independence of μp holds "while inertia is
      // small": μp = 40 and 80 Pa·s, the lower SCC range. Below ~40 Pa·s the collapse carries the
      // paste past the static shape (2-D column: +9 % at 20 Pa·s; 3-D at dp 10 mm: 494 / 466 mm
      // at 5 / 20 Pa·s against 432 / 423 at 40 / 80), so a pair at 5 / 20 Pa·s would mix inertia
      // into both checks. 8 s covers the slower approach.
      {"spread130_mu40", 130, 40, 4e5, 2400, 8, R::spread, 0},
      {"spread130_mu80", 130, 80, 4e5, 2400, 8, R::spread, 0},
      {"spread52_mu40", 52, 40, 4e5, 2400, 8, R::spread, 0},
      // The band's cases again with the cone pulled away at 2 m/s: it outruns the paste's free
      // fall and leaves it in ~0.1 s, so the paste collapses from the full cone shape, as when a
      // simulation removes the mould at once (the usual numerical set-up, Němeček 2021, Acta
      // Polytech. CTU Proc. 30:58). 4 m/s gives the same slump to 0.1 mm (τy = 400 Pa, dp 15
      // mm). The lift speed moves the slump (Yarahmadi et al. 2015, Appl. Rheol. 25:23416): here
      // 214 → 231 mm from 0.06 to 2 m/s at τy = 400 Pa (docs/slump.md, "The lift and the plate").
      at_arrest({"tau200_release", 200, 40, 4e5, 2300, 5, R::slump, 0, kQuickRelease_ms}),
      at_arrest({"tau400_release", 400, 40, 4e5, 2300, 5, R::slump, 0, kQuickRelease_ms}),
      at_arrest({"tau1000_release", 1000, 40, 4e5, 2300, 5, R::slump, 0, kQuickRelease_ms}),
      at_arrest({"tau2000_release", 2000, 40, 4e5, 2300, 5, R::slump, 0, kQuickRelease_ms}),
      // The band's cases at the standard's lift on a plate the paste slides on. Neither
      // correlation's source states its base condition (Hu et al. 1996, Roussel 2006), and the
      // plate moves the slump more than the lift does: τy = 400 Pa at dp 10 mm 216.8 mm no-slip,
      // 245.0 mm slipping (docs/slump.md, "The lift and the plate"). The pancake needs the yield
      // stress at the base, so the spread cases keep the no-slip plate.
      at_arrest(
          {"tau200_slip_plate", 200, 40, 4e5, 2300, 5, R::slump, 0, kStandardLiftSpeed_ms, true}),
      at_arrest(
          {"tau400_slip_plate", 400, 40, 4e5, 2300, 5, R::slump, 0, kStandardLiftSpeed_ms, true}),
      at_arrest(
          {"tau1000_slip_plate", 1000, 40, 4e5, 2300, 5, R::slump, 0, kStandardLiftSpeed_ms, true}),
  };
}

SlumpCase run_on_to(const SlumpCase& c, double end_time_s) {
  SlumpCase longer = c;
  if (end_time_s > c.end_time_s) {
    longer.mu_max_Pas *= end_time_s / c.end_time_s;
    longer.end_time_s = end_time_s;
  }
  return longer;
}

solver::Scene slump_case_scene(const SlumpCase& c, double dp_m) {
  solver::Scene scene = slump_scene();
  auto& law = scene.material.law;
  if (c.regime == SlumpRegime::newtonian) {
    law = {};
    law.kind = analytic::ModelKind::newtonian;
    law.mu = c.mu_p_Pas;
  } else {
    law.kind = analytic::ModelKind::bi_viscosity;
    law.tau_y_Pa = c.tau_y_Pa;
    law.mu = c.mu_p_Pas;
    law.mu_max_Pas = c.mu_max_Pas;
  }
  analytic::validate(law);
  scene.material.density_kgm3 = c.density_kgm3;
  scene.particle_spacing_m = dp_m;
  scene.end_time_s = c.end_time_s;
  set_lift_speed(scene, c.lift_speed_ms);
  set_plate_slip(scene, c.plate_slip);
  solver::validate(scene);
  return scene;
}

std::vector<SlumpCaseRun> run_slump_cases(const std::vector<SlumpCase>& cases, double dp_m,
                                          double spread_dp_m, solver::Backend backend,
                                          const SlumpSettings& settings, int jobs,
                                          const std::function<void(const SlumpCaseRun&)>& on_done) {
  std::vector<SlumpCaseRun> runs(cases.size());
  // The longest runs (finest spacing, longest end time) first, so they do not start last.
  std::vector<std::size_t> order(cases.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  auto cost = [&](std::size_t k) {
    const double dp = cases[k].regime == SlumpRegime::spread ? spread_dp_m : dp_m;
    return cases[k].end_time_s / std::pow(dp, 4);  // particles ∝ dp⁻³, steps ∝ dp⁻¹
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return cost(a) > cost(b); });
  std::atomic<std::size_t> next{0};
  std::mutex report;
  auto worker = [&] {
    for (std::size_t i; (i = next++) < order.size();) {
      const SlumpCase& c = cases[order[i]];
      const double dp = c.regime == SlumpRegime::spread ? spread_dp_m : dp_m;
      SlumpCaseRun& run = runs[order[i]];
      run.c = c;
      SlumpSettings own = settings;
      if (!c.stop_at_rest) own.rest_hold_s = std::numeric_limits<double>::infinity();
      // A case that cannot run (a bad parameter, a spacing that does not resolve the mould, a
      // device error) is reported failed with its message; the others go on.
      try {
        run.r = run_slump(slump_case_scene(c, dp), backend, own);
      } catch (const std::exception& e) {
        run.r = SlumpResult{};
        run.r.dp_m = dp;
        run.r.failed = true;
        run.r.failure = e.what();
        run.r.stop_reason = "failed: " + run.r.failure;
      }
      if (on_done) {
        std::lock_guard<std::mutex> lock(report);
        on_done(run);
      }
    }
  };
  const int threads = std::clamp(jobs, 1, static_cast<int>(cases.size()));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  return runs;
}

namespace {

// "a 210.3 > b 190.1 > ..." for a chain of runs and one of their values.
template <class Value>
std::string chain(const std::vector<const SlumpCaseRun*>& runs, Value value, const char* sep) {
  std::string s;
  for (const auto* run : runs) {
    s += fmt::format("{}{} {:.1f}", s.empty() ? "" : sep, run->c.name, value(*run));
  }
  return s;
}

// A run that ended neither at rest nor at its end time (a wall-time limit) has no final state to
// judge: a check on it fails and says so rather than judging a state midway.
bool incomplete(const SlumpCaseRun& run) {
  return !run.r.stopped && !run.r.failed && run.r.final_time_s < run.c.end_time_s - 1e-9;
}

// Whether `text` names case `name` as a whole word ("tau100" is not in "tau1000").
bool mentions(const std::string& text, const std::string& name) {
  for (auto at = text.find(name); at != std::string::npos; at = text.find(name, at + 1)) {
    const auto end = at + name.size();
    const auto word = [&](std::size_t k) {
      return std::isalnum(static_cast<unsigned char>(text[k])) || text[k] == '_';
    };
    if ((at == 0 || !word(at - 1)) && (end >= text.size() || !word(end))) return true;
  }
  return false;
}

}  // namespace

std::vector<ValidationCheck> check_slump_validation(const std::vector<SlumpCaseRun>& runs) {
  std::vector<ValidationCheck> checks;
  const double g = analytic::kStandardGravity_ms2;
  const double volume = analytic::AbramsCone{}.volume_m3();
  const double height_mm = 1e3 * kConeHeight_m;
  // Hard cases first: every run ends without a failure (NaN, solver divergence) and no paste goes
  // through the plate.
  for (const auto& run : runs) {
    const bool ok = !run.r.failed && !run.r.leaked_through_plate;
    checks.push_back({run.c.name + ": finite, no failure, no leak through the plate",
                      run.r.failed ? run.r.failure
                                   : fmt::format("{} ({} paste particles off the plate)",
                                                 run.r.stop_reason, run.r.paste_lost),
                      ok});
  }
  // Slump regime (Hu et al. 1996, Roussel 2006): inside the band of Hu–de Larrard (with its stated
  // 195 Pa average error) and Roussel 2006 for τy = 200–2000 Pa: a band, not a tight tolerance
  // (analytic/slump.hpp). The correlations' own values are printed beside it.
  for (const auto& run : runs) {
    if (run.c.regime != SlumpRegime::slump || run.c.tau_y_Pa < 200 || run.c.tau_y_Pa > 2000 ||
        run.c.mu_p_Pas != 40) {
      continue;
    }
    const auto band = analytic::slump_correlation_band(run.c.tau_y_Pa, run.c.density_kgm3);
    // The correlations give the slump once the flow has stopped (a stoppage test: Roussel et al.
    // 2005, Cem. Concr. Res. 35:817). A run at rest is judged by its final slump; one still moving
    // at its end by its extrapolation to arrest, a lower estimate of the arrested slump
    // (slump.hpp).
    const bool extrapolated = run.r.arrest_slump_mm.valid;
    const double s = extrapolated ? run.r.arrest_slump_mm.arrested : run.r.final.slump_mm;
    const std::string judged =
        extrapolated
            ? fmt::format("slump {:.1f} mm at {:.3g} s, still moving: ≥ {:.1f} mm at arrest",
                          run.r.final.slump_mm, run.r.final_time_s, s)
            : fmt::format("slump {:.1f} mm{}", s, run.r.stopped ? " at rest" : "");
    checks.push_back(
        {run.c.name + ": slump inside the correlation band",
         fmt::format("{} (cone lifted at {:.2g} m/s, {} plate); band {:.0f}–{:.0f} mm (the "
                     "correlations themselves {:.0f}–{:.0f} mm)",
                     judged, run.c.lift_speed_ms, run.c.plate_slip ? "slip" : "no-slip",
                     band.low_mm, band.high_mm, band.correlations_low_mm,
                     band.correlations_high_mm),
         s >= band.low_mm && s <= band.high_mm});
  }
  // Monotony (seed Figs. 24 and 27): the slump falls as τy rises at one density, μp, lift speed
  // and plate, and rises with density at one τy, lift speed and plate.
  using Group = std::tuple<double, double, bool>;  // (ρ or τy, lift speed, plate slips)
  std::map<Group, std::vector<const SlumpCaseRun*>> by_tau, by_density;
  for (const auto& run : runs) {
    if (run.c.regime == SlumpRegime::spread || run.c.mu_p_Pas != 40) continue;
    // The Newtonian reference is run on the no-slip plate only: it heads that plate's chain.
    by_tau[{run.c.density_kgm3, run.c.lift_speed_ms, run.c.plate_slip}].push_back(&run);
    if (run.c.regime == SlumpRegime::slump) {
      by_density[{run.c.tau_y_Pa, run.c.lift_speed_ms, run.c.plate_slip}].push_back(&run);
    }
  }
  auto slump = [](const SlumpCaseRun& r) { return r.r.final.slump_mm; };
  // Each group ordered by `key`, its slumps must change strictly in `direction` (+1 rising).
  auto monotony = [&](auto& groups, auto key, int direction, const char* what, const char* sep) {
    for (auto& [group, list] : groups) {
      if (list.size() < 2) continue;
      std::sort(list.begin(), list.end(), [&](auto* a, auto* b) { return key(*a) < key(*b); });
      bool ok = true;
      for (std::size_t k = 1; k < list.size(); ++k) {
        ok = ok && direction * (slump(*list[k]) - slump(*list[k - 1])) > 0;
      }
      checks.push_back({fmt::format(fmt::runtime(what), std::get<0>(group), std::get<1>(group),
                                    std::get<2>(group) ? "slip" : "no-slip"),
                        chain(list, slump, sep), ok});
    }
  };
  monotony(
      by_tau, [](const SlumpCaseRun& r) { return r.c.tau_y_Pa; }, -1,
      "slump falls as the yield stress rises (ρ = {:.0f}, lift {:.2g} m/s, {} plate)", " > ");
  monotony(
      by_density, [](const SlumpCaseRun& r) { return r.c.density_kgm3; }, +1,
      "slump rises with the density (τy = {:.0f} Pa, lift {:.2g} m/s, {} plate)", " < ");
  // Spread regime (§11): the area-equivalent radius within 10 % of Roussel–Coussot's, and the
  // final spread independent of μp (two viscosities within 5 %).
  std::map<std::pair<double, double>, std::vector<const SlumpCaseRun*>> spread_groups;
  for (const auto& run : runs) {
    if (run.c.regime != SlumpRegime::spread) continue;
    const double r_sim = 0.5e-3 * run.r.final.spread_area_mm;
    const double r_rc =
        0.5e-3 * analytic::abrams_pancake_spread_mm(run.c.tau_y_Pa, run.c.density_kgm3);
    checks.push_back({run.c.name + ": spread radius within 10 % of Roussel–Coussot",
                      fmt::format("radius {:.1f} mm (area-equivalent; two-diameter mean {:.1f}) vs "
                                  "{:.1f} mm: {:+.1f} %",
                                  1e3 * r_sim, 0.5 * run.r.final.spread_mm, 1e3 * r_rc,
                                  100 * (r_sim / r_rc - 1)),
                      std::abs(r_sim / r_rc - 1) <= 0.10});
    spread_groups[{run.c.tau_y_Pa, run.c.density_kgm3}].push_back(&run);
  }
  for (const auto& [key, list] : spread_groups) {
    if (list.size() < 2) continue;
    double lo = 1e300, hi = 0;
    for (const auto* run : list) {
      lo = std::min(lo, run->r.final.spread_area_mm);
      hi = std::max(hi, run->r.final.spread_area_mm);
    }
    const double rel = (hi - lo) / (0.5 * (hi + lo));
    checks.push_back(
        {fmt::format("spread independent of μp (τy = {:.0f} Pa), within 5 %", key.first),
         chain(
             list, [](const SlumpCaseRun& r) { return r.r.final.spread_area_mm; }, ", ") +
             fmt::format(" mm: {:.1f} %", 100 * rel),
         rel <= 0.05});
  }
  for (const auto& run : runs) {
    const double dp_mm = 1e3 * run.r.dp_m;
    if (run.c.regime == SlumpRegime::slump &&
        run.c.tau_y_Pa >= 0.5 * run.c.density_kgm3 * g * kConeHeight_m) {
      // Above τ′ = τy/(ρgH) = 0.5 no layer model lets the cone's paste flow (Pashias et al.
      // 1996): it keeps the cone's shape. The measurement resolves one particle spacing.
      const double s = run.r.final.slump_mm, d = run.r.final.spread_area_mm;
      checks.push_back(
          {run.c.name + ": no slump (keeps the cone's shape)",
           fmt::format("slump {:.1f} mm (≤ {:.1f}: one spacing), base {:.1f} mm (≤ {:.1f})", s,
                       std::max(dp_mm, 5.0), d, 200 + 2 * dp_mm),
           s <= std::max(dp_mm, 5.0) && d <= 200 + 2 * dp_mm});
    }
    if (run.c.regime == SlumpRegime::newtonian) {
      // No yield stress: it cannot come to rest (the rest detector must not fire), and it
      // collapses far below any yield-stress case. Huppert 1982 (J. Fluid Mech. 121:43) viscous
      // gravity current R = 0.894 (ρgV³t/(3μ))^(1/8), from release (t = 0 or the cone's clearing).
      auto huppert_mm = [&](double t) {
        return 2e3 *
               analytic::huppert_spread_radius_m(run.c.density_kgm3, run.c.mu_p_Pas, volume, t, g);
      };
      const double t = run.r.final_time_s;
      checks.push_back(
          {run.c.name + ": collapses and keeps flowing",
           fmt::format("slump {:.1f} mm (> 200), {}; spread {:.1f} mm (Huppert {:.0f}–{:.0f})",
                       run.r.final.slump_mm, run.r.stopped ? "at rest" : "still flowing",
                       run.r.final.spread_area_mm,
                       huppert_mm(t - std::max(0.0, run.r.cone_clear_s)), huppert_mm(t)),
           !run.r.stopped && run.r.final.slump_mm > 200 && run.r.final.slump_mm < height_mm});
    }
  }
  // Any check built on an incomplete or failed run fails, naming it (a failed run's own check
  // above already says why).
  for (auto& check : checks) {
    for (const auto& run : runs) {
      const bool named = mentions(check.name, run.c.name) || mentions(check.detail, run.c.name);
      if (!named) continue;
      if (incomplete(run)) {
        check.pass = false;
        check.detail +=
            fmt::format(" [incomplete: {} ended at t = {:.3g} s]", run.c.name, run.r.final_time_s);
      } else if (run.r.failed && check.detail != run.r.failure) {
        check.pass = false;
        check.detail += fmt::format(" [failed: {}]", run.c.name);
      }
    }
  }
  return checks;
}

}  // namespace concal::virtual_rheometer
