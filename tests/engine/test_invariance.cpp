// A rigid-body motion gives no force (MODEL.md 2): translation and rotation of a linked pair
// and of a whole sample, driven kinematically so that the positions are exactly rigid.
#include <gtest/gtest.h>

#include <cmath>

#include "engine_fixtures.hpp"

using namespace satdem;

namespace {

/// Drives every sphere along x(t) = c + R(t) (x0 - c) + u t with spin w, evaluating the forces
/// each step; returns the largest |force| and |torque| seen, relative to the force and torque
/// scales E A_eq and E A_eq D0 times the rotation angle reached.
std::pair<double, double> rigid_motion(Simulation& sim, const Vec3& u, const Vec3& w, int steps) {
  auto& P = sim.particles;
  const std::vector<Vec3> x0 = P.position;
  Vec3 c = Vec3::Zero();
  for (const auto& x : x0) c += x;
  c /= double(x0.size());
  const double dt = sim.settings.dt;
  double max_f = 0, max_t = 0;
  std::vector<Vec3> prev = x0;
  for (int s = 1; s <= steps; ++s) {
    const double angle = w.norm() * s * dt;
    const Eigen::AngleAxisd rot(angle, w.norm() > 0 ? Vec3(w.normalized()) : Vec3::UnitX());
    for (std::size_t i = 0; i < x0.size(); ++i) {
      P.position[i] = c + rot * (x0[i] - c) + u * (s * dt);
      P.velocity[i] = (P.position[i] - prev[i]) / dt;  // the half-step velocity that moved it
      P.spin[i] = w;
      prev[i] = P.position[i];
    }
    sim.advance_interactions();
    for (std::size_t i = 0; i < x0.size(); ++i) {
      max_f = std::max(max_f, P.force[i].norm());
      max_t = std::max(max_t, P.torque[i].norm());
    }
  }
  const auto& g = sim.links.geometry[0];
  const double angle = std::max(w.norm() * steps * dt, 1e-300);
  const double fscale = sim.settings.params.E * g.area * std::max(angle, 1e-3);
  return {max_f / fscale, max_t / (fscale * g.d0)};
}

}  // namespace

// Relative 1e-9 (the bound): a rigid rotation leaves D exactly unchanged up to round-off
// (1e-16), and the shear update is exact to O(dtheta^3) per step, 1e-15 for dtheta = 1e-5.
TEST(RigidBodyMotion, PairTranslationGivesNoForce) {
  Simulation sim = satdem::testing::linked_pair();
  const auto [f, t] = rigid_motion(sim, Vec3(3.0, -2.0, 1.0), Vec3::Zero(), 200);
  EXPECT_LT(f, 1e-9);
  EXPECT_LT(t, 1e-9);
}

TEST(RigidBodyMotion, PairRotationGivesNoForce) {
  Simulation sim = satdem::testing::linked_pair();
  const double dt = sim.settings.dt;
  const Vec3 w = Vec3(0.3, -1.0, 0.7).normalized() * (1e-5 / dt);  // 1e-5 rad per step
  const auto [f, t] = rigid_motion(sim, Vec3(0.5, 0, 0), w, 2000);
  EXPECT_LT(f, 1e-9);
  EXPECT_LT(t, 1e-9);
}

TEST(RigidBodyMotion, SampleRotationGivesNoForce) {
  Simulation sim = satdem::testing::small_sample(0.025, 0.5, 5);
  ASSERT_GT(sim.links.size(), 300u);
  const double dt = sim.settings.dt;
  const Vec3 w = Vec3(1.0, 0.2, -0.4).normalized() * (1e-5 / dt);
  const auto [f, t] = rigid_motion(sim, Vec3(0, 1.0, 0), w, 1000);
  EXPECT_LT(f, 1e-9);
  EXPECT_LT(t, 1e-9);
}

// The tests above start from a pair at rest: its stored shear is zero, and a zero vector is the
// same carried or not. Here the pair is sheared first, then turned rigidly by 0.3 rad about an
// axis that is neither the normal nor perpendicular to it (both parts of the carrying, the turn
// of the normal and the twist about it, are used): the force on b must turn with the pair,
// f = R f_0. Were the stored shear left fixed in space, or only its twist part skipped, the force
// would be off R f_0 by about the angle times |f_0| (10 to 30 %). Carried, each step is exact to
// O(dtheta^3) = 1e-15 in strain (dtheta = 1e-5), at most 3e-11 over the 30,000 steps, against a
// stored shear strain of 1.7e-3: 2e-8 relative; the bound 1e-6 tells the two apart by 1e5.
TEST(RigidBodyMotion, StoredShearTurnsWithThePair) {
  Simulation sim = satdem::testing::linked_pair();
  auto& P = sim.particles;
  const double dt = sim.settings.dt;
  // 1. shear: b moves 1e-5 m along y (1.7e-3 of D0; the elastic law has no cap), a stays
  const int shear_steps = 100;
  P.velocity[1] = Vec3(0, 1e-5 / (shear_steps * dt), 0);
  for (int s = 0; s < shear_steps; ++s) {
    P.position[1] += P.velocity[1] * dt;
    sim.advance_interactions();
  }
  P.velocity[1].setZero();
  const Vec3 f0 = P.force[1];
  ASSERT_GT(std::abs(f0.y()), 0.99 * f0.norm()) << "the pair carries a shear force";
  // 2. turn the sheared pair rigidly about its centre, 1e-5 rad per step
  const int steps = 30000;
  const Vec3 axis = Vec3(1.0, 0.5, 0.8).normalized();
  const Vec3 w = axis * (1e-5 / dt);
  (void)rigid_motion(sim, Vec3::Zero(), w, steps);
  const Eigen::AngleAxisd rot(w.norm() * steps * dt, axis);
  EXPECT_LT((P.force[1] - rot * f0).norm(), 1e-6 * f0.norm())
      << "force " << P.force[1].transpose() << ", turned f_0 " << (rot * f0).transpose();
}

// A sample as linked (every link at its creation distance D0, nothing moving) carries no force
// and no torque, exactly: the force loop measures D with the same expression as create_links().
// Exactly zero matters with local damping, whose sign(v) turns round-off at rest into motion.
TEST(RestState, SampleAsLinkedHasExactlyNoForce) {
  Simulation sim = satdem::testing::small_sample(0.025, 0.5, 5);
  ASSERT_GT(sim.links.size(), 300u);
  sim.compute_forces();
  for (std::size_t i = 0; i < sim.particles.size(); ++i) {
    ASSERT_EQ(sim.particles.force[i], Vec3::Zero()) << "sphere " << i;
    ASSERT_EQ(sim.particles.torque[i], Vec3::Zero()) << "sphere " << i;
  }
}
