#include "sample/packing_over_ranks.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <span>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include "core/error.hpp"
#include "core/exact_sum.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"
#include "neighbor/pair_search.hpp"
#include "parallel/message.hpp"
#include "sample/measure_over_ranks.hpp"
#include "sample/packing_schedule.hpp"
#include "sample/sample_file.hpp"

namespace satdem::sample {

namespace {

using namespace packing;
using parallel::Comm;
using parallel::Reader;
using parallel::Writer;

// the loops' settings (packing_schedule.hpp) as sizes (the sums over chunks are exact here, so
// the chunking does not show)
constexpr std::size_t kRankChunk = kChunk;
constexpr std::size_t kRankReadAhead = kReadAhead;
[[maybe_unused]] constexpr std::size_t kRankParallelFrom = kParallelFrom;  // unused without OpenMP

/// SplitMix64's finaliser (Steele, Lea and Flood 2014): a bijection of 64-bit words whose
/// outputs for consecutive inputs are unrelated, to seed each cell's generator.
std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

using Cell = std::array<int, 3>;

/// The grid of cells and how its cells are dealt to the ranks: contiguous runs of the cells'
/// Morton order, as equal in count as the cells allow.
class CellDeal {
 public:
  CellDeal(const PackingSpec& spec, int ranks, int rank)
      : CellDeal(packing_cells(spec), Vec3::Zero(), spec.size, ranks, rank) {}
  /// `dims` cells over the box from `origin` of edges `size`.
  CellDeal(const std::array<int, 3>& dims, const Vec3& origin, const Vec3& size, int ranks,
           int rank)
      : dims_(dims), origin_(origin) {
    for (int a = 0; a < 3; ++a) edge_[a] = size[a] / dims_[a];
    const std::size_t count = std::size_t(dims_[0]) * dims_[1] * dims_[2];
    std::vector<std::uint64_t> codes;
    codes.reserve(count);
    for (int z = 0; z < dims_[2]; ++z)
      for (int y = 0; y < dims_[1]; ++y)
        for (int x = 0; x < dims_[0]; ++x) codes.push_back(code({x, y, z}));
    std::sort(codes.begin(), codes.end());
    first_code_.resize(static_cast<std::size_t>(ranks) + 1, UINT64_MAX);
    const auto start = [&](int q) {
      // count < 2^41 (5e7 spheres per rank) and q < 2^20: no overflow
      return count * static_cast<std::size_t>(q) / static_cast<std::size_t>(ranks);
    };
    for (int q = 0; q < ranks; ++q)
      if (start(q) < count) first_code_[static_cast<std::size_t>(q)] = codes[start(q)];
    for (std::size_t k = start(rank); k < start(rank + 1); ++k) mine_.push_back(decode(codes[k]));
  }

  const std::array<int, 3>& dims() const { return dims_; }
  const Vec3& edge() const { return edge_; }
  /// This rank's cells, in Morton order.
  const std::vector<Cell>& mine() const { return mine_; }

  Cell cell_of(const Vec3& x) const {
    Cell c;
    for (int a = 0; a < 3; ++a)
      c[a] = static_cast<int>(
          std::clamp(std::floor((x[a] - origin_[a]) / edge_[a]), 0.0, double(dims_[a] - 1)));
    return c;
  }
  std::size_t linear(const Cell& c) const {
    return (std::size_t(c[2]) * dims_[1] + std::size_t(c[1])) * dims_[0] + std::size_t(c[0]);
  }
  static std::uint64_t code(const Cell& c) {
    return spread_bits(std::uint64_t(c[0])) | spread_bits(std::uint64_t(c[1])) << 1 |
           spread_bits(std::uint64_t(c[2])) << 2;
  }
  /// The rank dealt cell c: the last whose first code is not above c's (a rank dealt no cell
  /// shares its first code with the next one).
  int owner(const Cell& c) const {
    const auto end = first_code_.end() - 1;
    return static_cast<int>(std::upper_bound(first_code_.begin(), end, code(c)) -
                            first_code_.begin()) -
           1;
  }
  /// The cells within `reach` cells of c on every axis (clipped to the grid).
  template <class F>
  void for_each_near(const Cell& c, int reach, F&& f) const {
    for (int z = std::max(0, c[2] - reach); z <= std::min(dims_[2] - 1, c[2] + reach); ++z)
      for (int y = std::max(0, c[1] - reach); y <= std::min(dims_[1] - 1, c[1] + reach); ++y)
        for (int x = std::max(0, c[0] - reach); x <= std::min(dims_[0] - 1, c[0] + reach); ++x)
          f(Cell{x, y, z});
  }

