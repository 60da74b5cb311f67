// The packing by cells (sample.generator = "cells"): a dense random packing made, measured and
// written by every rank of a run together, with no rank holding the whole sample, and the same
// spheres to the bit on any number of ranks and threads (docs/PARALLEL.md, "The generator by
// cells"). The packing of generator.hpp draws every sphere from one random sequence, so one
// process makes it whole; this one gives each cell of a fixed grid its own sequence.
//
// Method (the relaxation is generator.hpp's, with its schedule and FIRE settings):
//  1. The box is cut into a grid of cells of edge at least 2 r_max + 0.7 r_min (the relaxation's
//     reach), independent of the ranks. Each cell draws, from its own std::mt19937_64 seeded by
//     (sample.seed, cell), radii uniform in [r_min, r_max] until its sphere volume is the target
//     compacity times its volume (to within half a sphere), and their centres uniform in the cell
//     (each at least its radius from the box's faces). A sphere's index is its place in the
//     cells' Morton order, then in its cell's draws.
//  2. The cells are dealt to the ranks in contiguous runs of that order. Each rank grows and
//     relaxes its spheres; the ghosts (the other ranks' spheres in the 26 cells around) travel at
//     every iteration, a sphere moves to the rank of the cell it has moved into at each rebuild
//     of the neighbour lists, each sphere's neighbours are summed in the order of their indices,
//     and FIRE's power and norms are exact sums over the ranks (ExactSum): the iterations are the
//     same on any number of ranks.
//  3. The centres are clamped into the box; with `cylinder` the spheres outside the cylinder
//     inscribed in the box (axis z) are dropped and the rest numbered again in order.
//  4. I_r (the midpoint between the K-th and (K+1)-th smallest D / (R_a + R_b), K = links per
//     sphere x N / 2: find_interaction_radius's rule) is found by a selection over the ranks, and
//     every statistic of compute_statistics() is summed over the ranks (the sums exact, the
//     Kolmogorov-Smirnov distance by a sort of the links' |cos| over the ranks).
//  5. Each rank ends with a slice of the sample: a contiguous run of its global order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/types.hpp"
#include "parallel/comm.hpp"
#include "sample/generator.hpp"
#include "sample/sample.hpp"
#include "sample/statistics.hpp"

namespace satdem::sample {

/// A contiguous run of a sample's spheres in its global order: what one rank holds of a sample
/// that no rank holds whole. Sphere k of the slice is sphere `first + k` of the sample.
struct SampleSlice {
  Vec3 box_lo = Vec3::Zero(), box_hi = Vec3::Zero();  ///< the sample's box [m]
  std::uint64_t seed = 0;
  double interaction_radius = 1;  ///< the sample's I_r
  std::size_t first = 0;          ///< the global index of the slice's first sphere
  std::size_t total = 0;          ///< the spheres of the whole sample
  std::vector<Vec3> centers;      ///< [m]
  std::vector<double> radii;      ///< [m]
};

/// What else to make of the packing.
struct CellPackingOptions {
  /// Keep only the spheres whose centre lies within the cylinder inscribed in the box, axis z
  /// (the impact test's cylindrical target), numbered again in order.
  bool cylinder = false;
  /// I_r of eq. 2: > 0 this value, 0 found for the spec's links per sphere.
  double interaction_radius = 0;
  int bins = 18;  ///< bins of the statistics' histograms
};

struct CellPacking {
  SampleSlice slice;            ///< this rank's slice
  SampleStatistics statistics;  ///< of the whole sample, the same bits on every rank
  GenerationReport report;      ///< the same on every rank (but `seconds`, this rank's)
};

/// The grid of the packing by cells: its cells per axis (each edge at least 2 r_max + 0.7 r_min,
/// as many as fit), the same for any number of ranks.
std::array<int, 3> packing_cells(const PackingSpec& spec);

/// Makes the packing by cells over the ranks of `comm` (collective; validate(spec, "sample",
/// comm.size()) first). Throws InputError on every rank when the compacity cannot be reached
/// (the message of generate_sample) or the links per sphere cannot be.
CellPacking generate_by_cells(const PackingSpec& spec, const CellPackingOptions& options,
                              const parallel::Comm& comm);

/// Whether x lies within the cylinder inscribed in the box [lo, hi], axis z (the impact test's
/// cylindrical target; on its surface counts as within).
bool in_inscribed_cylinder(const Vec3& x, const Vec3& lo, const Vec3& hi);

/// A sample held in slices (read_sample_over_ranks(): each rank a contiguous run of the file's
/// order) made ready for a run, as the packing by cells makes its own (collective): with
/// options.cylinder the spheres outside the inscribed cylinder dropped and the rest numbered again
/// in order, I_r options.interaction_radius or found for `target_links_per_sphere`
/// (find_interaction_radius()'s rule, over the ranks), the statistics of the whole sample
/// (compute_statistics()'s, to the bit) and the spheres dealt again as slices of the new order.
/// The spheres travel to the ranks of a grid of cells over the box for the measures, so no rank
/// holds more than its region and ghosts. The report holds the count only. Throws InputError on
/// every rank when the links per sphere cannot be reached.
CellPacking measure_slices(SampleSlice slice, const CellPackingOptions& options,
                           double target_links_per_sphere, const parallel::Comm& comm);

/// The sample of a slice that is the whole sample (one rank).
Sample whole_sample_of(SampleSlice slice);

/// Writes the sample that the ranks' slices make up (every rank's slice, in rank order, covers
/// it) to `path` through rank 0, one slice at a time (rank 0 holds its own slice and one other's
/// text at once), atomically: the bytes save_sample() writes of the whole sample. Collective; an
/// InputError on every rank when a slice would not load back or the file cannot be written.
void save_sample_over_ranks(const SampleSlice& slice, const std::filesystem::path& path,
                            const parallel::Comm& comm);

}  // namespace satdem::sample
