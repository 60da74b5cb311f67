#include "sample/statistics.hpp"

#include "core/exact_sum.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "neighbor/pair_search.hpp"
#include "sample/interaction_radius.hpp"

namespace satdem::sample {

namespace {

// The sums are exact (ExactSum): the same bits however the terms are ordered or spread over
// ranks, so statistics_over_ranks() gives this file's values to the bit (2026-12-21; they were
// sums in index order before, within 1e-11 of these).
Mat3 fabric_of(const std::vector<Vec3>& n) {
  std::array<ExactSum, 9> f;
  for (const Vec3& d : n)
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) f[std::size_t(3 * p + q)].add(d[p] * d[q]);
  Mat3 out = Mat3::Zero();
  for (int p = 0; p < 3; ++p)
    for (int q = 0; q < 3; ++q)
      out(p, q) = n.empty() ? 0.0 : f[std::size_t(3 * p + q)].value() / double(n.size());
  return out;
}

constexpr double kDeg = 180.0 / kPi;

}  // namespace

Histogram make_histogram(double lo, double hi, int bins) {
  Histogram h;
  if (!(hi > lo)) hi = lo + 1e-12 * std::max(1.0, std::abs(lo));  // a single value: one thin bin
  for (int b = 0; b <= bins; ++b) h.edges.push_back(lo + (hi - lo) * b / bins);
  h.edges.back() = hi;
  h.counts.assign(bins, 0);
  return h;
}

void add(Histogram& h, double v) {
  const int bins = static_cast<int>(h.counts.size());
  const double t = (v - h.edges.front()) / (h.edges.back() - h.edges.front());
  ++h.counts[std::clamp(static_cast<int>(std::floor(t * bins)), 0, bins - 1)];
}

double anisotropy_of(const Mat3& f) {
  if (f.trace() == 0) return 0;
  return std::sqrt(1.5) * (f - Mat3::Identity() / 3).norm();
}

double polar_deg_of(const Vec3& d) { return std::acos(std::min(1.0, std::abs(d.z()))) * kDeg; }

double azimuth_deg_of(const Vec3& d) {
  // A link and its reverse are the same: fold the azimuth onto [0, 180).
  double phi = std::atan2(d.y(), d.x()) * kDeg;
  if (phi < 0) phi += 180;
  if (phi >= 180) phi -= 180;
  return phi;
}

std::vector<double> expected_polar_counts(const Histogram& polar_deg, double links) {
  std::vector<double> e;
  for (std::size_t b = 0; b + 1 < polar_deg.edges.size(); ++b)
    e.push_back(links *
                (std::cos(polar_deg.edges[b] / kDeg) - std::cos(polar_deg.edges[b + 1] / kDeg)));
  return e;
}

double fabric_anisotropy(const std::vector<Vec3>& directions) {
  std::vector<Vec3> n;
  n.reserve(directions.size());
  for (const Vec3& d : directions)
    if (d.norm() > 0) n.push_back(d.normalized());
  return anisotropy_of(fabric_of(n));
}