 private:
  static Cell decode(std::uint64_t m) {
    Cell c{0, 0, 0};
    for (int b = 0; b < 21; ++b)
      for (int a = 0; a < 3; ++a) c[a] |= int((m >> (3 * b + a)) & 1u) << b;
    return c;
  }
  std::array<int, 3> dims_;
  Vec3 origin_ = Vec3::Zero();  ///< the box's low corner (the packing's is 0: x - 0 is x)
  Vec3 edge_ = Vec3::Ones();
  std::vector<std::uint64_t> first_code_;  ///< per rank, then UINT64_MAX
  std::vector<Cell> mine_;
};

/// A rank's spheres (HeldSpheres: the owned ones first, then its ghosts, in the order of their
/// senders; the index is the creation order) with their FIRE velocities.
struct Spheres : HeldSpheres {
  std::vector<Vec3> v;  ///< owned only
};

/// Which of a rank's spheres its neighbours hold as ghosts, and where its ghosts sit.
struct Halo {
  std::vector<std::vector<std::size_t>> send;  ///< per rank, owned entries
  std::vector<std::size_t> begin, count;       ///< per rank, the ghost entries it sends
};

/// Each owned sphere to the rank of the cell it is in (its velocity with it); the ghosts are
/// dropped. Arrivals follow the kept spheres, in the order of their senders.
void migrate(Spheres& s, const CellDeal& deal, const Comm& comm) {
  s.drop_ghosts();
  if (comm.size() == 1) return;
  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(comm.size()));
  std::size_t kept = 0;
  for (std::size_t k = 0; k < s.owned; ++k) {
    const int q = deal.owner(deal.cell_of(s.x[k]));
    if (q == comm.rank()) {
      s.id[kept] = s.id[k];
      s.x[kept] = s.x[k];
      s.r[kept] = s.r[k];
      s.v[kept] = s.v[k];
      ++kept;
      continue;
    }
    Writer w(out[static_cast<std::size_t>(q)]);
    w.put(s.id[k]);
    w.put_vec(s.x[k]);
    w.put_vec(s.v[k]);
    w.put(s.r[k]);
  }
  s.id.resize(kept);
  s.x.resize(kept);
  s.r.resize(kept);
  s.v.resize(kept);
  for (auto& message : comm.exchange_bytes(out)) {
    Reader rd(message);
    while (!rd.done()) {
      s.id.push_back(rd.get<std::uint64_t>());
      s.x.push_back(rd.get_vec());
      s.v.push_back(rd.get_vec());
      s.r.push_back(rd.get<double>());
    }
  }
  s.owned = s.id.size();
}

/// The ghosts: every other rank's spheres in the cells within `reach` cells of this rank's
/// spheres' cells (call after migrate()).
Halo gather_ghosts(Spheres& s, const CellDeal& deal, int reach, const Comm& comm) {
  s.drop_ghosts();
  const auto ranks = static_cast<std::size_t>(comm.size());
  Halo h;
  h.send.resize(ranks);
  h.begin.assign(ranks, s.owned);
  h.count.assign(ranks, 0);
  if (ranks == 1) return h;
  std::unordered_map<std::size_t, std::vector<int>> near_of_cell;
  std::vector<std::vector<std::byte>> out(ranks);
  for (std::size_t k = 0; k < s.owned; ++k) {
    const Cell c = deal.cell_of(s.x[k]);
    auto [it, fresh] = near_of_cell.try_emplace(deal.linear(c));
    std::vector<int>& near = it->second;
    if (fresh) {
      deal.for_each_near(c, reach, [&](const Cell& n) { near.push_back(deal.owner(n)); });
      std::sort(near.begin(), near.end());
      near.erase(std::unique(near.begin(), near.end()), near.end());
      std::erase(near, comm.rank());
    }
    for (const int q : near) {
      h.send[static_cast<std::size_t>(q)].push_back(k);
      Writer w(out[static_cast<std::size_t>(q)]);
      w.put(s.id[k]);
      w.put_vec(s.x[k]);
      w.put(s.r[k]);
    }
  }
  const auto in = comm.exchange_bytes(out);
  for (std::size_t q = 0; q < ranks; ++q) {
    h.begin[q] = s.id.size();
    Reader rd(in[q]);
    while (!rd.done()) {
      s.id.push_back(rd.get<std::uint64_t>());
      s.x.push_back(rd.get_vec());
      s.r.push_back(rd.get<double>());
    }
    h.count[q] = s.id.size() - h.begin[q];
  }
  return h;
}

/// The ghosts take their owners' positions.
void update_ghosts(Spheres& s, const Halo& h, const Comm& comm) {
  const auto ranks = static_cast<std::size_t>(comm.size());
  if (ranks == 1) return;
  std::vector<std::vector<double>> out(ranks), in(ranks);
  for (std::size_t q = 0; q < ranks; ++q) {
    out[q].reserve(3 * h.send[q].size());
    for (const std::size_t k : h.send[q])
      for (int a = 0; a < 3; ++a) out[q].push_back(s.x[k][a]);
    in[q].resize(3 * h.count[q]);
  }
  comm.exchange(out, in);
  for (std::size_t q = 0; q < ranks; ++q)
    for (std::size_t g = 0; g < h.count[q]; ++g)
      for (int a = 0; a < 3; ++a) s.x[h.begin[q] + g][a] = in[q][3 * g + std::size_t(a)];
}

/// The cells to look through to find every sphere within `distance` of a cell's spheres.
int reach_in_cells(const CellDeal& deal, double distance) {
  return std::max(1, static_cast<int>(std::ceil(distance / deal.edge().minCoeff())));
}

/// The mean sphere volume of radii uniform in [r_min, r_max]: (4/3) pi E[r^3].
double mean_sphere_volume(double r_min, double r_max) {
  const double r3 = r_max > r_min
                        ? (std::pow(r_max, 4) - std::pow(r_min, 4)) / (4 * (r_max - r_min))
                        : r_min * r_min * r_min;
  return 4.0 / 3.0 * kPi * r3;
}

/// A cell's spheres as drawn (before the relaxation).
struct CellDraw {
  std::vector<double> radii;
  std::vector<Vec3> centers;
};

/// The random sequence of cell c: its count, then its radii, then its centres.
std::mt19937_64 cell_stream(std::uint64_t seed, std::size_t cell) {
  return std::mt19937_64(mix64(seed ^ mix64(cell)));
}

/// A cell's count: the expected spheres of its volume, rounded up with the probability of the
/// fraction (the first draw of its sequence).
std::size_t cell_count(std::mt19937_64& rng, double expected) {
  const double whole = std::floor(expected);
  return static_cast<std::size_t>(whole) + (uniform01(rng()) < expected - whole ? 1 : 0);
}

double radius_draw(std::mt19937_64& rng, const PackingSpec& spec) {
  return spec.r_min + (spec.r_max - spec.r_min) * uniform01(rng());
}

/// A centre uniform in cell c, at least r from the box's faces (a cell is wider than a diameter,
/// so the range is never empty).
Vec3 centre_draw(std::mt19937_64& rng, const PackingSpec& spec, const CellDeal& deal, const Cell& c,
                 double r) {
  Vec3 x;
  for (int a = 0; a < 3; ++a) {
    const double lo = c[a] * deal.edge()[a];
    const double hi = c[a] + 1 == deal.dims()[a] ? spec.size[a] : (c[a] + 1) * deal.edge()[a];
    const double from = std::max(lo, r), to = std::min(hi, spec.size[a] - r);
    x[a] = from + (to - from) * uniform01(rng());
  }
  return x;
}

/// The spheres of this rank's cells (in their Morton order). Each cell draws a count of spheres
/// independent of their sizes (cell_count: a volume target met cell by cell would favour small
/// spheres, the last one's size deciding where a cell stops, a bias of a few per cent in the
/// mean radius with a few spheres per cell), then their radii and centres. The drawn volume
/// misses the target by about the square root of the count of spheres; a correction sequence
/// (its own stream, replayed alike by every rank, each applying what falls in its cells) then
/// adds fresh spheres to cells chosen at random until one more would pass the target by more
/// than half its volume (generate_sample's rule), or removes the last sphere of cells chosen at
/// random (an independent draw: a cell's count does not depend on its sizes) while the volume
/// stays above the target by half the sphere removed. Only the correction's last sphere depends
/// on its size.
std::vector<CellDraw> draw_cells(const PackingSpec& spec, const CellDeal& deal, const Comm& comm) {
  const std::size_t cells = std::size_t(deal.dims()[0]) * deal.dims()[1] * deal.dims()[2];
  const double cell_volume = deal.edge().prod();
  const double expected = spec.compacity * cell_volume / mean_sphere_volume(spec.r_min, spec.r_max);
  std::vector<CellDraw> draws(deal.mine().size());
  ExactSum volume;
  std::unordered_map<std::size_t, std::size_t> slot;  // a cell of this rank: its entry in draws
  for (std::size_t m = 0; m < deal.mine().size(); ++m) {
    const Cell& c = deal.mine()[m];
    slot.emplace(deal.linear(c), m);
    std::mt19937_64 rng = cell_stream(spec.seed, deal.linear(c));
    const std::size_t n = cell_count(rng, expected);
    CellDraw& d = draws[m];
    for (std::size_t k = 0; k < n; ++k) {
      d.radii.push_back(radius_draw(rng, spec));
      volume.add(4.0 / 3.0 * kPi * d.radii.back() * d.radii.back() * d.radii.back());
    }
    for (std::size_t k = 0; k < n; ++k)
      d.centers.push_back(centre_draw(rng, spec, deal, c, d.radii[k]));
  }
  const double target = spec.compacity * spec.size.prod();
  double total = comm.sum(volume).value();
  // the correction, the same on every rank
  std::mt19937_64 fix(mix64(spec.seed ^ 0x636f7272656374ULL));  // "correct"
  const auto cell_at = [&](std::size_t linear) {
    const auto dx = std::size_t(deal.dims()[0]), dy = std::size_t(deal.dims()[1]);
    return Cell{int(linear % dx), int(linear / dx % dy), int(linear / (dx * dy))};
  };
  const auto pick = [&] {
    return std::min(cells - 1, static_cast<std::size_t>(uniform01(fix()) * double(cells)));
  };
  if (total < target) {
    for (;;) {
      const double r = radius_draw(fix, spec);
      const double v = 4.0 / 3.0 * kPi * r * r * r;
      if (total + 0.5 * v > target) break;
      const std::size_t linear = pick();
      const Vec3 x = centre_draw(fix, spec, deal, cell_at(linear), r);
      total += v;
      if (const auto it = slot.find(linear); it != slot.end()) {
        draws[it->second].radii.push_back(r);
        draws[it->second].centers.push_back(x);
      }
    }
  } else {
    std::unordered_map<std::size_t, std::size_t> left;  // cells with spheres removed: how many left
    for (std::size_t tries = 0; tries < 64 * cells + 1024; ++tries) {
      const std::size_t linear = pick();
      auto [it, fresh] = left.try_emplace(linear, 0);
      std::mt19937_64 rng = cell_stream(spec.seed, linear);
      const std::size_t n = cell_count(rng, expected);
      if (fresh) it->second = n;
      if (it->second == 0) continue;
      // the radius of its last sphere still there: its sequence replayed
      double r = 0;
      for (std::size_t k = 0; k < it->second; ++k) r = radius_draw(rng, spec);
      const double v = 4.0 / 3.0 * kPi * r * r * r;
      if (!(total - 0.5 * v >= target)) break;
      total -= v;
      --it->second;
      if (const auto own = slot.find(linear); own != slot.end()) {
        draws[own->second].radii.pop_back();
        draws[own->second].centers.pop_back();
      }
    }
  }
  return draws;
}

/// generator.cpp's Relaxer over the ranks: soft spheres in the box, radii scaled, relaxed by
/// FIRE on Verlet lists whose rows are in the order of the neighbours' indices, FIRE's sums exact
/// over the ranks.
class RelaxerOverRanks {
 public:
  RelaxerOverRanks(const Vec3& hi, Spheres& s, const CellDeal& deal, const Comm& comm, double r_min,
                   double r_max)
      : hi_(hi), s_(s), deal_(deal), comm_(comm), r_max_(r_max), skin_(0.7 * r_min) {}

