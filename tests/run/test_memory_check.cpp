// The memory check before a run (run/memory_check.hpp): its per-link figure is the engine's
// entry, its peak counts the whole sample on every rank, and a run that does not fit is refused
// with figures and advice.
#include <gtest/gtest.h>

#include <cmath>

#include "run/memory_check.hpp"
#include "state/interactions.hpp"

namespace satdem {
namespace {

template <class T>
double entry(const std::vector<T>&) {
  return sizeof(T);
}

TEST(MemoryCheck, LinkBytesAreTheEngineEntry) {
  // the 14 arrays of an interaction, one entry each: what the estimate counts per link besides
  // its two adjacency entries (a field added to Interactions must move the estimate too)
  const Interactions I;
  const double bytes = entry(I.pair) + entry(I.geometry) + entry(I.normal) + entry(I.eps_s) +
                       entry(I.theta_b) + entry(I.theta_t) + entry(I.history) + entry(I.force_b) +
                       entry(I.torque_a) + entry(I.torque_b) + entry(I.sigma_n) +
                       entry(I.water_pressure) + entry(I.damage) + entry(I.state);
  EXPECT_DOUBLE_EQ(interaction_array_bytes(), bytes);
  // 6 links and 1 contact per sphere at 12 links per sphere, 7 entries with their 2 adjacency
  // entries of 8 B, over 258 B of spheres
  const double per_link = bytes + 16;
  EXPECT_DOUBLE_EQ(engine_bytes_per_sphere(12), 258 + 7 * per_link);
  EXPECT_DOUBLE_EQ(engine_bytes_per_sphere(8) + 2 * per_link, engine_bytes_per_sphere(12));
}

TEST(MemoryCheck, EveryRankHoldsTheWholeSampleWhileSettingUp) {
  // one rank: the set-up's peak, 2.4 times the engine's arrays (4.76 kB per sphere measured,
  // memory_check.cpp; the estimate 4.87 kB)
  const double one = rank_peak_bytes(1e6, 12, 1);
  EXPECT_DOUBLE_EQ(one, 2.4 * 1e6 * engine_bytes_per_sphere(12));
  EXPECT_NEAR(one / 1e6, 4760, 150) << "the measured peak per sphere";
  EXPECT_GE(one / 1e6, 4760) << "the estimate must not fall below the measured peak";
  // 4 ranks: the whole sample's set-up, then a quarter of it with a 20 % ghost layer
  EXPECT_DOUBLE_EQ(rank_peak_bytes(1e6, 12, 4), one + 1.2 / 4 * 1e6 * engine_bytes_per_sphere(12));
}

TEST(MemoryCheck, RefusesWhatDoesNotFitWithFiguresAndAdvice) {
  // 1e6 spheres (4.9 GB) on a 24 GB machine: fits
  EXPECT_FALSE(memory_shortfall(1e6, 12, 1, 1, 24e9).has_value());
  // 1e7 spheres (2.4 x 2,029 B x 1e7 = 48.7 GB) on one rank of a 24 GB machine: refused
  const auto big = memory_shortfall(1e7, 12, 1, 1, 24e9);
  ASSERT_TRUE(big.has_value());
  EXPECT_NE(big->find("48.7 GB"), std::string::npos) << *big;
  EXPECT_NE(big->find("24.0 GB"), std::string::npos) << *big;
  EXPECT_NE(big->find("smaller sample"), std::string::npos) << *big;
  // 4 ranks on one 16 GB machine, 1e6 spheres: 5.5 GB each, 22 GB in all: refused, and the
  // advice is fewer ranks per machine
  const auto ranks = memory_shortfall(1e6, 12, 4, 4, 16e9);
  ASSERT_TRUE(ranks.has_value());
  EXPECT_NE(ranks->find("fewer ranks per machine"), std::string::npos) << *ranks;
  // the same 4 ranks spread over 4 machines: one each, fits
  EXPECT_FALSE(memory_shortfall(1e6, 12, 4, 1, 16e9).has_value());
  // 90 % of the memory may be used
  const double need = rank_peak_bytes(1e6, 12, 1);
  EXPECT_FALSE(memory_shortfall(1e6, 12, 1, 1, need / 0.9 * 1.001).has_value());
  EXPECT_TRUE(memory_shortfall(1e6, 12, 1, 1, need / 0.9 * 0.999).has_value());
}

TEST(MemoryCheck, ReadsTheMachinesMemory) {
  const double available = available_memory_bytes();
  // Linux has /proc/meminfo: a finite figure (infinity would mean nothing was read)
  EXPECT_TRUE(std::isfinite(available)) << "MemAvailable was not read";
  EXPECT_GT(available, 1e8) << "a test machine has more than 100 MB free";
}

}  // namespace
}  // namespace satdem
