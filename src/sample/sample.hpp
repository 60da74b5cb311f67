// A sphere packing: the initial state of every simulation (MODEL.md 1).
#pragma once

#include <cstdint>
#include <vector>

#include "core/types.hpp"

namespace satdem::sample {

/// Rigid spheres in an axis-aligned box, ordered along a Morton curve by the generator.
/// A plain value type: the sample file (sample_file.hpp) stores every field exactly.
struct Sample {
  Vec3 box_lo = Vec3::Zero();  ///< [m]
  Vec3 box_hi = Vec3::Zero();  ///< [m]
  std::vector<Vec3> centers;   ///< [m]
  std::vector<double> radii;   ///< [m], > 0
  std::uint64_t seed = 0;      ///< seed the packing was generated with (0 if unknown)
  /// I_r of eq. 2: a link joins a and b when I_r (R_a + R_b) >= D0_ab; >= 1.
  double interaction_radius = 1;

  Index size() const { return static_cast<Index>(radii.size()); }
  Vec3 box_size() const { return box_hi - box_lo; }
};

}  // namespace satdem::sample
