// The warning of ranks whose OpenMP threads outnumber their machine's cores
// (run/thread_placement.hpp): a workstation's ranks, a cluster node's, a user who chose the wait
// policy; the remedy's thread count is the cores per rank; the cores are the union of the ranks'
// masks.
#include "run/thread_placement.hpp"

#include <gtest/gtest.h>
#include <sched.h>
#include <stdlib.h>

namespace satdem {
namespace {

ThreadPlacement placement(int ranks, int threads, int cores, bool policy = false) {
  ThreadPlacement p;
  p.ranks_on_node = ranks;
  p.threads = threads;
  p.cores = cores;
  p.wait_policy_set = policy;
  return p;
}

TEST(ThreadPlacement, TwoRanksOfTwoThreadsOnTwoCoresAreWarnedWithTheRemedy) {
  // mpirun -np 2 satdem run ... --threads 2 on a 2-core machine
  const auto why = oversubscription_warning(placement(2, 2, 2));
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("2 ranks x 2 threads on this machine's 2 cores"), std::string::npos) << *why;
  EXPECT_NE(why->find("OMP_WAIT_POLICY=passive"), std::string::npos) << *why;
  EXPECT_NE(why->find("1 thread (--threads 1)"), std::string::npos) << *why;
}

TEST(ThreadPlacement, WhatFitsOrDoesNotSpinIsNotWarned) {
  EXPECT_FALSE(oversubscription_warning(placement(2, 1, 2)));        // one thread per rank
  EXPECT_FALSE(oversubscription_warning(placement(4, 1, 2)));        // no barriers to spin at
  EXPECT_FALSE(oversubscription_warning(placement(1, 8, 2)));        // one rank: OpenMP throttles
  EXPECT_FALSE(oversubscription_warning(placement(2, 2, 4)));        // as many threads as cores
  EXPECT_FALSE(oversubscription_warning(placement(2, 2, 2, true)));  // the user's policy
  EXPECT_FALSE(oversubscription_warning(placement(4, 4, 16)));       // a node of 16 cores
}

TEST(ThreadPlacement, TheRemedyIsTheCoresPerRank) {
  // 2 ranks x 4 threads on 6 cores: 3 threads each fit
  const auto why = oversubscription_warning(placement(2, 4, 6));
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("3 threads (--threads 3)"), std::string::npos) << *why;
  // more ranks than cores: one thread each is the least there is
  const auto few = oversubscription_warning(placement(3, 2, 2));
  ASSERT_TRUE(few.has_value());
  EXPECT_NE(few->find("1 thread (--threads 1)"), std::string::npos) << *few;
}

TEST(ThreadPlacement, TheMaskIsThisProcessesAffinity) {
  const std::vector<std::uint64_t> words = affinity_mask_words();
  cpu_set_t set;
  CPU_ZERO(&set);
  ASSERT_EQ(sched_getaffinity(0, sizeof set, &set), 0);
  EXPECT_EQ(cores_in(words), CPU_COUNT(&set));
  for (int c = 0; c < CPU_SETSIZE; ++c)
    EXPECT_EQ(bool(words[std::size_t(c / 64)] >> (c % 64) & 1), bool(CPU_ISSET(c, &set))) << c;
  // two ranks bound to cores {0, 1} and {1, 2} of a machine: 3 cores between them
  std::vector<std::uint64_t> a(2, 0), b(2, 0);
  a[0] = 0b011, b[0] = 0b110;
  for (std::size_t k = 0; k < a.size(); ++k) a[k] |= b[k];
  EXPECT_EQ(cores_in(a), 3);
  EXPECT_EQ(cores_in(std::vector<std::uint64_t>{~std::uint64_t{0}, 1}), 65);
}

TEST(ThreadPlacement, TheWaitPolicyIsReadFromTheEnvironment) {
  const char* old_policy = std::getenv("OMP_WAIT_POLICY");
  const char* old_spin = std::getenv("GOMP_SPINCOUNT");
  const std::string policy = old_policy ? old_policy : "", spin = old_spin ? old_spin : "";
  ::unsetenv("OMP_WAIT_POLICY");
  ::unsetenv("GOMP_SPINCOUNT");
  EXPECT_FALSE(wait_policy_given());
  ::setenv("OMP_WAIT_POLICY", "passive", 1);
  EXPECT_TRUE(wait_policy_given());
  ::unsetenv("OMP_WAIT_POLICY");
  ::setenv("GOMP_SPINCOUNT", "1000", 1);
  EXPECT_TRUE(wait_policy_given());
  ::setenv("GOMP_SPINCOUNT", "", 1);  // empty: not given
  EXPECT_FALSE(wait_policy_given());
  ::unsetenv("GOMP_SPINCOUNT");
  if (old_policy) ::setenv("OMP_WAIT_POLICY", policy.c_str(), 1);
  if (old_spin) ::setenv("GOMP_SPINCOUNT", spin.c_str(), 1);
}

}  // namespace
}  // namespace satdem
