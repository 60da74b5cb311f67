// The ghost layer's plans (parallel/halo.hpp), pure: every rank's plan computed in one process.
#include <gtest/gtest.h>

#include <cstddef>
#include <random>
#include <vector>

#include "parallel/halo.hpp"

using namespace satdem;
using namespace satdem::parallel;

namespace {
std::vector<Vec3> random_points(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> x(n);
  for (auto& p : x) p = Vec3(u(rng), u(rng), 2 * u(rng));
  return x;
}
}  // namespace

TEST(Halo, DistanceToABox) {
  const Box b{Vec3(0, 0, 0), Vec3(1, 2, 3)};
  EXPECT_EQ(distance_to_box(Vec3(0.5, 1, 1), b), 0.0);
  EXPECT_DOUBLE_EQ(distance_to_box(Vec3(-3, 1, 1), b), 3.0);
  EXPECT_DOUBLE_EQ(distance_to_box(Vec3(4, 6, 3), b), 5.0);  // 3, 4, 0 from the corner
}

TEST(Halo, PlansOwnEverySphereOnceAndAgreeOnTheExchange) {
  const std::vector<Vec3> x = random_points(3000, 5);
  const double cutoff = 0.12;
  for (const int parts : {1, 2, 3, 4, 7}) {
    const Partition p = rcb_partition(x, parts);
    std::vector<HaloPlan> plans;
    for (int r = 0; r < parts; ++r) plans.push_back(halo_plan(x, p, r, cutoff));
    std::vector<int> owners(x.size(), 0);
    for (int r = 0; r < parts; ++r) {
      const HaloPlan& h = plans[static_cast<std::size_t>(r)];
      for (std::size_t k = 0; k < h.local.size(); ++k) {
        if (k > 0) {
          EXPECT_LT(h.local[k - 1], h.local[k]) << "in increasing global order";
        }
        const std::size_t i = h.local[k];
        if (h.owned[k]) {
          ++owners[i];
          EXPECT_EQ(p.part[i], r);
        } else {
          // a ghost: owned elsewhere, within the cut-off of this region
          EXPECT_NE(p.part[i], r);
          EXPECT_LT(distance_to_box(x[i], p.boxes[static_cast<std::size_t>(r)]), cutoff);
        }
      }
      // every sphere within the cut-off of the region is held (checked against all points)
      std::size_t within = 0;
      for (std::size_t i = 0; i < x.size(); ++i)
        within +=
            p.part[i] == r || distance_to_box(x[i], p.boxes[static_cast<std::size_t>(r)]) < cutoff;
      EXPECT_EQ(h.local.size(), within);
    }
    for (const int n : owners) EXPECT_EQ(n, 1) << parts << " parts";
    // r sends q exactly the spheres q receives from r, in one order
    for (int r = 0; r < parts; ++r)
      for (int q = 0; q < parts; ++q) {
        const auto& send = plans[static_cast<std::size_t>(r)].send[static_cast<std::size_t>(q)];
        const auto& recv = plans[static_cast<std::size_t>(q)].receive[static_cast<std::size_t>(r)];
        ASSERT_EQ(send.size(), recv.size()) << r << " -> " << q;
        for (std::size_t m = 0; m < send.size(); ++m)
          EXPECT_EQ(plans[static_cast<std::size_t>(r)].local[send[m]],
                    plans[static_cast<std::size_t>(q)].local[recv[m]]);
      }
    if (parts > 1) {
      std::size_t ghosts = 0;
      for (const HaloPlan& h : plans)
        for (unsigned char o : h.owned) ghosts += !o;
      EXPECT_GT(ghosts, 0u) << "the test has boundaries to cross";
    }
  }
}

TEST(Halo, BadArgumentsAreRefused) {
  const std::vector<Vec3> x = random_points(10, 1);
  const Partition p = rcb_partition(x, 2);
  EXPECT_THROW(halo_plan(x, p, 2, 0.1), std::invalid_argument);
  EXPECT_THROW(halo_plan(x, p, -1, 0.1), std::invalid_argument);
  EXPECT_THROW(halo_plan(x, p, 0, -0.1), std::invalid_argument);
  const std::vector<Vec3> fewer(x.begin(), x.begin() + 5);
  EXPECT_THROW(halo_plan(fewer, p, 0, 0.1), std::invalid_argument);
}
