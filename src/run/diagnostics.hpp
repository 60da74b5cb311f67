// Diagnostics of a finished (or running) lab test that go into summary.json: where the damage
// localised (paper Fig. 10) and how far the loading was from quasi-static. Pure functions of the
// state and of the history's per-row values; no files, no engine internals beyond the arrays.
#pragma once

#include <cstdint>
#include <vector>

#include "parallel/comm.hpp"
#include "state/interactions.hpp"
#include "state/particles.hpp"

namespace satdem {

/// Where the broken links of a test are along its loading axis, by the spheres' initial
/// positions (a broken link counts one half at each of its two spheres).
struct DamageLocalisation {
  double band_thickness = 0;  ///< two mean sphere diameters [m]
  double band_low = 0;       ///< the most damaged band starts here, from the low end of the box [m]
  double share = 0;          ///< broken links in that band / all broken links (0 without any)
  double uniform_share = 0;  ///< what a uniform spread gives: band_thickness / length
  double broken_links = 0;   ///< links broken since the start
  /// Ten equal bands along the axis, low end first: broken links in each, and the mean damage of
  /// its spheres (broken links count 1, intact ones their omega, over the sphere's initial links).
  std::vector<double> broken_profile, damage_profile;
};

/// What damage_localisation() reads of each sphere (in any order: the result does not depend on
/// it).
struct SphereDamage {
  std::vector<double> radius;   ///< [m]
  std::vector<double> z0;       ///< its initial coordinate along the axis [m]
  std::vector<double> intact;   ///< links intact now
  std::vector<double> omega;    ///< the sum of its intact links' damage, in the links' order
  std::vector<double> initial;  ///< links at the start
};
DamageLocalisation damage_localisation(const SphereDamage& d, double lo, double length);

/// damage_localisation() of the spheres that the ranks of `comm` hold together, each rank's `d`
/// its own spheres (collective): the same bits on any number of ranks and in any order of the
/// spheres. Its sums are exact (the mean diameter, the band profiles); the best band is found by
/// slabs of equal width along the axis, each rank the candidates of its slab with the broken link
/// ends within a band's thickness above it (16 B per sphere sent, once).
DamageLocalisation damage_localisation_over_ranks(const SphereDamage& d, double lo, double length,
                                                  const parallel::Comm& comm);

/// `initial_links[i]`: links of sphere i at the start; `lo`, `length`: the box along `axis`.
DamageLocalisation damage_localisation(const Particles& P, const Interactions& links,
                                       const std::vector<double>& initial_links, int axis,
                                       double lo, double length);

/// Links of each sphere that are intact now (what damage_localisation() compares to the start).
std::vector<double> intact_links_per_sphere(const Interactions& links, std::size_t spheres);

/// The median of the values `v[first, last)` (0 when empty); the mean of the two middle ones for
/// an even count.
double median_of(const std::vector<double>& v, std::size_t first, std::size_t last);

}  // namespace satdem
