// The run the decomposed-engine tests compare (test_decomposed.cpp, test_decomposed_mpi.cpp): a
// compression of a small packing by its end layers, fast enough that links break and contacts
// form within the steps, and the bitwise comparison of a domain's spheres with the one-rank run.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "domain/local_domain.hpp"
#include "loading/lab_test.hpp"
#include "model/link_params.hpp"
#include "parallel/comm.hpp"
#include "sample/generator.hpp"

using namespace satdem;

namespace satdem::testing {

inline constexpr int kSteps = 1000;

struct Compression {
  sample::Sample smp;
  Simulation whole;
  double cutoff = 0;
};

/// The one-rank simulation at its start: a 30 x 30 x 60 mm packing (about 220 spheres), the
/// saturated law with the R30A7 preset, S_r 0.5, damping 0.4; the spheres within 2 r_max of either
/// end held and driven towards each other at 6 m/s (a strain rate of 200 /s).
inline Compression compression() {
  Compression s;
  sample::PackingSpec spec;
  spec.size = Vec3(0.03, 0.03, 0.06);
  spec.seed = 7;
  spec.compacity = 0.53;  // what a box a few diameters wide reaches
  s.smp = sample::generate_sample(spec);
  Simulation& sim = s.whole;
  const std::size_t n = s.smp.centers.size();
  sim.particles.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    sim.particles.position[i] = s.smp.centers[i];
    sim.particles.radius[i] = s.smp.radii[i];
    sim.particles.saturation[i] = 0.5;
    const double z = s.smp.centers[i].z();
    const bool low = z<2 * spec.r_max, high = z> spec.size.z() - 2 * spec.r_max;
    if (low || high) {
      sim.particles.blocked[i] = kBlockAll;
      sim.particles.group[i] = low ? 1 : 2;
      sim.particles.velocity[i] = Vec3(0, 0, low ? 6.0 : -6.0);
    }
  }
  sim.particles.initial_position = sim.particles.position;
  sim.set_density(2300);
  sim.settings.law = "saturated";
  sim.settings.params = model::r30a7();
  sim.settings.damping = 0.4;
  sim.settings.skin = 0.2 * spec.r_min;
  sim.create_links(s.smp.interaction_radius);
  sim.reference_volume = spec.size.prod();
  sim.settings.dt = 0.6 * sim.critical_time_step();
  // every pair that can interact: the longest link, a contact's reach with the skin, and the
  // 1.0 mm the layers move over the run, with a margin of one smallest radius
  s.cutoff = s.smp.interaction_radius * 2 * spec.r_max + sim.settings.skin + 0.001 + spec.r_min;
  return s;
}

/// The same packing without driven layers, for a test between walls: `spec` a triaxial test at
/// 5 MPa of confinement and 200 /s, fast enough that the hydrostatic stage ends within a few
/// hundred steps and the lateral walls' servos act for the rest. The whole run's LabTest is set
/// up on `whole` (walls on the box faces).
struct Confined {
  sample::Sample smp;
  Simulation whole;
  LabTestSpec spec;
  double cutoff = 0;
  double reach = 0;  ///< the longest link, a contact's reach with the skin, a smallest radius
};
inline Confined confined() {
  Confined s;
  sample::PackingSpec spec;
  spec.size = Vec3(0.03, 0.03, 0.06);
  spec.seed = 7;
  spec.compacity = 0.53;
  s.smp = sample::generate_sample(spec);
  Simulation& sim = s.whole;
  const std::size_t n = s.smp.centers.size();
  sim.particles.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    sim.particles.position[i] = s.smp.centers[i];
    sim.particles.radius[i] = s.smp.radii[i];
    sim.particles.saturation[i] = 0.5;
  }
  sim.particles.initial_position = sim.particles.position;
  sim.set_density(2300);
  sim.settings.law = "saturated";
  sim.settings.params = model::r30a7();
  sim.settings.damping = 0.4;
  sim.settings.skin = 0.2 * spec.r_min;
  sim.create_links(s.smp.interaction_radius);
  sim.settings.dt = 0.6 * sim.critical_time_step();
  s.spec.type = TestType::Triaxial;
  s.spec.confining_pressure = 5e6;
  s.spec.strain_rate = 200;
  s.spec.ramp_transits = 1;
  // the longest link, a contact's reach with the skin, and 1.5 mm of motion (the axial walls
  // move 2 % of 60 mm over the steps of the test), with a margin of one smallest radius
  s.reach = s.smp.interaction_radius * 2 * spec.r_max + sim.settings.skin + spec.r_min;
  s.cutoff = s.reach + 0.0015;
  return s;
}

