// Statistics of a sample (MODEL.md 1, paper 4.1, Figs. 7 and 8a): what `satdem sample stats`
// prints and plots.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/types.hpp"
#include "sample/sample.hpp"

namespace satdem::sample {

/// Counts in equal-width bins over [edges.front(), edges.back()]; `expected` (when not empty)
/// is what an isotropic set of the same number of links would give on average.
struct Histogram {
  std::vector<double> edges;  ///< bins + 1 increasing values
  std::vector<std::int64_t> counts;
  std::vector<double> expected;
};

struct SampleStatistics {
  Index spheres = 0;
  Vec3 box_size = Vec3::Zero();             ///< [m]
  double box_volume = 0;                    ///< [m^3]
  double sphere_volume = 0;                 ///< [m^3]
  double compacity = 0;                     ///< sphere volume / box volume
  double r_min = 0, r_max = 0, r_mean = 0;  ///< [m]

  double interaction_radius = 1;  ///< I_r used for the links below
  std::int64_t links = 0;         ///< pairs with I_r (R_a + R_b) >= D0 (eq. 2)
  double links_per_sphere = 0;    ///< 2 links / spheres
  /// coordination[k] = number of spheres with k links.
  std::vector<std::int64_t> coordination;

  std::int64_t contacts = 0;  ///< pairs with D <= R_a + R_b (touching or overlapping)
  /// Largest overlap (R_a + R_b - D) / min(R_a, R_b) over all pairs; 0 when none overlap.
  double max_overlap = 0;

  Histogram diameters;  ///< sphere diameters [m] (paper Fig. 8a)
  /// Polar angle of the link directions from the z axis (the long axis of the default box),
  /// folded into [0, 90] degrees since a link has no sign; isotropic expectation
  /// links (cos(lo) - cos(hi)) per bin (paper Fig. 7).
  Histogram polar_deg;
  /// Azimuth of the link directions about z, folded into [0, 180) degrees; uniform if isotropic.
  Histogram azimuth_deg;
  /// Largest gap between the cumulative distribution of |cos(polar)| and the uniform one it has
  /// for isotropic links (a Kolmogorov-Smirnov distance, in [0, 1]).
  double polar_ks_distance = 0;

  /// Fabric tensor F = <n (x) n> over the links (trace 1; I/3 when isotropic).
  Mat3 fabric = Mat3::Zero();
  Vec3 fabric_eigenvalues = Vec3::Zero();  ///< increasing
  /// sqrt(3/2) |F - I/3| (Frobenius norm): 0 for isotropic links, 1 when all are parallel.
  /// For L independent random directions its expected value is about 1/sqrt(L). 0 if no links.
  double anisotropy = 0;
  double anisotropy_random_level = 0;  ///< 1 / sqrt(links): the noise floor of `anisotropy`
};

/// The pieces of compute_statistics() that its version over MPI ranks shares
/// (packing_over_ranks.cpp): `bins` equal bins over [lo, hi] (one thin bin for a single value);
/// a value counted in its bin (clamped into the first or last); the fabric's anisotropy (0 for
/// the zero matrix of no links); a link direction's polar angle from z folded into [0, 90] and
/// its azimuth about z folded into [0, 180) degrees; an isotropic set's expected counts of
/// `links` directions in the polar histogram's bins.
Histogram make_histogram(double lo, double hi, int bins);
void add(Histogram& h, double v);
double anisotropy_of(const Mat3& fabric);
double polar_deg_of(const Vec3& unit_direction);
double azimuth_deg_of(const Vec3& unit_direction);
std::vector<double> expected_polar_counts(const Histogram& polar_deg, double links);

/// Computes every statistic, with the links of s.interaction_radius and `bins` bins in each
/// histogram; the volumes, the mean radius and the fabric as exact sums (the bits of
/// statistics_over_ranks()). Throws std::invalid_argument for bins < 1.
SampleStatistics compute_statistics(const Sample& s, int bins = 18);

/// Fabric anisotropy sqrt(3/2) |<n (x) n> - I/3| of a set of directions (normalised here).
double fabric_anisotropy(const std::vector<Vec3>& directions);

/// Keys: spheres, compacity, links_per_sphere, anisotropy, interaction_radius, links, contacts,
/// max_overlap, box_size_m, radius_m {min, max, mean}, coordination, fabric, fabric_eigenvalues,
/// anisotropy_random_level, polar_ks_distance, histograms {diameter_m, polar_deg, azimuth_deg}
/// (each {edges, counts, expected}).
nlohmann::json to_json(const SampleStatistics& st);

}  // namespace satdem::sample
