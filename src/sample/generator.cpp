#include "sample/generator.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <utility>

#include "core/error.hpp"
#include "neighbor/pair_search.hpp"
#include "sample/interaction_radius.hpp"
#include "sample/packing_schedule.hpp"

namespace satdem::sample {

namespace {

using namespace packing;  // the schedule and FIRE's settings, shared with the packing by cells

// the loops' settings (packing_schedule.hpp) as this file's index type
constexpr Index kPrefetchAhead = kReadAhead;
constexpr Index kSumChunk = kChunk;
[[maybe_unused]] constexpr Index kParallelMin = kParallelFrom;  // unused without OpenMP

double mean_cubed_radius(double r_min, double r_max) {
  if (r_max <= r_min) return r_min * r_min * r_min;
  return (std::pow(r_max, 4) - std::pow(r_min, 4)) / (4 * (r_max - r_min));
}

// Soft spheres in the box, radii scaled by `scale`, relaxed by FIRE on a Verlet list.
class Relaxer {
 public:
  Relaxer(const Vec3& lo, const Vec3& hi, std::vector<Vec3>& x, const std::vector<double>& r)
      : lo_(lo), hi_(hi), x_(x), r_(r), v_(x.size()), f_(x.size()), balls_(x.size()) {
    r_min_ = *std::min_element(r.begin(), r.end());
    r_max_ = *std::max_element(r.begin(), r.end());
    skin_ = 0.7 * r_min_;  // bench/RESULTS.md, "The generator at 1e6 spheres, read ahead"
  }

  // Relaxes at radius scale `scale` until the largest relative overlap is below `tol`, after
  // `max_iter` iterations, or when it stalls (jammed). Returns {iterations, final overlap}.
  std::pair<long, double> relax(double scale, double tol, long max_iter) {
    scale_ = scale;
    const Index n = static_cast<Index>(x_.size());
    for (Index i = 0; i < n; ++i) balls_[i] = {x_[i], scale * r_[i]};
    std::fill(v_.begin(), v_.end(), Vec3::Zero());
    Fire fire;
    for (long it = 0;; ++it) {
      ensure_neighbors();
      const auto [overlap, power] = compute_forces();
      if (fire.done(it, overlap, tol, max_iter)) return {it, overlap};
      const bool back_off = fire.adapt(power);
      const double dt = fire.dt, alpha = fire.alpha;
      // The half-step back-off, the velocity's kick and the sums of |v|^2 and |f|^2, in one pass
      // (written out: a lambda per sphere was not inlined into the parallel loop).
      const Index nchunk = (n + kSumChunk - 1) / kSumChunk;
      chunk_v2_.assign(nchunk, 0.0);
      chunk_f2_.assign(nchunk, 0.0);
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
      for (Index c = 0; c < nchunk; ++c) {
        double v2 = 0, f2 = 0;
        const Index end = std::min(n, (c + 1) * kSumChunk);
        for (Index i = c * kSumChunk; i < end; ++i) {
          if (back_off) {
            x_[i] -= 0.5 * dt * v_[i];
            v_[i].setZero();
          }
          v_[i] += dt * f_[i];
          v2 += v_[i].squaredNorm();
          f2 += f_[i].squaredNorm();
        }
        chunk_v2_[c] = v2;
        chunk_f2_[c] = f2;
      }
      double vn2 = 0, fn2 = 0;
      for (Index c = 0; c < nchunk; ++c) {
        vn2 += chunk_v2_[c];
        fn2 += chunk_f2_[c];
      }
      const double mix = fn2 > 0 ? alpha * std::sqrt(vn2 / fn2) : 0.0;
      // The mixing, the drift and the largest displacement since the Verlet list was built (a
      // maximum of values >= 0: exact in any order).
      double max_d2 = 0;
#pragma omp parallel for schedule(static) reduction(max : max_d2) if (n >= kParallelMin)
      for (Index i = 0; i < n; ++i) {
        v_[i] = (1 - alpha) * v_[i] + mix * f_[i];
        x_[i] += dt * v_[i];
        balls_[i].x = x_[i];
        max_d2 = std::max(max_d2, (x_[i] - x_built_[i]).squaredNorm());
      }
      max_d2_ = max_d2;
    }
  }

