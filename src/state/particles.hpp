// Particle state as structure of arrays: one contiguous array per property, indexed by particle.
#pragma once

#include <cstdint>
#include <vector>

#include "core/types.hpp"

namespace satdem {

/// Bits of Particles::blocked: a blocked degree of freedom keeps its prescribed velocity.
enum BlockedDof : std::uint8_t {
  kBlockX = 1,
  kBlockY = 2,
  kBlockZ = 4,
  kBlockRotX = 8,
  kBlockRotY = 16,
  kBlockRotZ = 32,
  kBlockTranslation = 7,
  kBlockRotation = 56,
  kBlockAll = 63,
};

struct Particles {
  std::vector<Vec3> position;          ///< centre x [m]
  std::vector<Vec3> velocity;          ///< v at the half step t - dt/2 [m/s]
  std::vector<Vec3> spin;              ///< angular velocity at t - dt/2 [rad/s]
  std::vector<Vec3> force;             ///< force at t [N]
  std::vector<Vec3> torque;            ///< torque at t [N m]
  std::vector<Vec3> initial_position;  ///< x at the start of the run (displacement output)
  std::vector<double> radius;          ///< R [m]
  std::vector<double> mass;            ///< m [kg] (scaled when density scaling is on)
  std::vector<double> inertia;         ///< 2/5 m R^2 [kg m^2]
  std::vector<double> saturation;      ///< S_r in [0, 1]
  std::vector<std::uint8_t> blocked;   ///< BlockedDof bits
  std::vector<std::uint8_t> group;     ///< 0: free; 1, 2: boundary layers at the low / high end
  /// The intact links the sphere started with (set up with them; the VTK damage field's and the
  /// localisation's reference). A part's ghost holds its owner's count.
  std::vector<double> initial_links;

  std::size_t size() const { return position.size(); }

  /// Sphere i of `from`, every array, into entry `out` of this one.
  void copy_entry(std::size_t out, const Particles& from, std::size_t i) {
    position[out] = from.position[i];
    velocity[out] = from.velocity[i];
    spin[out] = from.spin[i];
    force[out] = from.force[i];
    torque[out] = from.torque[i];
    initial_position[out] = from.initial_position[i];
    radius[out] = from.radius[i];
    mass[out] = from.mass[i];
    inertia[out] = from.inertia[i];
    saturation[out] = from.saturation[i];
    blocked[out] = from.blocked[i];
    group[out] = from.group[i];
    initial_links[out] = from.initial_links[i];
  }

  void resize(std::size_t n) {
    position.resize(n, Vec3::Zero());
    velocity.resize(n, Vec3::Zero());
    spin.resize(n, Vec3::Zero());
    force.resize(n, Vec3::Zero());
    torque.resize(n, Vec3::Zero());
    initial_position.resize(n, Vec3::Zero());
    radius.resize(n, 0.0);
    mass.resize(n, 0.0);
    inertia.resize(n, 0.0);
    saturation.resize(n, 0.0);
    blocked.resize(n, 0);
    group.resize(n, 0);
    initial_links.resize(n, 0.0);
  }
};

}  // namespace satdem
