// The largest eigenvalue by Lanczos (core/lanczos.hpp) against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <vector>

#include "core/lanczos.hpp"

using namespace satdem;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// y = K x for a chain of n unit masses joined by springs k, both ends held: the discrete
/// Laplacian, lambda_j = 4 k sin^2(j pi / (2 (n + 1))), j = 1..n. Its top is dense (the gaps shrink
/// as 1 / n^2), the hard case for an iteration that converges on the largest eigenvalue.
void chain(double k, const std::vector<double>& x, std::vector<double>& y) {
  const std::size_t n = x.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double left = i > 0 ? x[i - 1] : 0.0, right = i + 1 < n ? x[i + 1] : 0.0;
    y[i] = k * (2 * x[i] - left - right);
  }
}

}  // namespace

TEST(Lanczos, LargestEigenvalueOfAHeldChain) {
  for (const std::size_t n : {10u, 300u, 3000u}) {
    const double k = 7.5;
    const double exact = 4 * k * std::pow(std::sin(kPi * double(n) / (2.0 * double(n + 1))), 2);
    const LargestEigenvalue e = largest_eigenvalue(
        n, [&](const std::vector<double>& x, std::vector<double>& y) { chain(k, x, y); });
    // the Ritz value is a Rayleigh quotient: never above lambda_max (to rounding)
    EXPECT_LE(e.ritz, exact * (1 + 1e-12)) << n;
    // converged to the default tolerance (residual <= 1e-3 of the value): within it of the top
    EXPECT_LE(e.residual, 1e-3 * e.ritz) << n << " after " << e.iterations;
    EXPECT_NEAR(e.ritz, exact, 1e-3 * exact) << n;
    // the upper estimate is at or above the exact value: what a time step may safely use
    EXPECT_GE(e.upper(), exact * (1 - 1e-12)) << n;
  }
}

TEST(Lanczos, DiagonalOperatorAndItsInvariantSubspace) {
  // a diagonal with one large entry: the answer is that entry, found exactly
  const std::size_t n = 50;
  std::vector<double> d(n);
  for (std::size_t i = 0; i < n; ++i) d[i] = 1.0 + 0.01 * double(i);
  d[17] = 40.0;
  const LargestEigenvalue e =
      largest_eigenvalue(n, [&](const std::vector<double>& x, std::vector<double>& y) {
        for (std::size_t i = 0; i < n; ++i) y[i] = d[i] * x[i];
      });
  // the Kato-Temple bound: a Ritz value is within residual^2 / gap of its eigenvalue (the gap to
  // the next one, 40 - 1.49)
  EXPECT_LE(e.residual, 1e-3 * e.ritz);
  EXPECT_NEAR(e.ritz, 40.0, e.residual * e.residual / (40.0 - 1.49));
  EXPECT_LE(e.ritz, 40.0 * (1 + 1e-12));
  // an operator of rank 1 ends the iteration at once with the exact value
  const LargestEigenvalue one =
      largest_eigenvalue(n, [&](const std::vector<double>& x, std::vector<double>& y) {
        double s = 0;
        for (double v : x) s += v;
        for (double& v : y) v = s;  // the all-ones matrix: lambda_max = n
      });
  EXPECT_NEAR(one.ritz, double(n), 1e-9 * double(n));
  EXPECT_LE(one.iterations, 2);
  // the same operator gives the same bits
  const LargestEigenvalue again =
      largest_eigenvalue(n, [&](const std::vector<double>& x, std::vector<double>& y) {
        for (std::size_t i = 0; i < n; ++i) y[i] = d[i] * x[i];
      });
  EXPECT_EQ(again.ritz, e.ritz);
  EXPECT_EQ(again.residual, e.residual);
}
