// The contact candidate list is a Verlet list: rebuilding it more often than needed must not
// change the result. In particular, when links break and no sphere has moved more than half the
// skin, the broken links' pairs are added to the list without a new search
// (Simulation::add_contact_candidates); this must give the same forces as a full rebuild.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <random>

#include "engine_fixtures.hpp"

using namespace satdem;

namespace {

/// A small sample with the saturated law, pulled apart along z by its top and bottom layers
/// (driven, their degrees of freedom blocked) to about 3 eps_f, so that links break, then pushed
/// back past its initial height, so that broken pairs touch again as residual contacts; with
/// `rebuild_every_step`, the candidate list is rebuilt from scratch before every step.
/// `after` (if given) sees the simulation after every step.
Simulation stretched(bool rebuild_every_step, int steps,
                     const std::function<void(const Simulation&)>& after = {}) {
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
    if (after) after(sim);
  }
  return sim;
}

}  // namespace

TEST(NeighborUpdate, RetiredLinksAreDroppedOnceMoreThanAThirtySecondOfTheList) {
  // Broken links wait in place, retired, for the next search, unless they are more than 1/32 of
  // the list: then the update drops them without a search (Simulation::update_neighbors).
  std::size_t most_retired = 0, drops_without_search = 0;
  std::size_t links_before = 0, searches_before = 0;
  const Simulation sim = stretched(false, 3000, [&](const Simulation& s) {
    std::size_t retired = 0;
    for (std::uint8_t st : s.links.state) retired += (st & kRetired) ? 1 : 0;
    EXPECT_LE(32 * retired, s.links.size()) << "step " << s.step_count;
    most_retired = std::max(most_retired, retired);
    if (s.links.size() < links_before && s.neighbor_searches() == searches_before)
      ++drops_without_search;
    links_before = s.links.size();
    searches_before = s.neighbor_searches();
  });
  ASSERT_GT(sim.total_broken_links(), 20u) << "the test is meant to break links";
  EXPECT_GT(most_retired, 0u) << "a few broken links should wait in place";
  EXPECT_GT(drops_without_search, 0u) << "and many be dropped without a search";
}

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

namespace {

/// A small sample with the saturated law, no damping, whose top fifth is fired up at `speed`
/// and whose next fifth is fired down into the rest at half of it: links break, the top flies
/// off as fragments, the middle is crushed and broken pairs meet as contacts. With
/// `rebuild_every_step`, the candidate list is rebuilt from scratch before every step.
Simulation fired(bool adaptive, bool rebuild_every_step, double speed, int steps) {
  Simulation sim = satdem::testing::small_sample(0.025, 0.5, 5);
  sim.settings.law = "saturated";
  sim.settings.damping = 0;
  sim.settings.adaptive_skin = adaptive;
  auto& P = sim.particles;
  double lo = 1e300, hi = -1e300;
  for (const auto& x : P.position) lo = std::min(lo, x.z()), hi = std::max(hi, x.z());
  for (std::size_t i = 0; i < P.size(); ++i) {
    const double z = (P.position[i].z() - lo) / (hi - lo);
    if (z > 0.8)
      P.velocity[i] = Vec3(0, 0, speed);
    else if (z > 0.6)
      P.velocity[i] = Vec3(0, 0, -0.5 * speed);
  }
  for (int s = 0; s < steps; ++s) {
    if (rebuild_every_step) sim.invalidate_neighbors();
    sim.step();
  }
  return sim;
}

}  // namespace

TEST(NeighborUpdate, AdaptiveSkinGivesTheSameRunWithFewerSearches) {
  // A candidate that is apart carries no memory (force_loop.hpp), so which pairs are candidates
  // cannot change a force: the per-sphere skin must give the run of the uniform skin and of a
  // search before every step, bit for bit, while searching less often.
  const int steps = 600;
  const double speed = 1000;  // m/s: 1e-4 m per step, the uniform half-skin (0.2 mm) in 2 steps
  const Simulation adaptive = fired(true, false, speed, steps);
  const Simulation uniform = fired(false, false, speed, steps);
  const Simulation full = fired(false, true, speed, steps);
  ASSERT_GT(adaptive.total_broken_links(), 50u) << "the test is meant to break links";
  EXPECT_EQ(adaptive.total_broken_links(), uniform.total_broken_links());
  EXPECT_EQ(adaptive.total_broken_links(), full.total_broken_links());
  // measured (2026-12-17): 75 searches against 300 (every 2 steps) and 600
  EXPECT_LT(2 * adaptive.neighbor_searches(), uniform.neighbor_searches())
      << "adaptive " << adaptive.neighbor_searches() << ", uniform " << uniform.neighbor_searches();
  for (std::size_t i = 0; i < adaptive.particles.size(); ++i) {
    ASSERT_EQ(adaptive.particles.position[i], uniform.particles.position[i]) << "sphere " << i;
    ASSERT_EQ(adaptive.particles.position[i], full.particles.position[i]) << "sphere " << i;
    ASSERT_EQ(adaptive.particles.spin[i], full.particles.spin[i]) << "sphere " << i;
  }
}

TEST(NeighborUpdate, CompactionKeepsTheKeptEntriesInOrder) {
  // Interactions::compact moves runs of kept entries down in blocks: against the one-by-one
  // copy, on patterns with drops at the start, the end, in runs and alone, and none at all.
  std::mt19937_64 rng(7);
  for (int pattern = 0; pattern < 200; ++pattern) {
    const std::size_t m = 1 + rng() % 300;
    Interactions inter;
    inter.resize(m);
    for (std::size_t k = 0; k < m; ++k) {
      inter.pair[k] = {static_cast<Index>(k), static_cast<Index>(k + 1)};
      inter.normal[k] = Vec3(double(k), 0.5 * double(k), -1.0);
      inter.theta_t[k] = 0.25 * double(k);
      inter.damage[k] = static_cast<float>(k);
      inter.state[k] = static_cast<std::uint8_t>(k % 7);
    }
    std::vector<std::uint8_t> keep(m);
    const unsigned drop_per_mille = pattern % 4 == 0 ? 0 : static_cast<unsigned>(rng() % 1000);
    for (auto& k : keep) k = (rng() % 1000) >= drop_per_mille;
    if (pattern % 5 == 1) keep.front() = 0;
    if (pattern % 5 == 2) keep.back() = 0;
    std::vector<std::size_t> expected;
    for (std::size_t k = 0; k < m; ++k)
      if (keep[k]) expected.push_back(k);
    inter.compact(keep);
    ASSERT_EQ(inter.size(), expected.size());
    ASSERT_EQ(inter.normal.size(), expected.size());
    ASSERT_EQ(inter.state.size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) {
      const std::size_t k = expected[i];
      ASSERT_EQ(inter.pair[i][0], static_cast<Index>(k)) << "pattern " << pattern;
      ASSERT_EQ(inter.normal[i], Vec3(double(k), 0.5 * double(k), -1.0));
      ASSERT_EQ(inter.theta_t[i], 0.25 * double(k));
      ASSERT_EQ(inter.damage[i], static_cast<float>(k));
      ASSERT_EQ(inter.state[i], static_cast<std::uint8_t>(k % 7));
    }
  }
}