/// Bitwise equality of two vectors.
inline bool same(const Vec3& a, const Vec3& b) {
  return std::memcmp(a.data(), b.data(), sizeof(Vec3)) == 0;
}

/// Bitwise equality of two doubles.
inline bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Owned spheres of `d` whose position, velocity or spin differs in any bit from `whole`'s.
inline std::int64_t mismatches(const LocalDomain& d, const Simulation& whole) {
  std::int64_t bad = 0;
  const Particles& L = d.sim.particles;
  for (std::size_t k = 0; k < d.plan.local.size(); ++k) {
    if (!d.plan.owned[k]) continue;
    const std::size_t i = d.plan.local[k];
    bad += !same(L.position[k], whole.particles.position[i]) ||
           !same(L.velocity[k], whole.particles.velocity[i]) ||
           !same(L.spin[k], whole.particles.spin[i]);
  }
  return bad;
}

template <class T>
inline bool same_column(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(static_cast<const void*>(a.data()),
                                   static_cast<const void*>(b.data()), a.size() * sizeof(T)) == 0);
}

/// Every column of two particle sets, and of two interaction lists, to the bit; the first
/// differing column's name, or empty.
inline std::string first_difference(const Particles& a, const Particles& b) {
  if (!same_column(a.position, b.position)) return "position";
  if (!same_column(a.velocity, b.velocity)) return "velocity";
  if (!same_column(a.spin, b.spin)) return "spin";
  if (!same_column(a.force, b.force)) return "force";
  if (!same_column(a.torque, b.torque)) return "torque";
  if (!same_column(a.initial_position, b.initial_position)) return "initial_position";
  if (!same_column(a.radius, b.radius)) return "radius";
  if (!same_column(a.mass, b.mass)) return "mass";
  if (!same_column(a.inertia, b.inertia)) return "inertia";
  if (!same_column(a.saturation, b.saturation)) return "saturation";
  if (!same_column(a.blocked, b.blocked)) return "blocked";
  if (!same_column(a.group, b.group)) return "group";
  if (!same_column(a.initial_links, b.initial_links)) return "initial_links";
  return {};
}
inline std::string first_difference(const Interactions& a, const Interactions& b) {
  if (!same_column(a.pair, b.pair)) return "pair";
  if (!same_column(a.geometry, b.geometry)) return "geometry";
  if (!same_column(a.normal, b.normal)) return "normal";
  if (!same_column(a.eps_s, b.eps_s)) return "eps_s";
  if (!same_column(a.theta_b, b.theta_b)) return "theta_b";
  if (!same_column(a.theta_t, b.theta_t)) return "theta_t";
  if (!same_column(a.history, b.history)) return "history";
  if (!same_column(a.force_b, b.force_b)) return "force_b";
  if (!same_column(a.torque_a, b.torque_a)) return "torque_a";
  if (!same_column(a.torque_b, b.torque_b)) return "torque_b";
  if (!same_column(a.sigma_n, b.sigma_n)) return "sigma_n";
  if (!same_column(a.water_pressure, b.water_pressure)) return "water_pressure";
  if (!same_column(a.damage, b.damage)) return "damage";
  if (!same_column(a.state, b.state)) return "state";
  return {};
}

/// The one-rank run over kSteps, checked to exercise breaking links and contacts.
inline void run_whole(Compression& s) {
  for (int step = 0; step < kSteps; ++step) s.whole.step();
  const Observation o = s.whole.observe();
  ASSERT_GT(o.broken_links, 0u) << "the test should break links";
  ASSERT_GT(o.active_contacts, 0u)
      << "the test should form contacts (" << o.broken_links << " links broke)";
}

}  // namespace satdem::testing
