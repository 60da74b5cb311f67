// Conservation and stability: energy without damping, the critical time step by experiment,
// Love-Weber stress against wall stresses, and thread-count independence.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/reduce.hpp"
#include "engine_fixtures.hpp"
#include "loading/lab_test.hpp"

using namespace satdem;

namespace {

double total_energy(const Simulation& sim) {
  return sim.observe().kinetic_energy + sim.elastic_energy();
}

/// Gives every sphere a small random velocity and spin (seeded): a vibrating sample.
void shake(Simulation& sim, double speed, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto u = [&] { return (double(rng() >> 11) * 0x1.0p-53) * 2 - 1; };
  for (std::size_t i = 0; i < sim.particles.size(); ++i) {
    sim.particles.velocity[i] = Vec3(u(), u(), u()) * speed;
    sim.particles.spin[i] = Vec3(u(), u(), u()) * speed / sim.particles.radius[i];
  }
}

}  // namespace

TEST(Energy, ConservedWithoutDampingOver1e5Steps) {
  Simulation sim = satdem::testing::small_sample(0.025, 0.5, 11);
  sim.settings.dt = 0.3 * sim.critical_time_step();
  shake(sim, 1e-3, 7);  // strains ~ v / c ~ 3e-7: the springs stay linear, no contact forms
  // Energy of the leapfrog is measured with half-step velocities, so it oscillates by
  // O((omega dt)^2) about a constant; the drift is the change of its average over 1000 steps.
  auto window_mean = [&](int steps) {
    double sum = 0;
    for (int s = 0; s < steps; ++s) {
      sim.step();
      sum += total_energy(sim);
    }
    return sum / steps;
  };
  const double e_start = window_mean(1000);
  for (int s = 0; s < 98000; ++s) sim.step();
  const double e_end = window_mean(1000);
  EXPECT_LT(std::abs(e_end - e_start) / e_start, 1e-3) << "start " << e_start << " end " << e_end;
}

namespace {
/// The 25 mm test packing (elastic law, no damping) shaken and run 3000 steps at the step
/// `step(sim)`: whether its energy grew a hundredfold (or the state stopped being finite).
template <class Step>
bool diverges(Step step) {
  Simulation sim = satdem::testing::small_sample(0.025, 0.5, 11);
  sim.settings.dt = step(sim);
  shake(sim, 1e-3, 9);
  const double e0 = total_energy(sim);
  for (int s = 0; s < 3000; ++s) {
    sim.step();
    if (!std::isfinite(sim.particles.position[0].x())) return true;
  }
  return total_energy(sim) > 100 * e0;
}
}  // namespace

TEST(TimeStep, EstimateIsNearTheTrueCriticalStep) {
  // Without damping, the elastic sample must stay bounded at the estimate (safety 1) and blow
  // up well above it: the estimate is neither unsafe nor wildly conservative.
  auto spring_sum = [](double safety) {
    return [safety](const Simulation& sim) { return safety * sim.critical_time_step(); };
  };
  EXPECT_FALSE(diverges(spring_sum(1.0)));
  EXPECT_TRUE(diverges(spring_sum(4.0)));
}

TEST(TimeStep, StabilityLimitIsTheSchemesThreshold) {
  // Simulation::stability_limit() is 2 / omega_max of the linearised sample: leapfrog without
  // damping is stable below it and unstable above it, whatever the sample. 3 % either side: at
  // 1.03 the top mode grows by a factor 1.6 per step (the roots of z^2 - (2 - (omega dt)^2) z + 1
  // at omega dt = 2.06), at 0.97 none grows; the shake's strains (~3e-7) keep the law linear and
  // no contact touches, so the links alone are the operator (the limit is taken before the first
  // step, when the contact list is empty).
  double ratio = 0;
  auto limit = [&ratio](double fraction) {
    return [fraction, &ratio](const Simulation& sim) {
      const double dt = sim.stability_limit().dt;
      ratio = dt / sim.critical_time_step();
      return fraction * dt;
    };
  };
  EXPECT_FALSE(diverges(limit(0.97)));
  EXPECT_TRUE(diverges(limit(1.03)));
  // and it is the larger step: the spring sum bounds each sphere as if its neighbours were held
  EXPECT_GT(ratio, 1.2);
}

TEST(LoveWeber, EqualsWallStressInHomogeneousElasticCompression) {
  const sample::Sample& smp = satdem::testing::default_sample();
  Simulation sim = satdem::testing::simulation_of(smp);
  // compress to a strain of 2e-4 (elastic), then hold the walls and let the sample settle
  const Measures m = satdem::testing::load_hold_and_settle(sim, smp, TestType::Hydrostatic);
  const Observation o = sim.observe();
  for (int a = 0; a < 3; ++a) {
    ASSERT_GT(m.stress[a], 1e5) << "the walls do not load the sample";
    // 2 %: the bound; at rest the only difference is the inertia of the spheres
    EXPECT_NEAR(-o.stress(a, a), m.stress[a], 0.02 * m.stress[a]) << "axis " << a;
  }
  EXPECT_LT(o.unbalanced_force, 0.05);
}

#ifdef _OPENMP
TEST(Determinism, SameResultsWithOneAndTwoThreads) {
  auto run = [](int threads) {
    omp_set_num_threads(threads);
    // a 70 mm cube: more spheres and interactions than kParallelMin, so every loop runs in
    // parallel, and small enough to generate quickly under the sanitizers
    Simulation sim = satdem::testing::small_sample(0.07, 0.55, 5);
    EXPECT_GT(sim.particles.size(), kParallelMin) << "the loops would run on one thread";
    sim.settings.damping = 0.2;
    shake(sim, 0.05, 3);
    for (int s = 0; s < 300; ++s) sim.step();
    return sim.particles.position;
  };
  const auto one = run(1);
  const auto two = run(2);
  omp_set_num_threads(omp_get_num_procs());
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t i = 0; i < one.size(); ++i)
    ASSERT_EQ(one[i], two[i]) << "sphere " << i;  // bitwise
}
#endif
