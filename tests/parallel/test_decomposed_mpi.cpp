// A decomposed run (domain/local_domain.hpp) against the one-rank run, bit for bit, one domain
// per MPI rank and the exchange through MPI (Comm::exchange): satdem_mpi_tests under mpirun
// (ctest Mpi.Ranks1, Ranks2, Ranks4).
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "decomposed_fixture.hpp"
#include "loading/lab_test.hpp"
#include "parallel/comm.hpp"
#include "run/state_slices.hpp"

using namespace satdem;
using namespace satdem::testing;

namespace fs = std::filesystem;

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

// Checkpoints over ranks: the state of a decomposed run gathered on rank 0 (gather_simulation) is
// a one-rank state that continues as the one-rank run does, and a one-rank state cut into any
// number of parts with its interactions (make_local_domain_of_state) continues as it too: the
// two halves of what `satdem resume` does with a checkpoint written on N ranks and read on M.
TEST(Decomposed, GatheredStateResumesOnAnyRankCount) {
  const parallel::Comm comm = parallel::Comm::world();
  constexpr int kHalf = 1500;
  constexpr double kMargin = 0.0002;  // new plans during the first half (spheres move 1 mm)
  Confined s = confined();
  const Simulation start = s.whole;
  // the one-rank run, every rank on its own, with its state at the middle
  LabTest whole_test(s.spec);
  whole_test.setup(s.whole, s.smp.box_lo, s.smp.box_hi);
  Measures m;
  const Simulation::Observer measure_whole = [&](const Simulation& sm) {
    m = whole_test.measure(sm);
  };
  Simulation mid;
  LabTest::State mid_test;
  for (int step = 0; step < 2 * kHalf; ++step) {
    if (step == kHalf) mid = s.whole, mid_test = whole_test.state();
    s.whole.step(&measure_whole);
    whole_test.control(s.whole, m);
  }
  const Observation at_mid = mid.observe();
  std::printf("[ state ] at step %d: %zu broken links, %zu touching contacts\n", kHalf,
              static_cast<std::size_t>(at_mid.broken_links),
              static_cast<std::size_t>(at_mid.active_contacts));
  EXPECT_GT(at_mid.active_contacts, 0u) << "the state should carry contacts' history";
  EXPECT_GT(s.whole.observe().broken_links, at_mid.broken_links) << "links break after it";

  // (a) the first half decomposed, gathered on rank 0 and continued there as one rank
  const parallel::Partition p = parallel::rcb_partition(start.particles.position, comm.size());
  LocalDomain d = make_local_domain(start, p, comm.rank(), s.reach + kMargin,
                                    s.smp.interaction_radius, &comm, kMargin);
  LabTest test(s.spec);
  test.setup(d.sim, s.smp.box_lo, s.smp.box_hi);
  const Simulation::Observer measure = [&](const Simulation& sm) { m = test.measure(sm); };
  for (int step = 0; step < kHalf; ++step) {
    d.sim.step(&measure);
    test.control(d.sim, m);
    exchange_ghosts(d, comm);
    redistribute_if_moved(d, comm);
  }
  Simulation gathered = gather_simulation(d, d.sim, comm);
  if (comm.rank() == 0) {
    ASSERT_EQ(gathered.particles.size(), mid.particles.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < mid.particles.size(); ++i)
      differ += !same(gathered.particles.position[i], mid.particles.position[i]) ||
                !same(gathered.particles.velocity[i], mid.particles.velocity[i]) ||
                !same(gathered.particles.spin[i], mid.particles.spin[i]);
    EXPECT_EQ(differ, 0u) << "gathered spheres against the one-rank run's";
    EXPECT_EQ(gathered.total_broken_links(), mid.total_broken_links());
    LabTest resumed(s.spec);
    resumed.set_state(test.state());
    const Simulation::Observer measure_resumed = [&](const Simulation& sm) {
      m = resumed.measure(sm);
    };
    for (int step = 0; step < kHalf; ++step) {
      gathered.step(&measure_resumed);
      resumed.control(gathered, m);
    }
    differ = 0;
    for (std::size_t i = 0; i < s.whole.particles.size(); ++i)
      differ += !same(gathered.particles.position[i], s.whole.particles.position[i]) ||
                !same(gathered.particles.velocity[i], s.whole.particles.velocity[i]);
    EXPECT_EQ(differ, 0u) << "resumed on one rank from the state gathered from " << comm.size();
    EXPECT_EQ(gathered.total_broken_links(), s.whole.total_broken_links());
  } else {
    EXPECT_EQ(gathered.particles.size(), 0u);
  }

  // (b) the one-rank state at the middle cut into this run's parts and continued on them
  const parallel::Partition pm = parallel::rcb_partition(mid.particles.position, comm.size());
  LocalDomain e =
      make_local_domain_of_state(mid, pm, comm.rank(), s.reach + kMargin, &comm, kMargin);
  LabTest part_test(s.spec);
  part_test.set_state(mid_test);
  const Simulation::Observer measure_part = [&](const Simulation& sm) {
    m = part_test.measure(sm);
  };
  for (int step = 0; step < kHalf; ++step) {
    e.sim.step(&measure_part);
    part_test.control(e.sim, m);
    exchange_ghosts(e, comm);
    redistribute_if_moved(e, comm);
  }
  EXPECT_EQ(comm.sum(mismatches(e, s.whole)), 0) << "the state resumed on " << comm.size();
  EXPECT_EQ(e.sim.global_count(static_cast<std::int64_t>(e.sim.total_broken_links())),
            static_cast<std::int64_t>(s.whole.total_broken_links()));
  EXPECT_EQ(e.sim.observe().broken_links, s.whole.observe().broken_links);
}

