#include "concal/fit/plateaus.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "concal/analytic/errors.hpp"

namespace concal::fit {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  double m = *mid;
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), mid));
  return m;
}

struct Line {
  double slope = 0;
  double slope_se = 0;            // corrected for serial correlation of the residuals
  double variance_inflation = 1;  // (1 + r1)/(1 − r1), r1 the lag-1 autocorrelation
};

// Ordinary least squares y = a + b x; the standard error of b from the residual variance.
Line fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  if (n < 3) return {};
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(n);
  const double my = std::accumulate(y.begin(), y.end(), 0.0) / static_cast<double>(n);
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  if (!(sxx > 0)) return {};
  const double b = sxy / sxx;
  std::vector<double> residual(n);
  double ssr = 0;
  for (std::size_t i = 0; i < n; ++i) {
    residual[i] = y[i] - my - b * (x[i] - mx);
    ssr += residual[i] * residual[i];
  }
  // Sensor noise sampled at 25-100 Hz is serially correlated, which makes the white-noise
  // standard error far too small. The AR(1) effective-sample-size correction inflates the
  // variance by (1 + r1)/(1 − r1) (e.g. Wilks, Statistical Methods in the Atmospheric Sciences).
  double lag1 = 0;
  for (std::size_t i = 1; i < n; ++i) lag1 += residual[i] * residual[i - 1];
  const double r1 = ssr > 0 ? std::clamp(lag1 / ssr, 0.0, 0.99) : 0.0;
  const double inflation = (1 + r1) / (1 - r1);
  return {b, std::sqrt(inflation * ssr / static_cast<double>(n - 2) / sxx), inflation};
}

struct Run {
  std::size_t first, last;  // sample indices, inclusive
  double speed_rps;
};

double tolerance(const FilterOptions& o, double speed) {
  return std::max(o.speed_tolerance_rps, o.speed_tolerance_rel * speed);
}

// Cuts the (median-filtered) speed into runs within the tolerance band of their running mean.
std::vector<Run> speed_runs(const std::vector<double>& speed, std::size_t begin,
                            const FilterOptions& o) {
  std::vector<Run> runs;
  if (begin >= speed.size()) return runs;
  std::size_t first = begin;
  double sum = speed[begin];
  for (std::size_t j = begin + 1; j <= speed.size(); ++j) {
    const double mean = sum / static_cast<double>(j - first);
    if (j < speed.size() && std::abs(speed[j] - mean) <= tolerance(o, mean)) {
      sum += speed[j];
      continue;
    }
    runs.push_back({first, j - 1, mean});
    if (j < speed.size()) {
      first = j;
      sum = speed[j];
    }
  }
  return runs;
}

std::vector<double> median_filter5(const std::vector<double>& x) {
  std::vector<double> out(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const std::size_t lo = i >= 2 ? i - 2 : 0, hi = std::min(x.size() - 1, i + 2);
    out[i] = median(std::vector<double>(x.begin() + static_cast<std::ptrdiff_t>(lo),
                                        x.begin() + static_cast<std::ptrdiff_t>(hi) + 1));
  }
  return out;
}

}  // namespace

void validate(const FilterOptions& o) {
  auto check = [](bool ok, const char* key, double value, const char* rule) {
    if (!ok)
      throw InvalidParameter(fmt::format("filter option {} = {}: must be {}", key, value, rule));
  };
  check(o.window_s > 0 && std::isfinite(o.window_s), "--window-s", o.window_s, "> 0");
  check(o.min_plateau_s > 0, "--min-plateau-s", o.min_plateau_s, "> 0");
  check(o.settle_s >= 0, "--settle-s", o.settle_s, ">= 0");
  check(o.speed_tolerance_rps > 0, "--speed-tolerance-rps", o.speed_tolerance_rps, "> 0");
  check(o.speed_tolerance_rel >= 0, "--speed-tolerance-rel", o.speed_tolerance_rel, ">= 0");
  check(o.spike_threshold > 0, "--spike-threshold", o.spike_threshold, "> 0");
  check(o.min_speed_rps >= 0, "--min-speed-rps", o.min_speed_rps, ">= 0");
  if (o.breakdown_s) check(*o.breakdown_s >= 0, "--breakdown-s", *o.breakdown_s, ">= 0");
}

