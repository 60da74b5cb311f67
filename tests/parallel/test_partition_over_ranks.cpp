// rcb_partition_over_ranks against rcb_partition of all the points together: the same boxes and
// the same part for every point, with every rank holding a scattered share of the points (not a
// spatial one), on one rank (satdem_parallel_tests) and under mpirun on 1, 2 and 4 ranks
// (satdem_mpi_tests: ctest Mpi.Ranks1, Ranks2, Ranks4). And the order key and Partition::part_of
// the two share, and halo_plan_of_held against halo_plan.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "parallel/comm.hpp"
#include "parallel/halo.hpp"
#include "parallel/partition.hpp"
#include "parallel/partition_over_ranks.hpp"

namespace satdem::parallel {
namespace {

// Random points, and a lattice (many equal coordinates: the ties go by index), and a few points
// with coordinates of both signs and of zero of both signs.
std::vector<Vec3> test_points(int set) {
  std::mt19937_64 rng(17 + set);
  std::uniform_real_distribution<double> u(-1.0, 2.0);
  std::vector<Vec3> p;
  if (set == 0)
    for (int i = 0; i < 6007; ++i) p.emplace_back(u(rng), 0.5 * u(rng), 2 * u(rng));
  else if (set == 1)
    for (int i = 0; i < 3000; ++i) p.emplace_back(i % 7, (i / 7) % 11, static_cast<double>(i % 3));
  else
    for (int i = 0; i < 500; ++i)
      p.emplace_back(i % 5 == 0 ? -0.0 : u(rng), i % 4 == 0 ? 0.0 : u(rng), -u(rng));
  return p;
}

TEST(OrderKey, IsMonotoneAndJoinsTheTwoZeros) {
  const double v[] = {-std::numeric_limits<double>::infinity(),
                      -1e300,
                      -1.0,
                      -std::numeric_limits<double>::denorm_min(),
                      0.0,
                      std::numeric_limits<double>::denorm_min(),
                      1e-300,
                      1.0,
                      1.0000000000000002,
                      std::numeric_limits<double>::infinity()};
  for (std::size_t a = 0; a + 1 < std::size(v); ++a)
    EXPECT_LT(order_key(v[a]), order_key(v[a + 1])) << v[a] << " and " << v[a + 1];
  EXPECT_EQ(order_key(-0.0), order_key(0.0));
}

TEST(Partition, PartOfFindsEveryPointsPart) {
  for (int set = 0; set < 3; ++set) {
    const auto pts = test_points(set);
    for (int parts : {1, 2, 3, 4, 5, 7, 8, 13}) {
      const Partition p = rcb_partition(pts, parts);
      ASSERT_EQ(p.cuts.size(), static_cast<std::size_t>(parts - 1));
      for (std::size_t i = 0; i < pts.size(); ++i)
        ASSERT_EQ(p.part_of(pts[i], i), p.part[i]) << "set " << set << ", " << parts << " parts";
    }
  }
}

TEST(Partition, PartsNearAreTheBoxesWithinTheCutoff) {
  const auto pts = test_points(0);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 2.5);
  std::vector<int> near;
  for (int parts : {1, 2, 5, 16, 37}) {
    const Partition p = rcb_partition(pts, parts);
    for (int trial = 0; trial < 2000; ++trial) {
      // random points, and points on a box's face or corner (distance 0 or the cutoff itself)
      const Vec3 x = trial % 3 == 0 ? p.boxes[static_cast<std::size_t>(trial % parts)].hi
                                    : Vec3(u(rng), 0.5 * u(rng), 2 * u(rng));
      const double cutoff = trial % 5 == 0 ? 0.0 : 0.02 * (trial % 40);
      std::vector<int> brute;
      for (int q = 0; q < parts; ++q)
        if (distance_to_box(x, p.boxes[static_cast<std::size_t>(q)]) < cutoff) brute.push_back(q);
      p.parts_near(x, cutoff, near);
      ASSERT_EQ(near, brute) << parts << " parts, trial " << trial;
    }
  }
}

TEST(Partition, HoldersAreTheHaloPlansHoldingRanks) {
  // holders_of(): the parts whose halo_plan() holds a point of the set, found plan by plan
  const auto pts = test_points(0);
  std::vector<int> holders;
  for (int parts : {1, 2, 5, 16}) {
    const Partition p = rcb_partition(pts, parts);
    const double cutoff = 0.15;
    std::vector<std::vector<std::size_t>> held(pts.size());
    for (int q = 0; q < parts; ++q)
      for (const std::size_t g : halo_plan(pts, p, q, cutoff).local)
        held[g].push_back(static_cast<std::size_t>(q));
    for (std::size_t i = 0; i < pts.size(); ++i) {
      p.holders_of(pts[i], i, cutoff, holders);
      std::vector<std::size_t> got(holders.begin(), holders.end());
      std::sort(got.begin(), got.end());
      ASSERT_EQ(got, held[i]) << parts << " parts, point " << i;
    }
  }
}

TEST(PartitionOverRanks, GivesThePartitionOfAllThePoints) {
  const Comm comm = Comm::world();
  for (int set = 0; set < 3; ++set) {
    const auto pts = test_points(set);
    // this rank's share: every size()-th point, shuffled in order
    std::vector<Vec3> mine;
    std::vector<std::size_t> index;
    for (std::size_t i = static_cast<std::size_t>(comm.rank()); i < pts.size();
         i += static_cast<std::size_t>(comm.size())) {
      mine.push_back(pts[i]);
      index.push_back(i);
    }
    std::mt19937 rng(5);
    for (std::size_t k = mine.size(); k > 1; --k) {
      const std::size_t j = rng() % k;
      std::swap(mine[k - 1], mine[j]);
      std::swap(index[k - 1], index[j]);
    }
    for (int parts : {1, 2, 3, 4, 5, 7, 8, 13}) {
      const Partition whole = rcb_partition(pts, parts);
      const Partition p = rcb_partition_over_ranks(mine, index, parts, comm);
      ASSERT_EQ(p.boxes.size(), whole.boxes.size());
      for (std::size_t b = 0; b < p.boxes.size(); ++b) {
        EXPECT_EQ(p.boxes[b].lo, whole.boxes[b].lo) << "set " << set << ", part " << b;
        EXPECT_EQ(p.boxes[b].hi, whole.boxes[b].hi) << "set " << set << ", part " << b;
      }
      ASSERT_EQ(p.part.size(), mine.size());
      for (std::size_t k = 0; k < mine.size(); ++k)
        ASSERT_EQ(p.part[k], whole.part[index[k]]) << "set " << set << ", " << parts << " parts";
      for (std::size_t i = 0; i < pts.size(); ++i)  // any rank finds any point's part
        ASSERT_EQ(p.part_of(pts[i], i), whole.part[i]) << "set " << set << ", " << parts;
    }
  }
  // no points at all, and fewer points than parts
  const Partition none = rcb_partition_over_ranks({}, {}, 3, comm);
  EXPECT_EQ(none.boxes.size(), 3u);
  std::vector<Vec3> one;
  std::vector<std::size_t> one_index;
  if (comm.rank() == 0) {
    one.emplace_back(1, 2, 3);
    one_index.push_back(0);
  }
  const Partition few = rcb_partition_over_ranks(one, one_index, 4, comm);
  const Partition few_whole = rcb_partition(std::vector<Vec3>{Vec3(1, 2, 3)}, 4);
  EXPECT_EQ(few.part_of(Vec3(1, 2, 3), 0), few_whole.part[0]);
  // bad arguments on every rank (each throws before any collective)
  const std::vector<Vec3> bad{Vec3(1, 2, 3)};
  const std::vector<std::size_t> bad_index{0};
  EXPECT_THROW(rcb_partition_over_ranks(bad, bad_index, 0, comm), std::invalid_argument);
  EXPECT_THROW(rcb_partition_over_ranks(bad, {}, 2, comm), std::invalid_argument);
}

TEST(Halo, PlanOfTheHeldSpheresIsThePlanOfAll) {
  const auto pts = test_points(0);
  for (int parts : {2, 3, 5}) {
    const Partition p = rcb_partition(pts, parts);
    for (int rank = 0; rank < parts; ++rank) {
      const HaloPlan all = halo_plan(pts, p, rank, 0.3);
      // what the owners would send this rank, in another order
      std::vector<std::size_t> held;
      std::vector<Vec3> x;
      for (std::size_t k = all.local.size(); k-- > 0;) {
        held.push_back(all.local[k]);
        x.push_back(pts[all.local[k]]);
      }
      const HaloPlan h = halo_plan_of_held(held, x, p, rank, 0.3);
      EXPECT_EQ(h.local, all.local);
      EXPECT_EQ(h.owned, all.owned);
      EXPECT_EQ(h.send, all.send);
      EXPECT_EQ(h.receive, all.receive);
      if (parts == 2 && rank == 0) {
        // a sphere this rank should not hold, and one held twice
        std::size_t far = 0;
        while (p.part[far] == rank || distance_to_box(pts[far], p.boxes[0]) < 0.3) ++far;
        held.push_back(far);
        x.push_back(pts[far]);
        EXPECT_THROW(halo_plan_of_held(held, x, p, rank, 0.3), std::logic_error);
        held.back() = held.front();
        x.back() = x.front();
        EXPECT_THROW(halo_plan_of_held(held, x, p, rank, 0.3), std::logic_error);
      }
    }
  }
}

}  // namespace
}  // namespace satdem::parallel
