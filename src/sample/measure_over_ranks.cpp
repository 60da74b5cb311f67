#include "sample/measure_over_ranks.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <span>

#include "core/error.hpp"
#include "core/exact_sum.hpp"
#include "neighbor/pair_search.hpp"
#include "parallel/message.hpp"
#include "sample/interaction_radius.hpp"

namespace satdem::sample {

namespace {

using parallel::Comm;
using parallel::Reader;
using parallel::Writer;

/// The pairs of held spheres within factor (R_a + R_b) that this rank counts (the owner of the
/// sphere of smaller index counts a pair), as (smaller-index entry, larger-index entry).
std::vector<std::array<std::size_t, 2>> counted_pairs(const HeldSpheres& s, double factor) {
  std::vector<std::array<std::size_t, 2>> out;
  if (s.x.empty()) return out;
  for (const auto& [p, q] : neighbor::find_pairs(s.x, s.r, factor, 0.0)) {
    auto a = static_cast<std::size_t>(p), b = static_cast<std::size_t>(q);
    if (s.id[b] < s.id[a]) std::swap(a, b);
    if (a < s.owned) out.push_back({a, b});
  }
  return out;
}

/// The smallest value among every rank's `values` (sorted, >= 0) at or below which at least
/// `rank[m]` of them lie, for each m: a bisection of the doubles' bit patterns (monotone for
/// values >= 0), one reduction of counts per bit for all of them.
std::vector<double> select_over_ranks(const std::vector<double>& values,
                                      const std::vector<std::int64_t>& rank, const Comm& comm) {
  const std::size_t m = rank.size();
  std::vector<std::uint64_t> lo(m, 0),
      hi(m, std::bit_cast<std::uint64_t>(std::numeric_limits<double>::infinity()));
  for (;;) {
    bool open = false;
    std::vector<std::int64_t> count(m, 0);
    std::vector<std::uint64_t> mid(m);
    for (std::size_t k = 0; k < m; ++k) {
      mid[k] = lo[k] + (hi[k] - lo[k]) / 2;
      open = open || lo[k] < hi[k];
      const double t = std::bit_cast<double>(mid[k]);
      count[k] = std::upper_bound(values.begin(), values.end(), t) - values.begin();
    }
    if (!open) break;  // the same on every rank: lo and hi move by the global counts
    comm.sum(std::span<std::int64_t>(count));
    for (std::size_t k = 0; k < m; ++k) {
      if (lo[k] >= hi[k]) continue;
      if (count[k] >= rank[k])
        hi[k] = mid[k];
      else
        lo[k] = mid[k] + 1;
    }
  }
  std::vector<double> out(m);
  for (std::size_t k = 0; k < m; ++k) out[k] = std::bit_cast<double>(lo[k]);
  return out;
}

}  // namespace

double interaction_radius_over_ranks(HeldSpheres& s,
                                     const std::function<void(double)>& ghosts_within, double r_max,
                                     double target, const Comm& comm) {
  const double wanted = links_wanted(target, double(comm.sum(static_cast<std::int64_t>(s.owned))));
  if (wanted < 1) return 1;
  const auto k = static_cast<std::int64_t>(wanted);
  std::vector<double> ratios;
  for (double factor = 1.6;; factor *= 1.25) {
    ghosts_within(2 * factor * r_max);
    const auto pairs = counted_pairs(s, factor);
    if (comm.sum(static_cast<std::int64_t>(pairs.size())) > k || factor > 1e6) {
      ratios.reserve(pairs.size());
      for (const auto& [a, b] : pairs)
        ratios.push_back((s.x[a] - s.x[b]).norm() / (s.r[a] + s.r[b]));
      if (comm.sum(static_cast<std::int64_t>(pairs.size())) <= k)  // only for absurdly sparse sets
        throw InputError(fmt::format("sample.links_per_sphere = {} cannot be reached", target));
      break;
    }
  }
  std::sort(ratios.begin(), ratios.end());
  // find_interaction_radius: the K-th smallest (below) and the (K+1)-th (above)
  const std::vector<double> v = select_over_ranks(ratios, {k, k + 1}, comm);
  return std::max(1.0, 0.5 * (v[0] + v[1]));
}

namespace {

void sum_counts(Histogram& h, const Comm& comm) { comm.sum(std::span<std::int64_t>(h.counts)); }

/// The largest gap between the distribution of every rank's values in [0, 1] and the uniform one
/// (statistics.cpp's polar_ks_distance): the values are sorted over the ranks (rank q takes those
/// in [q / P, (q + 1) / P)), each knows the place of its first one, and the gaps' maximum is
/// taken over the ranks. Ties do not matter: the gap over a run of equal values is the same
/// whatever their order.
double ks_distance_over_ranks(const std::vector<double>& values, const Comm& comm) {
  const auto ranks = static_cast<std::size_t>(comm.size());
  std::vector<double> mine;
  if (ranks == 1) {
    mine = values;
  } else {
    std::vector<std::vector<std::byte>> out(ranks);
    for (const double c : values) {
      const auto q = std::min(ranks - 1, static_cast<std::size_t>(c * double(ranks)));
      Writer(out[q]).put(c);
    }
    for (const auto& message : comm.exchange_bytes(out)) {
      Reader rd(message);
      while (!rd.done()) mine.push_back(rd.get<double>());
    }
  }
  std::sort(mine.begin(), mine.end());
  const std::vector<double> counts = comm.all_gather(std::vector<double>{double(mine.size())});
  double before = 0, total = 0;
  for (std::size_t q = 0; q < counts.size(); ++q) {
    if (q < static_cast<std::size_t>(comm.rank())) before += counts[q];
    total += counts[q];
  }
  double gap = 0;
  for (std::size_t k = 0; k < mine.size(); ++k) {
    const double place = before + double(k);
    const double below = place / total, above = (place + 1) / total;
    gap = std::max({gap, above - mine[k], mine[k] - below});
  }
  return comm.max(gap);
}

}  // namespace

SampleStatistics statistics_over_ranks(const HeldSpheres& s, const Vec3& box,
                                       double interaction_radius, int bins, const Comm& comm) {
  SampleStatistics st;
  const std::size_t n = s.owned;
  st.spheres = static_cast<Index>(comm.sum(static_cast<std::int64_t>(n)));
  st.box_size = box;
  st.box_volume = box.prod();
  st.interaction_radius = interaction_radius;
  double r_min = std::numeric_limits<double>::infinity(), r_max = 0;
  std::array<ExactSum, 2> sums;  // sphere volume, radii
  for (std::size_t i = 0; i < n; ++i) {
    const double r = s.r[i];
    r_min = std::min(r_min, r);
    r_max = std::max(r_max, r);
    sums[0].add(4.0 / 3.0 * kPi * r * r * r);
    sums[1].add(r);
  }
  comm.sum(std::span<ExactSum>(sums));
  st.r_min = st.spheres > 0 ? comm.min(r_min) : 0;
  st.r_max = st.spheres > 0 ? comm.max(r_max) : 0;
  st.sphere_volume = sums[0].value();
  st.r_mean = st.spheres > 0 ? sums[1].value() / double(st.spheres) : 0;
  st.compacity = st.box_volume > 0 ? st.sphere_volume / st.box_volume : 0;

  st.diameters = make_histogram(2 * st.r_min, 2 * st.r_max, bins);
  for (std::size_t i = 0; i < n; ++i) add(st.diameters, 2 * s.r[i]);
  sum_counts(st.diameters, comm);

  // the links of eq. 2, each counted by the owner of its sphere of smaller index; the degree of
  // each owned sphere over all of its links
  std::vector<int> degree(n, 0);
  std::vector<std::array<std::size_t, 2>> links;
  if (!s.x.empty())
    for (const auto& [p, q] : neighbor::find_pairs(s.x, s.r, interaction_radius, 0.0)) {
      auto a = static_cast<std::size_t>(p), b = static_cast<std::size_t>(q);
      if (a < n) ++degree[a];
      if (b < n) ++degree[b];
      if (s.id[b] < s.id[a]) std::swap(a, b);
      if (a < n) links.push_back({a, b});
    }
  st.links = comm.sum(static_cast<std::int64_t>(links.size()));
  st.links_per_sphere = st.spheres > 0 ? 2.0 * double(st.links) / double(st.spheres) : 0;
  int max_degree = 0;
  for (const int d : degree) max_degree = std::max(max_degree, d);
  max_degree = static_cast<int>(comm.max(double(max_degree)));
  st.coordination.assign(static_cast<std::size_t>(max_degree) + 1, 0);
  for (const int d : degree) ++st.coordination[static_cast<std::size_t>(d)];
  comm.sum(std::span<std::int64_t>(st.coordination));

  st.polar_deg = make_histogram(0, 90, bins);
  st.azimuth_deg = make_histogram(0, 180, bins);
  std::vector<double> abs_cos;
  abs_cos.reserve(links.size());
  std::array<ExactSum, 9> fabric;
  std::int64_t directions = 0;
  for (const auto& [a, b] : links) {
    const Vec3 e = s.x[b] - s.x[a];  // from the smaller index to the larger, as compute_statistics
    if (!(e.norm() > 0)) continue;
    const Vec3 d = e.normalized();
    ++directions;
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) fabric[std::size_t(3 * p + q)].add(d[p] * d[q]);
    abs_cos.push_back(std::min(1.0, std::abs(d.z())));
    add(st.polar_deg, polar_deg_of(d));
    add(st.azimuth_deg, azimuth_deg_of(d));
  }
  sum_counts(st.polar_deg, comm);
  sum_counts(st.azimuth_deg, comm);
  const double total = double(comm.sum(directions));
  st.polar_deg.expected = expected_polar_counts(st.polar_deg, total);
  st.azimuth_deg.expected.assign(static_cast<std::size_t>(bins), total / bins);
  st.polar_ks_distance = ks_distance_over_ranks(abs_cos, comm);
  comm.sum(std::span<ExactSum>(fabric));
  for (int p = 0; p < 3; ++p)
    for (int q = 0; q < 3; ++q)
      st.fabric(p, q) = total > 0 ? fabric[std::size_t(3 * p + q)].value() / total : 0.0;
  st.anisotropy = anisotropy_of(st.fabric);
  st.anisotropy_random_level = total > 0 ? 1 / std::sqrt(total) : 0;
  st.fabric_eigenvalues = Eigen::SelfAdjointEigenSolver<Mat3>(st.fabric).eigenvalues();

  // touching pairs (within R_a + R_b: among the links, I_r >= 1) and the largest overlap
  std::int64_t contacts = 0;
  double worst = 0;
  for (const auto& [a, b] : links) {
    if (!neighbor::within_cutoff(s.x[a], s.x[b], s.r[a], s.r[b], 1.0, 0.0)) continue;
    ++contacts;
    const double delta = s.r[a] + s.r[b] - (s.x[a] - s.x[b]).norm();
    worst = std::max(worst, delta / std::min(s.r[a], s.r[b]));
  }
  st.contacts = comm.sum(contacts);
  st.max_overlap = comm.max(worst);
  return st;
}

}  // namespace satdem::sample