  std::pair<long, double> relax(double scale, double tol, long max_iter) {
    scale_ = scale;
    refresh_balls(0, s_.x.size());
    std::fill(s_.v.begin(), s_.v.end(), Vec3::Zero());
    Fire fire;
    for (long it = 0;; ++it) {
      ensure_neighbors();
      const auto [overlap, power] = compute_forces();
      if (fire.done(it, overlap, tol, max_iter)) return {it, overlap};
      const bool back_off = fire.adapt(power);
      const double dt = fire.dt, alpha = fire.alpha;
      const std::size_t n = s_.owned;
      const std::size_t chunks = (n + kRankChunk - 1) / kRankChunk;
      std::vector<ExactSum> v2(chunks), f2(chunks);
#pragma omp parallel for schedule(static) if (n >= kRankParallelFrom)
      for (std::size_t c = 0; c < chunks; ++c) {
        const std::size_t end = std::min(n, (c + 1) * kRankChunk);
        for (std::size_t i = c * kRankChunk; i < end; ++i) {
          if (back_off) {
            s_.x[i] -= 0.5 * dt * s_.v[i];
            s_.v[i].setZero();
          }
          s_.v[i] += dt * f_[i];
          v2[c].add(s_.v[i].squaredNorm());
          f2[c].add(f_[i].squaredNorm());
        }
      }
      std::array<ExactSum, 2> norms;
      for (std::size_t c = 0; c < chunks; ++c) norms[0] += v2[c], norms[1] += f2[c];
      comm_.sum(std::span<ExactSum>(norms));
      const double vn2 = norms[0].value(), fn2 = norms[1].value();
      const double mix = fn2 > 0 ? alpha * std::sqrt(vn2 / fn2) : 0.0;
      double max_d2 = 0;
#pragma omp parallel for schedule(static) reduction(max : max_d2) if (n >= kRankParallelFrom)
      for (std::size_t i = 0; i < n; ++i) {
        s_.v[i] = (1 - alpha) * s_.v[i] + mix * f_[i];
        s_.x[i] += dt * s_.v[i];
        balls_[i].x = s_.x[i];
        max_d2 = std::max(max_d2, (s_.x[i] - x_built_[i]).squaredNorm());
      }
      max_d2_ = comm_.max(max_d2);
      update_ghosts(s_, halo_, comm_);
      refresh_balls(s_.owned, s_.x.size());
    }
  }

