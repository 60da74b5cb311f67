// The stress carried by the links inside the sample, away from the walls, against the stress the
// walls apply: an independent check (the whole-sample Love-Weber average of test_conservation.cpp
// includes the sphere-wall contacts, so at rest it equals the wall stress by the divergence
// theorem almost whatever the links do).
#include <gtest/gtest.h>

#include "engine_fixtures.hpp"
#include "loading/lab_test.hpp"

using namespace satdem;

// Quasi-oedometric elastic compression (axial strain 2e-4, lateral walls fixed: an anisotropic
// stress), then the walls are held and the sample settles. For each axis a, the slab S_a is the
// central half of the sample along a and its whole cross-section across. At rest, the force
// through every plane normal to a equals the force on the a walls (equilibrium; the other walls
// are frictionless, so they push across a only), so the average of sigma_aa over S_a is the wall
// stress exactly. Its estimate from the links alone is (1 / V_S) times the sum of l_a f_a over
// the links whose midpoint lies in S_a (l = x_b - x_a, f the force on b, compression positive):
// each link is counted whole or not at all at the two faces of the slab, an error of the order of
// (links cut by a face) / (links in the slab) times the fluctuation of the per-link term, about
// 2 % at most (measured: 0.1-0.4 %); the tolerance is 2 %. The shear components over the same
// slabs must stay below 2 % of the mean stress. (A central box instead of a slab reads 8-14 % more:
// the looser packing near the walls carries less, so the stress is not homogeneous across the
// section.)
TEST(LoveWeber, InteriorLinksCarryTheWallStress) {
  const sample::Sample& smp = satdem::testing::default_sample();
  Simulation sim = satdem::testing::simulation_of(smp);
  const Measures m = satdem::testing::load_hold_and_settle(sim, smp, TestType::Oedometric);
  ASSERT_EQ(sim.observe().active_contacts, 0u)
      << "elastic and small strain: the links carry everything";
  ASSERT_GT(m.stress[2], 1.2 * m.stress[0]) << "the test is meant to be anisotropic";
  const double mean = (m.stress[0] + m.stress[1] + m.stress[2]) / 3;

  const Vec3 size = smp.box_size();  // the strain of 2e-4 changes it by 2e-4: negligible here
  for (int a = 0; a < 3; ++a) {
    const double lo = smp.box_lo[a] + 0.25 * size[a], hi = smp.box_lo[a] + 0.75 * size[a];
    Mat3 sum = Mat3::Zero();
    std::size_t n = 0;
    for (std::size_t k = 0; k < sim.links.size(); ++k) {
      const auto [i, j] = sim.links.pair[k];
      const Vec3 l = sim.particles.position[j] - sim.particles.position[i];
      const double mid = sim.particles.position[i][a] + 0.5 * l[a];
      if (mid < lo || mid > hi) continue;
      sum += l * sim.links.force_b[k].transpose();
      ++n;
    }
    ASSERT_GT(n, 5000u);
    const Mat3 sigma = sum / (0.5 * size.prod());
    EXPECT_NEAR(sigma(a, a), m.stress[a], 0.02 * m.stress[a])
        << "axis " << a << ", " << n << " links";
    for (int c = 0; c < 3; ++c) {
      if (c == a) continue;
      EXPECT_LT(std::abs(sigma(a, c)), 0.02 * mean) << "component " << a << c;
    }
  }
}
