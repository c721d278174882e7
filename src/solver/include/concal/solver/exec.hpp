// The parallel seam. Engine code (engine_impl.hpp) is written once against an "exec" type that
// offers
//   Buffer<T>              owning storage with data(), size() and resize(n)
//   for_each(n, fn)        fn(i) for i in [0, n)
//   for_each_lanes(n, L, fn)  fn(i, lanes) with L threads per particle on the GPU (lanes.hpp;
//                          the CPU runs one lane), and sums_lanes<K>(n, L, fn(i, lanes, out))
//   resident_threads()     threads the device keeps in flight (0 on the CPU: one lane)
//   sum(n, fn)             Σ fn(i) in double
//   sums<K>(n, fn)         K sums at once of what fn(i, double out[K]) writes (one launch)
//   maxima<K>(n, fn)       per-component max of fn(i, Real out[K]) over i (inputs ≥ 0)
//   sums_by_key<K>(n, keys, fn)  keys × K sums: fn(i, double out[K]) returns particle i's key in
//                          [0, keys) (−1: none) and writes its K terms (per-body loads)
//   sort_pairs(...)        sort (key, index) pairs by key (stable on the CPU, radix on the GPU)
//   repeat_phases(n1, n2, repeats, f, g)  for r in [0, repeats): f(i, r) for i in [0, n1), then
//                          g(j, r) for j in [0, n2), each phase finished before the next (the
//                          GPU runs all of it in one thread block, one launch, where both fit)
// CpuExec runs them with OpenMP; CudaExec (cuda/exec.cuh) launches the same lambdas in kernels.
// Lambdas handed to these are written CONCAL_LAMBDA(int i) { ... }: host-and-device lambdas under
// nvcc (--extended-lambda), plain ones elsewhere.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

#include "concal/analytic/hd.hpp"
#include "concal/solver/engine.hpp"
#include "concal/solver/lanes.hpp"

#if defined(__CUDACC__)
#define CONCAL_LAMBDA [=] __host__ __device__
#else
#define CONCAL_LAMBDA [=]
#endif

namespace concal::solver {

// Dynamic chunks: a neighbour pass's cost per particle varies widely (a wall far from the fluid
// returns at once, a fluid particle loops over its neighbours), and particles sorted by cell put
// the cheap ones together. (Sums below take the same dynamic chunks and add their partial sums in
// chunk order, so they stay bitwise reproducible.)
template <class Fn>
void parallel_for(int n, Fn&& fn) {
#pragma omp parallel for schedule(dynamic, 256)
  for (int i = 0; i < n; ++i) fn(i);
}

struct CpuExec {
  template <class T>
  using Buffer = std::vector<T>;
  static constexpr Backend kBackend = Backend::cpu;

  std::string describe(std::size_t real_bytes) const;
  std::size_t temp_bytes() const { return 0; }
  void label(const char*) const {}  // names the next launches in CUDA error messages

  template <class Fn>
  void for_each(int n, Fn&& fn) const {
    parallel_for(n, fn);
  }

  long resident_threads() const { return 0; }

  template <class F, class G>
  void repeat_phases(int n1, int n2, int repeats, F&& f, G&& g) const {
    for (int r = 0; r < repeats; ++r) {
      parallel_for(n1, [&](int i) { f(i, r); });
      parallel_for(n2, [&](int j) { g(j, r); });
    }
  }

  template <class Fn>
  void for_each_lanes(int n, int /*lanes*/, Fn&& fn) const {
    parallel_for(n, [&](int i) { fn(i, Lanes{}); });
  }
  template <int K, class Fn>
  std::array<double, K> sums_lanes(int n, int /*lanes*/, Fn&& fn) const {
    return sums<K>(n, [&](int i, double* v) { fn(i, Lanes{}, v); });
  }

