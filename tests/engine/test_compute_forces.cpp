// Simulation::compute_forces() evaluates the forces without moving anything: called twice it
// gives the same forces and leaves the interactions' stored state as it found it, and its forces
// are those the force stage of a step (advance_interactions()) computes from the same state.
#include <gtest/gtest.h>

#include <cstring>

#include "engine_fixtures.hpp"

using namespace satdem;

namespace {

/// The stored state of the interactions, compared bit for bit.
struct Stored {
  std::vector<Vec3> normal, eps_s, theta_b;
  std::vector<double> theta_t;
  std::vector<model::LinkHistory> history;
  std::vector<std::uint8_t> state;
  explicit Stored(const Interactions& in)
      : normal(in.normal),
        eps_s(in.eps_s),
        theta_b(in.theta_b),
        theta_t(in.theta_t),
        history(in.history),
        state(in.state) {}
  bool operator==(const Stored& o) const {
    auto same = [](const auto& a, const auto& b) {
      return a.size() == b.size() &&
             (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0);
    };
    return same(normal, o.normal) && same(eps_s, o.eps_s) && same(theta_b, o.theta_b) &&
           same(theta_t, o.theta_t) && same(history, o.history) && same(state, o.state);
  }
};

/// A sample whose spheres move and spin (a shear increment on every link at each evaluation).
Simulation moving_sample() {
  Simulation sim = satdem::testing::small_sample(0.025, 0.5, 5);
  auto& P = sim.particles;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const double s = double(i % 7) - 3.0;
    P.velocity[i] = Vec3(1e-3 * s, -2e-3 * s, 5e-4);
    P.spin[i] = Vec3(0.1 * s, 0.05, -0.2 * s);
  }
  // a first step's worth of history, so that the stored vectors are not all zero
  sim.advance_interactions();
  return sim;
}

}  // namespace

TEST(ComputeForces, TwiceGivesTheSameForcesAndState) {
  Simulation sim = moving_sample();
  ASSERT_GT(sim.links.size(), 300u);
  const Stored links0(sim.links), contacts0(sim.contacts);
  sim.compute_forces();
  const std::vector<Vec3> f1 = sim.particles.force, t1 = sim.particles.torque;
  EXPECT_TRUE(Stored(sim.links) == links0) << "compute_forces() changed the links' stored state";
  EXPECT_TRUE(Stored(sim.contacts) == contacts0)
      << "compute_forces() changed the contacts' stored state";
  sim.compute_forces();
  EXPECT_TRUE(Stored(sim.links) == links0);
  std::size_t nonzero = 0;
  for (std::size_t i = 0; i < f1.size(); ++i) {
    ASSERT_EQ(sim.particles.force[i], f1[i]) << "sphere " << i;
    ASSERT_EQ(sim.particles.torque[i], t1[i]) << "sphere " << i;
    nonzero += f1[i].norm() > 0;
  }
  EXPECT_GT(nonzero, f1.size() / 2) << "the motion loads the sample";
}

TEST(ComputeForces, SameForcesAsTheForceStageOfAStep) {
  Simulation sim = moving_sample();
  sim.compute_forces();
  const std::vector<Vec3> f = sim.particles.force;
  const Stored before(sim.links);
  sim.advance_interactions();  // the same evaluation, which keeps the new state
  for (std::size_t i = 0; i < f.size(); ++i)
    ASSERT_EQ(sim.particles.force[i], f[i]) << "sphere " << i;
  EXPECT_FALSE(Stored(sim.links) == before)
      << "the step's evaluation stores this step's increments";
}
