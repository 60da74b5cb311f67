// Reductions whose result depends on neither the number of threads nor the ranks of an MPI run:
// the sums are exact (ExactSum), so no order or split of the terms changes a bit.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

#include "core/exact_sum.hpp"

namespace satdem {

/// Loops shorter than this run on one thread: a parallel region costs more than it saves.
inline constexpr std::size_t kParallelMin = 1024;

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
