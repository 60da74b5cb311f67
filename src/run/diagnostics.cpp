#include "run/diagnostics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <utility>

#include "core/exact_sum.hpp"
#include "parallel/message.hpp"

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
  return damage_localisation_over_ranks(d, lo, length, parallel::Comm::single());
}

namespace {
bool consistent(const SphereDamage& d) {
  const std::size_t n = d.radius.size();
  return d.initial.size() == n && d.intact.size() == n && d.omega.size() == n && d.z0.size() == n;
}
}  // namespace

DamageLocalisation damage_localisation_over_ranks(const SphereDamage& d, double lo, double length,
                                                  const parallel::Comm& comm) {
  DamageLocalisation out;
  const bool fits = consistent(d);
  const std::size_t n_here = fits ? d.radius.size() : 0;
  const auto spheres = comm.sum(static_cast<std::int64_t>(n_here));
  if (spheres == 0 || comm.min(fits ? 1.0 : 0.0) < 1 || !(length > 0)) return out;
  // the sums as exact sums: the same bits however the spheres are spread over the ranks (the
  // broken link ends are whole numbers, whose double sums are exact anyway)
  constexpr int kBands = 10;
  enum : std::size_t { kDiameter, kBroken, kProfiles };
  std::vector<ExactSum> sums(kProfiles + 3 * kBands);  // then broken, damage, count per band
  const auto z = [&](std::size_t i) { return d.z0[i] - lo; };
  std::vector<double> broken(n_here);
  for (std::size_t i = 0; i < n_here; ++i) {
    broken[i] = std::max(0.0, d.initial[i] - d.intact[i]);
    sums[kDiameter].add(2 * d.radius[i]);
    sums[kBroken].add(broken[i]);
    const auto b = static_cast<std::size_t>(
        std::clamp(static_cast<int>(z(i) / length * kBands), 0, kBands - 1));
    sums[kProfiles + b].add(0.5 * broken[i]);
    sums[kProfiles + kBands + b].add(d.initial[i] > 0 ? (broken[i] + d.omega[i]) / d.initial[i]
                                                      : 0.0);
    sums[kProfiles + 2 * kBands + b].add(1.0);
  }
  comm.sum(std::span<ExactSum>(sums));
  const double diameter = sums[kDiameter].value() / double(spheres);
  out.band_thickness = std::min(length, 2 * diameter);
  out.uniform_share = out.band_thickness / length;
  const double total = sums[kBroken].value();
  out.broken_links = 0.5 * total;
  out.broken_profile.assign(kBands, 0.0);
  out.damage_profile.assign(kBands, 0.0);
  for (std::size_t b = 0; b < kBands; ++b) {
    out.broken_profile[b] = sums[kProfiles + b].value();
    const double count = sums[kProfiles + 2 * kBands + b].value();
    out.damage_profile[b] = count > 0 ? sums[kProfiles + kBands + b].value() / count : 0.0;
  }
  if (total <= 0) return out;

  // The band [a, a + thickness) with the most broken link ends, a running over every sphere's
  // coordinate; the lowest such a wins. Ranks take slabs of equal width along the axis: each
  // sphere goes to its slab's rank as a candidate a, and each sphere with broken links, as a
  // term, to every rank whose slab holds a candidate whose band reaches it (a in
  // (z - thickness, z]). The band sums are sums of whole numbers, exact in any order.
  const double t = out.band_thickness;
  const auto ranks = static_cast<std::size_t>(comm.size());
  const auto slab_of = [&](double x) {
    return static_cast<std::size_t>(
        std::clamp(std::floor(x / length * double(ranks)), 0.0, double(ranks - 1)));
  };
  std::vector<double> candidates;
  std::vector<std::pair<double, double>> terms;  // (z, broken)
  if (ranks == 1) {
    for (std::size_t i = 0; i < n_here; ++i) {
      candidates.push_back(z(i));
      if (broken[i] > 0) terms.emplace_back(z(i), broken[i]);
    }
  } else {
    std::vector<std::vector<std::byte>> msg(ranks);
    for (std::size_t i = 0; i < n_here; ++i) {
      const double zi = z(i);
      const std::size_t q = slab_of(zi);
      parallel::Writer(msg[q]).put(0.0);  // a candidate (0), or a term (its broken ends)
      parallel::Writer(msg[q]).put(zi);
      if (broken[i] > 0)
        for (std::size_t p = slab_of(zi - t); p <= q; ++p) {
          parallel::Writer(msg[p]).put(broken[i]);
          parallel::Writer(msg[p]).put(zi);
        }
    }
    broken = {};
    for (const auto& m : comm.exchange_bytes(std::move(msg))) {
      parallel::Reader rd(m);
      while (!rd.done()) {
        const double tag = rd.get<double>();
        const double zi = rd.get<double>();
        if (tag > 0)
          terms.emplace_back(zi, tag);
        else
          candidates.push_back(zi);
      }
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::sort(terms.begin(), terms.end());
  double best = -1, best_low = std::numeric_limits<double>::infinity();
  std::size_t first = 0, last = 0;  // the terms in [a, a + t)
  double in_band = 0;
  for (const double a : candidates) {
    while (last < terms.size() && terms[last].first < a + t) in_band += terms[last++].second;
    while (first < last && terms[first].first < a) in_band -= terms[first++].second;
    if (in_band > best) best = in_band, best_low = a;
  }
  const double global_best = comm.max(best);
  out.band_low = comm.min(best == global_best ? best_low : std::numeric_limits<double>::infinity());
  out.share = global_best / total;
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
