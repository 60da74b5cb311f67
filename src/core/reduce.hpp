// Reductions whose result does not depend on the number of threads: deterministic_sum cuts the
// range into fixed blocks, sums each block in order (blocks in parallel), then the block sums in
// order; exact_sums is exact, so neither the threads nor the ranks of an MPI run change it.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

#include "core/exact_sum.hpp"

namespace satdem {

inline constexpr std::size_t kReduceBlock = 2048;
/// Loops shorter than this run on one thread: a parallel region costs more than it saves.
inline constexpr std::size_t kParallelMin = 1024;

/// Sums value(i) for i in [0, n), starting from `zero` (Eigen types do not value-initialise).
template <class T, class F>
T deterministic_sum(std::size_t n, const T& zero, F&& value) {
  const std::size_t blocks = (n + kReduceBlock - 1) / kReduceBlock;
  std::vector<T> partial(blocks, zero);
#pragma omp parallel for schedule(static) if (blocks > 1)
  for (std::size_t b = 0; b < blocks; ++b) {
    T s = zero;
    const std::size_t end = std::min(n, (b + 1) * kReduceBlock);
    for (std::size_t i = b * kReduceBlock; i < end; ++i) s += value(i);
    partial[b] = s;
  }
  T total = zero;
  for (const T& s : partial) total += s;
  return total;
}

/// Exact sums (ExactSum) of K terms per index over [0, n): term(i, t) writes index i's terms
/// into t (zeros on entry; a term left zero adds nothing). The same bits whatever the thread
/// count, the order of the terms or how the range is split: an MPI run adds its ranks'
/// accumulators (parallel::Comm::sum) to get the sum of the whole run.
template <std::size_t K, class F>
std::array<ExactSum, K> exact_sums(std::size_t n, F&& term) {
  std::array<ExactSum, K> total{};
#pragma omp parallel if (n > kParallelMin)
  {
    std::array<ExactSum, K> mine{};
#pragma omp for schedule(static) nowait
    for (std::size_t i = 0; i < n; ++i) {
      std::array<double, K> t{};
      term(i, t);
      for (std::size_t c = 0; c < K; ++c)
        if (t[c] != 0) mine[c].add(t[c]);
    }
#pragma omp critical(satdem_exact_sums)
    for (std::size_t c = 0; c < K; ++c) total[c] += mine[c];
  }
  return total;
}

}  // namespace satdem
