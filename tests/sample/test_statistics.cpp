#include <gtest/gtest.h>

#include "sample/statistics.hpp"

using namespace satdem;

namespace {

// Spheres of radius 0.5 on a cubic lattice of spacing 1 in [0, n]^3: axis neighbours touch.
sample::Sample lattice(int n, double interaction_radius) {
  sample::Sample s;
  s.box_hi = Vec3::Constant(n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        s.centers.emplace_back(i + 0.5, j + 0.5, k + 0.5);
        s.radii.push_back(0.5);
      }
  s.interaction_radius = interaction_radius;
  return s;
}

}  // namespace

TEST(Statistics, CubicLattice) {
  // I_r = 1.2 links axis neighbours (D0 / (R_a + R_b) = 1) but not diagonals (sqrt 2).
  const auto st = sample::compute_statistics(lattice(4, 1.2));
  EXPECT_EQ(st.spheres, 64);
  EXPECT_NEAR(st.compacity, kPi / 6, 1e-12);  // one sphere of diameter 1 per unit cell
  EXPECT_EQ(st.links, 3 * 3 * 16);            // 3 axes x 3 gaps x 16 rows
  EXPECT_NEAR(st.links_per_sphere, 2.0 * 144 / 64, 1e-12);
  // Corners have 3 links, edges 4, faces 5, interior 6.
  ASSERT_EQ(st.coordination.size(), 7u);
  EXPECT_EQ(st.coordination[3], 8);
  EXPECT_EQ(st.coordination[4], 24);
  EXPECT_EQ(st.coordination[5], 24);
  EXPECT_EQ(st.coordination[6], 8);
  // Links equally along x, y and z: the fabric is I/3 although the set is far from random.
  EXPECT_NEAR(st.anisotropy, 0, 1e-12);
  // But the polar histogram sees it: a third at 0 deg, two thirds at 90 deg.
  EXPECT_EQ(st.polar_deg.counts.front(), 48);
  EXPECT_EQ(st.polar_deg.counts.back(), 96);
  EXPECT_GT(st.polar_ks_distance, 0.3);
  // Touching spheres are contacts without overlap (rounding aside).
  EXPECT_EQ(st.contacts, 144);
  EXPECT_LT(st.max_overlap, 1e-12);
}

TEST(Statistics, OneLinkAlongZ) {
  sample::Sample s;
  s.box_hi = {1, 1, 2};
  s.centers = {{0.5, 0.5, 0.5}, {0.5, 0.5, 1.4}};
  s.radii = {0.5, 0.5};
  s.interaction_radius = 1;
  const auto st = sample::compute_statistics(s);
  EXPECT_EQ(st.links, 1);
  EXPECT_NEAR(st.anisotropy, 1, 1e-12);
  EXPECT_NEAR(st.max_overlap, 0.1 / 0.5, 1e-9);
  EXPECT_EQ(st.polar_deg.counts.front(), 1);
  const auto j = sample::to_json(st);
  for (const char* key :
       {"spheres", "compacity", "links_per_sphere", "anisotropy", "interaction_radius"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["histograms"]["polar_deg"]["counts"].size(), st.polar_deg.counts.size());
}

TEST(Statistics, NoLinksGiveZeroAnisotropy) {
  sample::Sample s;
  s.box_hi = {10, 10, 10};
  s.centers = {{1, 1, 1}, {8, 8, 8}};
  s.radii = {0.5, 0.5};
  const auto st = sample::compute_statistics(s);
  EXPECT_EQ(st.links, 0);
  EXPECT_EQ(st.anisotropy, 0);
  EXPECT_EQ(st.coordination, (std::vector<std::int64_t>{2}));
}