  int rebuilds() const { return rebuilds_; }

 private:
  // each held sphere's centre and radius at the stage's scale, in 32 bytes (generator.cpp's
  // layout: a neighbour read from one cache line)
  struct alignas(32) Ball {
    Vec3 x;
    double r;
  };
  struct Touch {  // a neighbour within reach: the centres' difference, its radius and entry
    Vec3 d;
    double rj;
    std::size_t j;
  };
  void refresh_balls(std::size_t from, std::size_t to) {
    balls_.resize(s_.x.size());
    for (std::size_t k = from; k < to; ++k) balls_[k] = {s_.x[k], scale_ * s_.r[k]};
  }

  // generator.cpp's rule, on the largest displacement over the ranks: the same decision on all
  void ensure_neighbors() {
    if (built_ && 2 * std::sqrt(max_d2_) + 2 * r_max_ * (scale_ - scale_built_) <= skin_) return;
    migrate(s_, deal_, comm_);
    halo_ = gather_ghosts(s_, deal_, 1, comm_);  // cells of at least 2 r_max + skin
    const std::size_t n = s_.owned;
    start_.assign(n + 1, 0);
    nb_.clear();
    longest_row_ = 0;
    if (!s_.x.empty()) {
      const neighbor::Adjacency a = neighbor::find_neighbors(s_.x, s_.r, scale_, skin_);
      for (std::size_t i = 0; i < n; ++i) {
        const auto b = static_cast<std::size_t>(a.start[i]),
                   e = static_cast<std::size_t>(a.start[i + 1]);
        const std::size_t at = nb_.size();
        nb_.insert(nb_.end(), a.neighbors.begin() + std::ptrdiff_t(b),
                   a.neighbors.begin() + std::ptrdiff_t(e));
        // a sphere's forces are summed in the order of its neighbours' indices, whatever the
        // ranks hold: the same bits on any number of them
        std::sort(nb_.begin() + std::ptrdiff_t(at), nb_.end(),
                  [&](Index p, Index q) { return s_.id[std::size_t(p)] < s_.id[std::size_t(q)]; });
        start_[i + 1] = nb_.size();
        longest_row_ = std::max(longest_row_, start_[i + 1] - start_[i]);
      }
    }
    // padding for the force loop's read-ahead: valid entries, never used as neighbours
    nb_.resize(nb_.size() + kRankReadAhead, 0);
    refresh_balls(0, s_.x.size());
    f_.assign(n, Vec3::Zero());
    x_built_.assign(s_.x.begin(), s_.x.begin() + std::ptrdiff_t(n));
    scale_built_ = scale_;
    max_d2_ = 0;
    built_ = true;
    ++rebuilds_;
  }

