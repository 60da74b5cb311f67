#include "parallel/partition.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <utility>

namespace satdem::parallel {

std::uint64_t order_key(double x) {
  // the IEEE bits of a positive double order as integers; a negative's are reversed and below
  const auto bits = std::bit_cast<std::uint64_t>(x + 0.0);  // + 0.0: -0 becomes +0
  return (bits >> 63) != 0 ? ~bits : bits | (std::uint64_t{1} << 63);
}

int Partition::part_of(const Vec3& x, std::uint64_t index) const {
  if (cuts.empty()) return 0;
  int node = 0;
  for (;;) {
    const RcbCut& c = cuts[static_cast<std::size_t>(node)];
    const std::uint64_t k = order_key(x[c.axis]);
    const bool below = k < c.key || (k == c.key && index < c.index);
    const int next = below ? c.below : c.above;
    if (next < 0) return -(next + 1);
    node = next;
  }
}

double distance_to_box(const Vec3& x, const Box& b) {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double below = b.lo[a] - x[a], above = x[a] - b.hi[a];
    const double d = std::max({0.0, below, above});
    d2 += d * d;
  }
  return std::sqrt(d2);
}

void Partition::holders_of(const Vec3& x, std::uint64_t index, double cutoff,
                           std::vector<int>& out) const {
  parts_near(x, cutoff, out);
  const int owner = part_of(x, index);
  if (std::find(out.begin(), out.end(), owner) == out.end()) out.push_back(owner);
}

void Partition::parts_near(const Vec3& x, double cutoff, std::vector<int>& out) const {
  out.clear();
  auto near = [&](int part) {
    return distance_to_box(x, boxes[static_cast<std::size_t>(part)]) < cutoff;
  };
  if (cuts.empty()) {
    if (!boxes.empty() && near(0)) out.push_back(0);
    return;
  }
  // a box below a cut ends at its plane: it is at least x - plane away when x is above it
  std::vector<int> stack{0};
  while (!stack.empty()) {
    const RcbCut& c = cuts[static_cast<std::size_t>(stack.back())];
    stack.pop_back();
    const double x_a = x[c.axis];
    for (const auto& [child, side_far] : {std::pair{c.above, c.plane - x_a >= cutoff},
                                          std::pair{c.below, x_a - c.plane >= cutoff}}) {
      if (side_far) continue;
      if (child >= 0)
        stack.push_back(child);
      else if (near(-(child + 1)))
        out.push_back(-(child + 1));
    }
  }
  std::sort(out.begin(), out.end());
}

namespace {

struct Bisection {
  std::span<const Vec3> points;
  std::span<const double> weights;
  Partition& out;

  double weight(int i) const {
    return weights.empty() ? 1.0 : weights[static_cast<std::size_t>(i)];
  }

  /// Assigns the points `idx` (any order) to parts [first, first + count) within `region`;
  /// returns the child link of RcbCut (a cut's entry, or -(part + 1) for one part).
  int split(std::vector<int>& idx, int first, int count, const Box& region) {
    if (count == 1) {
      for (int i : idx) out.part[static_cast<std::size_t>(i)] = first;
      out.boxes[static_cast<std::size_t>(first)] = region;
      return -(first + 1);
    }
    const int below = count / 2;
    int axis = 0;
    const Vec3 edge = region.hi - region.lo;
    for (int a = 1; a < 3; ++a)
      if (edge[a] > edge[axis]) axis = a;
    // a total order: the coordinate, then the index
    std::sort(idx.begin(), idx.end(), [&](int a, int b) {
      const double xa = points[static_cast<std::size_t>(a)][axis];
      const double xb = points[static_cast<std::size_t>(b)][axis];
      return xa < xb || (xa == xb && a < b);
    });
    double total = 0;
    for (int i : idx) total += weight(i);
    const double share = total * below / count;
    // the first k points (k >= 0) whose weight is nearest the share
    std::size_t k = 0;
    double acc = 0;
    while (k < idx.size() && acc + 0.5 * weight(idx[k]) <= share) acc += weight(idx[k++]);
    // the plane: halfway between the last point below and the first above, inside the region
    double plane;
    if (idx.empty())
      plane = 0.5 * (region.lo[axis] + region.hi[axis]);
    else if (k == 0)
      plane = std::min(region.lo[axis], points[static_cast<std::size_t>(idx.front())][axis]);
    else if (k == idx.size())
      plane = std::max(region.hi[axis], points[static_cast<std::size_t>(idx.back())][axis]);
    else
      plane = 0.5 * (points[static_cast<std::size_t>(idx[k - 1])][axis] +
                     points[static_cast<std::size_t>(idx[k])][axis]);
    plane = std::clamp(plane, region.lo[axis], region.hi[axis]);
    Box lower = region, upper = region;
    lower.hi[axis] = plane;
    upper.lo[axis] = plane;
    const auto node = static_cast<int>(out.cuts.size());
    RcbCut cut;
    cut.axis = axis;
    cut.plane = plane;
    if (k < idx.size()) {
      cut.key = order_key(points[static_cast<std::size_t>(idx[k])][axis]);
      cut.index = static_cast<std::uint64_t>(idx[k]);
    }
    out.cuts.push_back(cut);
    std::vector<int> hi_idx(idx.begin() + static_cast<std::ptrdiff_t>(k), idx.end());
    idx.resize(k);
    const int lo_child = split(idx, first, below, lower);
    const int hi_child = split(hi_idx, first + below, count - below, upper);
    out.cuts[static_cast<std::size_t>(node)].below = lo_child;
    out.cuts[static_cast<std::size_t>(node)].above = hi_child;
    return node;
  }
};

}  // namespace

Partition rcb_partition(std::span<const Vec3> points, int parts, std::span<const double> weights,
                        const Box& domain) {
  if (parts < 1) throw std::invalid_argument(fmt::format("rcb_partition: parts = {} < 1", parts));
  if (!weights.empty() && weights.size() != points.size())
    throw std::invalid_argument(
        fmt::format("rcb_partition: {} weights for {} points", weights.size(), points.size()));
  for (double w : weights)
    if (!(w > 0)) throw std::invalid_argument(fmt::format("rcb_partition: weight {} <= 0", w));
  Box root = domain;
  if (root.volume() <= 0 && !points.empty()) {
    root.lo = root.hi = points.front();
    for (const Vec3& p : points) {
      root.lo = root.lo.cwiseMin(p);
      root.hi = root.hi.cwiseMax(p);
    }
  }
  Partition out;
  out.part.assign(points.size(), 0);
  out.boxes.assign(static_cast<std::size_t>(parts), root);
  std::vector<int> idx(points.size());
  std::iota(idx.begin(), idx.end(), 0);
  Bisection{points, weights, out}.split(idx, 0, parts, root);
  return out;
}

}  // namespace satdem::parallel