  int rebuilds() const { return rebuilds_; }

 private:
  // Rebuilds the Verlet list when a pair closer than the current cutoff could be missing from it:
  // a pair moves closer by at most twice the largest displacement, and the cutoff grows with
  // the radius scale.
  void ensure_neighbors() {
    if (!adjacency_.start.empty() &&
        2 * std::sqrt(max_d2_) + 2 * r_max_ * (scale_ - scale_built_) <= skin_)
      return;
    adjacency_ = neighbor::find_neighbors(x_, r_, scale_, skin_);
    // padding for the force loop's read-ahead: valid indices, never used as neighbours
    adjacency_.neighbors.resize(adjacency_.neighbors.size() + kPrefetchAhead, 0);
    x_built_ = x_;
    scale_built_ = scale_;
    max_d2_ = 0;
    longest_row_ = 0;
    for (std::size_t i = 0; i + 1 < adjacency_.start.size(); ++i)
      longest_row_ = std::max(longest_row_, adjacency_.start[i + 1] - adjacency_.start[i]);
    ++rebuilds_;
  }

  // Forces of the harmonic overlap energy; returns the largest overlap relative to the smaller
  // scaled radius (pairs) or the scaled radius (faces), and the power f . v (FIRE's test) summed
  // in chunk order. Each sphere gathers its own force, so the result does not depend on
  // scheduling.
  std::pair<double, double> compute_forces() {
    const Index n = static_cast<Index>(x_.size());
    const Index nchunk = (n + kSumChunk - 1) / kSumChunk;
    chunk_power_.assign(nchunk, 0.0);
    chunk_worst_.assign(nchunk, 0.0);
    const Index* nb = adjacency_.neighbors.data();
#pragma omp parallel if (n >= kParallelMin)
    {
      // The touching neighbours of a sphere, found first (without a branch), then their forces:
      // the square roots and divisions of one sphere's contacts overlap in the pipeline, where a
      // branch per neighbour (taken about 6 times in 10, in no order) stalled it.
      std::vector<Touch> touching(static_cast<std::size_t>(longest_row_));
#pragma omp for schedule(static)
      for (Index c = 0; c < nchunk; ++c) {
        double power = 0, chunk_worst = 0;
        const Index end = std::min(n, (c + 1) * kSumChunk);
        for (Index i = c * kSumChunk; i < end; ++i) {
          const Vec3 xi = x_[i];
          const double ri = balls_[i].r;
          Vec3 f = Vec3::Zero();
          double worst = 0;
          Touch* t = touching.data();
          std::size_t count = 0;
          for (Index k = adjacency_.start[i]; k < adjacency_.start[i + 1]; ++k) {
            const Index j = nb[k];
            // the neighbour kPrefetchAhead entries on: its centre and radius are indirect loads
            // the hardware cannot foresee, and at 3e5 spheres and more they come from memory (the
            // same arithmetic: the packings are the same to the bit)
            const auto ahead = static_cast<std::size_t>(nb[k + kPrefetchAhead]);
            __builtin_prefetch(&balls_[ahead]);
            const Ball& bj = balls_[j];
            Touch& tc = t[count];
            tc.d = xi - bj.x;
            tc.rj = bj.r;
            tc.j = j;
            const double contact = ri + bj.r;
            count += static_cast<std::size_t>(!(tc.d.squaredNorm() >= contact * contact));
          }
          for (std::size_t q = 0; q < count; ++q) {
            const Vec3 d = t[q].d;
            const double rj = t[q].rj;
            const Index j = t[q].j;
            const double contact = ri + rj;
            const double dist = std::sqrt(d.squaredNorm());
            const double delta = contact - dist;
            // Coincident centres (probability zero, but possible): push apart along x, by index.
            const Vec3 normal =
                dist > 1e-12 * contact ? Vec3(d / dist) : Vec3(i < j ? -1 : 1, 0, 0);
            f += delta * normal;
            worst = std::max(worst, delta / std::min(ri, rj));
          }
          for (int a = 0; a < 3; ++a) {
            const double below = ri - (xi[a] - lo_[a]);
            const double above = xi[a] + ri - hi_[a];
            if (below > 0) f[a] += below;
            if (above > 0) f[a] -= above;
            worst = std::max(worst, std::max(below, above) / ri);
          }
          f_[i] = f;
          power += f.dot(v_[i]);
          chunk_worst = std::max(chunk_worst, worst);
        }
        chunk_power_[c] = power;
        chunk_worst_[c] = chunk_worst;
      }
    }
    double power = 0, worst = 0;  // the overlaps are >= 0; a maximum is exact in any order
    for (Index c = 0; c < nchunk; ++c) {
      power += chunk_power_[c];
      worst = std::max(worst, chunk_worst_[c]);
    }
    return {worst, power};
  }

