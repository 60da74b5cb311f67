// The projectile in the engine (Simulation::add_projectile_forces, move_projectile) against
// analytic collisions: a rigid ball striking one free sphere head-on is a linear-spring
// collision, with the exchange of velocities of an elastic impact, the contact time
// pi sqrt(mu / k), and the momentum kept exactly; with friction and an offset, the kinetic
// energy lost is what the friction dissipated.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/simulation.hpp"

using namespace satdem;

namespace {

struct Collision {
  Simulation sim;
  double m = 0;  ///< the sphere's mass
};

/// One free sphere of radius 3 mm at the origin and a steel ball of diameter `d` and mass `M`
/// above it at `offset` from the axis, moving down at `v`, `dt_fraction` of the critical step.
Collision ball_on_sphere(double M, double v, double friction, double offset, double dt_fraction) {
  Collision c;
  Simulation& sim = c.sim;
  sim.settings.law = "elastic";
  sim.particles.resize(1);
  sim.particles.radius[0] = 0.003;
  sim.set_density(2300);
  c.m = sim.particles.mass[0];
  Projectile& p = sim.projectile;
  p.enabled = true;
  p.shape = {model::ProjectileNose::Sphere, 0.01, 0.01, 1};
  p.law = {200e9, friction};
  p.mass = M;
  p.back_axis = Vec3(0, 0, 1);
  p.tip = Vec3(offset, 0, 0.003 + 1e-5);  // 10 um above the sphere's top, offset in x
  p.velocity = Vec3(0, 0, -v);
  sim.create_links(1.0);  // one sphere: none
  sim.settings.dt = dt_fraction * sim.critical_time_step();
  sim.settings.skin = 1e-3;
  return c;
}

/// Steps until the contact has begun and ended again; returns the steps in contact.
int run_through(Simulation& sim) {
  int touching = 0;
  bool began = false;
  for (int s = 0; s < 200000; ++s) {
    sim.step();
    if (sim.projectile.touching > 0) {
      began = true;
      ++touching;
    } else if (began) {
      return touching;
    }
  }
  return -1;
}

double sphere_energy(const Simulation& sim) {
  const auto& P = sim.particles;
  return 0.5 * P.mass[0] * P.velocity[0].squaredNorm() +
         0.5 * P.inertia[0] * P.spin[0].squaredNorm();
}

}  // namespace

TEST(ProjectileEngine, HeadOnStrikeIsAnElasticCollision) {
  const double M = 0.01, v = 100;
  Collision c = ball_on_sphere(M, v, 0.0, 0.0, 0.02);
  Simulation& sim = c.sim;
  const double m = c.m;
  const int steps = run_through(sim);
  ASSERT_GT(steps, 0);
  // 1D elastic collision: v_M' = (M - m) / (M + m) v, v_m' = 2 M / (M + m) v (downwards)
  const double vp = -(M - m) / (M + m) * v, vs = -2 * M / (M + m) * v;
  // Leapfrog on a linear spring is symplectic: the energy comes back to within the error of
  // the steps at which the contact begins and ends, O(dt / T) of the energy; dt = T / 110 here
  // (0.02 of the critical step, which counts the tangential spring on the rotation too).
  EXPECT_NEAR(sim.projectile.velocity[2], vp, 2e-2 * v);
  EXPECT_NEAR(sim.particles.velocity[0][2], vs, 2e-2 * v);
  // the forces on the two are equal and opposite at every step: momentum exactly (round-off)
  const double momentum = M * sim.projectile.velocity[2] + m * sim.particles.velocity[0][2];
  EXPECT_NEAR(momentum, -M * v, 1e-12 * M * v);
  // no offset, no friction: nothing sideways, no spin, nothing dissipated
  EXPECT_NEAR(sim.particles.velocity[0].head<2>().norm(), 0.0, 1e-12 * v);
  EXPECT_EQ(sim.projectile.friction_dissipated, 0.0);
  // the contact lasts half a period of the spring with the reduced mass: pi sqrt(mu / k)
  const double k =
      model::projectile_normal_stiffness(sim.projectile.law, sim.settings.params.E, 0.003);
  const double mu = M * m / (M + m);
  const double T = kPi * std::sqrt(mu / k);
  EXPECT_NEAR(steps * sim.settings.dt, T, 2 * sim.settings.dt);
}

