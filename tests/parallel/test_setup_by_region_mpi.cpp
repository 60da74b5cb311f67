// The set-up by regions (docs/PARALLEL.md): on each MPI rank of this test, a shipped scenario's
// part set up from the spheres rank 0 hands it, or every rank its slice of them
// (make_local_domain_from_slices(), setup_simulation()
// of them alone) against the whole one-rank simulation that every rank also builds here: the
// same spheres, the same links in the same order with the same bits, the same pore-water link
// density and the same time step, by the spring sums and by the Lanczos run over the ranks. On 1,
// 2 and 4 ranks (ctest Mpi.Ranks1, 2, 4); small loose samples, so that the whole fits beside it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "domain/local_domain.hpp"
#include "parallel/comm.hpp"
#include "parallel/partition.hpp"
#include "run/run.hpp"
#include "scenario/scenario.hpp"

using namespace satdem;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// The part of `s` on this rank, set up by regions, and the whole simulation, set up alike.
void compare_part_with_whole(const Scenario& s, bool sliced = false) {
  const parallel::Comm comm = parallel::Comm::world();
  const sample::Sample smp = build_sample(s);
  Simulation whole;
  setup_simulation(whole, s, smp);
  double r_max = 0, r_min = std::numeric_limits<double>::infinity();
  for (double r : smp.radii) r_max = std::max(r_max, r), r_min = std::min(r_min, r);
  const double cutoff = smp.interaction_radius * 2 * r_max + whole.settings.skin + r_min + r_max;
  // rank 0 alone hands the sample out (Run's set-up), or, as the packing by cells hands its
  // slices out, every rank a contiguous run of the order (`sliced`); the plan is the one of all
  // the centres either way
  const bool root = comm.rank() == 0;
  std::vector<double> held_radii;
  const std::size_t n = smp.centers.size();
  const auto q = static_cast<std::size_t>(comm.rank());
  const auto ranks = static_cast<std::size_t>(comm.size());
  const std::size_t first = sliced ? n * q / ranks : 0;
  const std::size_t last = sliced ? n * (q + 1) / ranks : (root ? n : 0);
  LocalDomain d = make_local_domain_from_slices(
      first, std::span<const Vec3>(smp.centers).subspan(first, last - first),
      std::span<const double>(smp.radii).subspan(first, last - first), comm, cutoff, r_max,
      held_radii);
  const parallel::HaloPlan all = parallel::halo_plan(
      smp.centers, parallel::rcb_partition(smp.centers, comm.size()), comm.rank(), cutoff);
  ASSERT_EQ(d.plan.local, all.local);
  ASSERT_EQ(d.plan.owned, all.owned);
  ASSERT_EQ(d.plan.send, all.send);
  ASSERT_EQ(d.plan.receive, all.receive);
  sample::Sample held;  // the part's spheres, in the whole sample's box
  held.box_lo = smp.box_lo;
  held.box_hi = smp.box_hi;
  held.interaction_radius = smp.interaction_radius;
  held.centers = d.sim.particles.position;
  held.radii = held_radii;
  // every rank's S_r is rank 0's (as Run's broadcast of the sample's figures sends it)
  const SamplePart sp{d.plan.local, comm.max(root ? sample_saturation_of(s, smp) : -1.0)};
  setup_simulation(d.sim, s, held, &sp);
  const Simulation& part = d.sim;
  ASSERT_EQ(part.particles.size(), d.plan.local.size());

  // every global figure of the set-up, to the bit
  EXPECT_TRUE(same_bits(part.settings.dt, whole.settings.dt))
      << part.settings.dt << " against " << whole.settings.dt;
  EXPECT_TRUE(same_bits(part.settings.link_density, whole.settings.link_density));
  EXPECT_TRUE(same_bits(part.settings.sample_saturation, whole.settings.sample_saturation));
  EXPECT_TRUE(
      same_bits(part.global_minimum(part.critical_time_step()), whole.critical_time_step()));
  EXPECT_TRUE(comm.same_on_every_rank(part.settings.dt));

  // each held sphere is the whole's sphere of its global index
  for (std::size_t k = 0; k < d.plan.local.size(); ++k) {
    const std::size_t g = d.plan.local[k];
    ASSERT_EQ(part.particles.position[k], whole.particles.position[g]) << g;
    ASSERT_TRUE(same_bits(part.particles.mass[k], whole.particles.mass[g])) << g;
    ASSERT_TRUE(same_bits(part.particles.inertia[k], whole.particles.inertia[g])) << g;
    ASSERT_TRUE(same_bits(part.particles.saturation[k], whole.particles.saturation[g])) << g;
    // the links it starts with, a ghost's too (its owner's count: its rank holds some of them)
    ASSERT_EQ(part.particles.initial_links[k], whole.particles.initial_links[g]) << g;
  }
  // the links: the whole's with an owned sphere, in the whole's order, with the same geometry
  std::vector<std::size_t> local_of(smp.centers.size(), std::numeric_limits<std::size_t>::max());
  for (std::size_t k = 0; k < d.plan.local.size(); ++k) local_of[d.plan.local[k]] = k;
  std::vector<std::size_t> expected;
  for (std::size_t j = 0; j < whole.links.size(); ++j) {
    const std::size_t a = local_of[static_cast<std::size_t>(whole.links.pair[j][0])],
                      b = local_of[static_cast<std::size_t>(whole.links.pair[j][1])];
    const bool owned_a = a < d.plan.owned.size() && d.plan.owned[a],
               owned_b = b < d.plan.owned.size() && d.plan.owned[b];
    if (owned_a || owned_b) expected.push_back(j);
  }
  ASSERT_EQ(part.links.size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    const std::size_t j = expected[k];
    ASSERT_EQ(d.plan.local[static_cast<std::size_t>(part.links.pair[k][0])],
              static_cast<std::size_t>(whole.links.pair[j][0]));
    ASSERT_EQ(d.plan.local[static_cast<std::size_t>(part.links.pair[k][1])],
              static_cast<std::size_t>(whole.links.pair[j][1]));
    ASSERT_TRUE(same_bits(part.links.geometry[k].area, whole.links.geometry[j].area));
    ASSERT_TRUE(same_bits(part.links.geometry[k].d0, whole.links.geometry[j].d0));
    ASSERT_TRUE(same_bits(part.links.geometry[k].saturation, whole.links.geometry[j].saturation));
  }
  // each link is held by one rank as the owner of its first sphere
  std::int64_t first_owned = 0;
  for (const auto& pr : part.links.pair) first_owned += part.owns(static_cast<std::size_t>(pr[0]));
  EXPECT_EQ(comm.sum(first_owned), static_cast<std::int64_t>(whole.links.size()));
}

