// A decomposed run (domain/local_domain.hpp) against the one-rank run, bit for bit, one domain
// per MPI rank and the exchange through MPI (Comm::exchange): satdem_mpi_tests under mpirun
// (ctest Mpi.Ranks1, Ranks2, Ranks4).
#include "decomposed_fixture.hpp"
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
