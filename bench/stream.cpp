// STREAM-like bandwidth kernels (McCalpin's copy, scale, add and triad, plus a read-only sum),
// the memory floor of the roofline note in bench/RESULTS.md. Run as `satdem_bench --stream`.
// Bandwidths are reported with STREAM's convention (copy and scale move 16 B per element, add
// and triad 24 B, sum 8 B); with write-allocate caches a store also reads its line first, so the
// DRAM traffic of the kernels that store is 1.5x (copy, scale) or 1.33x (add, triad) that figure.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <memory>

#include "bench_common.hpp"

namespace satdem::bench {

namespace {
using Clock = std::chrono::steady_clock;
}

int run_stream(double mib, int reps, int threads) {
  const std::size_t n = static_cast<std::size_t>(mib * 1048576.0 / sizeof(double));
  // new double[] without initialisation, then first touch in parallel (pages land near the thread)
  std::unique_ptr<double[]> pa(new double[n]), pb(new double[n]), pc(new double[n]);
  double* __restrict a = pa.get();
  double* __restrict b = pb.get();
  double* __restrict c = pc.get();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = 1.0;
    b[i] = 2.0;
    c[i] = 0.0;
  }
  const double s = 3.0;
  double best[5] = {1e300, 1e300, 1e300, 1e300, 1e300};
  double sink = 0;
  for (int r = 0; r < std::max(1, reps); ++r) {
    auto t = Clock::now();
    auto lap = [&](int k) {
      const auto now = Clock::now();
      best[k] = std::min(best[k], std::chrono::duration<double>(now - t).count());
      t = now;
    };
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) c[i] = a[i];
    lap(0);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) b[i] = s * c[i];
    lap(1);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) c[i] = a[i] + b[i];
    lap(2);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) a[i] = b[i] + s * c[i];
    lap(3);
    double sum = 0;
#pragma omp parallel for simd schedule(static) reduction(+ : sum)
    for (std::size_t i = 0; i < n; ++i) sum += a[i];
    lap(4);
    sink += sum;
  }
  const double bytes[5] = {16.0 * n, 16.0 * n, 24.0 * n, 24.0 * n, 8.0 * n};
  fmt::print(
      "SATDEM_STREAM threads={} array_MiB={:.0f} reps={} copy_GBs={:.2f} scale_GBs={:.2f} "
      "add_GBs={:.2f} "
      "triad_GBs={:.2f} sum_GBs={:.2f} check={:g}\n",
      threads, mib, reps, 1e-9 * bytes[0] / best[0], 1e-9 * bytes[1] / best[1],
      1e-9 * bytes[2] / best[2], 1e-9 * bytes[3] / best[3], 1e-9 * bytes[4] / best[4],
      sink / std::max(1, reps) / double(n));
  return 0;
}

}  // namespace satdem::bench
