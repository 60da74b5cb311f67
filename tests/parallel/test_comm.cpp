// The reduction layer: on one rank (satdem_parallel_tests) and under mpirun on 1, 2 and 4 ranks
// (satdem_mpi_tests, ctest Mpi.Ranks*), a global sum gives the same bits on every rank and for
// every number of ranks: the serial exact sum of all the terms, which every rank also computes
// by itself here as the independent reference.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <random>
#include <vector>

#include "parallel/comm.hpp"
#include "parallel/partition.hpp"

namespace satdem::parallel {
namespace {

TEST(Comm, GlobalSumIsTheSerialExactSumOnEveryRank) {
  const Comm comm = Comm::world();
  // the same terms and points on every rank; each rank sums the terms of its part of the points
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const std::size_t n = 50000;
  std::vector<Vec3> pts(n);
  std::vector<double> terms(n);
  for (std::size_t i = 0; i < n; ++i) {
    pts[i] = Vec3(u(rng), u(rng), u(rng));
    terms[i] = std::ldexp(u(rng) - 0.5, static_cast<int>(rng() % 80) - 40);
  }
  const Partition p = rcb_partition(pts, comm.size());
  std::vector<double> mine;
  for (std::size_t i = 0; i < n; ++i)
    if (p.part[i] == comm.rank()) mine.push_back(terms[i]);
  const double global = comm.sum(mine);
  ExactSum serial;
  for (double t : terms) serial.add(t);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(global), std::bit_cast<std::uint64_t>(serial.value()));
  EXPECT_TRUE(comm.same_on_every_rank(global));
}

TEST(Comm, HasTheLaunchersRankCount) {
  // under mpirun (OpenMPI names the count in the environment) every rank is in the communicator;
  // a program started alone is one rank
  const char* launched = std::getenv("OMPI_COMM_WORLD_SIZE");
  const Comm comm = Comm::world();
  if (launched != nullptr && built_with_mpi())
    EXPECT_EQ(comm.size(), std::atoi(launched));
  else
    EXPECT_EQ(comm.size(), 1);
}

TEST(Comm, IntegerSumsAndExtrema) {
  const Comm comm = Comm::world();
  const std::int64_t r = comm.rank(), n = comm.size();
  EXPECT_EQ(comm.sum(r + 1), n * (n + 1) / 2);
  EXPECT_EQ(comm.max(double(r)), double(n - 1));
  EXPECT_EQ(comm.min(double(r)), 0.0);
  EXPECT_GE(comm.rank(), 0);
  EXPECT_LT(comm.rank(), comm.size());
  comm.barrier();
}

TEST(Comm, SameOnEveryRankSeesADifference) {
  const Comm comm = Comm::world();
  EXPECT_TRUE(comm.same_on_every_rank(1.5));
  // a value that differs by rank is seen to differ as soon as there are two ranks
  EXPECT_EQ(comm.same_on_every_rank(double(comm.rank())), comm.size() == 1);
}

TEST(Comm, OrOnThisNodeIsTheUnionOfItsRanksWords) {
  const Comm comm = Comm::world();
  // each rank sets the bit of its rank, in the second of two words (ranks 64 and up: their own
  // bit's word), and a bit every rank sets: the union over this machine's ranks has one bit per
  // rank on it and the common one (every rank of a test run here is on one machine)
  std::vector<std::uint64_t> words(2 + std::size_t(comm.size()) / 64, 0);
  const std::size_t bit = 64 + std::size_t(comm.rank());
  words[bit / 64] |= std::uint64_t{1} << (bit % 64);
  words[0] = 0b100;
  comm.or_on_this_node(words);
  int bits = 0;
  for (const std::uint64_t w : words) bits += std::popcount(w);
  EXPECT_EQ(bits, comm.ranks_on_this_node() + 1);
  EXPECT_EQ(words[0], 0b100u);
  EXPECT_TRUE(words[bit / 64] >> (bit % 64) & 1);
}

}  // namespace
}  // namespace satdem::parallel