  Vec3 lo_, hi_;
  std::vector<Vec3>& x_;
  const std::vector<double>& r_;
  std::vector<Vec3> v_, f_, x_built_;
  // Each sphere's centre and radius at the stage's scale in 32 bytes: the force loop reads a
  // neighbour from one cache line (bench/RESULTS.md, "The generator at 1e6 spheres")
  struct alignas(32) Ball {
    Vec3 x;
    double r;
  };
  std::vector<Ball> balls_;
  struct Touch {  // a neighbour within reach: the centres' difference, its radius and index
    Vec3 d;
    double rj;
    Index j;
  };
  Index longest_row_ = 0;
  std::vector<double> chunk_power_, chunk_worst_, chunk_v2_, chunk_f2_;
  double max_d2_ = 0;  // the largest squared displacement since the list was built
  neighbor::Adjacency adjacency_;
  double r_min_ = 0, r_max_ = 0, skin_ = 0, scale_ = 1, scale_built_ = 1;
  int rebuilds_ = 0;
};

double largest_overlap(const Sample& s) {
  const auto pairs = neighbor::find_pairs(s.centers, s.radii, 1.0, 0.0);
  double worst = 0;
  for (const auto& [a, b] : pairs) {
    const double delta = s.radii[a] + s.radii[b] - (s.centers[a] - s.centers[b]).norm();
    worst = std::max(worst, delta / std::min(s.radii[a], s.radii[b]));
  }
  return worst;
}

}  // namespace

void validate(const PackingSpec& spec, std::string_view where, int ranks) {
  auto fail = [&](std::string_view key, const std::string& what) {
    throw InputError(fmt::format("{}: sample.{} {}", where, key, what));
  };
  for (int a = 0; a < 3; ++a)
    if (!(std::isfinite(spec.size[a]) && spec.size[a] > 0))
      fail("size_m", fmt::format("= [{}, {}, {}]: every edge must be positive and finite [m]",
                                 spec.size[0], spec.size[1], spec.size[2]));
  if (!(std::isfinite(spec.r_min) && spec.r_min > 0))
    fail("r_min_m", fmt::format("= {} must be > 0 and finite [m]", spec.r_min));
  if (!(std::isfinite(spec.r_max) && spec.r_max >= spec.r_min))
    fail("r_max_m", fmt::format("= {} must be >= sample.r_min_m = {} [m]", spec.r_max, spec.r_min));
  for (int a = 0; a < 3; ++a)
    if (!(spec.size[a] > 2 * spec.r_max))
      fail("size_m", fmt::format("= [{}, {}, {}]: every edge must exceed 2 sample.r_max_m = {} [m]",
                                 spec.size[0], spec.size[1], spec.size[2], 2 * spec.r_max));
  if (!(spec.compacity > 0 && spec.compacity <= kMaxCompacity))
    fail("compacity",
         fmt::format("= {} is outside the allowed range (0, {}]", spec.compacity, kMaxCompacity));
  if (!(spec.target_links_per_sphere > 0 && spec.target_links_per_sphere <= kMaxLinksPerSphere))
    fail("links_per_sphere", fmt::format("= {} is outside the allowed range (0, {}]",
                                         spec.target_links_per_sphere, kMaxLinksPerSphere));
  const double volume = spec.size.prod();
  const double estimate =
      spec.compacity * volume / (4.0 / 3.0 * kPi * mean_cubed_radius(spec.r_min, spec.r_max));
  const double limit = kMaxSpheres * std::max(1, ranks);
  if (estimate > limit)
    fail("size_m", fmt::format("gives about {:.3g} spheres with these radii; at most {:.0e} are "
                               "supported{}",
                               estimate, limit,
                               ranks > 1 ? fmt::format(" on {} ranks", ranks) : std::string()));
}

std::uint64_t spread_bits(std::uint64_t v) {
  // Inserts two zero bits between each of the low 21 bits.
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

void sort_along_morton_curve(Sample& s) {
  const Index n = s.size();
  const double extent = s.box_size().maxCoeff();
  const double cells = double(1 << 21);
  const double inv = extent > 0 ? cells / extent : 0.0;
  std::vector<std::pair<std::uint64_t, Index>> keys(n);
  for (Index i = 0; i < n; ++i) {
    std::uint64_t code = 0;
    for (int a = 0; a < 3; ++a) {
      const double q =
          std::clamp(std::floor((s.centers[i][a] - s.box_lo[a]) * inv), 0.0, cells - 1);
      code |= spread_bits(static_cast<std::uint64_t>(q)) << a;
    }
    keys[i] = {code, i};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<Vec3> centers(n);
  std::vector<double> radii(n);
  for (Index k = 0; k < n; ++k) {
    centers[k] = s.centers[keys[k].second];
    radii[k] = s.radii[keys[k].second];
  }
  s.centers = std::move(centers);
  s.radii = std::move(radii);
}

Sample generate_sample(const PackingSpec& spec, GenerationReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  validate(spec, "sample");
  Sample s;
  s.box_lo = Vec3::Zero();
  s.box_hi = spec.size;
  s.seed = spec.seed;

  // 1. Radii until the sphere volume is the target, to within half a sphere.
  std::mt19937_64 rng(spec.seed);
  const double target_volume = spec.compacity * spec.size.prod();
  double volume = 0;
  for (;;) {
    const double r = spec.r_min + (spec.r_max - spec.r_min) * uniform01(rng());
    const double v = 4.0 / 3.0 * kPi * r * r * r;
    if (!s.radii.empty() && volume + 0.5 * v > target_volume) break;
    s.radii.push_back(r);
    volume += v;
  }
  // 2. Centres, each at least its radius from every face.
  const Index n = s.size();
  s.centers.resize(n);
  for (Index i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      s.centers[i][a] = s.radii[i] + (spec.size[a] - 2 * s.radii[i]) * uniform01(rng());
  sort_along_morton_curve(s);  // locality for the relaxation as well

  // 3. Growth in stages, each relaxed.
  Relaxer relaxer(s.box_lo, s.box_hi, s.centers, s.radii);
  const double reached = volume / spec.size.prod();
  const Growth growth = grow_in_stages(reached, [&](double scale, double tol, long max_iter) {
    return relaxer.relax(scale, tol, max_iter);
  });
  check_not_jammed(growth, spec.compacity, reached);

  // 4. Inside the box, then along the Morton curve.
  for (Index i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      s.centers[i][a] =
          std::clamp(s.centers[i][a], s.box_lo[a] + s.radii[i], s.box_hi[a] - s.radii[i]);
  sort_along_morton_curve(s);
  s.interaction_radius = find_interaction_radius(s, spec.target_links_per_sphere);

  if (report) {
    report->spheres = n;
    report->growth_stages = growth.stages;
    report->relaxation_iterations = growth.iterations;
    report->neighbor_rebuilds = relaxer.rebuilds();
    report->max_overlap = largest_overlap(s);
    report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return s;
}

}  // namespace satdem::sample
