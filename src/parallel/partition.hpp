// Recursive coordinate bisection (RCB): the spatial partition of the spheres among MPI ranks
// (docs/PARALLEL.md). Pure and deterministic: the same points and weights give the same parts,
// whatever the order the points are listed in when no two share a coordinate (ties are broken by
// the point's index). No MPI here: every rank can compute the same partition from the same data,
// and the tests check it without a launcher.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/types.hpp"

namespace satdem::parallel {

/// An axis-aligned box, [lo, hi] on each axis.
struct Box {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
  bool contains(const Vec3& x) const {
    return (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all();
  }
  double volume() const { return (hi - lo).prod(); }
};

/// The distance from x to the box (0 inside it).
double distance_to_box(const Vec3& x, const Box& b);

/// The total order the bisection sorts points by along an axis: the coordinate, then the point's
/// index. order_key(x) is monotone in x (a < b gives order_key(a) < order_key(b); -0 and +0 are
/// one value), so (order_key(x), index) compares as (x, index) does.
std::uint64_t order_key(double x);

/// One bisection of an RCB partition: a point goes below the cut when (its coordinate on `axis`,
/// its index) comes before (the first point above it) in the total order; when no point was
/// above, every point goes below (key and index at their largest).
struct RcbCut {
  int axis = 0;
  std::uint64_t key = UINT64_MAX;    ///< order_key of the first point above
  std::uint64_t index = UINT64_MAX;  ///< its index
  int below = 0, above = 0;          ///< a child: >= 0 a cut (in `cuts`), < 0 the part -(child+1)
  double plane = 0;                  ///< the boxes' face between the two sides
};

struct Partition {
  std::vector<int> part;     ///< the part of each point, in [0, parts)
  std::vector<Box> boxes;    ///< each part's region: the domain cut by the bisection planes
  std::vector<RcbCut> cuts;  ///< the bisections, cuts[0] the first (none for one part)
  /// The part of a point of the partitioned set, from its position and index alone: the
  /// bisections it falls under, as the partition made them.
  int part_of(const Vec3& x, std::uint64_t index) const;
  /// The parts whose box is closer than `cutoff` to x (distance_to_box() < cutoff), in
  /// increasing order, into `out` (cleared): the cuts' planes prune the boxes too far away.
  void parts_near(const Vec3& x, double cutoff, std::vector<int>& out) const;
  /// The parts that hold a point of the partitioned set under halo_plan()'s rule, into `out`
  /// (cleared): its own part (part_of) and every part within `cutoff` (parts_near).
  void holders_of(const Vec3& x, std::uint64_t index, double cutoff, std::vector<int>& out) const;
};

/// Splits `points` into `parts` >= 1 parts of nearly equal weight: the part count is split in two
/// (parts / 2 below, the rest above), the points sorted along the longest edge of their region
/// and cut where the weight below reaches its share, and each half split again. The regions tile
/// `domain` (which should contain every point; the bounding box of the points when it is empty).
/// `weights` empty: every point weighs 1; else one positive weight per point. A part may be empty
/// when there are fewer points than parts. Throws std::invalid_argument for parts < 1 or a
/// weights array of the wrong size.
Partition rcb_partition(std::span<const Vec3> points, int parts,
                        std::span<const double> weights = {}, const Box& domain = {});

}  // namespace satdem::parallel
