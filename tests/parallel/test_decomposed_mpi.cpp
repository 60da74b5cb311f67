// A decomposed run (domain/local_domain.hpp) against the one-rank run, bit for bit, one domain
// per MPI rank and the exchange through MPI (Comm::exchange): satdem_mpi_tests under mpirun
// (ctest Mpi.Ranks1, Ranks2, Ranks4).
#include <cstdio>

#include "decomposed_fixture.hpp"
#include "loading/lab_test.hpp"
#include "parallel/comm.hpp"

using namespace satdem;
using namespace satdem::testing;

TEST(Decomposed, OneDomainPerRankGivesTheOneRankRun) {
  // under mpirun: each rank runs its domain and the exchange goes through MPI; on one rank (the
  // suite without a launcher) the domain is the whole sample
  const parallel::Comm comm = parallel::Comm::world();
  Compression s = compression();
  const Simulation start = s.whole;
  run_whole(s);
  const parallel::Partition p = parallel::rcb_partition(start.particles.position, comm.size());
  LocalDomain d = make_local_domain(start, p, comm.rank(), s.cutoff, s.smp.interaction_radius);
  for (int step = 0; step < kSteps; ++step) {
    d.sim.step();
    exchange_ghosts(d, comm);
  }
  const std::int64_t bad = comm.sum(mismatches(d, s.whole));
  std::int64_t owned = 0;
  for (unsigned char o : d.plan.owned) owned += o;
  EXPECT_EQ(bad, 0) << "on " << comm.size() << " ranks";
  EXPECT_EQ(comm.sum(owned), static_cast<std::int64_t>(start.particles.size()));
}

// Walls and servos over ranks: a triaxial test whose walls every rank holds, each wall's force
// the exact sum of its pushes on the owned spheres over the ranks (Simulation::Part), so that
// every rank's servo reads the one-rank run's stress and moves its walls by the same bits; the
// measures and observe() (stress, energies, counts) are the one-rank run's too.
namespace {
/// The run of the two tests below: with `margin` > 0 the plan's cut-off leaves only that much for
/// the spheres' motion and the domain is redistributed whenever a sphere moved half of it;
/// returns the number of new plans.
std::int64_t confined_run_matches_the_one_rank_run(double margin) {
  const parallel::Comm comm = parallel::Comm::world();
  constexpr int kWallSteps = 1500;
  Confined s = confined();
  const Simulation start = s.whole;
  // the one-rank run, every rank on its own (no Part: it owns every sphere and sums alone)
  LabTest whole_test(s.spec);
  whole_test.setup(s.whole, s.smp.box_lo, s.smp.box_hi);
  std::vector<double> q_whole;  // the deviatoric stress the servo-controlled run measures
  Measures m;
  const Simulation::Observer measure_whole = [&](const Simulation& sm) {
    m = whole_test.measure(sm);
  };
  for (int step = 0; step < kWallSteps; ++step) {
    s.whole.step(&measure_whole);
    whole_test.control(s.whole, m);
    q_whole.push_back(m.deviatoric_stress);
  }
  EXPECT_EQ(whole_test.phase(), "deviatoric") << "the servos should act";
  const Observation o_whole = s.whole.observe();
  EXPECT_GT(o_whole.broken_links + o_whole.active_contacts, 0u);

  // the same run decomposed, one domain per rank
  const parallel::Partition p = parallel::rcb_partition(start.particles.position, comm.size());
  const double cutoff = margin > 0 ? s.reach + margin : s.cutoff;
  LocalDomain d =
      make_local_domain(start, p, comm.rank(), cutoff, s.smp.interaction_radius, &comm, margin);
  LabTest test(s.spec);
  test.setup(d.sim, s.smp.box_lo, s.smp.box_hi);
  const Simulation::Observer measure = [&](const Simulation& sm) { m = test.measure(sm); };
  std::int64_t first_differing_step = -1;
  for (int step = 0; step < kWallSteps; ++step) {
    d.sim.step(&measure);
    test.control(d.sim, m);
    exchange_ghosts(d, comm);
    redistribute_if_moved(d, comm);
    if (first_differing_step < 0 && !same(m.deviatoric_stress, q_whole[std::size_t(step)]))
      first_differing_step = step;
  }
  EXPECT_EQ(first_differing_step, -1) << "on " << comm.size() << " ranks";
  EXPECT_EQ(comm.sum(mismatches(d, s.whole)), 0) << "on " << comm.size() << " ranks";
  for (int w = 0; w < 6; ++w) {
    EXPECT_TRUE(same(d.sim.walls.wall[w].position, s.whole.walls.wall[w].position)) << "wall " << w;
    EXPECT_TRUE(same(d.sim.walls.wall[w].force, s.whole.walls.wall[w].force)) << "wall " << w;
  }
  const Observation o = d.sim.observe();
  for (int c = 0; c < 9; ++c)
    EXPECT_TRUE(same(o.stress.data()[c], o_whole.stress.data()[c])) << "stress component " << c;
  EXPECT_TRUE(same(o.kinetic_energy, o_whole.kinetic_energy));
  EXPECT_TRUE(same(o.unbalanced_force, o_whole.unbalanced_force));
  EXPECT_EQ(o.intact_links, o_whole.intact_links);
  EXPECT_EQ(o.broken_links, o_whole.broken_links);
  EXPECT_EQ(o.active_contacts, o_whole.active_contacts);
  EXPECT_EQ(o.links_at_cap, o_whole.links_at_cap);
  EXPECT_TRUE(same(d.sim.stored_energy(), s.whole.stored_energy()));
  // spheres changed owners at the new plans: on 4 ranks (112 spheres over the run; on 2, the
  // one cut, at the median height, stays between the same spheres under this even compression)
  const std::int64_t moved_in = comm.sum(d.moved_in);
  std::printf("[ plans ] %lld new plans, %lld spheres changed owners on %d ranks\n",
              static_cast<long long>(d.replans), static_cast<long long>(moved_in), comm.size());
  if (margin > 0 && comm.size() >= 4) {
    EXPECT_GT(moved_in, 0) << "the test should move spheres between ranks";
  }
  return d.replans;
}
}  // namespace

TEST(Decomposed, WallsAndServosOverRanksGiveTheOneRankRun) {
  EXPECT_EQ(confined_run_matches_the_one_rank_run(0), 0);
}

// Migration: the same run with a cut-off that leaves 0.2 mm for the motion (the walls move the
// end spheres by about 1 mm), so that the domains are redistributed every 0.1 mm of motion: a
// new partition from the current positions, the spheres and their interactions sent to their
// new holders (domain/local_domain.hpp redistribute()). Every number stays the one-rank run's.
TEST(Decomposed, MigrationKeepsTheOneRankRun) {
  EXPECT_GE(confined_run_matches_the_one_rank_run(0.0002), 3) << "the test should plan again";
}
