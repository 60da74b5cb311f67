#include "run/diagnostics.hpp"

#include <algorithm>
#include <numeric>

namespace satdem {

std::vector<double> intact_links_per_sphere(const Interactions& links, std::size_t spheres) {
  std::vector<double> intact(spheres, 0.0);
  for (std::size_t k = 0; k < links.size(); ++k) {
    if (!(links.state[k] & kActive)) continue;
    for (Index i : links.pair[k]) intact[static_cast<std::size_t>(i)] += 1;
  }
  return intact;
}

DamageLocalisation damage_localisation(const Particles& P, const Interactions& links,
                                       const std::vector<double>& initial_links, int axis,
                                       double lo, double length) {
  const std::size_t n = P.size();
  if (initial_links.size() != n) return {};
  SphereDamage d;
  d.intact.assign(n, 0.0);
  d.omega.assign(n, 0.0);
  for (std::size_t k = 0; k < links.size(); ++k) {
    if (!(links.state[k] & kActive)) continue;
    for (Index i : links.pair[k]) {
      d.intact[static_cast<std::size_t>(i)] += 1;
      d.omega[static_cast<std::size_t>(i)] += links.damage[k];
    }
  }
  d.radius = P.radius;
  d.z0.resize(n);
  for (std::size_t i = 0; i < n; ++i) d.z0[i] = P.initial_position[i][axis];
  d.initial = initial_links;
  return damage_localisation(d, lo, length);
}

DamageLocalisation damage_localisation(const SphereDamage& d, double lo, double length) {
  DamageLocalisation out;
  const std::size_t n = d.radius.size();
  if (n == 0 || d.initial.size() != n || d.intact.size() != n || d.omega.size() != n ||
      d.z0.size() != n || !(length > 0))
    return out;
  const std::vector<double>& intact = d.intact;
  const std::vector<double>& omega = d.omega;
  const std::vector<double>& initial_links = d.initial;
  double diameter = 0;
  for (std::size_t i = 0; i < n; ++i) diameter += 2 * d.radius[i];
  diameter /= double(n);
  out.band_thickness = std::min(length, 2 * diameter);
  out.uniform_share = out.band_thickness / length;

  // broken link ends per sphere, at the spheres' initial coordinate along the axis, sorted
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  auto z = [&](std::size_t i) { return d.z0[i] - lo; };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return z(a) < z(b); });
  std::vector<double> broken(n);
  double total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    broken[i] = std::max(0.0, initial_links[i] - intact[i]);
    total += broken[i];
  }
  out.broken_links = 0.5 * total;

  constexpr int kBands = 10;
  out.broken_profile.assign(kBands, 0.0);
  out.damage_profile.assign(kBands, 0.0);
  std::vector<double> count(kBands, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const int b = std::clamp(static_cast<int>(z(i) / length * kBands), 0, kBands - 1);
    out.broken_profile[b] += 0.5 * broken[i];
    out.damage_profile[b] += initial_links[i] > 0 ? (broken[i] + omega[i]) / initial_links[i] : 0.0;
    count[b] += 1;
  }
  for (int b = 0; b < kBands; ++b)
    out.damage_profile[b] = count[b] > 0 ? out.damage_profile[b] / count[b] : 0.0;
  if (total <= 0) return out;

  // the band [z_j, z_j + thickness) with the most broken link ends, over every sphere j as its
  // low edge (two pointers over the sorted coordinates; the first best band wins)
  double in_band = 0, best = -1;
  std::size_t hi = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const double z0 = z(order[j]);
    while (hi < n && z(order[hi]) < z0 + out.band_thickness) in_band += broken[order[hi++]];
    if (in_band > best) {
      best = in_band;
      out.band_low = z0;
    }
    in_band -= broken[order[j]];
  }
  out.share = best / total;
  return out;
}

double median_of(const std::vector<double>& v, std::size_t first, std::size_t last) {
  last = std::min(last, v.size());
  if (first >= last) return 0;
  std::vector<double> w(v.begin() + static_cast<std::ptrdiff_t>(first),
                        v.begin() + static_cast<std::ptrdiff_t>(last));
  std::sort(w.begin(), w.end());
  const std::size_t m = w.size() / 2;
  return w.size() % 2 ? w[m] : 0.5 * (w[m - 1] + w[m]);
}

}  // namespace satdem
