#include <gtest/gtest.h>

#include <random>

#include "neighbor/pair_search.hpp"
#include "sample/generator.hpp"

using namespace satdem;
using neighbor::find_pairs;
using Pairs = std::vector<std::array<Index, 2>>;

namespace {

Pairs brute_force(const std::vector<Vec3>& x, const std::vector<double>& r, double factor,
                  double margin) {
  Pairs out;
  for (Index i = 0; i < static_cast<Index>(x.size()); ++i)
    for (Index j = i + 1; j < static_cast<Index>(x.size()); ++j)
      if (neighbor::within_cutoff(x[i], x[j], r[i], r[j], factor, margin)) out.push_back({i, j});
  return out;
}

struct Cloud {
  std::vector<Vec3> x;
  std::vector<double> r;
};

Cloud random_cloud(int n, double extent, double r_min, double r_max, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Cloud c;
  for (int i = 0; i < n; ++i) {
    c.x.emplace_back(extent * sample::uniform01(rng()), extent * sample::uniform01(rng()),
                     extent * sample::uniform01(rng()));
    c.r.push_back(r_min + (r_max - r_min) * sample::uniform01(rng()));
  }
  return c;
}

/// Calls check(cloud, n, factor, margin) over the sweep both searches are tested on: several
/// densities (n up to `n_max`, over several blocks of the search), radius spreads, factors and
/// margins; each cloud from its own seed after `seed`.
template <class Check>
void for_each_random_set(int seed, int n_max, Check&& check) {
  for (const int n : {1, 2, 50, 700, n_max})
    for (const double factor : {0.0, 1.0, 1.5})
      for (const double margin : {0.0, 0.05}) {
        if (factor == 0 && margin == 0) continue;
        check(random_cloud(n, 1.0, 0.01, 0.06, ++seed), n, factor, margin);
      }
}

}  // namespace

TEST(PairSearch, EqualsBruteForceOnRandomSets) {
  // Several densities, radius spreads, factors and margins; the comparison is exact because both
  // sides use the same predicate.
  for_each_random_set(0, 2000, [](const Cloud& c, int n, double factor, double margin) {
    EXPECT_EQ(find_pairs(c.x, c.r, factor, margin), brute_force(c.x, c.r, factor, margin))
        << "n " << n << " factor " << factor << " margin " << margin;
  });
}

TEST(PairSearch, ZeroRadiiAndCoincidentPoints) {
  std::vector<Vec3> x{{0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {1, 0, 0.5}};
  std::vector<double> r{0, 0, 0, 0};
  EXPECT_EQ(find_pairs(x, r, 1.0, 0.5), brute_force(x, r, 1.0, 0.5));
  EXPECT_EQ(find_pairs(x, r, 1.0, 0.5), (Pairs{{0, 1}, {2, 3}}));
}

TEST(PairSearch, PairsExactlyAtTheCutoffAreIncluded) {
  // Distances and cutoffs exactly representable: 3 = 2 * (1 + 0.5), and 5 = |(3, 4, 0)|.
  std::vector<Vec3> x{{0, 0, 0}, {3, 0, 0}, {3, 4, 0}, {0, 0, 3.0000000001}, {-3, 0, 0}};
  std::vector<double> r{1, 0.5, 1.5, 0.5, 0.5};
  const Pairs got = find_pairs(x, r, 2.0, 0.0);
  EXPECT_EQ(got, brute_force(x, r, 2.0, 0.0));
  // 0-1 at 3 (cutoff 3), 0-2 at 5 (cutoff 5), 0-4 at 3 (cutoff 3), 1-2 at 4 (cutoff 4); 0-3 is
  // just beyond its cutoff.
  EXPECT_EQ(got, (Pairs{{0, 1}, {0, 2}, {0, 4}, {1, 2}}));
  // The same with the cutoff made of factor 1 and a margin: 1 + 0.5 + 1.5 = 3.
  EXPECT_EQ(find_pairs(x, r, 1.0, 1.5), brute_force(x, r, 1.0, 1.5));
}

TEST(PairSearch, LatticeAtTheCutoffInEveryDirection) {
  // A cubic lattice of spacing exactly the cutoff: every axis neighbour is a pair, diagonals not.
  std::vector<Vec3> x;
  std::vector<double> r;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 6; ++k) {
        x.emplace_back(0.25 * i, 0.25 * j, 0.25 * k);
        r.push_back(0.125);
      }
  const Pairs got = find_pairs(x, r, 1.0, 0.0);
  EXPECT_EQ(got, brute_force(x, r, 1.0, 0.0));
  EXPECT_EQ(got.size(), 3u * 5 * 36);
}

