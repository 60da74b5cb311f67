#include "neighbor/pair_search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace satdem::neighbor {

namespace {

// Cells are padded by this relative amount so that two points exactly one cutoff apart can never
// land two cells apart through the rounding of (p - lo) / size.
constexpr double kCellPadding = 1e-10;

bool finite(const Vec3& v) { return v.allFinite(); }

}  // namespace

CellGrid::CellGrid(std::span<const Vec3> x, const Vec3& lo, const Vec3& hi, double min_cell_size) {
  if (!(std::isfinite(min_cell_size) && min_cell_size > 0))
    throw std::invalid_argument("CellGrid: the cell size must be positive and finite");
  if (!finite(lo) || !finite(hi)) throw std::invalid_argument("CellGrid: non-finite domain");
  if (x.size() > static_cast<std::size_t>(std::numeric_limits<Index>::max()))
    throw std::invalid_argument("CellGrid: too many particles for a 32-bit index");
  const Index n = static_cast<Index>(x.size());
  lo_ = lo;
  const Vec3 extent = (hi - lo).cwiseMax(0.0);
  // At most about two cells per particle: a few points far away must not blow up the memory.
  const double max_cells = std::min(2.0 * n + 64.0, double(std::numeric_limits<Index>::max() / 2));
  double h = min_cell_size * (1 + kCellPadding);
  for (;;) {
    double total = 1;
    for (int d = 0; d < 3; ++d) {
      const double cells = std::clamp(std::floor(extent[d] / h), 1.0, max_cells);
      dims_[d] = static_cast<int>(cells);
      total *= cells;
    }
    if (total <= max_cells) break;
    h *= 1.2599210498948732;  // cbrt(2): halves the number of cells
  }
  for (int d = 0; d < 3; ++d) {
    cell_size_[d] = std::max(extent[d] / dims_[d], h);
    inv_cell_size_[d] = 1.0 / cell_size_[d];
  }

  const std::size_t ncell = static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
  particle_cell_.resize(x.size());
  cell_start_.assign(ncell + 1, 0);
  for (Index i = 0; i < n; ++i) {
    if (!finite(x[i])) throw std::invalid_argument("CellGrid: non-finite coordinate");
    const auto c = cell_of(x[i]);
    particle_cell_[i] = static_cast<std::uint32_t>(cell_index(c[0], c[1], c[2]));
    ++cell_start_[particle_cell_[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  // Counting sort, stable: the particles of a cell stay in increasing index order.
  std::vector<Index> fill(cell_start_.begin(), cell_start_.end() - 1);
  particles_.resize(x.size());
  for (Index i = 0; i < n; ++i) particles_[fill[particle_cell_[i]]++] = i;
}

std::array<int, 3> CellGrid::cell_of(const Vec3& p) const {
  std::array<int, 3> c{};
  for (int d = 0; d < 3; ++d) {
    // Clamp in floating point first: a far-away point must not overflow the integer.
    const double f = std::floor((p[d] - lo_[d]) * inv_cell_size_[d]);
    c[d] = static_cast<int>(std::clamp(f, 0.0, double(dims_[d] - 1)));
  }
  return c;
}

namespace {

/// The search both find_pairs() and find_neighbors() run: validates, bins, and calls
/// emit(b, i, found) for each particle i of each fixed block b of kBlock particles, with `found`
/// its neighbours j within the cutoff, ascending, j > i only (upper) or every j != i; blocks in
/// parallel, a block's particles in order.
constexpr Index kBlock = 256;

template <class Emit>
Index search(std::span<const Vec3> x, std::span<const double> r, double factor, double margin,
             bool upper, const char* who, Emit&& emit) {
  if (x.size() != r.size())
    throw std::invalid_argument(std::string(who) + ": positions and radii differ in number");
  if (!(std::isfinite(factor) && factor >= 0 && std::isfinite(margin)))
    throw std::invalid_argument(std::string(who) + ": factor must be >= 0 and margin finite");
  if (x.empty()) return 0;
  if (x.size() > static_cast<std::size_t>(std::numeric_limits<Index>::max()))
    throw std::invalid_argument(std::string(who) + ": too many particles for a 32-bit index");
  const Index n = static_cast<Index>(x.size());

  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  double r_max = 0;
  for (Index i = 0; i < n; ++i) {
    if (!finite(x[i])) throw std::invalid_argument(std::string(who) + ": non-finite coordinate");
    if (!(std::isfinite(r[i]) && r[i] >= 0))
      throw std::invalid_argument(std::string(who) + ": radius " + std::to_string(i) +
                                  " is negative or not finite");
    lo = lo.cwiseMin(x[i]);
    hi = hi.cwiseMax(x[i]);
    r_max = std::max(r_max, r[i]);
  }
  const double max_cutoff = 2 * factor * r_max + margin;
  if (!(max_cutoff > 0))
    throw std::invalid_argument(std::string(who) + ": the largest cutoff is not positive");

  const CellGrid grid(x, lo, hi, max_cutoff);
  // Copies in cell order, so that the inner loop reads contiguous memory.
  const auto order = grid.particles();
  std::vector<Vec3> xc(x.size());
  std::vector<double> rc(x.size());
#pragma omp parallel for schedule(static) if (n >= 8 * kBlock)
  for (Index k = 0; k < n; ++k) {
    xc[k] = x[order[k]];
    rc[k] = r[order[k]];
  }

  // Fixed blocks of particles, emitted in order within each: the result does not depend on how
  // the blocks are spread over threads. 256 particles, so that the default sample (3,237
  // spheres) is searched on every core too.
  const Index nblock = (n + kBlock - 1) / kBlock;
  const auto dims = grid.dims();
  const auto particle_cell = grid.particle_cell();

#pragma omp parallel if (nblock >= 8)
  {
    std::vector<Index> found;
#pragma omp for schedule(dynamic, 1)
    for (Index b = 0; b < nblock; ++b) {
      const Index end = std::min(n, (b + 1) * kBlock);
      for (Index i = b * kBlock; i < end; ++i) {
        found.clear();
        const std::size_t c = particle_cell[i];
        const int ix = static_cast<int>(c % dims[0]);
        const int iy = static_cast<int>((c / dims[0]) % dims[1]);
        const int iz = static_cast<int>(c / (static_cast<std::size_t>(dims[0]) * dims[1]));
        const Vec3 xi = x[i];
        const double ri = r[i];
        // The three cells of a row along x are contiguous in cell order: 9 ranges of candidates.
        const int x0 = std::max(ix - 1, 0);
        const int x1 = std::min(ix + 1, dims[0] - 1);
        std::array<std::array<Index, 2>, 9> rows{};
        int nrows = 0;
        Index candidates = 0;
        for (int z = std::max(iz - 1, 0); z <= std::min(iz + 1, dims[2] - 1); ++z)
          for (int y = std::max(iy - 1, 0); y <= std::min(iy + 1, dims[1] - 1); ++y) {
            const Index k0 = grid.cell_start(grid.cell_index(x0, y, z));
            const Index k1 = grid.cell_start(grid.cell_index(x1, y, z) + 1);
            rows[nrows++] = {k0, k1};
            candidates += k1 - k0;
          }
        // Written without a branch on the outcome: "j > i" is true for half of the candidates
        // in no predictable order, and a branch on it was mispredicted about once in two
        // (bench/RESULTS.md, session 4). Each candidate is stored, the count moves on if it is one.
        found.resize(static_cast<std::size_t>(candidates));
        std::size_t count = 0;
        for (int row = 0; row < nrows; ++row)
          for (Index k = rows[row][0]; k < rows[row][1]; ++k) {
            const Index j = order[k];
            found[count] = j;
            const bool side = upper ? j > i : j != i;
            count += static_cast<std::size_t>(side &
                                              within_cutoff(xi, xc[k], ri, rc[k], factor, margin));
          }
        found.resize(count);
        std::sort(found.begin(), found.end());
        emit(b, i, found);
      }
    }
  }
  return nblock;
}

}  // namespace

std::vector<std::array<Index, 2>> find_pairs(std::span<const Vec3> x, std::span<const double> r,
                                             double factor, double margin) {
  std::vector<std::vector<std::array<Index, 2>>> block_pairs(
      static_cast<std::size_t>((x.size() + kBlock - 1) / kBlock));
  search(x, r, factor, margin, true, "find_pairs",
         [&](Index b, Index i, const std::vector<Index>& found) {
           auto& out = block_pairs[static_cast<std::size_t>(b)];
           for (const Index j : found) out.push_back({i, j});
         });
  std::size_t total = 0;
  for (const auto& bp : block_pairs) total += bp.size();
  std::vector<std::array<Index, 2>> pairs;
  pairs.reserve(total);
  for (auto& bp : block_pairs) {
    pairs.insert(pairs.end(), bp.begin(), bp.end());
    std::vector<std::array<Index, 2>>().swap(bp);
  }
  return pairs;
}

Adjacency find_neighbors(std::span<const Vec3> x, std::span<const double> r, double factor,
                         double margin) {
  const std::size_t n = x.size();
  const std::size_t nblock = (n + kBlock - 1) / kBlock;
  std::vector<std::vector<Index>> block_rows(nblock);
  Adjacency a;
  a.start.assign(n + 1, 0);
  search(x, r, factor, margin, false, "find_neighbors",
         [&](Index b, Index i, const std::vector<Index>& found) {
           auto& out = block_rows[static_cast<std::size_t>(b)];
           out.insert(out.end(), found.begin(), found.end());
           a.start[static_cast<std::size_t>(i) + 1] = static_cast<Index>(found.size());
         });
  if (n == 0) return a;
  for (std::size_t i = 0; i < n; ++i) a.start[i + 1] += a.start[i];
  a.neighbors.resize(static_cast<std::size_t>(a.start[n]));
#pragma omp parallel for schedule(static) if (nblock >= 8)
  for (std::size_t b = 0; b < nblock; ++b) {
    std::copy(block_rows[b].begin(), block_rows[b].end(),
              a.neighbors.begin() + a.start[b * static_cast<std::size_t>(kBlock)]);
    std::vector<Index>().swap(block_rows[b]);
  }
  return a;
}

Adjacency make_adjacency(std::span<const std::array<Index, 2>> pairs, Index n) {
  Adjacency a;
  a.start.assign(static_cast<std::size_t>(n) + 1, 0);
  for (const auto& p : pairs) {
    if (p[0] < 0 || p[1] < 0 || p[0] >= n || p[1] >= n)
      throw std::invalid_argument("make_adjacency: pair index out of range");
    ++a.start[p[0] + 1];
    ++a.start[p[1] + 1];
  }
  for (Index i = 0; i < n; ++i) a.start[i + 1] += a.start[i];
  a.neighbors.resize(a.start[n]);
  std::vector<Index> fill(a.start.begin(), a.start.end() - 1);
  // With pairs sorted by (i, j), every (a, b) with a < b comes before any (b, c): each row is
  // filled in increasing order without a sort.
  for (const auto& p : pairs) {
    a.neighbors[fill[p[0]]++] = p[1];
    a.neighbors[fill[p[1]]++] = p[0];
  }
  return a;
}

}  // namespace satdem::neighbor
