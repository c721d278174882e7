#include "concal/fit/calibration.hpp"

#include <fmt/format.h>
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <nlopt.hpp>
#include <stdexcept>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"

namespace concal::fit {

using nlohmann::json;
using Point = std::vector<double>;

double calibration_misfit(const CalibrationProblem& problem, const std::vector<double>& params,
                          const SimulatedMeasures& measures) {
  double sum = 0;
  for (const auto& m : problem.measured) {
    const auto it = measures.values.find(m.key);
    if (it == measures.values.end()) {
      throw std::logic_error("calibration: the evaluator gave no " + m.key);
    }
    // A value that is a lower bound (a T500 never reached) counts as the bound: the misfit then
    // grows with how far short the run fell, which leads the search towards the target.
    const double r = (it->second - m.value) / m.sd;
    sum += r * r;
  }
  for (const auto& prior : problem.priors) {
    for (std::size_t k = 0; k < problem.tuned.size(); ++k) {
      if (problem.tuned[k].key != prior.key) continue;
      const double r = std::log(params[k] / prior.value) / prior.sd_log;
      sum += r * r;
    }
  }
  return sum;
}

namespace {

constexpr int kCacheVersion = 1;

// A map of unit-named numbers (an entry's "params" or "values"), or nullopt.
std::optional<std::map<std::string, double>> numbers_of(const json& object) {
  if (!object.is_object()) return std::nullopt;
  std::map<std::string, double> out;
  for (const auto& [key, value] : object.items()) {
    if (!value.is_number() || !std::isfinite(value.get<double>())) return std::nullopt;
    out[key] = value.get<double>();
  }
  return out;
}

}  // namespace

std::vector<CachedSimulation> parse_calibration_cache(const std::string& text,
                                                      const std::string& source) {
  const auto not_a_cache = [&](const std::string& why) {
    return InputError(fmt::format("{}: {}; give another --cache file or remove it", source, why));
  };
  json file;
  try {
    file = json::parse(text);
  } catch (const json::exception& e) {
    throw not_a_cache(fmt::format("not a calibration cache ({})", e.what()));
  }
  if (!file.is_object() || !file.contains("concal_calibration_cache") ||
      file["concal_calibration_cache"] != kCacheVersion || !file.contains("entries") ||
      !file["entries"].is_array()) {
    throw not_a_cache(fmt::format("not a concal calibration cache (version {})", kCacheVersion));
  }
  std::vector<CachedSimulation> entries;
  for (std::size_t i = 0; i < file["entries"].size(); ++i) {
    const json& e = file["entries"][i];
    const auto bad = [&](const char* what) {
      return not_a_cache(fmt::format("entry {} {}", i, what));
    };
    if (!e.is_object()) throw bad("is not an object");
    CachedSimulation c;
    if (!e.contains("fidelity") || !e["fidelity"].is_string())
      throw bad("has no \"fidelity\" name");
    c.fidelity = e["fidelity"].get<std::string>();
    const auto params = e.contains("params") ? numbers_of(e["params"]) : std::nullopt;
    const auto values = e.contains("values") ? numbers_of(e["values"]) : std::nullopt;
    if (!params) throw bad("has no \"params\" of finite numbers");
    if (!values) throw bad("has no \"values\" of finite numbers");
    c.params = *params;
    c.measures.values = *values;
    if (e.contains("lower_bounds")) {
      if (!e["lower_bounds"].is_array()) throw bad("has \"lower_bounds\" that is not a list");
      for (const auto& key : e["lower_bounds"]) {
        if (!key.is_string()) throw bad("has a \"lower_bounds\" entry that is not a name");
        c.measures.lower_bounds.insert(key.get<std::string>());
      }
    }
    if (e.contains("wall_s")) {
      if (!e["wall_s"].is_number()) throw bad("has a \"wall_s\" that is not a number");
      c.measures.wall_s = e["wall_s"].get<double>();
    }
    entries.push_back(std::move(c));
  }
  return entries;
}

namespace {

std::string point_text(const CalibrationProblem& problem, const Point& p) {
  std::string s;
  for (std::size_t k = 0; k < p.size(); ++k) {
    s += fmt::format("{}{} = {:.5g}", k ? ", " : "", problem.tuned[k].key, p[k]);
  }
  return s;
}

// The evaluated points, by fidelity key, read from and written back to a JSON file.
class Cache {
 public:
  Cache(std::string path, const CalibrationProblem& problem) : path_(std::move(path)) {
    for (const auto& t : problem.tuned) keys_.push_back(t.key);
    if (path_.empty() || !std::filesystem::exists(path_)) return;
    entries_ = parse_calibration_cache(read_file(path_, "the calibration cache"), path_);
  }

