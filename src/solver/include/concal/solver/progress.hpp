// A one-line progress bar with ETA on stderr, for the run loops (`concal simulate`,
// `simulate-slump`): drawn only when stderr is a terminal, at most twice a second.
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace concal::solver {

class ProgressBar {
 public:
  explicit ProgressBar(bool wanted)
      : shown_(wanted && ::isatty(STDERR_FILENO)), start_(Clock::now()), last_(start_) {}

  // fraction in [0, 1]; `detail` follows the percentage (time, step, measurements).
  void update(double fraction, const std::string& detail) {
    if (!shown_) return;
    const auto now = Clock::now();
    if (now - last_ < std::chrono::milliseconds(500)) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
    const std::string bar(static_cast<std::size_t>(fraction * 30), '#');
    std::fprintf(stderr, "\r  [%-30s] %5.1f %%  %s  ETA %.0f s ", bar.c_str(), 100 * fraction,
                 detail.c_str(), eta);
    std::fflush(stderr);
  }
  void finish() const {
    if (shown_) std::fprintf(stderr, "\n");
  }
  // Seconds since construction (the run's wall time).
  double elapsed_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  using Clock = std::chrono::steady_clock;
  bool shown_;
  Clock::time_point start_, last_;
};

}  // namespace concal::solver