TEST(ProjectileEngine, HeadOnEnergyErrorShrinksWithTheTimeStep) {
  // the elastic collision's energy error is a discretisation error: a smaller step reduces it
  double previous = 1e300;
  for (double fraction : {0.2, 0.05, 0.0125}) {
    Collision c = ball_on_sphere(0.01, 100, 0.0, 0.0, fraction);
    ASSERT_GT(run_through(c.sim), 0);
    const double e0 = 0.5 * 0.01 * 100 * 100;
    const double e1 = c.sim.projectile.kinetic_energy() + sphere_energy(c.sim);
    const double error = std::abs(e1 - e0) / e0;
    EXPECT_LT(error, previous) << fraction;
    previous = error;
  }
  EXPECT_LT(previous, 5e-3);
}

TEST(ProjectileEngine, FrictionDissipatesWhatTheCollisionLoses) {
  // struck 6 mm off the axis: the contact normal is 49 degrees off the flight line, more than
  // the friction angle atan(0.3): the sphere slides along the ball
  const double M = 0.01, v = 100;
  Collision c = ball_on_sphere(M, v, 0.3, 0.006, 0.01);
  Simulation& sim = c.sim;
  ASSERT_GT(run_through(sim), 0);
  const double e0 = 0.5 * M * v * v;
  const double e1 = sim.projectile.kinetic_energy() + sphere_energy(sim);
  const double lost = e0 - e1;
  const double friction = sim.projectile.friction_dissipated;
  EXPECT_GT(friction, 1e-3 * e0);                // friction did act ...
  EXPECT_GT(sim.particles.spin[0].norm(), 0.0);  // ... and set the sphere spinning
  // the energy the velocities lost is the friction's slip work (about 0.2 % of e0: the sphere
  // is 40 times lighter than the ball), to the discretisation error of the elastic part: that
  // error is O(dt / T) of the energy the sphere takes, measured 0.4 % of the friction's work at
  // this step (2026-12-17); 2 % allows for the round-off of the sums, not for a missing term
  EXPECT_NEAR(lost, friction, 0.02 * friction) << "lost " << lost << " friction " << friction;
  // and momentum is kept whatever the friction
  const Vec3 momentum = M * sim.projectile.velocity + c.m * sim.particles.velocity[0];
  EXPECT_NEAR((momentum - Vec3(0, 0, -M * v)).norm(), 0.0, 1e-12 * M * v);
}

TEST(ProjectileEngine, ComputeForcesLeavesTheContactStateAsItWas) {
  Collision c = ball_on_sphere(0.01, 100, 0.5, 0.002, 0.02);
  Simulation& sim = c.sim;
  while (sim.projectile.touching == 0) sim.step();
  for (int s = 0; s < 5; ++s) sim.step();
  const Vec3 shear = sim.projectile.shear[0];
  const double friction = sim.projectile.friction_dissipated;
  sim.compute_forces();
  sim.compute_forces();
  EXPECT_EQ(sim.projectile.shear[0], shear);
  EXPECT_EQ(sim.projectile.friction_dissipated, friction);
}

TEST(ProjectileEngine, TimeStepCountsTheProjectilesStiffness) {
  Collision c = ball_on_sphere(0.01, 100, 0.2, 0.0, 1.0);
  const double with = c.sim.critical_time_step();
  c.sim.projectile.enabled = false;
  // a lone sphere with nothing else: no stiffness at all, no limit
  EXPECT_TRUE(std::isinf(c.sim.critical_time_step()));
  // translation: sqrt(m / k_n); rotation: sqrt(I / (k_t R^2)) = sqrt(0.4 m / ((G / E) k_n)),
  // the smaller of the two here (0.4 < G / E = 0.417)
  const double k = model::projectile_normal_stiffness(c.sim.projectile.law, 30e9, 0.003);
  const double m = c.m;
  const double expected = std::min(std::sqrt(m / k), std::sqrt(0.4 * m / (12.5 / 30.0 * k)));
  EXPECT_NEAR(with, expected, 1e-12 * expected);
}