Scenario shipped(const std::string& file, const std::vector<std::string>& sets) {
  return load_scenario(std::string(SATDEM_SOURCE_DIR) + "/scenarios/" + file, sets);
}

}  // namespace

TEST(SetUpByRegion, TriaxialPartIsTheWholesPart) {
  // the recommended model: the per-sphere pore water (its link density), the spring-sum step
  compare_part_with_whole(
      shipped("triaxial.toml", {"sample.size_m=[0.05,0.05,0.1]", "sample.compacity=0.5"}));
}

TEST(SetUpByRegion, TriaxialPartFromSlicesIsTheWholesPart) {
  // every rank hands its slice out (the packing by cells' way): the same part
  compare_part_with_whole(
      shipped("triaxial.toml", {"sample.size_m=[0.05,0.05,0.1]", "sample.compacity=0.5"}), true);
}

TEST(SetUpByRegion, ImpactPartIsTheWholesPartWithTheLanczosStep) {
  // time.step_estimate = "eigenvalue": the Lanczos run over the ranks gives the one-rank limit
  const Scenario s =
      shipped("impact_slab.toml", {"sample.size_m=[0.1,0.1,0.04]", "sample.compacity=0.5"});
  ASSERT_EQ(s.step_estimate, "eigenvalue");
  compare_part_with_whole(s);
}

TEST(SetUpByRegion, UndrainedSampleSaturationOverTheWholeSample) {
  // the undrained water's sample S_r, from a skin field (not uniform): every rank the whole's
  compare_part_with_whole(shipped(
      "hydrostatic.toml", {"sample.size_m=[0.05,0.05,0.05]", "sample.compacity=0.5",
                           "material.water_model=\"undrained\"", "material.saturation=0.5",
                           "material.skin_saturation=0.1", "material.skin_thickness_m=0.01"}));
}
