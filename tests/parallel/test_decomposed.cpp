// A decomposed run (domain/local_domain.hpp) against the one-rank run, bit for bit, with every
// rank's domain in one process and the halo exchange done by copies: any number of parts, no MPI
// (the MPI form: test_decomposed_mpi.cpp).
#include "decomposed_fixture.hpp"

using namespace satdem;
using namespace satdem::testing;

// With a short loop of its own for the force loop's last, partial block (before the block was
// padded to a full one, engine/force_loop.hpp), the 3-part run differed from step 278 on: one
// link of a rank's partial block took other last bits than in the one-rank run's full block.
TEST(Decomposed, EveryPartCountGivesTheOneRankRunInOneProcess) {
  Compression s = compression();
  const Simulation start = s.whole;
  run_whole(s);
  for (const int parts : {1, 2, 3, 4}) {
    const parallel::Partition p = parallel::rcb_partition(start.particles.position, parts);
    std::vector<LocalDomain> d;
    for (int r = 0; r < parts; ++r)
      d.push_back(make_local_domain(start, p, r, s.cutoff, s.smp.interaction_radius));
    for (int step = 0; step < kSteps; ++step) {
      for (auto& x : d) x.sim.step();
      // the exchange as copies: every ghost takes its owner's state
      for (int r = 0; r < parts; ++r)
        for (int q = 0; q < parts; ++q) {
          const auto& recv = d[std::size_t(r)].plan.receive[std::size_t(q)];
          const auto& send = d[std::size_t(q)].plan.send[std::size_t(r)];
          ASSERT_EQ(recv.size(), send.size());
          Particles& to = d[std::size_t(r)].sim.particles;
          const Particles& from = d[std::size_t(q)].sim.particles;
          for (std::size_t m = 0; m < recv.size(); ++m) {
            to.position[recv[m]] = from.position[send[m]];
            to.velocity[recv[m]] = from.velocity[send[m]];
            to.spin[recv[m]] = from.spin[send[m]];
          }
        }
    }
    std::int64_t bad = 0, ghosts = 0;
    for (const auto& x : d) {
      bad += mismatches(x, s.whole);
      for (unsigned char o : x.plan.owned) ghosts += !o;
    }
    EXPECT_EQ(bad, 0) << parts << " parts";
    if (parts > 1) {
      EXPECT_GT(ghosts, 0) << parts << " parts";
    }
  }
}