TEST(PairSearch, CellGridClampsPointsOutsideItsDomain) {
  // A grid over [0, 1]^3 with points far outside: pairs found through the grid stencil must
  // still be complete.
  Cloud c = random_cloud(300, 3.0, 0.02, 0.05, 7);
  for (auto& p : c.x) p -= Vec3::Constant(1.0);  // most points outside [0, 1]^3
  const double cutoff = 2 * 0.05 + 0.01;
  const neighbor::CellGrid grid(c.x, Vec3::Zero(), Vec3::Ones(), cutoff);
  EXPECT_GE(grid.cell_size().minCoeff(), cutoff);
  Pairs found;
  const auto order = grid.particles();
  for (Index i = 0; i < static_cast<Index>(c.x.size()); ++i) {
    const auto ci = grid.cell_of(c.x[i]);
    for (int z = std::max(ci[2] - 1, 0); z <= std::min(ci[2] + 1, grid.dims()[2] - 1); ++z)
      for (int y = std::max(ci[1] - 1, 0); y <= std::min(ci[1] + 1, grid.dims()[1] - 1); ++y)
        for (int xx = std::max(ci[0] - 1, 0); xx <= std::min(ci[0] + 1, grid.dims()[0] - 1); ++xx) {
          const std::size_t cell = grid.cell_index(xx, y, z);
          for (Index k = grid.cell_start(cell); k < grid.cell_start(cell + 1); ++k) {
            const Index j = order[k];
            if (j > i && neighbor::within_cutoff(c.x[i], c.x[j], c.r[i], c.r[j], 1.0, 0.01))
              found.push_back({i, j});
          }
        }
  }
  std::sort(found.begin(), found.end());
  EXPECT_EQ(found, brute_force(c.x, c.r, 1.0, 0.01));
}

TEST(PairSearch, FarAwayOutliersKeepMemoryLinear) {
  // One point a kilometre away must neither break the search nor make the grid huge.
  Cloud c = random_cloud(500, 1.0, 0.01, 0.03, 11);
  c.x.push_back({1000, -1000, 500});
  c.r.push_back(0.02);
  c.x.push_back({1000, -1000, 500.01});
  c.r.push_back(0.02);
  EXPECT_EQ(find_pairs(c.x, c.r, 1.0, 0.0), brute_force(c.x, c.r, 1.0, 0.0));
  const neighbor::CellGrid grid(c.x, Vec3(-1000, -1000, -1000), Vec3(1000, 1000, 1000), 0.06);
  EXPECT_LE(grid.cell_count(), 2 * c.x.size() + 64);
}

TEST(PairSearch, RejectsBadInput) {
  std::vector<Vec3> x{{0, 0, 0}, {std::nan(""), 0, 0}};
  std::vector<double> r{1, 1};
  EXPECT_THROW(find_pairs(x, r, 1.0, 0.0), std::invalid_argument);
  x[1] = {1, 0, 0};
  r[1] = -1;
  EXPECT_THROW(find_pairs(x, r, 1.0, 0.0), std::invalid_argument);
  r.pop_back();
  EXPECT_THROW(find_pairs(x, r, 1.0, 0.0), std::invalid_argument);
  EXPECT_TRUE(find_pairs({}, {}, 1.0, 0.0).empty());
}

TEST(PairSearch, AdjacencyIsSymmetricAndSorted) {
  const Cloud c = random_cloud(400, 1.0, 0.02, 0.06, 3);
  const Pairs pairs = find_pairs(c.x, c.r, 1.0, 0.0);
  const auto adj = neighbor::make_adjacency(pairs, 400);
  ASSERT_EQ(adj.neighbors.size(), 2 * pairs.size());
  for (Index i = 0; i < 400; ++i) {
    for (Index k = adj.start[i]; k < adj.start[i + 1]; ++k) {
      if (k > adj.start[i]) {
        EXPECT_LT(adj.neighbors[k - 1], adj.neighbors[k]);
      }
      const Index j = adj.neighbors[k];
      const std::array<Index, 2> p{std::min(i, j), std::max(i, j)};
      EXPECT_TRUE(std::binary_search(pairs.begin(), pairs.end(), p));
    }
  }
}

#ifdef _OPENMP
#include <omp.h>

TEST(PairSearch, IndependentOfThreadCount) {
  const Cloud c = random_cloud(30000, 1.0, 0.005, 0.012, 21);
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const Pairs one = find_pairs(c.x, c.r, 1.5, 0.0);
  omp_set_num_threads(4);
  const Pairs four = find_pairs(c.x, c.r, 1.5, 0.0);
  omp_set_num_threads(before);
  EXPECT_FALSE(one.empty());
  EXPECT_EQ(one, four);
}
#endif

TEST(PairSearch, NeighborRowsAreTheAdjacencyOfThePairs) {
  // find_neighbors() searches each particle's rows on its own (every j != i): the same rows,
  // entry for entry, as the pairs' adjacency, on clouds with many and with no neighbours, with
  // coincident points and zero radii, and over several blocks of the search (n > 256)
  for_each_random_set(100, 3000, [](const Cloud& c, int n, double factor, double margin) {
    const auto want = neighbor::make_adjacency(find_pairs(c.x, c.r, factor, margin), n);
    const auto got = neighbor::find_neighbors(c.x, c.r, factor, margin);
    EXPECT_EQ(got.start, want.start) << "n " << n << " factor " << factor;
    EXPECT_EQ(got.neighbors, want.neighbors) << "n " << n << " factor " << factor;
  });
  std::vector<Vec3> x{{0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {1, 0, 0.5}};
  std::vector<double> r{0, 0, 0, 0};
  const auto a = neighbor::find_neighbors(x, r, 1.0, 0.5);
  EXPECT_EQ(a.start, (std::vector<Index>{0, 1, 2, 3, 4}));
  EXPECT_EQ(a.neighbors, (std::vector<Index>{1, 0, 3, 2}));
  EXPECT_EQ(neighbor::find_neighbors({}, {}, 1.0, 0.0).start, (std::vector<Index>{0}));
  r.pop_back();
  EXPECT_THROW(neighbor::find_neighbors(x, r, 1.0, 0.0), std::invalid_argument);
}
