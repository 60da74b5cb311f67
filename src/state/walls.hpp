// Six rigid, frictionless, axis-aligned walls bounding the sample (MODEL.md 9).
// Wall w = 2 * axis + side, side 0 the low face (normal +axis), side 1 the high face.
#pragma once

#include <array>

#include "core/types.hpp"

namespace satdem {

enum class WallMode { Fixed, Velocity, Stress };

struct Wall {
  double position = 0;  ///< coordinate of the plane along its axis [m]
  double velocity = 0;  ///< along +axis [m/s]
  WallMode mode = WallMode::Fixed;
  double target_stress = 0;  ///< compressive target for WallMode::Stress [Pa]
  double force = 0;          ///< compressive normal force the spheres exert on it (>= 0) [N]
};

struct Walls {
  bool enabled = false;
  std::array<Wall, 6> wall;
  double stiffness_factor =
      1.0;  ///< k_wall = factor * E_link * pi * R (a link to its mirror image)

  Wall& at(int axis, int side) { return wall[2 * axis + side]; }
  const Wall& at(int axis, int side) const { return wall[2 * axis + side]; }

  double length(int axis) const { return at(axis, 1).position - at(axis, 0).position; }
  double volume() const { return length(0) * length(1) * length(2); }
  /// Current area of a face normal to `axis`, from the positions of the four other walls.
  double area(int axis) const { return length((axis + 1) % 3) * length((axis + 2) % 3); }
  /// Mean compressive stress on the two faces normal to `axis` [Pa], compression positive.
  double stress(int axis) const {
    return 0.5 * (at(axis, 0).force + at(axis, 1).force) / area(axis);
  }
};

}  // namespace satdem
