// A forward-mode dual number (value, derivative) for differentiating the rheology templates in
// double-only code (Reiner–Riwlin needs dτ/dγ̇). Only the operations the laws use are defined.
// Comparisons look at the value, as for ceres::Jet.
#pragma once

#include <cmath>

namespace concal::analytic {

struct Dual {
  double v = 0;  // value
  double d = 0;  // derivative

  constexpr Dual() = default;
  constexpr explicit Dual(double value, double derivative = 0) : v(value), d(derivative) {}
};

constexpr Dual operator+(Dual a, Dual b) {
  return Dual(a.v + b.v, a.d + b.d);
}
constexpr Dual operator-(Dual a, Dual b) {
  return Dual(a.v - b.v, a.d - b.d);
}
constexpr Dual operator-(Dual a) {
  return Dual(-a.v, -a.d);
}
constexpr Dual operator*(Dual a, Dual b) {
  return Dual(a.v * b.v, a.d * b.v + a.v * b.d);
}
constexpr Dual operator/(Dual a, Dual b) {
  return Dual(a.v / b.v, (a.d * b.v - a.v * b.d) / (b.v * b.v));
}
constexpr bool operator<(Dual a, Dual b) {
  return a.v < b.v;
}
constexpr bool operator>(Dual a, Dual b) {
  return a.v > b.v;
}

inline Dual exp(Dual a) {
  const double e = std::exp(a.v);
  return Dual(e, e * a.d);
}
inline Dual expm1(Dual a) {
  return Dual(std::expm1(a.v), std::exp(a.v) * a.d);
}
inline Dual sqrt(Dual a) {
  const double r = std::sqrt(a.v);
  return Dual(r, a.d / (2 * r));
}
// xʸ with d(xʸ) = y x^{y−1} dx + xʸ ln x dy; the ln-term is dropped when y is constant, so x = 0
// stays finite.
inline Dual pow(Dual x, Dual y) {
  const double value = std::pow(x.v, y.v);
  double derivative = x.d != 0 ? y.v * std::pow(x.v, y.v - 1) * x.d : 0.0;
  if (y.d != 0) derivative += value * std::log(x.v) * y.d;
  return Dual(value, derivative);
}

}  // namespace concal::analytic
