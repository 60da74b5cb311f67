// Recursive coordinate bisection (RCB): the spatial partition of the spheres among MPI ranks
// (docs/PARALLEL.md). Pure and deterministic: the same points and weights give the same parts,
// whatever the order the points are listed in when no two share a coordinate (ties are broken by
// the point's index). No MPI here: every rank can compute the same partition from the same data,
// and the tests check it without a launcher.
#pragma once

#include <array>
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

struct Partition {
  std::vector<int> part;   ///< the part of each point, in [0, parts)
  std::vector<Box> boxes;  ///< each part's region: the domain cut by the bisection planes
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
