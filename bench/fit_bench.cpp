// Benchmark (not a test): read, filter and fit a 10 000-sample raw log with every model.
// Usage: fit_bench [LOG.csv] [repeats]; prints the median and minimum wall time of each stage.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "concal/fit/model_fit.hpp"
#include "concal/fit/plateaus.hpp"
#include "concal/fit/raw_log.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path =
      argc > 1 ? argv[1] : std::string(CONCAL_SOURCE_DIR) + "/data/logs/bench_10k.csv";
  const int repeats = argc > 2 ? std::stoi(argv[2]) : 20;
  std::vector<double> read_s, filter_s, fit_six_s, fit_rr_s;
  std::size_t samples = 0, points = 0;
  for (int r = 0; r < repeats; ++r) {
    auto t0 = Clock::now();
    const auto log = concal::fit::read_raw_log(path);
    read_s.push_back(seconds_since(t0));
    t0 = Clock::now();
    const auto filtered = concal::fit::filter_plateaus(log, concal::fit::FilterOptions{});
    filter_s.push_back(seconds_since(t0));
    t0 = Clock::now();
    concal::fit::FitSetup six;
    const auto report =
        concal::fit::fit_models(filtered.points, concal::fit::fittable_models(), six);
    fit_six_s.push_back(seconds_since(t0));
    t0 = Clock::now();
    concal::fit::FitSetup rr;
    rr.conversion = concal::fit::Conversion::reiner_riwlin;
    concal::fit::fit_models(filtered.points, concal::fit::fittable_models(), rr);
    fit_rr_s.push_back(seconds_since(t0));
    samples = log.size();
    points = filtered.points.size();
    (void)report;
  }
  std::printf("fit_bench: %s, %zu samples, %zu plateaus, %d repeats\n", path.c_str(), samples,
              points, repeats);
  std::printf("%-32s %12s %12s\n", "stage", "median [ms]", "min [ms]");
  auto row = [](const char* name, const std::vector<double>& v) {
    std::printf("%-32s %12.2f %12.2f\n", name, 1e3 * median(v),
                1e3 * *std::min_element(v.begin(), v.end()));
  };
  row("read CSV", read_s);
  row("filter (plateaus, Hampel)", filter_s);
  row("fit 5 models, six-region", fit_six_s);
  row("fit 5 models, Reiner-Riwlin", fit_rr_s);
  std::vector<double> total;
  for (int r = 0; r < repeats; ++r) total.push_back(read_s[r] + filter_s[r] + fit_six_s[r]);
  row("read + filter + fit (six-region)", total);
  return 0;
}