  std::optional<SimulatedMeasures> find(const std::string& fidelity, const Point& p) const {
    for (const auto& e : entries_) {
      if (e.fidelity != fidelity || e.params.size() != keys_.size()) continue;
      bool same = true;
      for (std::size_t k = 0; same && k < keys_.size(); ++k) {
        const auto it = e.params.find(keys_[k]);
        same = it != e.params.end() && std::abs(it->second - p[k]) <= 1e-12 * std::abs(p[k]);
      }
      if (same) return e.measures;
    }
    return std::nullopt;
  }

  void add(const std::string& fidelity, const Point& p, const SimulatedMeasures& m) {
    if (m.failed) return;  // a failure is not a result to reuse
    CachedSimulation e{fidelity, {}, m};
    for (std::size_t k = 0; k < keys_.size(); ++k) e.params[keys_[k]] = p[k];
    entries_.push_back(std::move(e));
  }

  void save() const {
    if (path_.empty()) return;
    json entries = json::array();
    for (const auto& e : entries_) {
      entries.push_back({{"fidelity", e.fidelity},
                         {"params", e.params},
                         {"values", e.measures.values},
                         {"lower_bounds", e.measures.lower_bounds},
                         {"wall_s", e.measures.wall_s}});
    }
    write_file_atomically(
        path_,
        json{{"concal_calibration_cache", kCacheVersion}, {"entries", entries}}.dump(1) + "\n");
  }

 private:
  std::string path_;
  std::vector<std::string> keys_;
  std::vector<CachedSimulation> entries_;
};

// Raised inside a search when the simulation budget is spent.
struct BudgetSpent {};

class Driver {
 public:
  Driver(const CalibrationProblem& problem, const CalibrationOptions& options,
         CalibrationResult& result, const std::function<void(const Evaluation&)>& on_evaluation)
      : problem_(problem),
        options_(options),
        result_(result),
        on_evaluation_(on_evaluation),
        cache_(options.cache_file, problem) {}

  // The measures at each point, from the cache or run as one batch (up to the budget left; a
  // point beyond it raises BudgetSpent after the others are recorded).
  std::vector<SimulatedMeasures> run(const Fidelity& level, FidelityRuns& runs,
                                     const std::vector<Point>& points, const char* purpose) {
    std::vector<std::optional<SimulatedMeasures>> found(points.size());
    std::vector<Point> missing;
    std::vector<std::size_t> where;
    for (std::size_t k = 0; k < points.size(); ++k) {
      found[k] = cache_.find(level.cache_key, points[k]);
      if (found[k]) continue;
      // The same point twice in one batch runs once.
      bool repeat = false;
      for (std::size_t j = 0; j < k && !repeat; ++j) repeat = points[j] == points[k];
      if (!repeat) {
        missing.push_back(points[k]);
        where.push_back(k);
      }
    }
    const int left = options_.max_simulations - result_.simulations;
    bool spent = false;
    if (static_cast<int>(missing.size()) > left) {
      missing.resize(static_cast<std::size_t>(std::max(left, 0)));
      spent = true;
    }
    std::vector<SimulatedMeasures> fresh;
    if (!missing.empty()) fresh = level.evaluate(missing);
    result_.simulations += static_cast<int>(missing.size());
    runs.simulations += static_cast<int>(missing.size());
    for (std::size_t j = 0; j < missing.size(); ++j) {
      cache_.add(level.cache_key, missing[j], fresh[j]);
    }
    cache_.save();
    for (std::size_t j = 0; j < missing.size(); ++j) {
      if (fresh[j].failed) {
        throw std::runtime_error(fmt::format("the simulation at {} ({}) failed: {}",
                                             point_text(problem_, missing[j]), level.name,
                                             fresh[j].message));
      }
    }
    std::vector<SimulatedMeasures> out;
    for (std::size_t k = 0; k < points.size(); ++k) {
      bool cached = found[k].has_value();
      std::optional<SimulatedMeasures> m = found[k];
      for (std::size_t j = 0; !m && j < missing.size(); ++j) {
        if (missing[j] == points[k]) {
          m = fresh[j];
          cached = where[j] != k;  // a repeat within the batch
        }
      }
      if (!m) throw BudgetSpent{};
      Evaluation e{level.name, purpose, points[k], *m, calibration_misfit(problem_, points[k], *m),
                   cached};
      ++runs.evaluations;
      result_.evaluations.push_back(e);
      if (on_evaluation_) on_evaluation_(e);
      out.push_back(*m);
    }
    if (spent && out.size() < points.size()) throw BudgetSpent{};
    return out;
  }