  // generator.cpp's forces of the harmonic overlap energy, on the owned spheres; the largest
  // relative overlap and the power over the ranks
  std::pair<double, double> compute_forces() {
    const std::size_t n = s_.owned;
    const std::size_t chunks = (n + kRankChunk - 1) / kRankChunk;
    std::vector<ExactSum> power(chunks);
    std::vector<double> worst_of(chunks, 0.0);
    const Ball* balls = balls_.data();
    const Index* nb = nb_.data();
#pragma omp parallel if (n >= kRankParallelFrom)
    {
      // generator.cpp's two passes: the touching neighbours first (without a branch), then
      // their forces, in row order (the neighbours' index order)
      std::vector<Touch> touching(longest_row_);
#pragma omp for schedule(static)
      for (std::size_t c = 0; c < chunks; ++c) {
        double chunk_worst = 0;
        const std::size_t end = std::min(n, (c + 1) * kRankChunk);
        for (std::size_t i = c * kRankChunk; i < end; ++i) {
          const Vec3 xi = balls[i].x;
          const double ri = balls[i].r;
          Vec3 f = Vec3::Zero();
          double worst = 0;
          std::size_t count = 0;
          for (std::size_t k = start_[i]; k < start_[i + 1]; ++k) {
            const auto j = static_cast<std::size_t>(nb[k]);
            __builtin_prefetch(&balls[static_cast<std::size_t>(nb[k + kRankReadAhead])]);
            Touch& t = touching[count];
            t.d = xi - balls[j].x;
            t.rj = balls[j].r;
            t.j = j;
            const double contact = ri + t.rj;
            count += static_cast<std::size_t>(!(t.d.squaredNorm() >= contact * contact));
          }
          for (std::size_t q = 0; q < count; ++q) {
            const Vec3 d = touching[q].d;
            const double rj = touching[q].rj;
            const double contact = ri + rj;
            const double dist = std::sqrt(d.squaredNorm());
            const double delta = contact - dist;
            const Vec3 normal = dist > 1e-12 * contact
                                    ? Vec3(d / dist)
                                    : Vec3(s_.id[i] < s_.id[touching[q].j] ? -1 : 1, 0, 0);
            f += delta * normal;
            worst = std::max(worst, delta / std::min(ri, rj));
          }
          for (int a = 0; a < 3; ++a) {
            const double below = ri - xi[a];
            const double above = xi[a] + ri - hi_[a];
            if (below > 0) f[a] += below;
            if (above > 0) f[a] -= above;
            worst = std::max(worst, std::max(below, above) / ri);
          }
          f_[i] = f;
          power[c].add(f.dot(s_.v[i]));
          chunk_worst = std::max(chunk_worst, worst);
        }
        worst_of[c] = chunk_worst;
      }
    }
    ExactSum total;
    double worst = 0;  // a maximum of values >= 0: exact in any order
    for (std::size_t c = 0; c < chunks; ++c)
      total += power[c], worst = std::max(worst, worst_of[c]);
    return {comm_.max(worst), comm_.sum(total).value()};
  }