// A checkpoint written by slices (run/state_slices.hpp): every rank its own, read back whole it is
// the state gathered on rank 0 (what a one-file checkpoint stores), every array to the bit; read
// over the same ranks, each rank holds again the spheres it owned, at their positions. (The
// resumed runs on other rank counts: tests/scenario/mpi_run.sh.)
TEST(Decomposed, CheckpointBySlicesIsTheGatheredState) {
  const parallel::Comm comm = parallel::Comm::world();
  constexpr int kSteps = 800;
  constexpr double kMargin = 0.0002;
  Confined s = confined();
  for (std::size_t i = 0; i < s.whole.particles.size(); ++i)
    s.whole.particles.initial_links[i] = double(i % 11);
  const parallel::Partition p = parallel::rcb_partition(s.whole.particles.position, comm.size());
  LocalDomain d = make_local_domain(s.whole, p, comm.rank(), s.reach + kMargin,
                                    s.smp.interaction_radius, &comm, kMargin);
  LabTest test(s.spec);
  test.setup(d.sim, s.smp.box_lo, s.smp.box_hi);
  Measures m;
  const Simulation::Observer measure = [&](const Simulation& sm) { m = test.measure(sm); };
  for (int step = 0; step < kSteps; ++step) {
    d.sim.step(&measure);
    test.control(d.sim, m);
    exchange_ghosts(d, comm);
    redistribute_if_moved(d, comm);
  }
  const std::size_t n = s.whole.particles.size();
  const fs::path file = fs::temp_directory_path() /
                        ("satdem_sliced_" + std::to_string(comm.size()) + "_ranks.satdem-ckpt");
  ScenarioSource source;
  source.text = "# the test's";
  RunState st;
  st.summary = {{"spheres", n}};
  save_state_by_slices(file, source, d, d.sim, test.state(), st, comm);
  const Simulation gathered = gather_simulation(d, d.sim, comm);
  if (comm.rank() == 0) {
    const DecodedState back = read_state(file);
    ASSERT_TRUE(back.slices.has_value());
    EXPECT_EQ(back.slices->slices.size(), static_cast<std::size_t>(comm.size()));
    EXPECT_EQ(first_difference(back.sim.particles, gathered.particles), "");
    EXPECT_EQ(first_difference(back.sim.links, gathered.links), "");
    EXPECT_EQ(first_difference(back.sim.contacts, gathered.contacts), "");
    EXPECT_GT(gathered.total_broken_links(), 0u) << "the state should carry broken links";
    EXPECT_EQ(back.sim.total_broken_links(), gathered.total_broken_links());
    for (int w = 0; w < 6; ++w) {
      EXPECT_TRUE(same(back.sim.walls.wall[w].position, gathered.walls.wall[w].position)) << w;
    }
  }
  const DecodedState mine = read_state_over_ranks(file, comm);
  std::vector<std::size_t> owned_before, owned_now;
  std::int64_t moved = 0;
  for (std::size_t k = 0; k < d.plan.local.size(); ++k)
    if (d.plan.owned[k]) owned_before.push_back(d.plan.local[k]);
  for (std::size_t k = 0; k < mine.held_global.size(); ++k) {
    if (!mine.held_owned[k]) continue;
    owned_now.push_back(mine.held_global[k]);
    const auto it = std::lower_bound(d.plan.local.begin(), d.plan.local.end(), mine.held_global[k]);
    moved += !same(mine.sim.particles.position[k],
                   d.sim.particles.position[static_cast<std::size_t>(it - d.plan.local.begin())]);
  }
  EXPECT_EQ(owned_now, owned_before) << "rank " << comm.rank() << " reads back its own slice";
  EXPECT_EQ(moved, 0);
  EXPECT_EQ(mine.sim.total_broken_links(),
            comm.rank() == 0 ? gathered.total_broken_links() : std::size_t{0})
      << "the count of broken links is rank 0's";
  comm.barrier();
  if (comm.rank() == 0) remove_checkpoint(file);
}