  const CalibrationProblem& problem() const { return problem_; }
  const CalibrationOptions& options() const { return options_; }

 private:
  const CalibrationProblem& problem_;
  const CalibrationOptions& options_;
  CalibrationResult& result_;
  const std::function<void(const Evaluation&)>& on_evaluation_;
  Cache cache_;
};

// The outcome of one level's search.
struct LevelOptimum {
  Point params;
  SimulatedMeasures measures;
  double misfit = 0;
  bool converged = false;
  std::string message;
  double log_slope = 0;  // one-parameter search: d residual / d ln p near the root (0: none)
};

double residual(const Measured& m, const SimulatedMeasures& s) {
  return (s.values.at(m.key) - m.value) / m.sd;
}

// One parameter, one measure monotone in it: bracket the root of the scaled residual in ln p and
// close it by regula falsi, stepping by the secant (or the hinted) slope until it is bracketed.
LevelOptimum secant_search(Driver& d, const Fidelity& level, FidelityRuns& runs, double start,
                           double slope_hint, bool slope_measured) {
  const auto& problem = d.problem();
  const auto& options = d.options();
  const TunedParameter& t = problem.tuned[0];
  const Measured& m = problem.measured[0];
  const double lo = std::log(t.lower), hi = std::log(t.upper);
  const double xtol = std::log1p(options.x_tolerance_rel);
  const int batch = std::max(1, options.batch);
  struct Sample {
    double x, r;
    SimulatedMeasures s;
  };
  std::vector<Sample> samples;
  auto evaluate = [&](std::vector<double> xs) {
    std::vector<Point> points;
    for (double& x : xs) {
      x = std::clamp(x, lo, hi);
      const Point p{std::exp(x)};
      if (std::find(points.begin(), points.end(), p) == points.end()) points.push_back(p);
    }
    const auto measures = d.run(level, runs, points, "search");
    for (std::size_t k = 0; k < points.size(); ++k) {
      samples.push_back({std::log(points[k][0]), residual(m, measures[k]), measures[k]});
    }
  };
  LevelOptimum out;
  auto finish = [&](bool converged, std::string message) {
    const auto best = std::min_element(samples.begin(), samples.end(), [](auto& a, auto& b) {
      return std::abs(a.r) < std::abs(b.r);
    });
    out.params = {std::exp(best->x)};
    out.measures = best->s;
    out.misfit = best->r * best->r;
    out.converged = converged;
    out.message = std::move(message);
    // The slope near the root: the secant across the narrowest bracket, if that is as local as
    // the sensitivity stencil (±step about the root); a wider one averages the curvature (a
    // slump's slope in ln τy halves between 600 and 300 Pa) and would understate the interval.
    std::vector<Sample> by_x = samples;
    std::sort(by_x.begin(), by_x.end(), [](auto& a, auto& b) { return a.x < b.x; });
    double span = 2 * std::log1p(options.sensitivity_step_rel) + 1e-12;
    for (std::size_t k = 1; k < by_x.size(); ++k) {
      const double w = by_x[k].x - by_x[k - 1].x;
      if (by_x[k].r * by_x[k - 1].r <= 0 && w > 0 && w < span) {
        span = w;
        out.log_slope = (by_x[k].r - by_x[k - 1].r) / w;
      }
    }
    return out;
  };
  const double x0 = std::log(start);
  std::vector<double> first{x0};
  for (int k = 1; static_cast<int>(first.size()) < batch; ++k) {
    const double step = std::log(1.25) * ((k + 1) / 2) * (k % 2 ? 1 : -1);
    first.push_back(x0 + step);
  }
  try {
    evaluate(first);
    for (;;) {
      std::vector<Sample> by_x = samples;
      std::sort(by_x.begin(), by_x.end(), [](auto& a, auto& b) { return a.x < b.x; });
      const auto best = std::min_element(samples.begin(), samples.end(), [](auto& a, auto& b) {
        return std::abs(a.r) < std::abs(b.r);
      });
      if (std::abs(best->r) <= options.tolerance_sd) {
        return finish(true, fmt::format("the simulated {} is within {:.3g} sd of the measured",
                                        m.key, options.tolerance_sd));
      }
      // The narrowest bracket of the sign change.
      const Sample* a = nullptr;
      const Sample* b = nullptr;
      for (std::size_t k = 1; k < by_x.size(); ++k) {
        if (by_x[k].r * by_x[k - 1].r < 0 && (!a || by_x[k].x - by_x[k - 1].x < b->x - a->x)) {
          a = &by_x[k - 1];
          b = &by_x[k];
        }
      }
      std::vector<double> next;
      if (a) {
        const double w = b->x - a->x;
        if (w <= xtol) {
          return finish(true, fmt::format("the bracket of {} is narrower than {:.3g} %", t.key,
                                          100 * options.x_tolerance_rel));
        }
        // Regula falsi, kept 10 % of the bracket away from its ends so that a curved residual
        // does not pin one end (the failure of plain false position).
        double x = a->x - a->r * w / (b->r - a->r);
        x = std::clamp(x, a->x + 0.1 * w, b->x - 0.1 * w);
        next.push_back(x);
        for (int j = 1; static_cast<int>(next.size()) < batch && j < 2 * batch; ++j) {
          const double xj = a->x + w * j / batch;
          if (std::abs(xj - x) > 0.25 * w / batch && xj < b->x) next.push_back(xj);
        }
      } else {
        // No bracket yet: a Newton step from the best sample with the secant slope of the two
        // best (or the hint), at most a factor 4 in the parameter.
        double slope = slope_hint;
        // Theory's slope is a guess: step 20 % long, so the next sample likely lands across the
        // root. A slope measured (here, or at a coarser level) gets the plain Newton step.
        double reach = slope_measured ? 1.0 : 1.2;
        if (samples.size() >= 2) {
          std::vector<Sample> by_r = samples;
          std::sort(by_r.begin(), by_r.end(),
                    [](auto& p, auto& q) { return std::abs(p.r) < std::abs(q.r); });
          const double dx = by_r[1].x - by_r[0].x;
          const double s = dx != 0 ? (by_r[1].r - by_r[0].r) / dx : 0;
          if (std::isfinite(s) && s != 0 && (slope_hint == 0 || s * slope_hint > 0)) {
            slope = s;
            reach = 1.0;
          }
        }
        double step = slope != 0 ? -reach * best->r / slope : std::log(2.0);
        step = std::clamp(step, -std::log(4.0), std::log(4.0));
        const double x = std::clamp(best->x + step, lo, hi);
        const bool at_bound = std::abs(best->x - lo) < 1e-12 || std::abs(best->x - hi) < 1e-12;
        if (std::abs(x - best->x) <= xtol) {
          if (at_bound) {
            const bool low = std::abs(best->x - lo) < 1e-12;
            throw InputError(fmt::format(
                "the measured {} = {:.4g} is not reached with {} within [{:.4g}, {:.4g}]: at "
                "its {} bound {:.4g} the simulation ({}) gives {} = {:.4g}, the nearest "
                "attainable; "
                "widen --bounds {} or check the measurement",
                m.key, m.value, t.key, t.lower, t.upper, low ? "lower" : "upper", std::exp(best->x),
                level.name, m.key, best->s.values.at(m.key), t.key));
          }
          return finish(true, fmt::format("the step in {} is below {:.3g} %", t.key,
                                          100 * options.x_tolerance_rel));
        }
        next.push_back(x);
        for (double f : {1.8, 0.5, 2.6, 0.25}) {
          if (static_cast<int>(next.size()) >= batch) break;
          next.push_back(best->x + f * (x - best->x));
        }
      }
      evaluate(next);
    }
  } catch (const BudgetSpent&) {
    if (samples.empty()) throw;
    return finish(false, fmt::format("stopped at --max-simulations {}", options.max_simulations));
  }
}

std::optional<nlopt::algorithm> algorithm_from(const std::string& name) {
  if (name == "bobyqa") return nlopt::LN_BOBYQA;
  if (name == "cobyla") return nlopt::LN_COBYLA;
  if (name == "sbplx") return nlopt::LN_SBPLX;
  if (name == "direct-l") return nlopt::GN_DIRECT_L;
  return std::nullopt;
}

// NLopt in ln p. Its first points (the start and a step each way along each axis, which BOBYQA
// and the simplex methods take first) run as one batch ahead of it; NLopt's later requests come
// one at a time.
LevelOptimum nlopt_search(Driver& d, const Fidelity& level, FidelityRuns& runs, const Point& start,
                          double initial_step_log) {
  const auto& problem = d.problem();
  const auto& options = d.options();
  const std::size_t n = problem.tuned.size();
  std::vector<double> lo(n), hi(n), x(n), dx(n);
  for (std::size_t k = 0; k < n; ++k) {
    lo[k] = std::log(problem.tuned[k].lower);
    hi[k] = std::log(problem.tuned[k].upper);
    x[k] = std::clamp(std::log(start[k]), lo[k], hi[k]);
    dx[k] = std::min(initial_step_log, 0.45 * (hi[k] - lo[k]));
  }
  auto to_point = [](const std::vector<double>& v) {
    Point p(v.size());
    for (std::size_t k = 0; k < v.size(); ++k) p[k] = std::exp(v[k]);
    return p;
  };
  LevelOptimum best;
  best.misfit = std::numeric_limits<double>::infinity();
  auto consider = [&](const Point& p, const SimulatedMeasures& m) {
    const double f = calibration_misfit(problem, p, m);
    if (f < best.misfit) {
      best.misfit = f;
      best.params = p;
      best.measures = m;
    }
    return f;
  };
  if (options.batch > 1) {
    std::vector<Point> design{to_point(x)};
    for (std::size_t k = 0; k < n; ++k) {
      for (double sign : {1.0, -1.0}) {
        std::vector<double> y = x;
        y[k] = std::clamp(x[k] + sign * dx[k], lo[k], hi[k]);
        design.push_back(to_point(y));
      }
    }
    try {
      const auto measures = d.run(level, runs, design, "search");
      for (std::size_t k = 0; k < design.size(); ++k) consider(design[k], measures[k]);
    } catch (const BudgetSpent&) {
    }
  }
  const nlopt::algorithm algorithm = *algorithm_from(options.algorithm);
  // BOBYQA needs two dimensions in NLopt 2.7; one parameter against several measures goes to the
  // subplex method.
  nlopt::opt opt(n == 1 && algorithm == nlopt::LN_BOBYQA ? nlopt::LN_SBPLX : algorithm,
                 static_cast<unsigned>(n));
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  opt.set_initial_step(dx);
  opt.set_xtol_abs(std::log1p(options.x_tolerance_rel));
  // Every measure within tolerance_sd of its sd (in the root-mean-square sense).
  const double stop_at = problem.priors.empty() ? static_cast<double>(problem.measured.size()) *
                                                      options.tolerance_sd * options.tolerance_sd
                                                : -std::numeric_limits<double>::infinity();
  opt.set_stopval(stop_at);
  opt.set_maxeval(10 * options.max_simulations + 100);
  bool spent = false;
  std::function<double(const std::vector<double>&)> objective = [&](const std::vector<double>& v) {
    const Point p = to_point(v);
    try {
      return consider(p, d.run(level, runs, {p}, "search")[0]);
    } catch (const BudgetSpent&) {
      spent = true;
      throw nlopt::forced_stop();
    }
  };
  opt.set_min_objective(
      [](unsigned dim, const double* v, double*, void* data) -> double {
        return (*static_cast<std::function<double(const std::vector<double>&)>*>(data))(
            std::vector<double>(v, v + dim));
      },
      &objective);
  double f = 0;
  nlopt::result code = nlopt::FAILURE;
  try {
    code = opt.optimize(x, f);
  } catch (const nlopt::forced_stop&) {
    code = nlopt::FORCED_STOP;
  } catch (const nlopt::roundoff_limited&) {
    code = nlopt::ROUNDOFF_LIMITED;
  }
  if (best.params.empty()) throw BudgetSpent{};
  const bool within = best.misfit <= stop_at;
  best.converged = within || code == nlopt::XTOL_REACHED || code == nlopt::FTOL_REACHED ||
                   code == nlopt::ROUNDOFF_LIMITED;
  best.message =
      within  ? fmt::format("every measure within {:.3g} sd", options.tolerance_sd)
      : spent ? fmt::format("stopped at --max-simulations {}", options.max_simulations)
      : code == nlopt::XTOL_REACHED
          ? fmt::format("the step is below {:.3g} %", 100 * options.x_tolerance_rel)
          : fmt::format("NLopt {} stopped (code {})", options.algorithm, static_cast<int>(code));
  return best;
}

// The 95 % intervals from the local sensitivity: J = ∂r/∂ln p by central differences (one-sided
// at a bound), the covariance of ln p (JᵀJ + the priors' information)⁻¹, the interval
// exp(ln p ± 1.96 σ).
void sensitivity(Driver& d, const Fidelity& level, FidelityRuns& runs, const LevelOptimum& opt,
                 CalibrationResult& result) {
  const auto& problem = d.problem();
  const std::size_t n = problem.tuned.size(), m = problem.measured.size();
  const double h = std::log1p(d.options().sensitivity_step_rel);
  Eigen::MatrixXd J(m, n);
  if (n == 1 && m == 1 && opt.log_slope != 0) {
    J(0, 0) = opt.log_slope;  // the bracket's secant: no extra runs
  } else {
    std::vector<Point> stencil;
    std::vector<double> steps(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double x = std::log(opt.params[k]);
      const double up = std::min(x + h, std::log(problem.tuned[k].upper));
      const double down = std::max(x - h, std::log(problem.tuned[k].lower));
      steps[k] = up - down;
      for (double y : {up, down}) {
        Point p = opt.params;
        p[k] = std::exp(y);
        stencil.push_back(p);
      }
    }
    const auto measures = d.run(level, runs, stencil, "sensitivity");
    for (std::size_t k = 0; k < n; ++k) {
      for (std::size_t i = 0; i < m; ++i) {
        J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) =
            (residual(problem.measured[i], measures[2 * k]) -
             residual(problem.measured[i], measures[2 * k + 1])) /
            steps[k];
      }
    }
  }
  Eigen::MatrixXd information = J.transpose() * J;
  for (const auto& prior : problem.priors) {
    for (std::size_t k = 0; k < n; ++k) {
      if (problem.tuned[k].key == prior.key) {
        information(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)) +=
            1 / (prior.sd_log * prior.sd_log);
      }
    }
  }
  // A parameter the measures (and priors) carry no information on has an unbounded interval; the
  // others' covariance is the inverse of their own block. A block that is singular still (two
  // parameters the measures see only in one combination) leaves every interval unbounded.
  const double inf = std::numeric_limits<double>::infinity();
  const auto N = static_cast<Eigen::Index>(n);
  Eigen::MatrixXd covariance = Eigen::MatrixXd::Constant(N, N, inf);
  std::vector<Eigen::Index> informed;
  const double most = information.diagonal().maxCoeff();
  for (Eigen::Index k = 0; k < N; ++k) {
    if (most > 0 && information(k, k) > 1e-12 * most) informed.push_back(k);
  }
  bool singular = informed.empty();
  if (!singular) {
    const auto M = static_cast<Eigen::Index>(informed.size());
    Eigen::MatrixXd block(M, M);
    for (Eigen::Index i = 0; i < M; ++i) {
      for (Eigen::Index j = 0; j < M; ++j) block(i, j) = information(informed[i], informed[j]);
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(block);
    singular = svd.singularValues()(M - 1) < 1e-10 * svd.singularValues()(0);
    if (!singular) {
      const Eigen::MatrixXd inverse = block.inverse();
      for (Eigen::Index i = 0; i < M; ++i) {
        for (Eigen::Index j = 0; j < M; ++j) covariance(informed[i], informed[j]) = inverse(i, j);
      }
    }
  }
  result.ci95.clear();
  result.sd_log.clear();
  result.identifiability.clear();
  for (std::size_t k = 0; k < n; ++k) {
    const auto& t = problem.tuned[k];
    const double s =
        std::sqrt(covariance(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)));
    result.sd_log.push_back(s);
    const double x = std::log(opt.params[k]);
    result.ci95.push_back(
        {std::max(t.lower, std::exp(x - 1.96 * s)), std::min(t.upper, std::exp(x + 1.96 * s))});
    if (!std::isfinite(s) || s > 1.0) {
      result.identifiability.push_back(fmt::format(
          "{} is not identifiable from these measures: they hardly change with it (95 % interval "
          "beyond a factor {:.3g}); fix it or add a measure that depends on it",
          t.key, std::isfinite(s) ? std::exp(1.96 * s) : std::numeric_limits<double>::infinity()));
    } else {
      result.identifiability.push_back(
          fmt::format("{} is identified to ±{:.2g} % (1 sd)", t.key, 100 * std::expm1(s)));
    }
  }
  result.correlation = n >= 2 && std::isfinite(covariance(0, 1))
                           ? covariance(0, 1) / std::sqrt(covariance(0, 0) * covariance(1, 1))
                           : 0;
}

}  // namespace

