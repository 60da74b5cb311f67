// The memory check before a run (run/memory_check.hpp): its per-link figure is the engine's
// entry, its peaks cover the measured ones (one rank, each rank's part, rank 0's checkpoint
// gathering), and a run that does not fit is refused with figures and advice.
#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include "run/memory_check.hpp"
#include "state/interactions.hpp"

namespace satdem {
namespace {

template <class T>
double entry(const std::vector<T>&) {
  return sizeof(T);
}

TEST(MemoryCheck, LinkBytesAreTheEngineEntry) {
  // the 14 arrays of an interaction, one entry each: what the estimate counts per link besides
  // its two adjacency entries (a field added to Interactions must move the estimate too)
  const Interactions I;
  const double bytes = entry(I.pair) + entry(I.geometry) + entry(I.normal) + entry(I.eps_s) +
                       entry(I.theta_b) + entry(I.theta_t) + entry(I.history) + entry(I.force_b) +
                       entry(I.torque_a) + entry(I.torque_b) + entry(I.sigma_n) +
                       entry(I.water_pressure) + entry(I.damage) + entry(I.state);
  EXPECT_DOUBLE_EQ(interaction_array_bytes(), bytes);
  // 6 links and 1 contact per sphere at 12 links per sphere, 7 entries with their 2 adjacency
  // entries of 8 B, over 258 B of spheres
  const double per_link = bytes + 16;
  EXPECT_DOUBLE_EQ(engine_bytes_per_sphere(12), 258 + 7 * per_link);
  EXPECT_DOUBLE_EQ(engine_bytes_per_sphere(8) + 2 * per_link, engine_bytes_per_sphere(12));
}

TEST(MemoryCheck, PeaksCoverTheMeasuredOnes) {
  // the runs memory_check.cpp measured (the recommended model, 10 links per sphere, maximum
  // resident set): the estimate must not fall below any of them, nor exceed them by much more
  // than its margins
  const double links = 10;
  const double one = rank_peak_bytes(1e6, links, 1);
  EXPECT_DOUBLE_EQ(one, 3.0 * 1e6 * engine_bytes_per_sphere(links));
  EXPECT_GE(one, 4.812e9 / 1.002173) << "one rank at 1,002,173 spheres: 4,812 MB";
  EXPECT_GE(rank_peak_bytes(257658, links, 1), 1.327e9) << "one rank at 257,658: 1,327 MB";
  // each rank sets up its own part, rank 0 hands the sample out (1,002,173 spheres): 2 ranks
  // 1,892 and 1,870 MB, 4 ranks 996 MB on rank 0 and 957-974 MB, 8 ranks 540 and 513-516 MB
  for (const auto& [ranks, root, other] :
       {std::tuple{2, 1.892e9, 1.870e9}, std::tuple{4, 0.996e9, 0.974e9},
        std::tuple{8, 0.540e9, 0.516e9}}) {
    EXPECT_GE(rank_peak_bytes(1002173, links, ranks, false, true), root) << ranks;
    EXPECT_GE(rank_peak_bytes(1002173, links, ranks, false, false), other) << ranks;
    EXPECT_LT(rank_peak_bytes(1002173, links, ranks, false, true), 1.5 * root) << ranks;
    EXPECT_LT(rank_peak_bytes(1002173, links, ranks, false, false), 1.5 * other) << ranks;
  }
  // far below one rank's whole set-up: the 4 ranks of a machine need about the memory of one
  EXPECT_LT(4 * rank_peak_bytes(1002173, links, 4), 1.3 * one);
  // each rank writes its slice of a checkpoint: 623 and 609 MB on 2 ranks, 315-333 MB on 4
  // (257,658 spheres); rank 0 no more than the others
  for (const bool root : {true, false}) {
    EXPECT_GE(rank_peak_bytes(257658, links, 2, true, root), 0.623e9) << root;
    EXPECT_LT(rank_peak_bytes(257658, links, 2, true, root), 1.5 * 0.623e9) << root;
    EXPECT_GE(rank_peak_bytes(257658, links, 4, true, root), 0.333e9) << root;
    EXPECT_LT(rank_peak_bytes(257658, links, 4, true, root), 1.5 * 0.333e9) << root;
  }
  // many ranks: the whole-sample stage (the generator's 0.5 kB per sphere) is rank 0's floor;
  // the others hold their part alone
  EXPECT_DOUBLE_EQ(rank_peak_bytes(1e6, links, 1000, false, true), 550 * 1e6);
  EXPECT_LT(rank_peak_bytes(1e6, links, 1000, false, false), 30 * 1e6);
  // the packing by cells: no rank holds the whole sample, rank 0 no more than the others; one
  // process at 298,697 spheres: the generator's 227 MB (satdem sample generate --generator
  // cells), under the set-up's peak
  EXPECT_LT(rank_peak_bytes(1e6, links, 1000, false, true, true), 30 * 1e6);
  EXPECT_DOUBLE_EQ(rank_peak_bytes(1e6, links, 8, false, true, true),
                   rank_peak_bytes(1e6, links, 8, false, false, true));
  EXPECT_GE(rank_peak_bytes(298697, links, 1, false, false, true), 0.227e9);
}

TEST(MemoryCheck, RefusesWhatDoesNotFitWithFiguresAndAdvice) {
  // 1e6 spheres (3.0 x 1,776 B x 1e6 = 5.3 GB) on a 24 GB machine: fits
  EXPECT_FALSE(memory_shortfall(1e6, 10, 1, 1, 24e9).has_value());
  // 5e6 spheres (26.6 GB) on one rank of a 24 GB machine: refused
  const auto big = memory_shortfall(5e6, 10, 1, 1, 24e9);
  ASSERT_TRUE(big.has_value());
  EXPECT_NE(big->find("26.6 GB"), std::string::npos) << *big;
  EXPECT_NE(big->find("24.0 GB"), std::string::npos) << *big;
  EXPECT_NE(big->find("smaller sample"), std::string::npos) << *big;
  // 8 ranks on one 16 GB machine, 1e7 spheres: 6.4 GB each: refused, the advice is more machines
  // or fewer ranks per machine
  const auto ranks = memory_shortfall(1e7, 10, 8, 8, 16e9);
  ASSERT_TRUE(ranks.has_value());
  EXPECT_NE(ranks->find("fewer ranks per machine"), std::string::npos) << *ranks;
  // the same 8 ranks spread over 8 machines: one each, fits
  EXPECT_FALSE(memory_shortfall(1e7, 10, 8, 1, 16e9).has_value());
  // 1e8 spheres of the "whole" generator on 1,000 ranks, 16 per 64 GB machine: each part is
  // small, but rank 0 holds the whole sample (550 B per sphere, 55 GB): refused, and the advice
  // is the packing by cells (with which the same run fits), not more ranks
  const auto root = memory_shortfall(1e8, 10, 1000, 16, 64e9, false, true, false);
  ASSERT_TRUE(root.has_value());
  EXPECT_NE(root->find("rank 0 builds and measures the whole sample"), std::string::npos) << *root;
  EXPECT_NE(root->find("sample.generator = \"cells\""), std::string::npos) << *root;
  EXPECT_FALSE(memory_shortfall(1e8, 10, 1000, 16, 64e9, false, true, true).has_value());
  // the machines without rank 0 fit the "whole" generator's run too
  EXPECT_FALSE(memory_shortfall(1e8, 10, 1000, 16, 64e9, false, false, false).has_value());
  // checkpoints are written by slices: no rank gathers the state, so 1e6 spheres on 8 ranks of
  // machines with 1 GB free, one rank each, fit with them as without (rank 0 included, with the
  // packing by cells)
  EXPECT_FALSE(memory_shortfall(1e6, 10, 8, 1, 1e9, true, false).has_value());
  EXPECT_FALSE(memory_shortfall(1e6, 10, 8, 1, 1e9, true, true, true).has_value());
  // 90 % of the memory may be used
  const double need = rank_peak_bytes(1e6, 12, 1);
  EXPECT_FALSE(memory_shortfall(1e6, 12, 1, 1, need / 0.9 * 1.001).has_value());
  EXPECT_TRUE(memory_shortfall(1e6, 12, 1, 1, need / 0.9 * 0.999).has_value());
}

TEST(MemoryCheck, ResumeCoversTheMeasuredPeaks) {
  // a 384,177,207-byte checkpoint (257,658 spheres) resumed: 974 MB on one rank; 1,707 MB on rank
  // 0 and 637 MB on rank 1 of 2; 1,542 MB on rank 0 and 329-343 MB on the others of 4
  const double f = 384177207;
  EXPECT_GE(resume_peak_bytes(f, 1, true), 0.974e9);
  EXPECT_GE(resume_peak_bytes(f, 2, true), 1.707e9);
  EXPECT_GE(resume_peak_bytes(f, 2, false), 0.637e9);
  EXPECT_GE(resume_peak_bytes(f, 4, true), 1.542e9);
  EXPECT_GE(resume_peak_bytes(f, 4, false), 0.343e9);
  for (const auto& [ranks, root, measured] :
       {std::tuple{1, true, 0.974e9}, std::tuple{2, true, 1.707e9}, std::tuple{2, false, 0.637e9},
        std::tuple{4, true, 1.542e9}, std::tuple{4, false, 0.343e9}})
    EXPECT_LT(resume_peak_bytes(f, ranks, root), 1.4 * measured) << ranks << " " << root;
  // refused where it does not fit, with the reason; the same file on a larger machine fits
  const auto small = resume_memory_shortfall(f, 2, 2, 2e9, true);
  ASSERT_TRUE(small.has_value());
  EXPECT_NE(small->find("rank 0 among them"), std::string::npos) << *small;
  EXPECT_FALSE(resume_memory_shortfall(f, 2, 2, 8e9, true).has_value());
}

TEST(MemoryCheck, ResumeBySlicesCoversTheMeasuredPeaks) {
  // the same state written by slices (a 9,415-byte manifest and 406,927,335 bytes of slices):
  // written on 2 ranks (slices of 204.6 and 202.3 MB), resumed on one rank 975 MB, on 2 ranks
  // 837 and 703 MB, on 4 ranks 484 and 478 MB for the two that read a slice each, 329-342 MB for
  // the others; written on 4 (slices of 99.9-102.9 MB) and resumed on 4, 360-440 MB
  const double manifest = 9415;
  const SliceBytes two{406927344, 204606182, 2}, four{407122000, 102852509, 4};
  EXPECT_GE(resume_peak_bytes(manifest, 1, true, two), 0.975e9);
  for (const bool root : {true, false}) {
    EXPECT_GE(resume_peak_bytes(manifest, 2, root, two), 0.837e9);
    EXPECT_LT(resume_peak_bytes(manifest, 2, root, two), 1.4 * 0.837e9);
    EXPECT_GE(resume_peak_bytes(manifest, 4, root, two), 0.484e9);
    EXPECT_LT(resume_peak_bytes(manifest, 4, root, two), 1.4 * 0.484e9);
    EXPECT_GE(resume_peak_bytes(manifest, 4, root, four), 0.440e9);
    EXPECT_LT(resume_peak_bytes(manifest, 4, root, four), 1.4 * 0.440e9);
  }
  // 1,002,173 spheres written on 4 ranks (1,583,116,323 bytes of slices, the largest about 400 MB):
  // resumed on 2 ranks 3,360 MB, on 4 1,651 MB, on 8 936 MB at most
  const SliceBytes million{1583116323, 400216014, 4};
  for (const auto& [ranks, measured] :
       {std::pair{2, 3.360e9}, std::pair{4, 1.651e9}, std::pair{8, 0.936e9}}) {
    EXPECT_GE(resume_peak_bytes(9645, ranks, true, million), measured) << ranks;
    EXPECT_LT(resume_peak_bytes(9645, ranks, true, million), 1.4 * measured) << ranks;
  }
  // no rank reads the whole: rank 0 needs what the others do, and more ranks need less each
  EXPECT_LT(resume_peak_bytes(manifest, 8, true, four), resume_peak_bytes(manifest, 4, true, four));
  EXPECT_LT(resume_peak_bytes(manifest, 2, true, two), resume_peak_bytes(384177207, 2, true));
  const auto small = resume_memory_shortfall(manifest, 2, 2, 1e9, true, two);
  ASSERT_TRUE(small.has_value());
  EXPECT_NE(small->find("in 2 slices"), std::string::npos) << *small;
  EXPECT_NE(small->find("on more ranks"), std::string::npos) << *small;
  EXPECT_FALSE(resume_memory_shortfall(manifest, 2, 2, 4e9, true, two).has_value());
}

TEST(MemoryCheck, ReadsTheMachinesMemory) {
  const double available = available_memory_bytes();
  // Linux has /proc/meminfo: a finite figure (infinity would mean nothing was read)
  EXPECT_TRUE(std::isfinite(available)) << "MemAvailable was not read";
  EXPECT_GT(available, 1e8) << "a test machine has more than 100 MB free";
}

}  // namespace
}  // namespace satdem
