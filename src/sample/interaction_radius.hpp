// The interaction radius I_r of eq. 2 and the initial links it defines (MODEL.md 1).
#pragma once

#include <array>
#include <vector>

#include "core/types.hpp"
#include "sample/sample.hpp"

namespace satdem::sample {

/// The I_r >= 1 that gives a mean of `target_links_per_sphere` links per sphere
/// (2 links / spheres), to within 1/N: the pairs' ratios D0 / (R_a + R_b) are sorted, K =
/// round(target N / 2) is the number of links wanted, and I_r is the midpoint between the K-th
/// and the (K+1)-th ratio (so that no pair sits at the threshold); 1 if that midpoint is below 1.
/// Throws InputError naming sample.links_per_sphere if the target is not positive and finite or
/// needs more pairs than the sample has.
double find_interaction_radius(const Sample& s, double target_links_per_sphere);

/// K = round(target N / 2), the links find_interaction_radius() wants of `spheres` spheres (< 1:
/// I_r is 1), with its InputErrors; its version over the ranks shares it.
double links_wanted(double target_links_per_sphere, double spheres);

/// The links of eq. 2: pairs a < b with I_r (R_a + R_b) >= D0_ab, sorted by (a, b).
std::vector<std::array<Index, 2>> find_link_pairs(const Sample& s, double interaction_radius);

}  // namespace satdem::sample