  Vec3 hi_;
  Spheres& s_;
  const CellDeal& deal_;
  const Comm& comm_;
  Halo halo_;
  std::vector<std::size_t> start_;
  std::vector<Index> nb_;
  std::size_t longest_row_ = 0;
  std::vector<Ball> balls_;
  std::vector<Vec3> f_, x_built_;
  double r_max_, skin_, scale_ = 1, scale_built_ = 1, max_d2_ = 0;
  bool built_ = false;
  int rebuilds_ = 0;
};

/// Where a sample's spheres sit and how they were numbered, for finish().
struct SampleFrame {
  Vec3 lo, hi;                ///< the box
  std::uint64_t seed = 0;     ///< the sample's
  std::uint64_t created = 0;  ///< the spheres' indices are below it
  double r_max = 0;           ///< the largest radius
};

/// The spheres `s` owns (each with its index in the sample, every sphere owned once), cut to the
/// cylinder inscribed in the box with options.cylinder (the rest numbered again in order), given
/// their I_r (options.interaction_radius, or found for `target_links_per_sphere`) and measured,
/// as slices of the sample in the order of the indices (collective; `deal` a grid over the box).
CellPacking finish(Spheres& s, const CellDeal& deal, const SampleFrame& f,
                   const CellPackingOptions& options, double target_links_per_sphere,
                   const Comm& comm) {
  s.drop_ghosts();
  if (options.cylinder) {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < s.owned; ++i) {
      if (!in_inscribed_cylinder(s.x[i], f.lo, f.hi)) continue;
      s.id[kept] = s.id[i], s.x[kept] = s.x[i], s.r[kept] = s.r[i], s.v[kept] = s.v[i];
      ++kept;
    }
    s.owned = kept;
    s.drop_ghosts();
    s.v.resize(kept);
  }
  migrate(s, deal, comm);

  // I_r and the statistics, with the ghosts they need.
  const auto ghosts_within = [&](double reach) {
    gather_ghosts(s, deal, reach_in_cells(deal, reach), comm);
  };
  const double interaction_radius =
      options.interaction_radius > 0
          ? options.interaction_radius
          : interaction_radius_over_ranks(s, ghosts_within, f.r_max, target_links_per_sphere, comm);
  // the statistics' reach, the links' (I_r may be 1 with no search for a tiny sample; the search
  // held the ghosts of a wider reach)
  ghosts_within(2 * interaction_radius * f.r_max);
  CellPacking out;
  out.statistics = statistics_over_ranks(s, f.hi - f.lo, interaction_radius, options.bins, comm);

  // The slices: each sphere to the rank of its run of indices, numbered again.
  s.drop_ghosts();
  std::vector<std::pair<std::uint64_t, std::size_t>> order;  // (index, entry)
  std::vector<Vec3> x;
  std::vector<double> r;
  if (comm.size() == 1) {
    x = std::move(s.x);
    r = std::move(s.r);
    for (std::size_t k = 0; k < r.size(); ++k) order.emplace_back(s.id[k], k);
  } else {
    const auto ranks = static_cast<std::size_t>(comm.size());
    std::vector<std::vector<std::byte>> msg(ranks);
    for (std::size_t k = 0; k < s.owned; ++k) {
      // indices below 5e7 per rank times the ranks: the product stays below 2^64 up to 1e5 ranks
      const auto q =
          static_cast<std::size_t>(s.id[k] * ranks / std::max<std::uint64_t>(f.created, 1));
      Writer w(msg[q]);
      w.put(s.id[k]);
      w.put_vec(s.x[k]);
      w.put(s.r[k]);
    }
    s = {};
    for (auto& message : comm.exchange_bytes(msg)) {
      Reader rd(message);
      while (!rd.done()) {
        order.emplace_back(rd.get<std::uint64_t>(), r.size());
        x.push_back(rd.get_vec());
        r.push_back(rd.get<double>());
      }
      message = {};
    }
  }
  std::sort(order.begin(), order.end());
  SampleSlice& slice = out.slice;
  slice.box_lo = f.lo;
  slice.box_hi = f.hi;
  slice.seed = f.seed;
  slice.interaction_radius = interaction_radius;
  slice.centers.reserve(order.size());
  slice.radii.reserve(order.size());
  for (const auto& [id, k] : order) {
    slice.centers.push_back(x[k]);
    slice.radii.push_back(r[k]);
  }
  const std::vector<double> sizes = comm.all_gather(std::vector<double>{double(order.size())});
  for (std::size_t q = 0; q < sizes.size(); ++q) {
    if (q < static_cast<std::size_t>(comm.rank())) slice.first += std::size_t(sizes[q]);
    slice.total += std::size_t(sizes[q]);
  }
  out.report.spheres = static_cast<Index>(slice.total);
  return out;
}

