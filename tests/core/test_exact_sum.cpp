// ExactSum: the exact sum of doubles, rounded once. Checked against sums whose exact value is
// known by construction (terms that cancel around a known value), IEEE's rounding of a single
// operation (a + b in double is the correctly rounded exact sum, so a two-term ExactSum must give
// the same bits), and independence of order and grouping.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "core/exact_sum.hpp"
#include "core/reduce.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace satdem {
namespace {

double sum_of(const std::vector<double>& v) {
  ExactSum s;
  for (double x : v) s.add(x);
  return s.value();
}

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

/// Doubles over a wide range of exponents and both signs.
std::vector<double> wide_terms(std::size_t n, unsigned seed, int min_exp, int max_exp) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> mant(1.0, 2.0);
  std::uniform_int_distribution<int> ex(min_exp, max_exp);
  std::vector<double> v(n);
  for (auto& x : v) x = std::ldexp(mant(rng), ex(rng)) * ((rng() & 1) ? 1.0 : -1.0);
  return v;
}

TEST(ExactSum, EmptyIsZeroAndZerosAddNothing) {
  ExactSum s;
  EXPECT_EQ(s.value(), 0.0);
  s.add(0.0);
  s.add(-0.0);
  EXPECT_EQ(s.value(), 0.0);
}

TEST(ExactSum, TwoTermsAreTheCorrectlyRoundedAdditionOfIeee) {
  // a + b in IEEE double is the exact sum rounded to nearest, ties to even: the same bits
  const auto v = wide_terms(20000, 1, -60, 60);
  for (std::size_t i = 0; i + 1 < v.size(); i += 2) {
    ExactSum s;
    s.add(v[i]);
    s.add(v[i + 1]);
    ASSERT_EQ(bits(s.value()), bits(v[i] + v[i + 1])) << v[i] << " + " << v[i + 1];
  }
  // and across the whole range, subnormals included
  const auto w = wide_terms(20000, 2, -1074, 1022);
  for (std::size_t i = 0; i + 1 < w.size(); i += 2) {
    ExactSum s;
    s.add(w[i]);
    s.add(w[i + 1]);
    const double ieee = w[i] + w[i + 1];
    ASSERT_EQ(bits(s.value()), bits(ieee == 0 ? 0.0 : ieee)) << w[i] << " + " << w[i + 1];
  }
}

TEST(ExactSum, RoundsTiesToEvenAndAboveHalfUp) {
  const double u = std::ldexp(1.0, -53);  // half an ulp of 1
  ExactSum tie;                           // 1 + 2^-53: a tie, 1 is even
  tie.add(1.0);
  tie.add(u);
  EXPECT_EQ(tie.value(), 1.0);
  ExactSum above;  // 1 + 2^-53 + 2^-120: above the tie, up (no double sum gives this)
  above.add(1.0);
  above.add(u);
  above.add(std::ldexp(1.0, -120));
  EXPECT_EQ(above.value(), 1.0 + std::ldexp(1.0, -52));
  ExactSum odd_tie;  // (1 + 2^-52) + 2^-53: a tie, 1 + 2^-52 is odd, up to 1 + 2^-51
  odd_tie.add(1.0 + std::ldexp(1.0, -52));
  odd_tie.add(u);
  EXPECT_EQ(odd_tie.value(), 1.0 + std::ldexp(1.0, -51));
}

TEST(ExactSum, CancellationLeavesTheExactRemainder) {
  // every term and its negative, around a known value: the sum is that value exactly, where a
  // plain double sum loses it under the large terms
  auto v = wide_terms(5000, 3, -200, 300);
  const std::size_t n = v.size();
  for (std::size_t i = 0; i < n; ++i) v.push_back(-v[i]);
  const double known = 0.1;
  v.push_back(known);
  std::mt19937_64 rng(4);
  std::shuffle(v.begin(), v.end(), rng);
  EXPECT_EQ(bits(sum_of(v)), bits(known));
  double naive = 0;
  for (double x : v) naive += x;
  EXPECT_NE(naive, known);  // the reason for ExactSum
  EXPECT_EQ(sum_of({1e308, 1.0, -1e308}), 1.0);
}

