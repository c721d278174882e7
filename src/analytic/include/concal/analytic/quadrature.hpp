// ∫_a^b f(x) dx by the tanh–sinh (double-exponential) rule (Takahasi & Mori 1974), refined by
// halving the step until two levels agree.
//
// Why this rule: the region integrals of the vane model and the Reiner–Riwlin gap integral have
// integrands like γ̇ⁿ (n = 0.1 ... 3) whose derivatives are singular at an end point; tanh–sinh
// converges exponentially for those (the error roughly squares at each halving of the step) and
// never evaluates f at the end points (so 0ⁿ never meets a Jet's log). Interior kinks
// (bi-viscosity's γ̇_c) must be split off by the caller; each piece then is smooth.
//
// f may return a ceres::Jet: the refinement decision looks at the value only, and the nodes of a
// level do not depend on f, so the result is differentiable.
#pragma once

#include <array>
#include <cmath>
#include <type_traits>

#include "concal/analytic/hd.hpp"

namespace concal::analytic {

struct TanhSinhRule {
  // Finest step 1/64 over t ∈ [−4, 4]; a level of step 2^{−L} uses every 2^{6−L}-th node. The
  // node distance to the end point reaches 1e-37 relative at t = 4, below anything resolvable.
  static constexpr int kFinestPerUnit = 64;
  static constexpr int kHalfCount = 4 * kFinestPerUnit;
  // offset[k]: distance of node ±k from the nearer end, as a fraction of the interval (0, 1/2];
  // weight[k]: dx/dt at that node for an interval of length 1 (the step is applied per level).
  std::array<double, kHalfCount + 1> offset{};
  std::array<double, kHalfCount + 1> weight{};

  TanhSinhRule() {
    constexpr double half_pi = 1.5707963267948966;
    for (int k = 0; k <= kHalfCount; ++k) {
      const double t = static_cast<double>(k) / kFinestPerUnit;
      const double u = half_pi * std::sinh(t);
      // x = tanh(u) on [−1, 1]; 1 − x = 2/(e^{2u} + 1) computed without cancellation.
      const double one_minus_x = 2.0 / (std::exp(2.0 * u) + 1.0);
      const double cosh_u = std::cosh(u);
      offset[k] = 0.5 * one_minus_x;
      weight[k] = 0.5 * half_pi * std::cosh(t) / (cosh_u * cosh_u);
    }
  }

  static const TanhSinhRule& get() {
    static const TanhSinhRule rule;
    return rule;
  }
};

// Relative tolerance between successive levels. Because the error squares with each halving,
// agreement to 1e-11 means the accepted (finer) level is good to near machine precision.
inline constexpr double kQuadratureTolerance = 1e-11;

// Whether two successive levels agree: on the value for a number or a Jet (see above), on every
// component for a vector of integrals taken together (an Eigen vector, e.g. a law's parameter
// derivatives, which share the nodes and the law's evaluation there).
template <class R>
bool levels_agree(const R& refined, const R& estimate) {
  if constexpr (requires { refined.cwiseAbs(); }) {
    return ((refined - estimate).cwiseAbs().array() <=
            kQuadratureTolerance * refined.cwiseAbs().array())
        .all();
  } else {
    return std::abs(value_of(refined) - value_of(estimate)) <=
           kQuadratureTolerance * std::abs(value_of(refined));
  }
}

template <class F>
auto integrate(F&& f, double a, double b) -> std::decay_t<decltype(f(a))> {
  using R = std::decay_t<decltype(f(a))>;
  const TanhSinhRule& rule = TanhSinhRule::get();
  const double length = b - a;
  // Returned as R: an Eigen expression of the two values would outlive them.
  auto pair_at = [&](int k) -> R {
    const double d = rule.offset[k] * length;
    return rule.weight[k] * (f(a + d) + f(b - d));
  };
  // Level 1: step 1/2.
  int stride = TanhSinhRule::kFinestPerUnit / 2;
  R sum = rule.weight[0] * f(a + 0.5 * length);
  for (int k = stride; k <= TanhSinhRule::kHalfCount; k += stride) sum += pair_at(k);
  double step = 0.5;
  R estimate = sum * (step * length);
  while (stride > 1) {
    // Halve the step: the new nodes are the odd multiples of the new stride.
    const int finer = stride / 2;
    for (int k = finer; k <= TanhSinhRule::kHalfCount; k += stride) sum += pair_at(k);
    stride = finer;
    step *= 0.5;
    const R refined = sum * (step * length);
    const bool agree = levels_agree(refined, estimate);
    estimate = refined;
    if (agree) break;
  }
  return estimate;
}

}  // namespace concal::analytic
