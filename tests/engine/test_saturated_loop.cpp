// The engine evaluates the saturated law's links in a vectorised loop over plain doubles
// (model::saturated_link_state, with the history moved in and out around it). This checks that
// loop, link by link, against the scalar law model::saturated_link applied to the same strains and
// histories, on states spread over every branch of the law: tension below and past the elastic
// limit, links broken before and now, compaction on each phase of the envelope and on unloading
// lines, dry, wet and saturated links with and without pore water, inside and on the shear cap.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.hpp"
#include "engine_fixtures.hpp"
#include "model/saturated_law.hpp"

using namespace satdem;

namespace {

/// A unit vector perpendicular to n, from two uniform numbers.
Vec3 perpendicular(const Vec3& n, double a, double b) {
  const Vec3 t1 = n.unitOrthogonal();
  const Vec3 t2 = n.cross(t1);
  return a * t1 + b * t2;
}

struct Case {
  Simulation sim = satdem::testing::small_sample(0.025, 0.5, 5);
  std::vector<model::InteractionStrain> strain;  ///< what the scalar law is given, per link
  std::vector<model::LinkHistory> history;       ///< history before the evaluation
};

/// Spheres displaced at random (strains up to about +-5 %), the stored normal set to the current
/// one and zero velocities and spins: the engine's kinematics then carry nothing (no rotation of
/// the pair, no increment), so the strain the law sees is ln(D/D0) with the stored shear strain
/// and rotations, which the test sets at random too, as it does the histories.
Case make_case(std::uint64_t seed) {
  Case c;
  Simulation& sim = c.sim;
  sim.settings.law = "saturated";
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  for (std::size_t i = 0; i < sim.particles.size(); ++i)
    sim.particles.position[i] += 0.03 * sim.particles.radius[i] * Vec3(u(rng), u(rng), u(rng));
  const model::LinkParams& p = sim.settings.params;
  auto& L = sim.links;
  for (std::size_t k = 0; k < L.size(); ++k) {
    auto& g = L.geometry[k];
    const double pick = u01(rng);
    g.saturation = pick < 0.3 ? 0.0 : (pick < 0.5 ? 1.0 : u01(rng));
    const auto [a, b] = L.pair[k];
    const Vec3 d = sim.particles.position[b] - sim.particles.position[a];
    const Vec3 n = d.normalized();
    L.normal[k] = n;
    // shear strains up to 1e-3 (G eps up to 12 MPa, against caps of a few MPa to tens of MPa)
    L.eps_s[k] = 1e-3 * u01(rng) * perpendicular(n, u(rng), u(rng)).normalized();
    L.theta_b[k] = 1e-3 * perpendicular(n, u(rng), u(rng));
    L.theta_t[k] = 1e-3 * u(rng);
    model::LinkHistory h;
    const double hk = u01(rng);  // no damage, damaged, broken before this step
    h.kappa = hk < 0.4 ? 0.0 : (hk < 0.9 ? p.eps_f * u01(rng) : p.eps_f * (1 + u01(rng)));
    h.max_compaction = u01(rng) < 0.5 ? 0.0 : 0.05 * u01(rng);  // up to past consolidation
    h.plastic_slip = 1e-4 * u01(rng);
    L.history[k] = h;
    c.history.push_back(h);
    model::InteractionStrain s;
    s.eps_n = std::log(d.norm() / g.d0);
    s.eps_s = L.eps_s[k];
    s.theta_b = L.theta_b[k];
    s.theta_t = L.theta_t[k];
    c.strain.push_back(s);
  }
  for (std::size_t i = 0; i < sim.particles.size(); ++i) {
    sim.particles.velocity[i].setZero();
    sim.particles.spin[i].setZero();
  }
  return c;
}

}  // namespace