TEST(ExactSum, OrderAndGroupingDoNotChangeTheBits) {
  auto v = wide_terms(30000, 5, -80, 80);
  const double reference = sum_of(v);
  std::mt19937_64 rng(6);
  for (int round = 0; round < 5; ++round) {
    std::shuffle(v.begin(), v.end(), rng);
    ASSERT_EQ(bits(sum_of(v)), bits(reference));
    // partial sums over uneven chunks, merged in a scrambled order
    std::vector<ExactSum> parts(7);
    for (std::size_t i = 0; i < v.size(); ++i) parts[(i * i + round) % parts.size()].add(v[i]);
    ExactSum total;
    for (std::size_t k = parts.size(); k-- > 0;) total += parts[k];
    ASSERT_EQ(bits(total.value()), bits(reference));
    // and through the words a reduction across processes sums
    ExactSum::Words w{};
    for (const auto& p : parts) {
      const auto pw = p.words();
      for (int i = 0; i < ExactSum::kWords; ++i) w[i] += pw[i];
    }
    ASSERT_EQ(bits(ExactSum::from_words(w).value()), bits(reference));
  }
}

TEST(ExactSum, SubnormalsAndTheEdgesOfTheRange) {
  const double tiny = std::numeric_limits<double>::denorm_min();
  EXPECT_EQ(sum_of({tiny, tiny, tiny}), 3 * tiny);
  EXPECT_EQ(sum_of({-tiny, tiny}), 0.0);
  const double big = std::numeric_limits<double>::max();
  EXPECT_EQ(sum_of({big, big}), std::numeric_limits<double>::infinity());
  EXPECT_EQ(sum_of({-big, -big}), -std::numeric_limits<double>::infinity());
  // the accumulator has room above DBL_MAX: the overflow is not final until read
  EXPECT_EQ(sum_of({big, big, -big}), big);
  EXPECT_EQ(sum_of({std::numeric_limits<double>::min(), -tiny}),
            std::numeric_limits<double>::min() - tiny);
}

TEST(ExactSum, InfinitiesAndNanFollowIeee) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(sum_of({1.0, inf}), inf);
  EXPECT_EQ(sum_of({1.0, -inf}), -inf);
  EXPECT_TRUE(std::isnan(sum_of({inf, -inf})));
  EXPECT_TRUE(std::isnan(sum_of({1.0, std::numeric_limits<double>::quiet_NaN()})));
}

TEST(ExactSum, ManyTermsPastTheNormalisationCount) {
  // an add puts up to 2^52 into a word, so more than 1023 adds overflow the words without
  // normalisation: 1,000 and 4,096 adds per accumulator, merged 4,096 and 999 times (each merge
  // normalises too), and the total must come out exactly
  ExactSum one;
  for (int i = 0; i < 1000; ++i) one.add(std::numeric_limits<double>::max() / 4096);
  ExactSum many;
  for (int i = 0; i < 4096; ++i) many += one;  // 4,096,000 terms of DBL_MAX / 4096
  ExactSum back = many;
  for (int i = 0; i < 999; ++i) {
    // take all but one thousandth away again: 4096 * (1000 - 999) terms remain = DBL_MAX
    ExactSum neg;
    for (int k = 0; k < 4096; ++k) neg.add(-std::numeric_limits<double>::max() / 4096);
    back += neg;
  }
  EXPECT_EQ(back.value(), std::numeric_limits<double>::max());
  EXPECT_EQ(many.value(), std::numeric_limits<double>::infinity());
}

// exact_sums (core/reduce.hpp), the form the engine's global sums take: several quantities per
// index, over threads. Each quantity must be the serial exact sum of its terms (zeros included or
// skipped alike), on one thread and on several, over ranges shorter and longer than the parallel
// threshold.
TEST(ExactSum, ExactSumsOverThreadsAreTheSerialExactSums) {
#ifdef _OPENMP
  const int threads_before = omp_get_max_threads();
#endif
  for (const std::size_t n : {std::size_t{0}, std::size_t{10}, std::size_t{50000}}) {
    const auto a = wide_terms(n, 11, -60, 60), b = wide_terms(n, 12, -20, 20);
    auto term = [&](std::size_t i, std::array<double, 3>& t) {
      t[0] = a[i];
      t[1] = (i % 3 == 0) ? 0.0 : b[i];  // zeros left out
      t[2] = a[i] * b[i];
    };
    std::array<ExactSum, 3> serial{};
    for (std::size_t i = 0; i < n; ++i) {
      std::array<double, 3> t{};
      term(i, t);
      for (int c = 0; c < 3; ++c) serial[c].add(t[c]);
    }
    for (const int threads : {1, 2, 3}) {
#ifdef _OPENMP
      omp_set_num_threads(threads);
#endif
      const std::array<ExactSum, 3> got = exact_sums<3>(n, term);
      for (int c = 0; c < 3; ++c)
        EXPECT_EQ(bits(got[c].value()), bits(serial[c].value()))
            << "quantity " << c << ", n " << n << ", " << threads << " threads";
    }
  }
#ifdef _OPENMP
  omp_set_num_threads(threads_before);
#endif
}

}  // namespace
}  // namespace satdem