CalibrationResult calibrate(const CalibrationProblem& problem,
                            const std::vector<Fidelity>& fidelities,
                            const CalibrationOptions& options,
                            const std::function<void(const Evaluation&)>& on_evaluation) {
  const auto started = std::chrono::steady_clock::now();
  if (problem.tuned.empty()) throw InputError("calibration: no parameter to tune");
  if (problem.measured.empty()) throw InputError("calibration: no measured quantity");
  if (fidelities.empty()) throw std::logic_error("calibration: no fidelity to evaluate at");
  if (!algorithm_from(options.algorithm)) {
    throw InputError(fmt::format("--algorithm {}: unknown; use bobyqa, cobyla, sbplx or direct-l",
                                 options.algorithm));
  }
  if (options.max_simulations < 1) throw InputError("--max-simulations must be at least 1");
  for (const auto& t : problem.tuned) {
    if (!(t.lower > 0 && t.lower < t.upper)) {
      throw InputError(
          fmt::format("--bounds {}={}:{}: need 0 < lower < upper", t.key, t.lower, t.upper));
    }
    if (!(t.start >= t.lower && t.start <= t.upper)) {
      throw InputError(fmt::format("{}: the start {:.4g} lies outside its bounds [{:.4g}, {:.4g}]",
                                   t.key, t.start, t.lower, t.upper));
    }
  }
  for (const auto& m : problem.measured) {
    if (!(m.sd > 0)) throw InputError(fmt::format("the sd of {} must be > 0", m.key));
  }
  for (const auto& p : problem.priors) {
    if (!(p.value > 0 && p.sd_log > 0)) {
      throw InputError(fmt::format("the prior on {} needs a positive value and spread", p.key));
    }
  }
  CalibrationResult result;
  Driver driver(problem, options, result, on_evaluation);
  const bool one_dimensional =
      problem.tuned.size() == 1 && problem.measured.size() == 1 && problem.priors.empty();
  Point start;
  for (const auto& t : problem.tuned) start.push_back(t.start);
  double slope = problem.measured[0].log_slope_hint / problem.measured[0].sd;
  double step = std::log(1.5);
  LevelOptimum optimum;
  FidelityRuns* last = nullptr;
  for (const Fidelity& level : fidelities) {
    result.levels.push_back({level.name, 0, 0});
    last = &result.levels.back();
    try {
      optimum = one_dimensional ? secant_search(driver, level, *last, start[0], slope,
                                                &level != &fidelities.front())
                                : nlopt_search(driver, level, *last, start, step);
    } catch (const BudgetSpent&) {
      result.message = fmt::format("stopped at --max-simulations {} before {} had a result",
                                   options.max_simulations, level.name);
      break;
    }
    start = optimum.params;
    if (optimum.log_slope != 0) slope = optimum.log_slope;
    step = std::log(1.15);  // a finer level starts near its answer
    result.message = optimum.message;
  }
  if (optimum.params.empty()) {
    result.wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    return result;
  }
  result.params = optimum.params;
  result.simulated = optimum.measures;
  result.misfit = optimum.misfit;
  result.converged = optimum.converged;
  try {
    sensitivity(driver, fidelities.back(), *last, optimum, result);
  } catch (const BudgetSpent&) {
    result.message += "; no budget left for the intervals' stencil (raise --max-simulations)";
  }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

}  // namespace concal::fit