TEST(SaturatedLoop, EveryLinkAsTheScalarLaw) {
  Case c = make_case(7);
  Simulation& sim = c.sim;
  const model::LinkParams& p = sim.settings.params;
  auto& L = sim.links;
  ASSERT_GT(L.size(), 64u) << "several full blocks and a partial one";
  sim.advance_interactions();  // the stored state below is the evaluation's

  // Tolerances. The strains differ from the test's by rounding only: ln(D/D0) through the
  // engine's series against std::log (<= 4.4e-16 absolute) and the stored vectors carried with
  // the pair through a rotation by ~1e-16. The vectorised and the scalar law may also contract
  // a * b + c into fused multiply-adds differently (-ffp-contract=fast). The law is Lipschitz in
  // its strains with constants E, G and the cap's slope (all below 1e11 Pa), so a stress differs
  // by < 1e11 x 1e-15 = 1e-4 Pa from the strains, plus 1e-15 relative from the arithmetic.
  // Allow 1e-3 Pa absolute plus 1e-12 relative, against stresses of 1e5 to 1e9 Pa: a wrong
  // branch, a history not carried or a swapped component is off by far more.
  auto close = [](double a, double b, double scale) {
    return std::abs(a - b) <= 1e-3 + 1e-12 * scale;
  };
  int broken = 0, at_cap = 0, wet = 0, compacted = 0, damaged = 0;
  for (std::size_t k = 0; k < L.size(); ++k) {
    const model::InteractionGeometry g = L.geometry[k];
    const model::LinkResponse r = model::saturated_link(p, g, c.strain[k], c.history[k]);
    const Vec3 n = L.normal[k];
    const double A = g.area;
    const bool active = !r.broken;
    const Vec3 f = active ? Vec3(-(r.sigma_total * A) * n - A * r.sigma_s) : Vec3::Zero();
    const double scale_f = (std::abs(r.sigma_total) + r.sigma_s.norm() + 1e6) * A;  // [N]
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(close(L.force_b[k][i] / A, f[i] / A, scale_f / A))
          << "link " << k << " component " << i << ": " << L.force_b[k][i] << " against " << f[i];
    }
    // the torques: the arm is half the distance, and the moments are K theta
    const Vec3 moment_on_b = active ? Vec3(-(r.moment_b + r.moment_t * n)) : Vec3::Zero();
    const Vec3 arm =
        0.5 * (sim.particles.position[L.pair[k][1]] - sim.particles.position[L.pair[k][0]]);
    const Vec3 ta = arm.cross(-f) - moment_on_b, tb = (-arm).cross(f) + moment_on_b;
    const double scale_t = scale_f * arm.norm() + r.moment_b.norm() + std::abs(r.moment_t) + 1e-12;
    for (int i = 0; i < 3; ++i) {
      ASSERT_NEAR(L.torque_a[k][i], ta[i], 1e-11 * scale_t) << "link " << k;
      ASSERT_NEAR(L.torque_b[k][i], tb[i], 1e-11 * scale_t) << "link " << k;
    }
    // the stored state: shear strain after the return, history, flags, outputs
    for (int i = 0; i < 3; ++i) ASSERT_NEAR(L.eps_s[k][i], r.eps_s[i], 1e-15) << "link " << k;
    const model::LinkHistory& h = L.history[k];
    ASSERT_NEAR(h.kappa, r.history.kappa, 1e-15) << "link " << k;
    ASSERT_NEAR(h.max_compaction, r.history.max_compaction, 1e-15) << "link " << k;
    ASSERT_NEAR(h.plastic_slip, r.history.plastic_slip, 1e-15) << "link " << k;
    ASSERT_EQ(bool(L.state[k] & kBroken), r.broken) << "link " << k;
    ASSERT_EQ(bool(L.state[k] & kActive), !r.broken) << "link " << k;
    const bool returned = r.eps_s != c.strain[k].eps_s;
    ASSERT_EQ(bool(L.state[k] & kAtCap), !r.broken && returned) << "link " << k;
    ASSERT_NEAR(L.water_pressure[k], r.water_pressure, 1e-6 * r.water_pressure + 1e-3)
        << "link " << k;                                       // float
    ASSERT_NEAR(L.damage[k], r.damage, 1e-6) << "link " << k;  // float
    broken += r.broken;
    at_cap += !r.broken && returned;
    wet += r.water_pressure > 0;
    compacted += r.history.max_compaction > p.eps_el;
    damaged += !r.broken && r.damage > 0;
  }
  // the random states reach every branch the test is meant to cover
  EXPECT_GT(broken, 10);
  EXPECT_GT(at_cap, 10);
  EXPECT_GT(wet, 10);
  EXPECT_GT(compacted, 10);
  EXPECT_GT(damaged, 10);
  EXPECT_GT(static_cast<int>(L.size()) - broken - at_cap, 10) << "links inside the cap";
}

TEST(SaturatedLoop, WaterAtItsPoleIsANumericalErrorNotACrash) {
  // s_w = 20 puts the pole of eq. 27 at eta = 0.05, reached by a wet link compressed to 2 % past
  // consolidation; validate() refuses such parameters, so only an engine driven directly meets it
  Case c = make_case(11);
  c.sim.settings.params.s_w = 20;
  c.sim.settings.params.eps_el = 1e-3;
  c.sim.settings.params.eps_pl = 2e-3;
  EXPECT_THROW(c.sim.compute_forces(), NumericalError);
}
