// The contact candidate list is a Verlet list: rebuilding it more often than needed must not
// change the result. In particular, when links break and no sphere has moved more than half the
// skin, the broken links' pairs are added to the list without a new search
// (Simulation::add_contact_candidates); this must give the same forces as a full rebuild.
#include <gtest/gtest.h>

#include <algorithm>

#include "engine_fixtures.hpp"

using namespace satdem;

namespace {

/// A small sample with the saturated law, pulled apart along z by its top and bottom layers
/// (driven, their degrees of freedom blocked) to about 3 eps_f, so that links break, then pushed
/// back past its initial height, so that broken pairs touch again as residual contacts; with
/// `rebuild_every_step`, the candidate list is rebuilt from scratch before every step.
Simulation stretched(bool rebuild_every_step, int steps) {
  Simulation sim = satdem::testing::small_sample(0.025, 0.5, 5);
  sim.settings.law = "saturated";
  sim.settings.damping = 0.2;
  auto& P = sim.particles;
  double lo = 1e300, hi = -1e300;
  for (const auto& x : P.position) lo = std::min(lo, x.z()), hi = std::max(hi, x.z());
  const double layer = 0.15 * (hi - lo);
  const double v = 3.0 * sim.settings.params.eps_f * (hi - lo) / (steps * sim.settings.dt) / 2;
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (P.position[i].z() > hi - layer) P.blocked[i] = kBlockAll, P.velocity[i] = Vec3(0, 0, v);
    if (P.position[i].z() < lo + layer) P.blocked[i] = kBlockAll, P.velocity[i] = Vec3(0, 0, -v);
  }
  for (int s = 0; s < 2 * steps; ++s) {
    if (s == steps)  // reverse, to twice the pull
      for (std::size_t i = 0; i < P.size(); ++i)
        if (P.blocked[i]) P.velocity[i] *= -2.0;
    if (rebuild_every_step) sim.invalidate_neighbors();
    sim.step();
  }
  return sim;
}

}  // namespace

TEST(NeighborUpdate, BreakageWithoutARebuildGivesTheSameResultAsFullRebuilds) {
  const int steps = 3000;
  const Simulation verlet = stretched(false, steps);
  const Simulation full = stretched(true, steps);
  ASSERT_GT(verlet.total_broken_links(), 20u) << "the test is meant to break links";
  std::size_t touching = 0;
  for (std::uint8_t st : verlet.contacts.state) touching += st & kActive;
  ASSERT_GT(touching, 5u) << "and to bring broken pairs back into contact";
  EXPECT_EQ(verlet.total_broken_links(), full.total_broken_links());
  // measured: 101 links broken, 14 contacts touching at the end, 99 list updates against 6,000
  EXPECT_LT(verlet.neighbor_rebuilds(), full.neighbor_rebuilds() / 2)
      << "the Verlet list should hold most steps";
  ASSERT_EQ(verlet.particles.size(), full.particles.size());
  for (std::size_t i = 0; i < verlet.particles.size(); ++i) {
    ASSERT_EQ(verlet.particles.position[i], full.particles.position[i])
        << "sphere " << i;  // bitwise
    ASSERT_EQ(verlet.particles.spin[i], full.particles.spin[i]) << "sphere " << i;
  }
}
