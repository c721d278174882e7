// Several threads per particle in a neighbour pass. A particle's neighbour loop is split over
// `count` lanes (consecutive threads of one warp, lane `index` taking candidates index,
// index + count, ...); each lane sums its share and sum()/max() combine the shares so that every
// lane holds the particle's total, and all lanes then write the same result. On the CPU (and in
// every CPU-only build) there is one lane and both are the identity. Why: the slump's paste is
// 44 k particles at dp = 5 mm, 1/6 of the threads an H100 keeps resident, so one thread per
// particle leaves most of the card idle (docs/performance.md).
#pragma once

#include "concal/analytic/hd.hpp"

namespace concal::solver {

struct Lanes {
  int index = 0;       // this thread's lane, 0 ≤ index < count
  int count = 1;       // a power of two ≤ 32, so a particle's lanes lie in one warp
  unsigned mask = 1u;  // the warp lanes of this particle (for the shuffles)

  CONCAL_HD bool leader() const { return index == 0; }

  // Σ over the particle's lanes of v, on every lane (butterfly: log2(count) shuffles).
  template <class T>
  CONCAL_HD T sum(T v) const {
#if defined(__CUDA_ARCH__)
    for (int offset = count / 2; offset > 0; offset /= 2) {
      v += __shfl_xor_sync(mask, v, offset);
    }
#endif
    return v;
  }
  template <class T>
  CONCAL_HD T max(T v) const {
#if defined(__CUDA_ARCH__)
    for (int offset = count / 2; offset > 0; offset /= 2) {
      const T other = __shfl_xor_sync(mask, v, offset);
      v = other > v ? other : v;
    }
#endif
    return v;
  }
  template <class T, int N>
  CONCAL_HD void sum(T (&values)[N]) const {
    for (int k = 0; k < N; ++k) values[k] = sum(values[k]);
  }
};

// The lanes of thread `thread` (a global index) when each particle has `count` of them: particle
// thread / count, lane thread % count.
CONCAL_HD inline Lanes lanes_of_thread(long thread, int count) {
  Lanes l;
  l.count = count;
  l.index = static_cast<int>(thread % count);
  const int warp_lane = static_cast<int>(thread % 32);
  const unsigned group = count >= 32 ? 0xffffffffu : ((1u << count) - 1u);
  l.mask = count >= 32 ? group : group << (warp_lane - l.index);
  return l;
}

}  // namespace concal::solver
