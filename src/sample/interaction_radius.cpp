#include "sample/interaction_radius.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "neighbor/pair_search.hpp"

namespace satdem::sample {

double links_wanted(double target_links_per_sphere, double spheres) {
  if (!(std::isfinite(target_links_per_sphere) && target_links_per_sphere > 0))
    throw InputError(fmt::format("sample.links_per_sphere = {} must be positive and finite",
                                 target_links_per_sphere));
  const double max_links = spheres * (spheres - 1) / 2;
  const double wanted = std::round(target_links_per_sphere * spheres / 2);
  if (wanted >= 1 && wanted >= max_links)
    throw InputError(
        fmt::format("sample.links_per_sphere = {} needs {} links but {} spheres have only {} pairs",
                    target_links_per_sphere, wanted, spheres, max_links));
  return wanted;
}

double find_interaction_radius(const Sample& s, double target_links_per_sphere) {
  const double wanted = links_wanted(target_links_per_sphere, double(s.size()));
  if (wanted < 1) return 1;
  const auto k = static_cast<std::size_t>(wanted);

  // Widen the search until it holds more than K pairs; in a packing 1.6 is usually enough.
  std::vector<double> ratios;
  for (double factor = 1.6;; factor *= 1.25) {
    const auto pairs = neighbor::find_pairs(s.centers, s.radii, factor, 0.0);
    if (pairs.size() > k || factor > 1e6) {
      ratios.reserve(pairs.size());
      for (const auto& [a, b] : pairs)
        ratios.push_back((s.centers[a] - s.centers[b]).norm() / (s.radii[a] + s.radii[b]));
      break;
    }
  }
  if (ratios.size() <= k)  // only reached for absurdly sparse sets
    throw InputError(
        fmt::format("sample.links_per_sphere = {} cannot be reached", target_links_per_sphere));
  std::nth_element(ratios.begin(), ratios.begin() + k, ratios.end());
  const double above = ratios[k];
  const double below = *std::max_element(ratios.begin(), ratios.begin() + k);
  return std::max(1.0, 0.5 * (below + above));
}

std::vector<std::array<Index, 2>> find_link_pairs(const Sample& s, double interaction_radius) {
  return neighbor::find_pairs(s.centers, s.radii, interaction_radius, 0.0);
}

}  // namespace satdem::sample