  // Fixed chunks summed in chunk order, whichever thread ran each: the result does not depend on
  // the thread count or the schedule (bitwise-reproducible CPU runs), and the chunks are dealt
  // out dynamically (a neighbour pass's cost per particle varies, see parallel_for).
  template <int K, class Fn>
  std::array<double, K> sums(int n, Fn&& fn) const {
    constexpr int kChunk = 256;
    const int chunks = (n + kChunk - 1) / kChunk;
    std::vector<std::array<double, K>> partial(static_cast<std::size_t>(chunks));
#pragma omp parallel for schedule(dynamic, 1)
    for (int c = 0; c < chunks; ++c) {
      std::array<double, K> total{};
      const int end = std::min(n, (c + 1) * kChunk);
      for (int i = c * kChunk; i < end; ++i) {
        double v[K] = {};
        fn(i, v);
        for (int k = 0; k < K; ++k) total[k] += v[k];
      }
      partial[static_cast<std::size_t>(c)] = total;
    }
    std::array<double, K> result{};
    for (const auto& total : partial) {
      for (int k = 0; k < K; ++k) result[k] += total[k];
    }
    return result;
  }
  template <class Fn>
  double sum(int n, Fn&& fn) const {
    return sums<1>(n, [&](int i, double* v) { v[0] = static_cast<double>(fn(i)); })[0];
  }

  // Fixed chunks, each summed as runs of equal keys (particles sorted by cell hold a body's
  // particles in runs), and the runs added in chunk order: reproducible whatever the thread count,
  // and no keys × chunks table for a scene of many bodies.
  template <int K, class Fn>
  std::vector<double> sums_by_key(int n, int keys, Fn&& fn) const {
    struct Run {
      int key;
      std::array<double, K> sum;
    };
    constexpr int kChunk = 4096;
    const int chunks = (n + kChunk - 1) / kChunk;
    std::vector<std::vector<Run>> runs(static_cast<std::size_t>(chunks));
#pragma omp parallel for schedule(dynamic, 1)
    for (int c = 0; c < chunks; ++c) {
      auto& own = runs[static_cast<std::size_t>(c)];
      const int end = std::min(n, (c + 1) * kChunk);
      for (int i = c * kChunk; i < end; ++i) {
        double v[K] = {};
        const int key = fn(i, v);
        if (key < 0 || key >= keys) continue;
        if (own.empty() || own.back().key != key) own.push_back({key, {}});
        for (int k = 0; k < K; ++k) own.back().sum[static_cast<std::size_t>(k)] += v[k];
      }
    }
    std::vector<double> result(static_cast<std::size_t>(keys) * K, 0.0);
    for (const auto& own : runs) {
      for (const Run& r : own) {
        for (int k = 0; k < K; ++k) {
          result[static_cast<std::size_t>(r.key) * K + k] += r.sum[static_cast<std::size_t>(k)];
        }
      }
    }
    return result;
  }

  template <int K, class Real, class Fn>
  std::array<double, K> maxima(int n, Fn&& fn) const {
    // A maximum does not depend on the order, so the threads' partial maxima give the serial
    // answer (the neighbour-list build runs its cell scan through this).
    double most[K] = {};
#pragma omp parallel for reduction(max : most[:K]) schedule(dynamic, 256)
    for (int i = 0; i < n; ++i) {
      Real v[K];
      for (int k = 0; k < K; ++k) v[k] = Real(0);
      fn(i, v);
      for (int k = 0; k < K; ++k) most[k] = std::max(most[k], static_cast<double>(v[k]));
    }
    std::array<double, K> result{};
    for (int k = 0; k < K; ++k) result[k] = most[k];
    return result;
  }

  // keys/order in, sorted_keys/sorted_order out; stable, so particles in one cell keep their
  // relative order (bitwise-reproducible CPU runs).
  void sort_pairs(int n, const std::uint32_t* keys, std::uint32_t* sorted_keys,
                  std::int32_t* sorted_order, int /*key_bits*/) {
    std::iota(sorted_order, sorted_order + n, 0);
    std::stable_sort(sorted_order, sorted_order + n,
                     [&](std::int32_t a, std::int32_t b) { return keys[a] < keys[b]; });
    for (int k = 0; k < n; ++k) sorted_keys[k] = keys[sorted_order[k]];
  }

  template <class T>
  void fill(Buffer<T>& b, T value) const {
    std::fill(b.begin(), b.end(), value);
  }
  template <class T, class U>
  void upload(Buffer<T>& b, const std::vector<U>& host) const {
    b.assign(host.begin(), host.end());
  }
  template <class T, class U>
  void download(const Buffer<T>& b, int n, std::vector<U>* host) const {
    host->assign(b.begin(), b.begin() + n);
  }
  void synchronize() const {}
};

}  // namespace concal::solver
