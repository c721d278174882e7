// ∫_a^b f(x) dx by the tanh–sinh (double-exponential) rule (Takahasi & Mori 1974).
//
// Why this rule: the region integrals of the vane model have integrands like z^n (n = 0.3 ... 3)
// whose derivatives are singular at an end point; tanh–sinh converges exponentially for those and
// never evaluates f at the end points (so 0^n never meets a Jet's log). Nodes are fixed, so the
// rule is differentiable: f may return a ceres::Jet. Interior kinks (bi-viscosity's γ̇_c) must be
// split off by the caller; each piece then is smooth.
#pragma once

#include <array>
#include <cmath>

namespace concal::analytic {

struct TanhSinhRule {
  // Step 1/16 over t ∈ [−4, 4]: 129 nodes; the node distance to the end point reaches 1e-37
  // relative, far below what any integrand here can resolve.
  static constexpr int kHalfCount = 64;
  static constexpr double kStep = 1.0 / 16.0;
  // offset[k]: distance of node ±k from the nearer end, as a fraction of the interval (0, 1/2];
  // weight[k]: its weight for an interval of length 1.
  std::array<double, kHalfCount + 1> offset{};
  std::array<double, kHalfCount + 1> weight{};

  TanhSinhRule() {
    constexpr double half_pi = 1.5707963267948966;
    for (int k = 0; k <= kHalfCount; ++k) {
      const double t = k * kStep;
      const double u = half_pi * std::sinh(t);
      // x = tanh(u) on [−1, 1]; 1 − x = 2/(e^{2u} + 1) computed without cancellation.
      const double one_minus_x = 2.0 / (std::exp(2.0 * u) + 1.0);
      const double cosh_u = std::cosh(u);
      offset[k] = 0.5 * one_minus_x;
      // dx/dt = (π/2) cosh t / cosh² u on [−1, 1]; halved for an interval of length 1.
      weight[k] = 0.5 * kStep * half_pi * std::cosh(t) / (cosh_u * cosh_u);
    }
  }

  static const TanhSinhRule& get() {
    static const TanhSinhRule rule;
    return rule;
  }
};

template <class F>
auto integrate(F&& f, double a, double b) -> decltype(f(a)) {
  using R = decltype(f(a));
  const TanhSinhRule& rule = TanhSinhRule::get();
  const double length = b - a;
  R sum = rule.weight[0] * f(a + 0.5 * length);
  for (int k = 1; k <= TanhSinhRule::kHalfCount; ++k) {
    const double d = rule.offset[k] * length;
    sum += rule.weight[k] * (f(a + d) + f(b - d));
  }
  return sum * length;
}

}  // namespace concal::analytic
