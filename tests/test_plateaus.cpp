// Plateau detection, spike rejection, steadiness and breakdown on synthetic logs whose plateau
// torques are known exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "concal/fit/plateaus.hpp"

namespace {

using concal::fit::filter_plateaus;
using concal::fit::FilterOptions;
using concal::fit::RawLog;

struct Step {
  double speed_rps;
  double duration_s;
  double torque_Nm;       // steady torque
  double drift_Nm_s = 0;  // linear torque drift while on the step
};

// A log at `rate_hz`: 0.3 s ramps between steps, an overshoot of 30 % of the torque jump decaying
// with 0.5 s, white noise of `noise_Nm`, and a spike of +25 % every `spike_every` samples.
RawLog make_log(const std::vector<Step>& steps, double rate_hz, double noise_Nm, int spike_every,
                std::vector<double>* spike_times = nullptr, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  RawLog log;
  log.source = "synthetic.csv";
  double t = 0, previous_speed = 0, previous_torque = 0;
  int sample = 0;
  for (const Step& s : steps) {
    const double start = t;
    while (t < start + s.duration_s - 1e-9) {
      const double age = t - start;
      const double speed =
          age < 0.3 ? previous_speed + (s.speed_rps - previous_speed) * age / 0.3 : s.speed_rps;
      double torque = s.torque_Nm + 0.3 * (s.torque_Nm - previous_torque) * std::exp(-age / 0.5) +
                      s.drift_Nm_s * age + noise_Nm * gauss(rng);
      if (spike_every > 0 && sample % spike_every == spike_every / 2) {
        torque *= 1.25;
        if (spike_times) spike_times->push_back(t);
      }
      log.time_s.push_back(t);
      log.speed_rps.push_back(speed);
      log.torque_Nm.push_back(torque);
      log.line.push_back(sample + 2);
      t += 1.0 / rate_hz;
      ++sample;
    }
    previous_speed = s.speed_rps;
    previous_torque = s.torque_Nm;
  }
  return log;
}

const std::vector<Step> kPaperSteps = {{0.55, 7, 4.5},  {0.475, 7, 4.4}, {0.40, 7, 4.3},
                                       {0.325, 7, 4.2}, {0.25, 7, 4.1},  {0.175, 7, 4.0}};

TEST(Plateaus, FindsEveryStepAndItsTorque) {
  std::vector<double> spikes;
  const RawLog log = make_log(kPaperSteps, 50, 0.02, 37, &spikes);
  const auto result = filter_plateaus(log, FilterOptions{});
  ASSERT_EQ(result.points.size(), kPaperSteps.size());
  for (std::size_t i = 0; i < kPaperSteps.size(); ++i) {
    const auto& p = result.points[i];
    EXPECT_NEAR(p.speed_rps, kPaperSteps[i].speed_rps, 1e-9);
    // 150 samples of σ = 0.02 N·m: the mean's σ is 0.0016; 5σ = 0.008 N·m.
    EXPECT_NEAR(p.torque_Nm, kPaperSteps[i].torque_Nm, 0.008) << "step " << i;
    EXPECT_NEAR(p.torque_sd_Nm, 0.02, 0.005);
    EXPECT_NEAR(p.window_start_s, p.plateau_end_s - 3.0, 1e-9);
    EXPECT_TRUE(p.steady) << "step " << i;
    int spikes_in_window = 0;
    for (double ts : spikes) spikes_in_window += ts >= p.window_start_s && ts <= p.plateau_end_s;
    // Every spike is rejected; beyond them only the rare clean sample past 3σ (0.27 %) and the
    // one sample where the next step's torque starts before its speed changes.
    EXPECT_GE(p.samples_rejected, spikes_in_window);
    EXPECT_LE(p.samples_rejected, spikes_in_window + 3);
  }
  EXPECT_GT(result.transient_samples, 0);
}

TEST(Plateaus, SpikesBiasTheMeanWithoutRejection) {
  // Control for the test above: with the Hampel rule effectively off, the spikes shift the mean.
  const RawLog log = make_log(kPaperSteps, 50, 0.02, 7);
  FilterOptions off;
  off.spike_threshold = 1e9;
  const auto raw = filter_plateaus(log, off);
  const auto filtered = filter_plateaus(log, FilterOptions{});
  ASSERT_EQ(raw.points.size(), filtered.points.size());
  for (std::size_t i = 0; i < raw.points.size(); ++i) {
    EXPECT_GT(raw.points[i].torque_Nm - kPaperSteps[i].torque_Nm, 0.1);  // 25 %/7 ≈ +3.6 %
    EXPECT_NEAR(filtered.points[i].torque_Nm, kPaperSteps[i].torque_Nm, 0.01);
  }
}

TEST(Plateaus, SeparateBreakdownOffTheGridIsExcluded) {
  std::vector<Step> steps = {{0.60, 20, 5.0}};
  steps.insert(steps.end(), kPaperSteps.begin(), kPaperSteps.end());
  const auto result = filter_plateaus(make_log(steps, 50, 0.02, 0), FilterOptions{});
  ASSERT_TRUE(result.breakdown.has_value());
  EXPECT_NEAR(result.breakdown->speed_rps, 0.60, 1e-9);
  EXPECT_EQ(result.points.size(), kPaperSteps.size());
  // With an explicit --breakdown-s 0 the same plateau is kept as a point.
  FilterOptions keep;
  keep.breakdown_s = 0.0;
  EXPECT_EQ(filter_plateaus(make_log(steps, 50, 0.02, 0), keep).points.size(), steps.size());
}

TEST(Plateaus, BreakdownAtTheFirstStepKeepsThatStep) {
  // ICAR style: pre-shear at the first measuring speed, contiguous with it: one long plateau whose
  // last window is the first point.
  std::vector<Step> steps = kPaperSteps;
  steps[0].duration_s = 27;
  const auto result = filter_plateaus(make_log(steps, 50, 0.02, 0), FilterOptions{});
  EXPECT_FALSE(result.breakdown.has_value());
  ASSERT_EQ(result.points.size(), steps.size());
  EXPECT_NEAR(result.points[0].torque_Nm, 4.5, 0.008);
}

TEST(Plateaus, ExplicitBreakdownSeconds) {
  FilterOptions o;
  o.breakdown_s = 10.0;  // skips the first step and the start of the second
  const auto result = filter_plateaus(make_log(kPaperSteps, 50, 0.02, 0), o);
  ASSERT_EQ(result.points.size(), kPaperSteps.size() - 1);
  EXPECT_NEAR(result.points[0].speed_rps, 0.475, 1e-9);
}

TEST(Plateaus, DriftingTorqueIsFlaggedNotSteady) {
  std::vector<Step> steps = kPaperSteps;
  steps[2].drift_Nm_s =
      -0.03;  // 0.09 N·m (2 %) over the 3 s window, σ = 0.02: clearly beyond noise
  const auto result = filter_plateaus(make_log(steps, 50, 0.02, 0), FilterOptions{});
  ASSERT_EQ(result.points.size(), steps.size());
  for (std::size_t i = 0; i < steps.size(); ++i) {
    EXPECT_EQ(result.points[i].steady, i != 2) << "step " << i;
  }
  EXPECT_NEAR(result.points[2].drift_Nm, -0.09, 0.03);
  bool warned = false;
  for (const auto& w : result.warnings) warned = warned || w.find("drifts") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(Plateaus, ShortPlateauUsesWhatFollowsTheSettlingTime) {
  std::vector<Step> steps = kPaperSteps;
  steps[3].duration_s = 2.5;  // 2.5 s step, of which 0.3 s ramp: ~2.2 s on speed
  const auto result = filter_plateaus(make_log(steps, 50, 0.02, 0), FilterOptions{});
  ASSERT_EQ(result.points.size(), steps.size());
  // Window = on-speed time − 1 s settle ≈ 1.2 s; the band is entered up to ~0.1 s before the
  // ramp ends (tolerance 0.01 rev/s on a 0.075 rev/s ramp of 0.3 s) and samples are 0.02 s apart.
  EXPECT_NEAR(result.points[3].plateau_end_s - result.points[3].window_start_s, 1.22, 0.1);
  EXPECT_FALSE(result.warnings.empty());
}

TEST(Plateaus, SlowRampIsNotAPlateau) {
  // A continuous ramp 0.6 → 0.1 rev/s over 100 s stays within ±0.01 rev/s for 2 s at a time but
  // trends: no plateau at all.
  RawLog log;
  log.source = "ramp.csv";
  for (int i = 0; i < 5000; ++i) {
    log.time_s.push_back(i * 0.02);
    log.speed_rps.push_back(0.6 - 0.005 * i * 0.02);
    log.torque_Nm.push_back(4.0 + 0.5 * log.speed_rps.back());
    log.line.push_back(i + 2);
  }
  EXPECT_TRUE(filter_plateaus(log, FilterOptions{}).points.empty());
}

}  // namespace
