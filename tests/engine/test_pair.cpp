// Two linked spheres pulled, pushed, sheared, bent and twisted against the analytic forces and
// moments of the elastic law (MODEL.md 2-3), and their free oscillation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "engine_fixtures.hpp"

using namespace satdem;
using satdem::testing::linked_pair;

namespace {

struct PairFixture {
  Simulation sim = linked_pair();
  const model::InteractionGeometry g() const { return sim.links.geometry[0]; }
  const model::LinkParams& p() const { return sim.settings.params; }
  /// Moves the spheres with constant velocities and spins for `steps` steps, evaluating forces
  /// after each move, as the integrator would (the increments use v dt).
  void drive(const Vec3& vb, const Vec3& wb, int steps) {
    sim.particles.velocity[1] = vb;
    sim.particles.spin[1] = wb;
    for (int s = 0; s < steps; ++s) {
      sim.particles.position[1] += vb * sim.settings.dt;
      sim.advance_interactions();
    }
  }
};

}  // namespace

TEST(LinkedPair, OneLinkWithAreaOfTheSmallerSphere) {
  PairFixture f;
  ASSERT_EQ(f.sim.links.size(), 1u);
  EXPECT_DOUBLE_EQ(f.g().area, kPi * 0.002 * 0.002);  // eq. 8
  EXPECT_DOUBLE_EQ(f.g().d0, 0.006);
}

TEST(LinkedPair, PullAndPushGiveTheLogStrainForce) {
  for (double stretch : {1.0005, 0.999, 0.98}) {
    PairFixture f;
    f.sim.particles.position[1] = f.sim.particles.position[0] + Vec3(0.006 * stretch, 0, 0);
    f.sim.compute_forces();
    const double expected = f.p().E * f.g().area * std::log(stretch);  // eq. 9, 11, 14
    // force on b is -sigma A n: pulled (stretch > 1) it points back to a (-x)
    EXPECT_NEAR(f.sim.particles.force[1].x(), -expected, 1e-12 * std::abs(expected));
    EXPECT_NEAR(f.sim.particles.force[0].x(), expected, 1e-12 * std::abs(expected));
    EXPECT_NEAR(f.sim.particles.force[1].tail<2>().norm(), 0, 1e-12 * std::abs(expected));
  }
}

TEST(LinkedPair, ShearGivesGTimesShearStrain) {
  PairFixture f;
  const int steps = 100;
  const double total = 1e-7;  // tangential displacement [m], 1.7e-5 of D0
  const Vec3 vb(0, total / (steps * f.sim.settings.dt), 0);
  f.drive(vb, Vec3::Zero(), steps);
  const double d0 = 0.006;
  // Analytic: the stored shear displacement is the tangential displacement, rotated with the
  // normal; for a displacement t << D0 its length is t to O((t/D0)^2) and it points along -n x
  // (n x y) ~ +y. F_s on b = -G A t / D0 (eq. 10, 12). Relative tolerance 1e-6 > (t/D0)^2.
  const double fs = f.p().G * f.g().area * total / d0;
  const Vec3 n = (f.sim.particles.position[1] - f.sim.particles.position[0]).normalized();
  const Vec3 force = f.sim.particles.force[1];
  const Vec3 tangential = force - force.dot(n) * n;
  EXPECT_NEAR(tangential.norm(), fs, 1e-6 * fs);
  // b moved +y relative to a: the shear force on b resists it
  EXPECT_GT(tangential.normalized().dot(Vec3(0, -1, 0)), 1 - 1e-9);
  // action and reaction
  EXPECT_NEAR((f.sim.particles.force[0] + f.sim.particles.force[1]).norm(), 0, 1e-12 * fs);
}

TEST(LinkedPair, BendingGivesKbThetaPlusTheShearCouple) {
  PairFixture f;
  const int steps = 50;
  const double theta = 2e-5;  // total rotation of b about z [rad]
  const Vec3 w(0, 0, theta / (steps * f.sim.settings.dt));
  f.drive(Vec3::Zero(), w, steps);
  const double d = 0.006, d0 = 0.006;
  const double ga = f.p().G * f.g().area;
  const double kb = model::bending_stiffness(f.p(), f.g());  // alpha_b K_s A_eq (eq. 17)
  // Rotating b in place slides its contact point (at mid-distance) by -theta D/2 along y, so
  // the link carries a shear force G A theta D / (2 D0) along +y on b besides the moment.
  const Vec3 fb(0, ga * theta * d / (2 * d0), 0);
  const Vec3 tb(0, 0, -ga * d * d * theta / (4 * d0) - kb * theta);
  const Vec3 ta(0, 0, -ga * d * d * theta / (4 * d0) + kb * theta);
  // The shear vector is carried with the pair (rotation by the mean spin about n is zero here),
  // so the only error is the O(theta^2) of the small-rotation update: relative 1e-8 is ample.
  EXPECT_NEAR((f.sim.particles.force[1] - fb).norm(), 0, 1e-8 * fb.norm());
  EXPECT_NEAR((f.sim.particles.torque[1] - tb).norm(), 0, 1e-8 * tb.norm());
  EXPECT_NEAR((f.sim.particles.torque[0] - ta).norm(), 0, 1e-8 * tb.norm());
}

