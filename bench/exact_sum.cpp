// The cost of an exact sum (core/exact_sum.hpp) against a plain one, per term, on one thread:
// `satdem_bench --exact-sum [--reps R]`. The terms are 1e6 doubles spread over 2^-40 to 2^40
// (the spread of a stress sum's terms), summed R times; the best time of the R is kept.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "bench_common.hpp"
#include "core/exact_sum.hpp"

namespace satdem::bench {

int run_exact_sum(int reps) {
  using Clock = std::chrono::steady_clock;
  const std::size_t n = 1000000;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> v(n);
  for (auto& x : v) x = std::ldexp(u(rng), static_cast<int>(rng() % 81) - 40);
  double best_plain = 1e300, best_exact = 1e300, sink = 0;
  for (int r = 0; r < std::max(1, reps); ++r) {
    auto t = Clock::now();
    double s = 0;
    for (double x : v) s += x;
    best_plain = std::min(best_plain, std::chrono::duration<double>(Clock::now() - t).count());
    sink += s;
    t = Clock::now();
    ExactSum e;
    for (double x : v) e.add(x);
    sink += e.value();
    best_exact = std::min(best_exact, std::chrono::duration<double>(Clock::now() - t).count());
  }
  fmt::print(
      "SATDEM exact_sum terms={} plain_ns_per_term={:.3f} exact_ns_per_term={:.3f} ratio={:.1f} "
      "sink={:g}\n",
      n, 1e9 * best_plain / double(n), 1e9 * best_exact / double(n), best_exact / best_plain, sink);
  return 0;
}

}  // namespace satdem::bench