SampleStatistics compute_statistics(const Sample& s, int bins) {
  if (bins < 1) throw std::invalid_argument("compute_statistics: bins must be >= 1");
  SampleStatistics st;
  const Index n = s.size();
  st.spheres = n;
  st.box_size = s.box_size();
  st.box_volume = st.box_size.prod();
  st.interaction_radius = s.interaction_radius;
  if (n > 0) {
    st.r_min = *std::min_element(s.radii.begin(), s.radii.end());
    st.r_max = *std::max_element(s.radii.begin(), s.radii.end());
  }
  ExactSum volume, r_sum;  // exact, as fabric_of()'s
  for (const double r : s.radii) {
    volume.add(4.0 / 3.0 * kPi * r * r * r);
    r_sum.add(r);
  }
  st.sphere_volume = volume.value();
  st.r_mean = n > 0 ? r_sum.value() / double(n) : 0;
  st.compacity = st.box_volume > 0 ? st.sphere_volume / st.box_volume : 0;

  st.diameters = make_histogram(2 * st.r_min, 2 * st.r_max, bins);
  for (const double r : s.radii) add(st.diameters, 2 * r);

  // Links of eq. 2 and their directions.
  const auto links = find_link_pairs(s, s.interaction_radius);
  st.links = static_cast<std::int64_t>(links.size());
  st.links_per_sphere = n > 0 ? 2.0 * st.links / n : 0;
  std::vector<int> degree(n, 0);
  std::vector<Vec3> dirs;
  dirs.reserve(links.size());
  for (const auto& [a, b] : links) {
    ++degree[a];
    ++degree[b];
    const Vec3 d = s.centers[b] - s.centers[a];
    if (d.norm() > 0) dirs.push_back(d.normalized());
  }
  const int max_degree = n > 0 ? *std::max_element(degree.begin(), degree.end()) : 0;
  st.coordination.assign(max_degree + 1, 0);
  for (const int k : degree) ++st.coordination[k];

  st.polar_deg = make_histogram(0, 90, bins);
  st.azimuth_deg = make_histogram(0, 180, bins);
  std::vector<double> abs_cos;
  abs_cos.reserve(dirs.size());
  for (const Vec3& d : dirs) {
    abs_cos.push_back(std::min(1.0, std::abs(d.z())));
    add(st.polar_deg, polar_deg_of(d));
    add(st.azimuth_deg, azimuth_deg_of(d));
  }
  const double total = double(dirs.size());
  st.polar_deg.expected = expected_polar_counts(st.polar_deg, total);
  st.azimuth_deg.expected.assign(static_cast<std::size_t>(bins), total / bins);
  // |cos| is uniform on [0, 1] for isotropic directions.
  std::sort(abs_cos.begin(), abs_cos.end());
  for (std::size_t k = 0; k < abs_cos.size(); ++k) {
    const double below = double(k) / total, above = double(k + 1) / total;
    st.polar_ks_distance = std::max({st.polar_ks_distance, above - abs_cos[k], abs_cos[k] - below});
  }

  st.fabric = fabric_of(dirs);
  st.anisotropy = anisotropy_of(st.fabric);
  st.anisotropy_random_level = dirs.empty() ? 0 : 1 / std::sqrt(total);
  st.fabric_eigenvalues = Eigen::SelfAdjointEigenSolver<Mat3>(st.fabric).eigenvalues();

  // Touching pairs and the largest overlap.
  for (const auto& [a, b] : neighbor::find_pairs(s.centers, s.radii, 1.0, 0.0)) {
    ++st.contacts;
    const double delta = s.radii[a] + s.radii[b] - (s.centers[a] - s.centers[b]).norm();
    st.max_overlap = std::max(st.max_overlap, delta / std::min(s.radii[a], s.radii[b]));
  }
  return st;
}

nlohmann::json to_json(const SampleStatistics& st) {
  auto hist = [](const Histogram& h) {
    nlohmann::json j{{"edges", h.edges}, {"counts", h.counts}};
    if (!h.expected.empty()) j["expected"] = h.expected;
    return j;
  };
  nlohmann::json fabric = nlohmann::json::array();
  for (int a = 0; a < 3; ++a) fabric.push_back({st.fabric(a, 0), st.fabric(a, 1), st.fabric(a, 2)});
  return {
      {"spheres", st.spheres},
      {"compacity", st.compacity},
      {"links_per_sphere", st.links_per_sphere},
      {"anisotropy", st.anisotropy},
      {"interaction_radius", st.interaction_radius},
      {"links", st.links},
      {"contacts", st.contacts},
      {"max_overlap", st.max_overlap},
      {"box_size_m", {st.box_size.x(), st.box_size.y(), st.box_size.z()}},
      {"box_volume_m3", st.box_volume},
      {"sphere_volume_m3", st.sphere_volume},
      {"radius_m", {{"min", st.r_min}, {"max", st.r_max}, {"mean", st.r_mean}}},
      {"coordination", st.coordination},
      {"fabric", fabric},
      {"fabric_eigenvalues",
       {st.fabric_eigenvalues.x(), st.fabric_eigenvalues.y(), st.fabric_eigenvalues.z()}},
      {"anisotropy_random_level", st.anisotropy_random_level},
      {"polar_ks_distance", st.polar_ks_distance},
      {"histograms",
       {{"diameter_m", hist(st.diameters)},
        {"polar_deg", hist(st.polar_deg)},
        {"azimuth_deg", hist(st.azimuth_deg)}}},
  };
}

}  // namespace satdem::sample
