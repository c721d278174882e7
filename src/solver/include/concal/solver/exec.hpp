// The one parallel seam: parallel_for(n, fn) calls fn(i) for i in [0, n). The CPU backend runs it
// with OpenMP; the CUDA backend (issue 4) launches the same fn in a kernel.
#pragma once

namespace concal::solver {

template <class Fn>
void parallel_for(int n, Fn&& fn) {
#pragma omp parallel for schedule(static)
  for (int i = 0; i < n; ++i) fn(i);
}

}  // namespace concal::solver
