// Host/device annotation and the small numeric helpers every law needs.
//
// Physics in src/analytic is written once as templates on the number type, so the fitter (double
// and ceres::Jet), the CPU solver (float/double) and the CUDA solver (float) run the same formula.
#pragma once

#include <type_traits>

#if defined(__CUDACC__)
#define CONCAL_HD __host__ __device__
#else
#define CONCAL_HD
#endif

namespace concal {

// Value part of a number: the number itself for arithmetic types, the `.a` member for automatic
// differentiation types such as ceres::Jet. Used only for decisions (branching, brackets), never
// inside a formula whose derivative matters.
template <class T>
CONCAL_HD constexpr double value_of(const T& x) {
  if constexpr (std::is_arithmetic_v<T>) {
    return static_cast<double>(x);
  } else {
    return value_of(x.a);
  }
}

template <class T>
CONCAL_HD constexpr T max_of(const T& a, const T& b) {
  return a < b ? b : a;
}

}  // namespace concal
