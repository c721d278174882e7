#include "concal/virtual_rheometer/slump_calibration.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/slump.hpp"
#include "concal/solver/device.hpp"

namespace concal::virtual_rheometer {

std::optional<double>& law_input(LawInputs& inputs, std::string_view key, std::string_view what) {
  if (key == "tau_y_Pa") return inputs.tau_y_Pa;
  if (key == "mu_p_Pas") return inputs.mu_p_Pas;
  if (key == "K_Pasn") return inputs.K_Pasn;
  if (key == "n") return inputs.n;
  if (key == "m_s") return inputs.m_s;
  if (key == "mu_max_Pas") return inputs.mu_max_Pas;
  throw InputError(fmt::format(
      "{}: unknown parameter '{}'; use tau_y_Pa, mu_p_Pas, K_Pasn, n, m_s or mu_max_Pas", what,
      key));
}

std::vector<SlumpResult> run_slumps(
    const std::vector<SlumpSpec>& specs, solver::Backend backend, int jobs,
    const std::function<void(std::size_t, const SlumpResult&)>& on_done) {
  std::vector<SlumpResult> results(specs.size());
  std::atomic<std::size_t> next{0};
  std::mutex report;
  const int threads = std::clamp(jobs, 1, std::max(1, static_cast<int>(specs.size())));
  auto worker = [&] {
    if (backend != solver::Backend::cuda && threads > 1) solver::share_cpu_cores(threads);
    for (std::size_t k; (k = next++) < specs.size();) {
      SlumpResult& r = results[k];
      try {
        r = run_slump(specs[k], backend).result;
      } catch (const std::exception& e) {
        r = SlumpResult{};
        r.failed = true;
        r.failure = e.what();
        r.stop_reason = "failed: " + r.failure;
      }
      if (on_done) {
        std::lock_guard<std::mutex> lock(report);
        on_done(k, r);
      }
    }
  };
  // One run: on this thread. Several: each on a thread of its own (whose share of the cores
  // ends with it).
  if (threads == 1) {
    worker();
    return results;
  }
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  return results;
}

fit::SimulatedMeasures calibration_measures(const SlumpResult& r) {
  fit::SimulatedMeasures m;
  m.values["slump_mm"] = slump_at_arrest_mm(r);
  m.values["spread_mm"] = spread_at_arrest_mm(r);
  m.values["t500_s"] = r.t500_s.value_or(r.final_time_s);
  if (!r.t500_s) m.lower_bounds.insert("t500_s");
  m.wall_s = r.wall_s;
  // An interrupted run measured nothing: reported failed, it is not cached, and the calibration
  // resumes from the runs that finished.
  m.failed = r.failed || r.interrupted;
  m.message = r.interrupted ? r.stop_reason : r.failure;
  return m;
}

fit::Fidelity slump_fidelity(const SlumpSpec& base, const std::vector<std::string>& tuned,
                             double dp_m, solver::Backend backend, int jobs,
                             const std::function<void(const SlumpResult&)>& on_run) {
  SlumpSpec spec = base;
  spec.dp_m = dp_m;
  spec.to_arrest = true;
  spec.run.out_dir.clear();
  spec.run.progress = false;
  for (const auto& key : tuned) law_input(spec.inputs, key, "--params").reset();
  // Everything but the tuned inputs, so that a cached point is reused only for the same runs.
  std::string key =
      fmt::format("slump v2; backend {}; {}", solver::to_string(backend), slump_spec_key(spec));
  for (const auto& t : tuned) key += " tuned " + t;
  fit::Fidelity f;
  f.name = fmt::format("dp {:.4g} m", dp_m);
  f.cache_key = key;
  f.evaluate = [spec, tuned, backend, jobs,
                on_run](const std::vector<std::vector<double>>& points) {
    std::vector<SlumpSpec> specs;
    for (const auto& p : points) {
      SlumpSpec s = spec;
      for (std::size_t k = 0; k < tuned.size(); ++k)
        law_input(s.inputs, tuned[k], "--params") = p[k];
      specs.push_back(std::move(s));
    }
    const auto results = run_slumps(specs, backend, jobs, [&](std::size_t, const SlumpResult& r) {
      if (on_run) on_run(r);
    });
    std::vector<fit::SimulatedMeasures> out;
    for (const auto& r : results) out.push_back(calibration_measures(r));
    return out;
  };
  return f;
}

CalibrationTheory calibration_theory(std::optional<double> slump_mm,
                                     std::optional<double> spread_mm, std::optional<double> t500_s,
                                     double density_kgm3, double paste_volume_m3) {
  CalibrationTheory t;
  if (slump_mm) {
    const double tau = 0.5 * (analytic::hu_de_larrard_yield_stress_Pa(*slump_mm, density_kgm3) +
                              analytic::roussel_2006_yield_stress_Pa(*slump_mm, density_kgm3));
    t.tau_y_from_slump_Pa = tau;
    // d slump / d ln τy = τy × the mean of the two correlations' slopes, −347/ρ and −176/ρ mm/Pa.
    t.slump_log_slope_mm = -0.5 * (347.0 + 176.0) * tau / density_kgm3;
  }
  if (spread_mm) {
    t.tau_y_from_spread_Pa = analytic::roussel_coussot_yield_stress_Pa(
        0.5e-3 * *spread_mm, density_kgm3, paste_volume_m3);
    // The pancake's spread goes as τy^(−1/5).
    t.spread_log_slope_mm = -*spread_mm / 5;
  }
  if (t500_s) {
    t.mu_p_from_t500_Pas = analytic::huppert_viscosity_Pas(density_kgm3, paste_volume_m3,
                                                           0.5e-3 * kT500Spread_mm, *t500_s);
  }
  return t;
}

std::array<double, 2> default_calibration_bounds(const std::string& key) {
  if (key == "tau_y_Pa") return {5, 5000};  // SCC's ~10 Pa to a stiff mix that barely slumps
  if (key == "mu_p_Pas") return {1, 1000};
  if (key == "K_Pasn") return {0.1, 5000};
  if (key == "n") return {0.2, 2};
  if (key == "m_s") return {1e-3, 1e6};
  return {1, 1e9};  // mu_max_Pas
}

SlumpCalibrationPlan plan_slump_calibration(const SlumpCalibrationRequest& request) {
  const SlumpTarget& target = request.target;
  if (target.slump_mm && target.spread_mm) {
    throw InputError(
        "give a slump (--slump-mm, a stiff mix) or a slump flow (--spread-mm, a self-compacting "
        "one), not both: a mix that spreads has no slump to measure");
  }
  if (!target.slump_mm && !target.spread_mm) {
    throw InputError("nothing to calibrate against: give --slump-mm or --spread-mm");
  }
  if (target.t500_s && !target.spread_mm) {
    throw InputError("--t500-s is read in a slump-flow test: give the final spread (--spread-mm)");
  }
  const double cone_mm = 1e3 * kConeHeight_m;
  if (target.slump_mm && !(*target.slump_mm > 0 && *target.slump_mm < cone_mm)) {
    throw InputError(
        fmt::format("--slump-mm {}: a slump lies between 0 and the cone's height, {} mm",
                    *target.slump_mm, cone_mm));
  }
  if (target.spread_mm && !(*target.spread_mm > 200)) {
    throw InputError(fmt::format(
        "--spread-mm {}: a spread is at least the cone's 200 mm base; below ~400 mm measure the "
        "slump instead (--slump-mm)",
        *target.spread_mm));
  }
  if (target.t500_s && !(*target.t500_s > 0)) {
    throw InputError(fmt::format("--t500-s {}: must be > 0", *target.t500_s));
  }
  if (target.t500_s && *target.spread_mm < kT500Spread_mm) {
    throw InputError(
        fmt::format("--t500-s with --spread-mm {}: a spread that stops short of 500 mm has no T500",
                    *target.spread_mm));
  }
  for (const auto& [sd, name] : {std::pair{target.slump_sd_mm, "--slump-sd-mm"},
                                 {target.spread_sd_mm, "--spread-sd-mm"},
                                 {target.t500_sd_s, "--t500-sd-s"}}) {
    if (!(sd > 0)) throw InputError(fmt::format("{} {}: must be > 0", name, sd));
  }
  SlumpCalibrationPlan plan;
  plan.base = request.base;
  SlumpSpec& base = plan.base;
  if (request.fitted_law) base.law = request.fitted_law;
  if (base.model.empty() && !base.law) base.model = "bingham";
  const PreparedSlump prepared = prepare_slump(base);
  const double density = prepared.scene.material.density_kgm3;
  plan.model = base.model.empty() ? analytic::to_string(base.law->kind) : base.model;
  plan.theory = calibration_theory(target.slump_mm, target.spread_mm, target.t500_s, density,
                                   paste_volume_m3(prepared.scene));
  std::vector<std::string> params = request.params;
  if (params.empty()) {
    params = {"tau_y_Pa"};
    if (target.t500_s) params.push_back("mu_p_Pas");
  }
  for (std::size_t k = 0; k < params.size(); ++k) {
    law_input(base.inputs, params[k], "--params");
    for (std::size_t j = 0; j < k; ++j) {
      if (params[j] == params[k]) throw InputError("--params: " + params[k] + " given twice");
    }
  }
  // The arrested shape is a balance of the yield stress and gravity (Roussel & Coussot 2005): a
  // viscosity sets how fast it gets there, not where it stops, so only a T500 identifies it.
  if (!target.t500_s) {
    for (const char* viscous : {"mu_p_Pas", "K_Pasn"}) {
      const auto it = std::find(params.begin(), params.end(), viscous);
      if (it == params.end()) continue;
      params.erase(it);
      plan.notes.push_back(fmt::format(
          "{} is not identifiable from a {} alone: the arrested shape depends on the yield stress "
          "and the density, not on how fast the paste got there; kept fixed (measure a slump "
          "flow's T500 to tune it)",
          viscous, target.slump_mm ? "slump" : "final spread"));
    }
  }
  if (params.empty()) throw InputError("--params: nothing left to tune");
  const std::size_t measures = 1 + (target.t500_s ? 1 : 0);
  const std::size_t priors = request.prior_weight > 0 ? request.fitted_ci95.size() : 0;
  if (params.size() > measures + priors) {
    throw InputError(
        fmt::format("{} parameters from {} measure{}: fix some (--fix) or add a measure or a prior "
                    "(--rheology with --prior-weight)",
                    params.size(), measures, measures == 1 ? "" : "s"));
  }
  // The law as the start point runs it, for the values of what is not tuned.
  const auto& law = prepared.scene.material.law;
  for (const auto& key : params) {
    auto bounds = default_calibration_bounds(key);
    if (const auto it = request.bounds.find(key); it != request.bounds.end()) bounds = it->second;
    fit::TunedParameter t{key, 0, bounds[0], bounds[1]};
    double start = 0;
    if (request.fitted_law) {
      start = analytic::get_parameter(*request.fitted_law, key);
    } else if (key == "tau_y_Pa") {
      start =
          target.slump_mm ? *plan.theory.tau_y_from_slump_Pa : *plan.theory.tau_y_from_spread_Pa;
    } else if (key == "mu_p_Pas" && plan.theory.mu_p_from_t500_Pas) {
      start = *plan.theory.mu_p_from_t500_Pas;
    } else {
      start = analytic::get_parameter(law, key);
    }
    // Theory can fall outside the bounds (a slump beyond a correlation's range): start inside.
    t.start = std::clamp(start, t.lower, t.upper);
    plan.problem.tuned.push_back(t);
  }
  for (const auto& key : request.bounds) {
    if (std::find(params.begin(), params.end(), key.first) == params.end()) {
      throw InputError(fmt::format("--bounds {}: not a tuned parameter (--params)", key.first));
    }
  }
  if (target.slump_mm) {
    plan.problem.measured.push_back(
        {"slump_mm", *target.slump_mm, target.slump_sd_mm, plan.theory.slump_log_slope_mm});
  } else {
    plan.problem.measured.push_back(
        {"spread_mm", *target.spread_mm, target.spread_sd_mm, plan.theory.spread_log_slope_mm});
  }
  if (target.t500_s) plan.problem.measured.push_back({"t500_s", *target.t500_s, target.t500_sd_s});
  if (request.prior_weight > 0) {
    for (const auto& key : params) {
      const auto it = request.fitted_ci95.find(key);
      if (it == request.fitted_ci95.end() || !(it->second[0] > 0)) continue;
      const double sd_log = std::log(it->second[1] / it->second[0]) / (2 * 1.96);
      plan.problem.priors.push_back({key, analytic::get_parameter(*request.fitted_law, key),
                                     sd_log / std::sqrt(request.prior_weight)});
    }
  }
  // The user's model's own parameters (a Bingham law's plateau is the regularisation's).
  for (const auto& p : analytic::parameter_list(*analytic::model_kind_from_string(plan.model))) {
    const std::string key(p.key);
    if (std::find(params.begin(), params.end(), key) == params.end()) {
      plan.fixed[key] = analytic::get_parameter(law, key);
    }
  }
  return plan;
}

std::vector<UncertaintyRun> slump_uncertainty(
    const SlumpSpec& spec, const std::map<std::string, std::array<double, 2>>& ci95,
    solver::Backend backend, int jobs, const std::function<void(const UncertaintyRun&)>& on_done) {
  if (!spec.law) throw InputError("--uncertainty needs a fit result (--rheology FIT.json)");
  if (ci95.empty()) {
    throw InputError("--uncertainty: the fit gives no 95 % interval for any parameter");
  }
  std::vector<std::string> keys;
  for (const auto& [key, interval] : ci95) keys.push_back(key);
  std::vector<UncertaintyRun> runs;
  std::vector<SlumpSpec> specs;
  auto add = [&](const std::map<std::string, double>& params) {
    SlumpSpec s = spec;
    for (const auto& [key, value] : params) analytic::set_parameter(*s.law, key, value);
    specs.push_back(std::move(s));
    runs.push_back({params, {}});
  };
  {
    std::map<std::string, double> centre;
    int count = 0;
    const auto params = analytic::named_parameters(*spec.law, &count);
    for (int k = 0; k < count; ++k) centre[std::string(params[k].key)] = params[k].value;
    add(centre);
  }
  for (unsigned corner = 0; corner < (1u << keys.size()); ++corner) {
    std::map<std::string, double> params;
    for (std::size_t k = 0; k < keys.size(); ++k) {
      const auto& interval = ci95.at(keys[k]);
      // A fit's interval may reach below zero (a small τy); no law takes a negative parameter.
      params[keys[k]] = std::max(interval[(corner >> k) & 1u], 0.0);
    }
    add(params);
  }
  const auto results = run_slumps(specs, backend, jobs, [&](std::size_t k, const SlumpResult& r) {
    if (on_done) on_done({runs[k].params, r});
  });
  for (std::size_t k = 0; k < runs.size(); ++k) runs[k].result = results[k];
  return runs;
}

}  // namespace concal::virtual_rheometer