/// A grid for finish() over the box of a sample read from a file: cells of edge at least
/// 2 r_max + 0.7 r_min as in the packing, but no more than some 8 per sphere (a few small spheres
/// in a large box would otherwise ask for a grid too large to list).
std::array<int, 3> grid_for(const Vec3& size, double r_min, double r_max, std::size_t spheres) {
  const double reach = 2 * r_max + 0.7 * r_min;
  std::array<int, 3> dims{1, 1, 1};
  for (int a = 0; a < 3; ++a)
    if (reach > 0 && size[a] > 0)
      dims[a] = static_cast<int>(std::clamp(std::floor(size[a] / reach), 1.0, double(1 << 20)));
  const double cap = 8.0 * double(spheres) + 64;
  while (double(dims[0]) * dims[1] * dims[2] > cap) {
    const auto a =
        static_cast<std::size_t>(std::max_element(dims.begin(), dims.end()) - dims.begin());
    dims[a] = std::max(1, dims[a] / 2);
  }
  return dims;
}

}  // namespace

std::array<int, 3> packing_cells(const PackingSpec& spec) {
  const double reach = 2 * spec.r_max + 0.7 * spec.r_min;  // the relaxation's cut-off and skin
  std::array<int, 3> dims;
  for (int a = 0; a < 3; ++a)
    dims[a] = std::clamp(static_cast<int>(std::floor(spec.size[a] / reach)), 1, 1 << 20);
  return dims;
}

