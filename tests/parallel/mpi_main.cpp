// The main of satdem_mpi_tests: MPI around GoogleTest (started before the tests, ended after),
// rank 0 alone prints, and the exit status is non-zero when a test failed on any rank.
#include <gtest/gtest.h>

#include <cstdint>

#include "parallel/comm.hpp"

int main(int argc, char** argv) {
  satdem::parallel::Environment mpi(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  const satdem::parallel::Comm comm = satdem::parallel::Comm::world();
  if (comm.rank() != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int rc = RUN_ALL_TESTS();
  const std::int64_t failed = comm.sum(static_cast<std::int64_t>(rc != 0));
  return failed != 0 ? 1 : 0;
}
