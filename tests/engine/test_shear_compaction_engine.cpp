// The spheres' distortion in the engine (link.shear_compaction > 0): the best-fit deformation
// gradient of each sphere's intact links is exact for a homogeneous deformation, so every sphere
// with three independent links shows the distortion of the applied F (to the rounding of the
// positions, ~1e-16 relative in the pair vectors, against distortions of ~1e-2: 1e-9 relative).
#include <gtest/gtest.h>

#include "engine_fixtures.hpp"
#include "model/distortion.hpp"

using namespace satdem;

namespace {

Simulation deformed_sample(const Mat3& F) {
  Simulation sim = satdem::testing::small_sample(0.025, 0.5, 5);
  sim.settings.law = "saturated";
  sim.settings.params.shear_compaction = 0.5;
  for (std::size_t i = 0; i < sim.particles.size(); ++i) {
    sim.particles.initial_position[i] = sim.particles.position[i];
    sim.particles.position[i] = F * sim.particles.position[i];
  }
  return sim;
}

}  // namespace

TEST(ShearCompactionEngine, DistortionOfAHomogeneousDeformationIsExact) {
  Mat3 F = Mat3::Identity();
  F(0, 2) = 0.02;                              // a shear
  F = Vec3(0.99, 1.0, 1.01).asDiagonal() * F;  // and an unequal stretch
  F = Eigen::AngleAxisd(0.4, Vec3(0, 1, 1).normalized()).toRotationMatrix() * F;
  Simulation sim = deformed_sample(F);
  ASSERT_TRUE(sim.uses_sphere_distortion());
  sim.update_sphere_distortion();
  const double expected = model::equivalent_deviatoric_strain(F);
  ASSERT_GT(expected, 0.005);
  std::size_t fitted = 0;
  for (std::size_t i = 0; i < sim.particles.size(); ++i) {
    const double d = sim.sphere_distortion()[i];
    if (d == 0) continue;  // fewer than three independent links
    ASSERT_NEAR(d, expected, 1e-9 * expected) << "sphere " << i;
    ++fitted;
  }
  EXPECT_GT(fitted, sim.particles.size() / 2);
}

TEST(ShearCompactionEngine, RigidMotionAndBrokenLinksGiveNoDistortion) {
  const Mat3 R = Eigen::AngleAxisd(1.1, Vec3(1, -2, 0.5).normalized()).toRotationMatrix();
  Simulation sim = deformed_sample(R);
  sim.update_sphere_distortion();
  // F is R to the rounding of the fit (~1e-15), so F^T F - I and its deviator are ~1e-15:
  // 1e-12 leaves room for the inverse of M and is far below a real one (0.005 in the test above)
  for (double d : sim.sphere_distortion()) ASSERT_NEAR(d, 0.0, 1e-12);
  // every link broken: no neighbourhood, no distortion (the fit is skipped, not divided by 0)
  Mat3 F = Mat3::Identity();
  F(0, 1) = 0.05;
  Simulation broken = deformed_sample(F);
  for (auto& st : broken.links.state) st |= kBroken;
  broken.update_sphere_distortion();
  for (double d : broken.sphere_distortion()) ASSERT_EQ(d, 0.0);
}