CellPacking generate_by_cells(const PackingSpec& spec, const CellPackingOptions& options,
                              const Comm& comm) {
  const auto t0 = std::chrono::steady_clock::now();
  validate(spec, "sample", comm.size());
  const CellDeal deal(spec, comm.size(), comm.rank());

  // 1. Each cell's spheres from its own random sequence, in the cells' Morton order; then the
  //    correction sequence that every rank replays, adding or removing spheres until the volume
  //    is the target to within half a sphere.
  const std::vector<CellDraw> draws = draw_cells(spec, deal, comm);
  Spheres s;
  for (const CellDraw& d : draws) {
    for (std::size_t k = 0; k < d.radii.size(); ++k) {
      s.r.push_back(d.radii[k]);
      s.x.push_back(d.centers[k]);
    }
  }
  s.owned = s.r.size();
  s.v.assign(s.owned, Vec3::Zero());
  ExactSum drawn_volume;
  for (const double r : s.r) drawn_volume.add(4.0 / 3.0 * kPi * r * r * r);
  const std::vector<double> counts = comm.all_gather(std::vector<double>{double(s.owned)});
  std::uint64_t offset = 0, created = 0;
  for (std::size_t q = 0; q < counts.size(); ++q) {
    if (q < static_cast<std::size_t>(comm.rank())) offset += std::uint64_t(counts[q]);
    created += std::uint64_t(counts[q]);
  }
  s.id.resize(s.owned);
  for (std::size_t k = 0; k < s.owned; ++k) s.id[k] = offset + k;

  // 2. Growth in stages, each relaxed: generate_sample's loop, on the values of every rank.
  const double reached = comm.sum(drawn_volume).value() / spec.size.prod();
  RelaxerOverRanks relaxer(spec.size, s, deal, comm, spec.r_min, spec.r_max);
  const Growth growth = grow_in_stages(reached, [&](double scale, double tol, long max_iter) {
    return relaxer.relax(scale, tol, max_iter);
  });
  check_not_jammed(growth, spec.compacity, reached);

  // 3. Inside the box; then the cylinder, I_r, the statistics and the slices (finish()).
  s.drop_ghosts();
  for (std::size_t i = 0; i < s.owned; ++i)
    for (int a = 0; a < 3; ++a) s.x[i][a] = std::clamp(s.x[i][a], s.r[i], spec.size[a] - s.r[i]);
  CellPacking out = finish(s, deal, {Vec3::Zero(), spec.size, spec.seed, created, spec.r_max},
                           options, spec.target_links_per_sphere, comm);
  out.report.growth_stages = growth.stages;
  out.report.relaxation_iterations = growth.iterations;
  out.report.neighbor_rebuilds = relaxer.rebuilds();
  out.report.max_overlap = out.statistics.max_overlap;
  out.report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

bool in_inscribed_cylinder(const Vec3& x, const Vec3& lo, const Vec3& hi) {
  const double cx = 0.5 * (lo[0] + hi[0]), cy = 0.5 * (lo[1] + hi[1]);
  const double radius = 0.5 * std::min(hi[0] - lo[0], hi[1] - lo[1]);
  return std::hypot(x[0] - cx, x[1] - cy) <= radius;
}

CellPacking measure_slices(SampleSlice slice, const CellPackingOptions& options,
                           double target_links_per_sphere, const Comm& comm) {
  double r_min = std::numeric_limits<double>::infinity(), r_max = 0;
  for (const double r : slice.radii) r_min = std::min(r_min, r), r_max = std::max(r_max, r);
  r_min = comm.min(r_min);
  r_max = comm.max(r_max);
  if (!(r_min <= r_max)) r_min = r_max = 0;  // no sphere at all (a file holds one at least)
  const Vec3 size = slice.box_hi - slice.box_lo;
  const CellDeal deal(grid_for(size, r_min, r_max, slice.total), slice.box_lo, size, comm.size(),
                      comm.rank());
  Spheres s;
  s.owned = slice.centers.size();
  s.id.resize(s.owned);
  for (std::size_t k = 0; k < s.owned; ++k) s.id[k] = slice.first + k;
  s.x = std::move(slice.centers);
  s.r = std::move(slice.radii);
  s.v.assign(s.owned, Vec3::Zero());
  return finish(s, deal, {slice.box_lo, slice.box_hi, slice.seed, slice.total, r_max}, options,
                target_links_per_sphere, comm);
}

Sample whole_sample_of(SampleSlice slice) {
  if (slice.first != 0 || slice.centers.size() != slice.total)
    throw std::invalid_argument("whole_sample_of: the slice is not the whole sample");
  Sample s;
  s.box_lo = slice.box_lo;
  s.box_hi = slice.box_hi;
  s.seed = slice.seed;
  s.interaction_radius = slice.interaction_radius;
  s.centers = std::move(slice.centers);
  s.radii = std::move(slice.radii);
  return s;
}

void save_sample_over_ranks(const SampleSlice& slice, const std::filesystem::path& path,
                            const Comm& comm) {
  std::string refused;
  try {
    check_slice(slice.box_lo, slice.box_hi, slice.interaction_radius, slice.centers, slice.radii,
                slice.first);
  } catch (const std::invalid_argument& e) {
    refused = e.what();
  }
  if (comm.max(refused.empty() ? 0.0 : 1.0) > 0 || comm.sum(std::int64_t(slice.total)) == 0)
    throw std::invalid_argument(
        "save_sample: " + (refused.empty() ? std::string("a slice would not load back") : refused));
  std::string text = format_sphere_lines(slice.centers, slice.radii);
  std::unique_ptr<io::AtomicFileWriter> file;
  std::uint64_t hash = 0;
  std::string failed;
  const auto write = [&](std::string_view piece) {
    if (!file || !failed.empty()) return;
    try {
      file->append(piece);
      hash = io::fnv1a64_continue(hash, piece);
    } catch (const std::runtime_error& e) {
      failed = e.what();
    }
  };
  if (comm.rank() == 0) {
    try {
      file = std::make_unique<io::AtomicFileWriter>(path);
    } catch (const std::runtime_error& e) {
      failed = e.what();
    }
    const std::string header = format_sample_header(slice.box_lo, slice.box_hi, slice.total,
                                                    slice.seed, slice.interaction_radius);
    hash = io::fnv1a64(header);
    if (file && failed.empty()) try {
        file->append(header);
      } catch (const std::runtime_error& e) {
        failed = e.what();
      }
    write(text);
    text = {};
  }
  // the other ranks' lines, one rank at a time, in rank order, in pieces of at most kPiece bytes
  // (a message's size is an int in MPI)
  constexpr std::size_t kPiece = std::size_t{1} << 28;
  const std::vector<double> sizes = comm.all_gather(std::vector<double>{double(text.size())});
  for (int q = 1; q < comm.size(); ++q) {
    const auto size = static_cast<std::size_t>(sizes[std::size_t(q)]);
    for (std::size_t at = 0; at < size; at += kPiece) {
      const std::size_t piece = std::min(kPiece, size - at);
      std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(comm.size()));
      if (comm.rank() == q) {
        out[0].resize(piece);
        std::memcpy(out[0].data(), text.data() + at, piece);
      }
      const auto in = comm.exchange_bytes(out);
      if (comm.rank() == 0)
        write(std::string_view(reinterpret_cast<const char*>(in[std::size_t(q)].data()),
                               in[std::size_t(q)].size()));
    }
    if (comm.rank() == q) text = {};
  }
  if (comm.rank() == 0 && file && failed.empty()) try {
      file->append(format_sample_checksum(hash));
      file->commit();
    } catch (const std::runtime_error& e) {
      failed = e.what();
    }
  if (comm.max(failed.empty() ? 0.0 : 1.0) > 0)
    throw InputError(failed.empty() ? fmt::format("cannot write '{}' (on rank 0)", path.string())
                                    : failed);
}

}  // namespace satdem::sample
