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

// For the small helpers a neighbour loop calls once per pair (the separation, a neighbour's
// record). GCC's -O3 left two of them as calls in every pass (perf on a CPU slump: 14 % of the
// time inside them, their d[3] going through memory); the CUDA compiler inlines them anyway.
#if defined(__CUDACC__)
#define CONCAL_HD_INLINE __host__ __device__ __forceinline__
#else
#define CONCAL_HD_INLINE [[gnu::always_inline]] inline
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