FilterResult filter_plateaus(const RawLog& log, const FilterOptions& o) {
  validate(o);
  FilterResult result;
  const std::vector<double>& t = log.time_s;
  const std::vector<double> speed = median_filter5(log.speed_rps);

  // An explicit breakdown period: skip it from the start of rotation.
  std::size_t begin = 0;
  if (o.breakdown_s) {
    std::size_t start = 0;
    while (start < speed.size() && speed[start] <= o.min_speed_rps) ++start;
    const double cutoff = (start < t.size() ? t[start] : t.back()) + *o.breakdown_s;
    while (begin < t.size() && t[begin] < cutoff) ++begin;
  }

  std::vector<Run> plateaus;
  for (const Run& run : speed_runs(speed, begin, o)) {
    const double duration = t[run.last] - t[run.first];
    bool is_plateau = duration >= o.min_plateau_s && run.speed_rps > o.min_speed_rps;
    if (is_plateau) {
      // A slow ramp stays within the band for a while but trends: not a plateau.
      std::vector<double> tt(t.begin() + static_cast<std::ptrdiff_t>(run.first),
                             t.begin() + static_cast<std::ptrdiff_t>(run.last) + 1);
      std::vector<double> ss(speed.begin() + static_cast<std::ptrdiff_t>(run.first),
                             speed.begin() + static_cast<std::ptrdiff_t>(run.last) + 1);
      is_plateau = std::abs(fit_line(tt, ss).slope) * duration <= 0.5 * tolerance(o, run.speed_rps);
    }
    if (is_plateau) {
      plateaus.push_back(run);
    } else if (run.speed_rps > o.min_speed_rps) {
      result.transient_samples += static_cast<int>(run.last - run.first + 1);
    }
  }

  // The band admits the first samples of the ramps on either side; drop those that are off the
  // run's median speed by more than the encoder noise (4 robust σ, at least 1e-4 relative), so the
  // torque of the next step's start never enters the window.
  const std::vector<double>& raw_speed = log.speed_rps;
  for (Run& run : plateaus) {
    std::vector<double> ss(raw_speed.begin() + static_cast<std::ptrdiff_t>(run.first),
                           raw_speed.begin() + static_cast<std::ptrdiff_t>(run.last) + 1);
    const double m = median(ss);
    std::vector<double> deviation;
    for (double x : ss) deviation.push_back(std::abs(x - m));
    const double guard = std::max(4.0 * 1.4826 * median(deviation), 1e-4 * m);
    while (run.last > run.first && std::abs(raw_speed[run.last] - m) > guard) --run.last;
    while (run.first < run.last && std::abs(raw_speed[run.first] - m) > guard) ++run.first;
  }

  std::vector<PlateauPoint> points;
  for (const Run& run : plateaus) {
    PlateauPoint p;
    p.plateau_start_s = t[run.first];
    p.plateau_end_s = t[run.last];
    const double duration = p.plateau_end_s - p.plateau_start_s;
    const double window = std::min(o.window_s, duration - o.settle_s);
    if (window < 0.5) {
      result.warnings.push_back(fmt::format(
          "{}: plateau at {:.3f} rev/s (t = {:.1f}–{:.1f} s) is too short for a {:.1f} s settle "
          "plus a 0.5 s window; not used",
          log.source, run.speed_rps, p.plateau_start_s, p.plateau_end_s, o.settle_s));
      continue;
    }
    if (window < o.window_s) {
      result.warnings.push_back(
          fmt::format("{}: plateau at {:.3f} rev/s lasts {:.1f} s; only its last {:.1f} s are used "
                      "(not {:.1f} s)",
                      log.source, run.speed_rps, duration, window, o.window_s));
    }
    p.window_start_s = p.plateau_end_s - window;
    std::vector<std::size_t> idx;
    for (std::size_t i = run.first; i <= run.last; ++i) {
      if (t[i] >= p.window_start_s) idx.push_back(i);
    }
    std::vector<double> torque;
    for (std::size_t i : idx) torque.push_back(log.torque_Nm[i]);
    const double med = median(torque);
    std::vector<double> deviation;
    for (double x : torque) deviation.push_back(std::abs(x - med));
    double scale = 1.4826 * median(deviation);
    if (!(scale > 0)) {  // quantised torque: fall back on the standard deviation
      double ss = 0;
      for (double x : torque) ss += (x - med) * (x - med);
      scale = std::sqrt(ss / static_cast<double>(torque.size()));
    }
    // With few samples the MAD itself is uncertain (its relative standard error is ~1/√n):
    // below 8 samples the threshold is doubled so that clean samples are not thrown away.
    const double threshold = idx.size() < 8 ? 2.0 * o.spike_threshold : o.spike_threshold;
    std::vector<double> kept_t, kept_torque, kept_speed;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const double sample_speed = log.speed_rps[idx[k]];
      const bool spike = std::abs(torque[k] - med) > threshold * scale && scale > 0;
      const bool off_speed = std::abs(sample_speed - run.speed_rps) > tolerance(o, run.speed_rps);
      if (spike || off_speed) {
        ++p.samples_rejected;
        result.rejected_samples.push_back(idx[k]);
        continue;
      }
      kept_t.push_back(t[idx[k]]);
      kept_torque.push_back(torque[k]);
      kept_speed.push_back(sample_speed);
    }
    p.samples_kept = static_cast<int>(kept_torque.size());
    p.first_line = log.line[idx.front()];
    p.last_line = log.line[idx.back()];
    if (p.samples_kept < 3) {
      result.warnings.push_back(
          fmt::format("{}:{}-{}: plateau at {:.3f} rev/s keeps fewer than 3 samples; not used",
                      log.source, p.first_line, p.last_line, run.speed_rps));
      continue;
    }
    const double n = static_cast<double>(p.samples_kept);
    auto mean_sd = [n](const std::vector<double>& v, double* sd) {
      const double m = std::accumulate(v.begin(), v.end(), 0.0) / n;
      double ss = 0;
      for (double x : v) ss += (x - m) * (x - m);
      *sd = std::sqrt(ss / (n - 1));
      return m;
    };
    p.torque_Nm = mean_sd(kept_torque, &p.torque_sd_Nm);
    p.speed_rps = mean_sd(kept_speed, &p.speed_sd_rps);
    const Line drift = fit_line(kept_t, kept_torque);
    p.torque_se_Nm = p.torque_sd_Nm * std::sqrt(drift.variance_inflation / n);
    p.drift_Nm = drift.slope * window;
    const bool significant =
        drift.slope_se > 0 && std::abs(drift.slope / drift.slope_se) > o.drift_t_limit;
    p.steady = !(significant && std::abs(p.drift_Nm) > o.drift_rel_limit * p.torque_Nm);
    points.push_back(p);
  }

  // Automatic breakdown rule (see the header).
  if (!o.breakdown_s && points.size() >= 3) {
    std::vector<double> durations, steps;
    for (std::size_t i = 1; i < points.size(); ++i) {
      durations.push_back(points[i].plateau_end_s - points[i].plateau_start_s);
      if (i + 1 < points.size()) steps.push_back(points[i].speed_rps - points[i + 1].speed_rps);
    }
    const double first_duration = points[0].plateau_end_s - points[0].plateau_start_s;
    const double first_step = points[0].speed_rps - points[1].speed_rps;
    const bool long_first = first_duration >= 2.0 * median(durations);
    const bool off_grid = std::none_of(steps.begin(), steps.end(), [&](double step) {
      return std::abs(first_step - step) <= 0.25 * std::abs(step);
    });
    if (long_first && off_grid) {
      result.breakdown = points.front();
      points.erase(points.begin());
      result.warnings.push_back(fmt::format(
          "{}: the first plateau ({:.3f} rev/s, {:.1f} s) is taken as the breakdown (pre-shear) "
          "and not used; pass --breakdown-s 0 to keep it",
          log.source, result.breakdown->speed_rps, first_duration));
    }
  }

  for (const PlateauPoint& p : points) {
    if (!p.steady) {
      result.warnings.push_back(fmt::format(
          "{}:{}-{}: torque at {:.3f} rev/s drifts by {:.4g} N·m over the window (not steady: "
          "thixotropy or settling?)",
          log.source, p.first_line, p.last_line, p.speed_rps, p.drift_Nm));
    }
  }
  result.points = std::move(points);
  return result;
}

}  // namespace concal::fit
