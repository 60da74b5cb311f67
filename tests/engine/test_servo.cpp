// The servo controller on its own: a mass on a spring pushed by a servo-driven wall must settle
// at the target force, without particles (DESIGN.md habit 6).
#include <gtest/gtest.h>

#include <cmath>

#include "engine_fixtures.hpp"
#include "loading/lab_test.hpp"
#include "loading/servo.hpp"

using satdem::ServoController;

namespace {
/// A wall at position w presses a spring of stiffness k (force k (w - x) for w > x, a mass m at
/// x tied to the ground by a second spring). The servo moves the wall to keep the spring force
/// at `target`. Returns the final force error relative to the target.
double settle(double gain, double integral_time, int steps) {
  const double k = 1e6, m = 1.0, k_ground = 3e6, target = 1e4, dt = 1e-5;
  double x = 0, v = 0, wall = 0;
  ServoController servo(gain, integral_time, 10.0);
  double force = 0;
  for (int s = 0; s < steps; ++s) {
    force = k * std::max(0.0, wall - x);
    const double a = (force - k_ground * x - 20.0 * v) / m;
    v += a * dt;
    x += v * dt;
    // the servo sees a "stress" (here a force) and answers with the outward wall velocity
    wall -= servo.update(force - target, dt) * dt;
  }
  return std::abs(force - target) / target;
}
}  // namespace

TEST(Servo, ProportionalSettlesAtTheTarget) { EXPECT_LT(settle(2e-4, 0, 200000), 1e-3); }

TEST(Servo, ProportionalIntegralSettlesAtTheTarget) { EXPECT_LT(settle(2e-4, 0.01, 200000), 1e-4); }

TEST(Servo, OutputIsSaturated) {
  ServoController servo(1.0, 0, 0.5);
  EXPECT_DOUBLE_EQ(servo.update(1e9, 1e-3), 0.5);
  EXPECT_DOUBLE_EQ(servo.update(-1e9, 1e-3), -0.5);
}

TEST(Servo, ZeroGainNeverMoves) {
  ServoController servo(0.0, 0, 1.0);
  EXPECT_DOUBLE_EQ(servo.update(123.0, 1e-3), 0.0);
}

TEST(Servo, ResponseInTransitsDoesNotDependOnTheTimeStep) {
  // test.servo_response_transits: the servo's response time is a number of wave transits, the
  // same whatever the step; test.servo_response_steps: that many steps
  auto tau = [](double dt, double transits, double* transit) {
    satdem::Simulation sim = satdem::testing::small_sample(0.025, 0.5, 11);
    sim.settings.dt = dt;
    satdem::LabTestSpec spec;
    spec.type = satdem::TestType::Triaxial;
    spec.confining_pressure = 1e6;
    spec.servo_response_transits = transits;
    satdem::LabTest test(spec);
    test.setup(sim, satdem::Vec3(0, 0, 0), satdem::Vec3(0.025, 0.025, 0.025));
    *transit = test.wave_transit_time();
    return test.servo_response_time();
  };
  double transit = 0;
  const double a = tau(1e-7, 0.4, &transit), b = tau(3e-7, 0.4, &transit);
  EXPECT_GT(transit, 0);
  EXPECT_EQ(a, b);
  EXPECT_DOUBLE_EQ(a, 0.4 * transit);
  EXPECT_DOUBLE_EQ(tau(3e-7, 0, &transit), 50 * 3e-7);  // the default: 50 steps
}
