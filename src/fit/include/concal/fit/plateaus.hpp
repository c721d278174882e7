// From a raw log to flow-curve points: find the speed plateaus, keep the last seconds of each
// (the seed's protocol: "the last 3 s after the rotational speed is stable"), and drop the
// aggregate-hit spikes with a Hampel rule.
//
// Plateaus. The speed (median-filtered over 5 samples against encoder noise) is cut into runs that
// stay within max(speed_tolerance_rps, speed_tolerance_rel·speed) of the run's mean speed. A run is
// a plateau when it lasts at least min_plateau_s, turns faster than min_speed_rps, and its speed
// does not trend (a slow continuous ramp is not a plateau). Shorter runs are ramps and transients.
//
// Window. The last window_s of each plateau; a plateau shorter than window_s + settle_s keeps
// only what follows its first settle_s (with a warning), so the start-up transient is not used.
//
// Spikes. Within the window, a torque sample is rejected when |T − median| > k·1.4826·MAD
// (Hampel identifier, k = spike_threshold; 1.4826·MAD estimates σ for Gaussian noise, so k = 3
// rejects 0.3 % of clean samples). Samples whose speed leaves the plateau band are rejected too.
//
// Steadiness. A least-squares line through the kept torque over time: the plateau is unsteady
// (a warning, still used) when its drift over the window is both significant (|t| > drift_t_limit,
// the slope's standard error corrected for the serial correlation of the noise) and relevant
// (> drift_rel_limit of the mean torque): thixotropic breakdown or settling.
//
// Breakdown. The pre-shear at the start is excluded: explicitly with breakdown_s (the first
// breakdown_s seconds after rotation starts), or automatically: the first plateau is the breakdown
// when it lasts at least twice as long as the median of the others and its speed is off their
// step grid (the first speed step matches none of the later steps within 25 %). A breakdown
// contiguous with the first measuring step (ICAR: breakdown at the first speed) needs no rule: only
// the last window of that plateau is used.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "concal/fit/raw_log.hpp"

namespace concal::fit {

struct FilterOptions {
  double window_s = 3.0;
  double min_plateau_s = 2.0;
  double settle_s = 1.0;
  double speed_tolerance_rps = 0.01;
  double speed_tolerance_rel = 0.03;
  double min_speed_rps = 0.005;
  double spike_threshold = 3.0;
  double drift_t_limit = 3.0;
  double drift_rel_limit = 0.01;
  std::optional<double> breakdown_s;  // nullopt: automatic rule
};

// Throws concal::InvalidParameter naming the option when a value is out of range.
void validate(const FilterOptions& options);

struct PlateauPoint {
  double speed_rps = 0;
  double speed_sd_rps = 0;
  double torque_Nm = 0;     // mean of the kept samples
  double torque_sd_Nm = 0;  // their standard deviation
  double torque_se_Nm = 0;  // standard error of the mean (serial correlation accounted for)
  int samples_kept = 0;
  int samples_rejected = 0;
  double plateau_start_s = 0;
  double plateau_end_s = 0;
  double window_start_s = 0;
  double drift_Nm = 0;  // fitted torque change over the window
  bool steady = true;
  int first_line = 0;  // source lines of the window
  int last_line = 0;
};

struct FilterResult {
  std::vector<PlateauPoint> points;           // in time order
  std::optional<PlateauPoint> breakdown;      // the excluded pre-shear plateau, if one was found
  int transient_samples = 0;                  // samples in ramps/transients (not on a plateau)
  std::vector<std::size_t> rejected_samples;  // log indices of the windows' rejected samples
  std::vector<std::string> warnings;
};

FilterResult filter_plateaus(const RawLog& log, const FilterOptions& options);

}  // namespace concal::fit
