// log1p_small() against std::log1p and std::log over the range of D / D0 it is used for.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "core/log1p_small.hpp"

using namespace satdem;

namespace {

double relative_error(double got, double ref) {
  if (ref == 0) return got == 0 ? 0.0 : std::numeric_limits<double>::infinity();
  return std::abs(got - ref) / std::abs(ref);
}

}  // namespace

// 1e-15 relative, about 4.5 ulp: s = u / (2 + u) is rounded twice (2.2e-16), the series is
// truncated at 1.6e-17, and std::log1p / std::log are themselves within about 1 ulp. The strains
// of a run lie well inside the range (links break at eps_f = 2e-3, compaction is a few percent).
TEST(Log1pSmall, MatchesStdLogForDOverD0From05To15) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> ratio(1.0 - kLog1pSmallMax, 1.0 + kLog1pSmallMax);
  double worst = 0;
  auto check = [&](double r) {
    const double u = r - 1.0;  // exact for r in [0.5, 2] (Sterbenz)
    worst = std::max(worst, relative_error(log1p_small(u), std::log(r)));
  };
  for (int i = 0; i < 2'000'000; ++i) check(ratio(rng));
  for (int i = 0; i <= 100'000; ++i) check(0.5 + i / 100'000.0);  // a grid, both ends included
  EXPECT_LT(worst, 1e-15);
  RecordProperty("worst_relative_error", std::to_string(worst));
}

TEST(Log1pSmall, MatchesStdLog1pDownToTheSmallestStrains) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(-kLog1pSmallMax, kLog1pSmallMax);
  std::uniform_real_distribution<double> exponent(-300, -0.302);  // |u| from 1e-300 to 0.499
  double worst = 0;
  for (int i = 0; i < 1'000'000; ++i) {
    const double u = uniform(rng);
    worst = std::max(worst, relative_error(log1p_small(u), std::log1p(u)));
    const double e = std::pow(10.0, exponent(rng));
    worst = std::max(worst, relative_error(log1p_small(e), std::log1p(e)));
    worst = std::max(worst, relative_error(log1p_small(-e), std::log1p(-e)));
  }
  EXPECT_LT(worst, 1e-15);
  EXPECT_EQ(log1p_small(0.0), 0.0);
}

TEST(Log1pSmall, IsMonotonic) {
  // the engine's strain must not step backwards as D grows
  double prev = log1p_small(-kLog1pSmallMax);
  for (int i = 1; i <= 1'000'000; ++i) {
    const double u = -kLog1pSmallMax + 2 * kLog1pSmallMax * i / 1'000'000.0;
    const double v = log1p_small(u);
    ASSERT_GT(v, prev) << "u = " << u;
    prev = v;
  }
}
