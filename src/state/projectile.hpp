// A rigid projectile (the impact test): its shape, mass, motion and, per sphere, the state of
// its contact with that sphere. It translates and does not rotate (docs/TUTORIAL_IMPACT.md,
// "What the projectile is"); its contacts are computed against its true surface
// (model/projectile.hpp), not as a large sphere in the neighbour grid.
#pragma once

#include <cstddef>
#include <vector>

#include "core/types.hpp"
#include "model/projectile.hpp"

namespace satdem {

struct Projectile {
  bool enabled = false;
  model::ProjectileShape shape;
  model::ProjectileContactLaw law;
  double mass = 0;                 ///< [kg]
  Vec3 tip = Vec3::Zero();         ///< the nose tip [m]
  Vec3 back_axis{0, 0, 1};         ///< unit vector from the tip towards the back (fixed)
  Vec3 velocity = Vec3::Zero();    ///< at the half step t - dt/2, as the spheres' [m/s]
  Vec3 force = Vec3::Zero();       ///< the spheres' force on it at t [N]
  std::vector<Vec3> shear;         ///< per sphere: the tangential force on it (0: no contact)
  double friction_dissipated = 0;  ///< by the contacts' Coulomb slip since the start [J]
  double contact_energy = 0;       ///< in the contact springs at the last evaluation [J]
  std::size_t touching = 0;        ///< spheres in contact at the last evaluation

  /// The point of the axis halfway along the body (the centre of its bounding sphere) [m].
  Vec3 mid_axis() const { return tip + 0.5 * shape.length * back_axis; }
  double kinetic_energy() const { return 0.5 * mass * velocity.squaredNorm(); }
};

}  // namespace satdem