TEST(LinkedPair, TwistingGivesKtTheta) {
  PairFixture f;
  const int steps = 50;
  const double theta = 3e-5;
  f.drive(Vec3::Zero(), Vec3(theta / (steps * f.sim.settings.dt), 0, 0), steps);
  const double kt = model::twisting_stiffness(f.p(), f.g());  // eq. 18
  EXPECT_NEAR(f.sim.particles.torque[1].x(), -kt * theta, 1e-9 * kt * theta);
  EXPECT_NEAR(f.sim.particles.torque[0].x(), kt * theta, 1e-9 * kt * theta);
  EXPECT_NEAR(f.sim.particles.force[1].norm(), 0, 1e-9 * kt * theta / 0.006);
}

TEST(LinkedPair, OscillatesAtTheAnalyticFrequency) {
  Simulation sim = linked_pair();
  const double d0 = 0.006;
  sim.settings.dt = 0.02 * sim.critical_time_step();
  sim.particles.position[1].x() += 1e-6 * d0;  // small amplitude: ln(D/D0) is linear to 1e-6
  const double ka = sim.settings.params.E * sim.links.geometry[0].area / d0;  // eq. 6
  const double ma = sim.particles.mass[0], mb = sim.particles.mass[1];
  const double omega = std::sqrt(ka * (ma + mb) / (ma * mb));
  // zero crossings of D - D0 (downwards), by linear interpolation
  std::vector<double> crossings;
  double prev = 1e-6 * d0, prev_t = 0;
  while (crossings.size() < 21) {
    sim.step();
    const double gap = (sim.particles.position[1] - sim.particles.position[0]).norm() - d0;
    if (prev > 0 && gap <= 0) crossings.push_back(prev_t + sim.settings.dt * prev / (prev - gap));
    prev = gap;
    prev_t = sim.time;
  }
  const double period = (crossings.back() - crossings.front()) / 20;
  // Leapfrog's frequency error is (omega dt)^2 / 24 (~1e-5 here) and the interpolated crossings
  // are good to ~(omega dt)^2 of a step: 1e-4 relative is a safe, still sharp, tolerance.
  EXPECT_NEAR(period, 2 * kPi / omega, 1e-4 * 2 * kPi / omega);
}

// The tensile rate effect through the force loop (material.tensile_dif): a saturated link opened
// at a constant speed v has the opening rate v / D0, and its largest tensile stress is the
// static E eps_0 times Malvar and Ross's DIF at that rate (model/rate_effect.hpp); off, the
// static one at any speed.
TEST(LinkedPair, OpeningRateRaisesTheTensileStrengthByTheDif) {
  for (const double rate : {1.0, 100.0}) {
    for (const bool on : {false, true}) {
      PairFixture f;
      f.sim.settings.law = "saturated";
      if (on) f.sim.settings.tensile_rate = model::malvar_ross(34);
      const double d0 = f.g().d0;
      // steps of rate x dt = 1e-7 of strain: the peak found to 1e-7 / (DIF eps_0) < 0.2 %
      f.sim.settings.dt = 1e-7 / rate;
      const double dif = on ? model::tensile_dif(f.sim.settings.tensile_rate, rate) : 1.0;
      const int steps = static_cast<int>(1.3 * dif * f.p().eps_0 / 1e-7);
      double peak = 0;
      const Vec3 vb(rate * d0, 0, 0);
      for (int s = 0; s < steps; ++s) {
        f.drive(vb, Vec3::Zero(), 1);
        peak = std::max(peak, -f.sim.particles.force[1].x() / f.g().area);
      }
      const double expected = dif * f.p().E * f.p().eps_0;
      EXPECT_NEAR(peak, expected, 2e-3 * expected) << "rate " << rate << (on ? " DIF" : "");
    }
  }
}
