// A link that breaks in tension is gone for good; when its spheres touch again they interact
// through a residual contact (MODEL.md 4 and 8).
#include <gtest/gtest.h>

#include <cmath>

#include "engine_fixtures.hpp"

using namespace satdem;

TEST(Breakage, BrokenLinkBecomesAResidualContactOnTouch) {
  Simulation sim = satdem::testing::linked_pair(0.003, 0.003, 0.0062);  // a gap of 0.2 mm
  sim.settings.law = "saturated";
  auto& P = sim.particles;
  const double d0 = 0.0062;
  const double eps_f = sim.settings.params.eps_f;
  // both spheres driven kinematically (blocked degrees of freedom keep their velocity)
  P.blocked[0] = P.blocked[1] = kBlockAll;
  // pull b away until the normal strain passes eps_f: the link must break exactly then
  P.velocity[1] = Vec3(0.05, 0, 0);
  bool broke = false;
  for (int s = 0; s < 200000 && !broke; ++s) {
    const double strain_before = std::log((P.position[1] - P.position[0]).norm() / d0);
    sim.step();
    if (sim.total_broken_links() == 1) {
      broke = true;
      EXPECT_GE(strain_before, eps_f) << "broke before eps_f";
      EXPECT_LT(strain_before, eps_f + 0.05 * sim.settings.dt / d0 + 1e-12)
          << "broke later than one step past eps_f";
    }
  }
  ASSERT_TRUE(broke);
  const std::size_t searches = sim.neighbor_searches();
  sim.step();  // the neighbour update retires the link, its pair a contact candidate
  // the lone link is more than 1/32 of the list: dropped at once, search or not (a long list
  // keeps a few retired links in place: NeighborUpdate.RetiredLinks...)
  EXPECT_EQ(sim.links.size(), 0u) << (sim.neighbor_searches() == searches ? "no search" : "search");
  ASSERT_EQ(sim.contacts.size(), 1u) << "the broken pair is a contact candidate at once";
  // push b back until the spheres overlap: a compressive contact force appears, no tension ever
  P.velocity[1] = Vec3(-0.05, 0, 0);
  double max_push = 0, max_pull = 0;
  for (int s = 0; s < 400000; ++s) {
    sim.step();
    const double gap = (P.position[1] - P.position[0]).norm() - 0.006;
    const double fx = P.force[1].x();  // on b: + pushes b away from a
    max_push = std::max(max_push, fx);
    max_pull = std::max(max_pull, -fx);
    if (gap < -1e-6) break;
  }
  ASSERT_EQ(sim.contacts.size(), 1u);
  EXPECT_TRUE(sim.contacts.state[0] & kActive);
  EXPECT_GT(max_push, 0.0);
  EXPECT_EQ(max_pull, 0.0) << "a residual contact carries no tension";
  ASSERT_GT(sim.neighbor_searches(), searches) << "the spheres moved past the skin: a search";
  EXPECT_EQ(sim.links.size(), 0u) << "the search dropped the broken link; it never comes back";
}
