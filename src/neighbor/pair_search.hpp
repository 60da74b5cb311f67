// Pair search on a uniform cell grid: all pairs closer than factor (r_i + r_j) + margin.
// The engine rebuilds its Verlet list with it (factor 1, margin = skin) and finds the initial
// links with it (factor I_r, margin 0), so it must stay O(N) in time and memory for a million
// spheres and give the same answer whatever the thread count.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "core/types.hpp"

namespace satdem::neighbor {

/// The one cutoff predicate every caller and every test uses, so that a pair exactly at the
/// cutoff is classified the same way everywhere: |x_i - x_j|^2 <= (factor (r_i + r_j) + margin)^2.
inline bool within_cutoff(const Vec3& xi, const Vec3& xj, double ri, double rj, double factor,
                          double margin) {
  const double cut = factor * (ri + rj) + margin;
  return (xi - xj).squaredNorm() <= cut * cut;
}

/// A uniform grid of cubic-ish cells over an axis-aligned domain, with the particles binned by
/// a counting sort (compressed rows: the particles of cell c are
/// particles()[cell_start(c) .. cell_start(c + 1)), in increasing index order).
///
/// Every cell edge is at least `min_cell_size`, so two points closer than that lie in the same
/// or in adjacent cells (the 27-cell stencil finds them). Points outside the domain are clamped
/// into the boundary cells: clamping never increases the index distance, so the stencil stays
/// complete and the grid stays correct, only slower, for points far outside. The number of cells
/// is capped at about 2 N + 64 (cells are enlarged if needed) so that memory stays linear even
/// for a few far-away points.
class CellGrid {
 public:
  CellGrid() = default;
  /// Bins `x` into a grid over [lo, hi]. Throws std::invalid_argument on a non-finite
  /// coordinate or a non-positive / non-finite min_cell_size.
  CellGrid(std::span<const Vec3> x, const Vec3& lo, const Vec3& hi, double min_cell_size);

  /// Integer cell coordinates of a point (clamped into the grid).
  std::array<int, 3> cell_of(const Vec3& p) const;
  /// Linear cell index of integer cell coordinates (x fastest).
  std::size_t cell_index(int ix, int iy, int iz) const {
    return (static_cast<std::size_t>(iz) * dims_[1] + static_cast<std::size_t>(iy)) * dims_[0] +
           static_cast<std::size_t>(ix);
  }
  const std::array<int, 3>& dims() const { return dims_; }
  std::size_t cell_count() const { return cell_start_.empty() ? 0 : cell_start_.size() - 1; }
  const Vec3& cell_size() const { return cell_size_; }
  Index cell_start(std::size_t c) const { return cell_start_[c]; }
  /// Particle indices in cell order.
  std::span<const Index> particles() const { return particles_; }
  /// The cell each particle was binned into.
  std::span<const std::uint32_t> particle_cell() const { return particle_cell_; }

 private:
  Vec3 lo_ = Vec3::Zero();
  Vec3 cell_size_ = Vec3::Ones();
  Vec3 inv_cell_size_ = Vec3::Ones();
  std::array<int, 3> dims_{1, 1, 1};
  std::vector<Index> cell_start_;
  std::vector<Index> particles_;
  std::vector<std::uint32_t> particle_cell_;
};

/// All pairs i < j with within_cutoff(x_i, x_j, r_i, r_j, factor, margin), sorted by (i, j).
/// The grid covers the bounding box of the points, with cells no smaller than the largest
/// possible cutoff 2 factor max(r) + margin. Runs over particles in parallel (OpenMP) and
/// returns the same vector for any thread count.
/// Throws std::invalid_argument if the spans differ in size, a value is not finite, a radius is
/// negative, factor < 0 or the largest cutoff is not positive.
std::vector<std::array<Index, 2>> find_pairs(std::span<const Vec3> x, std::span<const double> r,
                                             double factor, double margin);

/// The pairs of find_pairs as symmetric adjacency in compressed rows: the neighbours of i are
/// neighbors[start[i] .. start[i + 1]), in increasing order. `start` has n + 1 entries.
struct Adjacency {
  std::vector<Index> start;
  std::vector<Index> neighbors;
};
Adjacency make_adjacency(std::span<const std::array<Index, 2>> pairs, Index n);

/// make_adjacency(find_pairs(x, r, factor, margin), n) in one parallel pass: each particle's
/// row comes from its own search of the cells around it (every j != i within the cutoff, the
/// predicate being symmetric), so no pair list is built and transposed. The same rows, entry for
/// entry; the same exceptions as find_pairs.
Adjacency find_neighbors(std::span<const Vec3> x, std::span<const double> r, double factor,
                         double margin);

}  // namespace satdem::neighbor
