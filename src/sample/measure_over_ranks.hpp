// A sample's measures over MPI ranks, with no rank holding the whole sample: its interaction
// radius I_r for a number of links per sphere and its statistics (the summary's `sample` block),
// each the one-process value of the gathered sample (find_interaction_radius,
// compute_statistics) to the bit: counts, histograms, extrema, I_r and the polar
// Kolmogorov-Smirnov distance, and the volumes, mean radius and fabric as exact sums (as
// compute_statistics takes them). The packing by cells measures itself with them
// (packing_over_ranks.hpp); they need only each rank's spheres with their global indices and a
// way to hold the others' within a distance as ghosts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "core/types.hpp"
#include "parallel/comm.hpp"
#include "sample/statistics.hpp"

namespace satdem::sample {

/// A rank's spheres: those it owns first (`owned` of them), then ghosts (other ranks' spheres),
/// each with its global index; every sphere of the sample is owned by one rank.
struct HeldSpheres {
  std::vector<std::uint64_t> id;  ///< global index
  std::vector<Vec3> x;
  std::vector<double> r;
  std::size_t owned = 0;

  void drop_ghosts() {
    id.resize(owned);
    x.resize(owned);
    r.resize(owned);
  }
};

/// find_interaction_radius() of the sample the ranks' owned spheres make up (collective): K =
/// round(target N / 2), the midpoint between the K-th and (K+1)-th smallest D / (R_a + R_b) over
/// the pairs (each counted by the owner of its sphere of smaller index), found by a bisection of
/// the doubles' bit patterns with one reduction of two counts per bit. `ghosts_within(d)` makes
/// `s` hold (after its owned spheres) every other rank's sphere within d of its own (the search
/// widens as find_interaction_radius's does; `r_max` the largest radius of the sample). The same
/// InputErrors, on every rank.
double interaction_radius_over_ranks(HeldSpheres& s,
                                     const std::function<void(double)>& ghosts_within, double r_max,
                                     double target, const parallel::Comm& comm);

/// compute_statistics() of the sample the ranks' owned spheres make up (collective; `s` holds
/// as ghosts every sphere within interaction_radius (R_a + R_b) of its own; `box` the box's edges).
SampleStatistics statistics_over_ranks(const HeldSpheres& s, const Vec3& box,
                                       double interaction_radius, int bins,
                                       const parallel::Comm& comm);

}  // namespace satdem::sample
