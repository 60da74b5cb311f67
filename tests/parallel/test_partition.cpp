// rcb_partition: parts of nearly equal weight, regions that tile the domain and hold their
// points, the same parts whatever the order of the points.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "parallel/partition.hpp"

namespace satdem::parallel {
namespace {

std::vector<Vec3> random_points(std::size_t n, unsigned seed, const Vec3& size) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> p(n);
  for (auto& x : p) x = Vec3(u(rng) * size.x(), u(rng) * size.y(), u(rng) * size.z());
  return p;
}

TEST(Partition, PartsHaveNearlyEqualCounts) {
  const auto pts = random_points(10007, 1, Vec3(1.0, 0.5, 2.0));
  for (int parts : {1, 2, 3, 4, 5, 7, 8, 16}) {
    const Partition p = rcb_partition(pts, parts);
    std::vector<int> count(parts, 0);
    for (int k : p.part) {
      ASSERT_GE(k, 0);
      ASSERT_LT(k, parts);
      ++count[k];
    }
    // each bisection rounds its cut to a whole point: at most one point per level off the
    // exact share n / parts
    const double share = double(pts.size()) / parts;
    const double levels = std::ceil(std::log2(double(parts)));
    for (int c : count) EXPECT_LE(std::abs(c - share), levels + 1) << parts << " parts";
  }
}

TEST(Partition, RegionsTileTheDomainAndHoldTheirPoints) {
  const auto pts = random_points(5000, 2, Vec3(3.0, 1.0, 1.0));
  const Box domain{Vec3::Zero(), Vec3(3.0, 1.0, 1.0)};
  for (int parts : {2, 3, 6, 8}) {
    const Partition p = rcb_partition(pts, parts, {}, domain);
    for (std::size_t i = 0; i < pts.size(); ++i)
      ASSERT_TRUE(p.boxes[p.part[i]].contains(pts[i])) << "point " << i;
    double volume = 0;
    for (const Box& b : p.boxes) volume += b.volume();
    EXPECT_NEAR(volume, domain.volume(), 1e-12 * domain.volume());  // no overlap, no gap
    for (std::size_t a = 0; a < p.boxes.size(); ++a)
      for (std::size_t b = a + 1; b < p.boxes.size(); ++b) {
        const Vec3 lo = p.boxes[a].lo.cwiseMax(p.boxes[b].lo);
        const Vec3 hi = p.boxes[a].hi.cwiseMin(p.boxes[b].hi);
        EXPECT_LE((hi - lo).cwiseMax(0.0).prod(), 0.0) << a << " and " << b << " overlap";
      }
  }
}

TEST(Partition, CutsTheLongestEdgeFirst) {
  // a long bar splits into slices along its length
  const auto pts = random_points(4000, 3, Vec3(10.0, 1.0, 1.0));
  const Partition p = rcb_partition(pts, 4);
  for (const Box& b : p.boxes) {
    EXPECT_LT(b.hi.x() - b.lo.x(), 3.5);
    EXPECT_NEAR(b.hi.y() - b.lo.y(), p.boxes[0].hi.y() - p.boxes[0].lo.y(), 1e-12);
  }
}

TEST(Partition, TheOrderOfThePointsDoesNotMatter) {
  auto pts = random_points(3000, 4, Vec3(1.0, 1.0, 1.0));
  const Partition a = rcb_partition(pts, 5);
  std::vector<int> order(pts.size());
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(5);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<Vec3> shuffled(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) shuffled[i] = pts[order[i]];
  const Partition b = rcb_partition(shuffled, 5);
  for (std::size_t i = 0; i < pts.size(); ++i) ASSERT_EQ(b.part[i], a.part[order[i]]);
}

TEST(Partition, WeightsAreBalancedNotCounts) {
  // the left half of the box weighs three times the right: two parts of equal weight put the
  // cut left of the middle
  const auto pts = random_points(20000, 6, Vec3(2.0, 1.0, 1.0));
  std::vector<double> w(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) w[i] = pts[i].x() < 1.0 ? 3.0 : 1.0;
  const Partition p = rcb_partition(pts, 2, w);
  double w0 = 0, w1 = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) (p.part[i] == 0 ? w0 : w1) += w[i];
  EXPECT_NEAR(w0 / (w0 + w1), 0.5, 3.0 / (w0 + w1));  // within one point's weight
  // the cut: 3 x (left of it) = 3 x 1 + 1 x 1 - ..., at x = 2/3 of the left half's weight share
  EXPECT_NEAR(p.boxes[0].hi.x(), 2.0 / 3.0, 0.03);
}

TEST(Partition, FewerPointsThanPartsAndBadArguments) {
  const auto pts = random_points(3, 7, Vec3(1.0, 1.0, 1.0));
  const Partition p = rcb_partition(pts, 8);
  EXPECT_EQ(p.boxes.size(), 8u);
  EXPECT_THROW(rcb_partition(pts, 0), std::invalid_argument);
  const std::vector<double> two(2, 1.0);
  EXPECT_THROW(rcb_partition(pts, 2, two), std::invalid_argument);
  const std::vector<double> bad{1.0, 0.0, 1.0};
  EXPECT_THROW(rcb_partition(pts, 2, bad), std::invalid_argument);
}

}  // namespace
}  // namespace satdem::parallel
