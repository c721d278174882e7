// The extrapolation of a yield-stress flow to its arrested state (src/analytic/arrest.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "concal/analytic/arrest.hpp"

namespace concal::analytic {
namespace {

struct Series {
  std::vector<double> t_s, x;
};

template <class F>
Series sampled(F x_of_t, double from_s, double to_s, double every_s) {
  Series s;
  for (double t = from_s; t <= to_s + 1e-12; t += every_s) {
    s.t_s.push_back(t);
    s.x.push_back(x_of_t(t));
  }
  return s;
}

TEST(ArrestExtrapolation, RecoversTheLimitOfAnExactAlgebraicApproach) {
  // x = x∞ − A/tⁿ is the fitted line itself: the limit and amplitude come back to rounding, for
  // a rising front (n = 1, Bingham) and a falling height (n = 0.5, a shear-thinning HB paste).
  // Samples before the window (the collapse) must not enter.
  Series rising = sampled([](double t) { return t < 5 ? 0.0 : 0.5962 - 0.69 / t; }, 0.5, 48, 0.25);
  const auto up = extrapolate_to_arrest(rising.t_s, rising.x, 1.0, 24.0);
  ASSERT_TRUE(up.valid);
  EXPECT_NEAR(up.arrested, 0.5962, 1e-12);
  EXPECT_NEAR(up.amplitude, 0.69, 1e-10);
  EXPECT_EQ(up.samples, 97);  // 24, 24.25, ..., 48 s
  Series falling = sampled([](double t) { return 0.12 + 0.05 / std::sqrt(t); }, 1, 20, 0.1);
  const auto down = extrapolate_to_arrest(falling.t_s, falling.x, 0.5, 10.0);
  ASSERT_TRUE(down.valid);
  EXPECT_NEAR(down.arrested, 0.12, 1e-12);
  EXPECT_NEAR(down.amplitude, -0.05, 1e-12);
}

TEST(ArrestExtrapolation, AnApproachSlowerThanItsLawGivesALowerEstimateThatRises) {
  // Before the 1/t regime a front approaches more slowly, here x = x∞ − B/t^0.5 (the cone slump's
  // deficit over 5–40 s also shrinks more slowly than 1/t, docs/slump.md). The
  // 1/t fit of a late window then
  // falls short of x∞ and, as the window moves on, rises towards it: the header's reading of the
  // extrapolation as a lower estimate. Exact values: the fit of t^−1/2 by t^−1 over [T/2, T].
  const double limit = 230.0;
  auto x = [&](double t) { return limit - 40.0 / std::sqrt(t); };
  double previous = 0;
  for (double end_s : {5.0, 10.0, 20.0, 40.0, 80.0}) {
    const Series s = sampled(x, 0.05, end_s, 0.05);
    const auto e = extrapolate_to_arrest(s.t_s, s.x, 1.0, 0.5 * end_s);
    ASSERT_TRUE(e.valid) << end_s;
    EXPECT_GT(e.arrested, s.x.back()) << "better than the last value, end " << end_s;
    EXPECT_LT(e.arrested, limit) << "a lower estimate, end " << end_s;
    EXPECT_GT(e.arrested, previous) << "rising with the window, end " << end_s;
    previous = e.arrested;
  }
}

TEST(ArrestExtrapolation, RefusesSeriesThatAreNotArresting) {
  // Too few samples in the window; a flat series (nothing to extrapolate); a series accelerating
  // away from its fitted limit (x = t², which the line in 1/t fits with A < 0 while x rises).
  const Series two = sampled([](double t) { return 1.0 - 1.0 / t; }, 1, 10, 1);
  EXPECT_FALSE(extrapolate_to_arrest(two.t_s, two.x, 1.0, 9.0).valid);
  const Series flat = sampled([](double) { return 0.3; }, 1, 10, 0.5);
  EXPECT_FALSE(extrapolate_to_arrest(flat.t_s, flat.x, 1.0, 5.0).valid);
  const Series runaway = sampled([](double t) { return t * t; }, 1, 10, 0.5);
  EXPECT_FALSE(extrapolate_to_arrest(runaway.t_s, runaway.x, 1.0, 5.0).valid);
  EXPECT_FALSE(extrapolate_to_arrest(two.t_s, two.x, 1.0, 0.0).valid)
      << "the window must start after t = 0";
}

}  // namespace
}  // namespace concal::analytic
