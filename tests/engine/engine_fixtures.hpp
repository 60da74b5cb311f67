// Small builders shared by the engine tests.
#pragma once

#include <vector>

#include "engine/simulation.hpp"
#include "loading/lab_test.hpp"
#include "model/elastic_law.hpp"
#include "sample/generator.hpp"
#include "sample/sample_cache.hpp"

namespace satdem::testing {

/// Two spheres on the x axis, D0 apart, linked (I_r large enough), elastic law, no damping.
inline Simulation linked_pair(double ra = 0.003, double rb = 0.002, double d0 = 0.006) {
  Simulation sim;
  sim.particles.resize(2);
  sim.particles.position[0] = Vec3(0.01, 0.02, 0.03);
  sim.particles.position[1] = sim.particles.position[0] + Vec3(d0, 0, 0);
  sim.particles.radius[0] = ra;
  sim.particles.radius[1] = rb;
  sim.particles.initial_position = sim.particles.position;
  sim.set_density(2300);
  sim.settings.law = "elastic";
  sim.settings.params = model::r30a7();
  sim.settings.skin = 0.0004;
  sim.create_links(1.5);
  sim.settings.dt = 0.2 * sim.critical_time_step();
  return sim;
}

/// The default sample of the paper (70 x 70 x 140 mm, radii 2-4 mm), generated once per test
/// program.
inline const sample::Sample& default_sample() {
  // through the suite's sample cache (SATDEM_SAMPLE_CACHE, set by ctest): generated once
  static const sample::Sample smp = sample::cached_generate_sample(
      sample::PackingSpec{}, sample::sample_cache_dir_from_environment());
  return smp;
}

inline Simulation simulation_of(const sample::Sample& smp) {
  Simulation sim;
  sim.particles.resize(smp.centers.size());
  for (std::size_t i = 0; i < smp.centers.size(); ++i) {
    sim.particles.position[i] = smp.centers[i];
    sim.particles.radius[i] = smp.radii[i];
  }
  sim.particles.initial_position = sim.particles.position;
  sim.set_density(2300);
  sim.settings.law = "elastic";
  sim.settings.params = model::r30a7();
  sim.settings.skin = 0.0004;
  sim.create_links(smp.interaction_radius);
  const Vec3 size = smp.box_size();
  sim.reference_volume = size.prod();
  sim.settings.dt = 0.5 * sim.critical_time_step();
  return sim;
}

/// A small random packing with its links (elastic law, no walls, no damping).
inline Simulation small_sample(double edge = 0.03, double compacity = 0.55,
                               std::uint64_t seed = 3) {
  sample::PackingSpec spec;
  spec.size = Vec3(edge, edge, edge);
  spec.compacity = compacity;
  spec.seed = seed;
  const sample::Sample smp = sample::generate_sample(spec);
  Simulation sim = simulation_of(smp);
  sim.settings.skin = 0.2 * spec.r_min;
  return sim;
}

/// The default sample between walls, elastic law, damping 0.4: loaded by a lab test of `type` at
/// a strain rate of 0.5/s to an axial strain of 2e-4, then held (walls at rest) for 4000 steps to
/// settle. Returns the wall measures of the last step.
inline Measures load_hold_and_settle(Simulation& sim, const sample::Sample& smp, TestType type) {
  sim.settings.damping = 0.4;
  LabTestSpec spec;
  spec.type = type;
  spec.strain_rate = 0.5;
  spec.max_mean_stress = 1e300;
  spec.max_axial_strain = 1;
  LabTest test(spec);
  test.setup(sim, smp.box_lo, smp.box_hi);
  sim.settings.dt = 0.5 * sim.critical_time_step();
  Measures m;
  const Simulation::Observer obs = [&](const Simulation& s) { m = test.measure(s); };
  while (m.axial_strain < 2e-4) {
    sim.step(&obs);
    test.control(sim, m);
  }
  for (auto& w : sim.walls.wall) w.velocity = 0;
  for (int s = 0; s < 4000; ++s) sim.step(&obs);
  return m;
}

}  // namespace satdem::testing
