// Reductions whose result does not depend on the number of threads: the range is cut into fixed
// blocks, each block is summed in order (blocks in parallel), then the block sums in order.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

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

}  // namespace satdem
