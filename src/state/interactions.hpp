// Links and residual contacts as structure of arrays. Both kinds share one layout; a Simulation
// owns one Interactions for the cohesive links and one for the contacts. Entries are ordered by
// (a, b) with a < b, which fixes the order of every sum and makes results independent of threads.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/types.hpp"
#include "model/interaction.hpp"

namespace satdem {

struct Interactions {
  // identity and geometry (fixed while the interaction lives)
  std::vector<std::array<Index, 2>> pair;            ///< (a, b), a < b
  std::vector<model::InteractionGeometry> geometry;  ///< A_eq, D0, S_r
  // kinematic history, carried with the pair
  std::vector<Vec3> normal;     ///< n at the previous step (to rotate the stored vectors)
  std::vector<Vec3> eps_s;      ///< stored shear strain vector, perpendicular to n
  std::vector<Vec3> theta_b;    ///< accumulated bending rotation, perpendicular to n [rad]
  std::vector<double> theta_t;  ///< accumulated twist [rad]
  std::vector<model::LinkHistory> history;  ///< the law's own history (opaque here)
  // results of the last force evaluation
  std::vector<Vec3> force_b;          ///< force on b (force on a is its opposite) [N]
  std::vector<Vec3> torque_a;         ///< torque on a [N m]
  std::vector<Vec3> torque_b;         ///< torque on b [N m]
  std::vector<float> sigma_n;         ///< total normal stress, tension positive [Pa]
  std::vector<float> water_pressure;  ///< p_w [Pa]
  std::vector<float> damage;          ///< omega
  std::vector<std::uint8_t> state;    ///< bit 0: active (contact touching / link intact); bit 1: at
                                      ///< shear cap; bit 2: broken

  std::size_t size() const { return pair.size(); }

  void clear() { resize(0); }

  void resize(std::size_t n) {
    pair.resize(n);
    geometry.resize(n);
    normal.resize(n, Vec3::Zero());
    eps_s.resize(n, Vec3::Zero());
    theta_b.resize(n, Vec3::Zero());
    theta_t.resize(n, 0.0);
    history.resize(n);
    force_b.resize(n, Vec3::Zero());
    torque_a.resize(n, Vec3::Zero());
    torque_b.resize(n, Vec3::Zero());
    sigma_n.resize(n, 0.f);
    water_pressure.resize(n, 0.f);
    damage.resize(n, 0.f);
    state.resize(n, 0);
  }

  /// Keeps only the entries with keep[k] true, in order.
  void compact(const std::vector<std::uint8_t>& keep);

  /// Entry k of `from`, every array, into entry `out` of this one.
  void copy_entry(std::size_t out, const Interactions& from, std::size_t k) {
    pair[out] = from.pair[k];
    geometry[out] = from.geometry[k];
    normal[out] = from.normal[k];
    eps_s[out] = from.eps_s[k];
    theta_b[out] = from.theta_b[k];
    theta_t[out] = from.theta_t[k];
    history[out] = from.history[k];
    force_b[out] = from.force_b[k];
    torque_a[out] = from.torque_a[k];
    torque_b[out] = from.torque_b[k];
    sigma_n[out] = from.sigma_n[k];
    water_pressure[out] = from.water_pressure[k];
    damage[out] = from.damage[k];
    state[out] = from.state[k];
  }
};

/// kRetired: a link broken at an earlier step, left in place with no force until the next
/// neighbour search compacts the list (its pair is already a contact candidate). Links break at
/// almost every step of an impact; compacting the arrays and rebuilding the gather's adjacency
/// each time was most of the step at 3e5 spheres (bench/RESULTS.md).
enum InteractionState : std::uint8_t { kActive = 1, kAtCap = 2, kBroken = 4, kRetired = 8 };

}  // namespace satdem
