// The per-sphere pore pressure in the engine (material.water_model = "pore_pressure"): the
// pressure field of a homogeneous compaction, its neighbour average, the water force on a link
// and the water's stiffness in the critical time step. Tolerances: the homogeneous compaction is
// the same log strain on every link up to the rounding of the scaled positions (~1e-16 relative in
// D, ~1e-14 relative in ln(D / D0) ~ 1e-2), so the compaction agrees to ~1e-13 relative and the
// pressure, whose relative slope d ln p / d ln e is ~10 here, to ~1e-12: we use 1e-9 relative.
#include <gtest/gtest.h>

#include <cmath>

#include "engine_fixtures.hpp"
#include "model/pore_pressure.hpp"

using namespace satdem;

namespace {

/// A small sample, saturated, saturated law with the pore pressure, every position scaled by
/// `scale` about the centre (a homogeneous compaction of -3 ln(scale)).
Simulation compacted_sample(double scale, int smoothing) {
  Simulation sim = satdem::testing::small_sample(0.025, 0.5, 5);
  sim.settings.law = "saturated";
  sim.settings.water_model = model::WaterModel::PorePressure;
  sim.settings.pore.closure = 0.025;
  sim.settings.pore.smoothing = smoothing;
  sim.settings.link_density = 5.0;
  for (auto& s : sim.particles.saturation) s = 1.0;
  for (auto& g : sim.links.geometry) g.saturation = 1.0;
  Vec3 centre = Vec3::Zero();
  for (const Vec3& x : sim.particles.position) centre += x;
  centre /= double(sim.particles.size());
  for (Vec3& x : sim.particles.position) x = centre + scale * (x - centre);
  return sim;
}

}  // namespace

TEST(PorePressureEngine, HomogeneousCompactionGivesTheAnalyticPressureEverywhere) {
  const double scale = 0.988;
  const double compaction = -3 * std::log(scale);  // 0.036217
  const model::LinkParams p = model::r30a7();
  const double eta = (compaction - 0.025) / (1.0 * p.phi_i);
  const double expected = model::mie_gruneisen_pressure(p, eta);
  ASSERT_GT(expected, 100e6);
  for (int smoothing : {0, 1, 3}) {  // the neighbour average keeps a uniform field as it is
    Simulation sim = compacted_sample(scale, smoothing);
    sim.update_pore_pressure();
    const auto& u = sim.pore_pressure();
    ASSERT_EQ(u.size(), sim.particles.size());
    for (std::size_t i = 0; i < u.size(); ++i) {
      // a sphere without links has no compaction (none in this packing, but keep it general)
      bool linked = false;
      for (const auto& pr : sim.links.pair)
        linked = linked || pr[0] == Index(i) || pr[1] == Index(i);
      if (!linked) continue;
      ASSERT_NEAR(u[i], expected, 1e-9 * expected) << "sphere " << i << ", smoothing " << smoothing;
    }
  }
}

// material.water_lambda_gate: with S_r = 0.44 and the air closing first (air_first = 1), a
// homogeneous compaction of 0.036 is past the closure 0.025 but short of the closure plus the air,
// 0.025 + 0.56 x 0.12 = 0.092: no sphere's water carries pressure, so the "pressure" gate keeps
// every link on lambda_0 and the "compaction" gate opens on every linked sphere (exact 0 and 1:
// comparisons of the same compaction with the closure). Below the closure both stay shut.
TEST(PorePressureEngine, LambdaGateOpensOnThePressureOrOnTheClosure) {
  for (const double scale : {0.988, 0.995}) {  // compaction 0.036 and 0.015
    for (const bool on_compaction : {false, true}) {
      Simulation sim = compacted_sample(scale, 1);
      for (auto& sr : sim.particles.saturation) sr = 0.44;
      sim.settings.pore.air_first = 1;
      sim.settings.pore.lambda_on_compaction = on_compaction;
      sim.update_pore_pressure();
      const auto& u = sim.pore_pressure();
      const auto& gate = sim.lambda_gate();
      ASSERT_EQ(gate.size(), sim.particles.size());
      std::size_t open = 0;
      for (std::size_t i = 0; i < gate.size(); ++i) {
        EXPECT_EQ(u[i], 0.0) << i;
        open += gate[i] > 0;
      }
      const bool expect_open = on_compaction && scale < 0.99;
      // every sphere of the small packing has links (the test above checks the same)
      EXPECT_EQ(open, expect_open ? gate.size() : 0u)
          << "scale " << scale << ", gate on the compaction " << on_compaction;
    }
  }
}

TEST(PorePressureEngine, NeighbourAverageSpreadsALocalCompactionAndLowersItsPeak) {
  // one sphere compacted alone (its links shortened) spreads its excess over its neighbours:
  // with smoothing the peak pressure falls, the field stays non-negative
  Simulation a = compacted_sample(1.0, 0), b = compacted_sample(1.0, 1);
  for (Simulation* s : {&a, &b}) {
    // move sphere 0's linked neighbours towards it by 2 % of the distance
    for (const auto& pr : s->links.pair) {
      if (pr[0] != 0) continue;
      Vec3& x = s->particles.position[pr[1]];
      x = s->particles.position[0] + 0.98 * (x - s->particles.position[0]);
    }
    s->update_pore_pressure();
  }
  double max_a = 0, max_b = 0;
  for (double v : a.pore_pressure()) max_a = std::max(max_a, v);
  for (double v : b.pore_pressure()) {
    max_b = std::max(max_b, v);
    EXPECT_GE(v, 0.0);
  }
  EXPECT_GT(max_a, 0.0);
  EXPECT_LT(max_b, max_a);
}

TEST(PorePressureEngine, WaterForceOnALinkIsThePressureOverTheLinkDensity) {
  // a linked pair compacted by 1 %: each sphere has one link, compaction -3 ln(0.99) = 0.0302,
  // eta = (0.0302 - 0.025) / 0.12, below the design pressure; the force on b differs from the dry
  // skeleton's by A s_w along -n, s_w = 1.5 (u + u) / rho_l. Forces are sums of a few doubles: 1e-9
  // relative.
  auto make = [](bool pore, model::PorePairs pairs) {
    Simulation sim = satdem::testing::linked_pair();
    sim.settings.law = "saturated";
    if (pore) {
      sim.settings.water_model = model::WaterModel::PorePressure;
      sim.settings.pore.pairs = pairs;
      sim.settings.pore.closure = 0.025;
      sim.settings.pore.smoothing = 1;
      sim.settings.link_density = 4.0;
      for (auto& s : sim.particles.saturation) s = 1.0;
      sim.links.geometry[0].saturation = 1.0;
    }
    const Vec3 x0 = sim.particles.position[0];
    sim.particles.position[1] = x0 + 0.99 * (sim.particles.position[1] - x0);
    sim.compute_forces();
    return sim;
  };
  const Simulation dry = make(false, model::PorePairs::Intact);
  const Simulation wet = make(true, model::PorePairs::Intact);
  const Simulation initial = make(true, model::PorePairs::Initial);
  const model::LinkParams p = model::r30a7();
  const double compaction = -3 * std::log(0.99);
  const double u = model::mie_gruneisen_pressure(p, (compaction - 0.025) / p.phi_i);
  ASSERT_GT(u, 10e6);
  ASSERT_LT(u, 1e9);
  const double sw = 1.5 * 2 * u / 4.0;
  const double A = wet.links.geometry[0].area;
  const Vec3 df = wet.particles.force[1] - dry.particles.force[1];
  EXPECT_NEAR(df[0], A * sw, 1e-9 * A * sw);  // pushes b away from a (+x)
  EXPECT_NEAR(df[1], 0.0, 1e-12 * A * sw);
  EXPECT_NEAR(df[2], 0.0, 1e-12 * A * sw);
  EXPECT_NEAR(wet.pore_pressure()[0], u, 1e-9 * u);
  EXPECT_NEAR(wet.links.water_pressure[0], u, 1e-6 * u);  // stored as float
  // the initial pairs carry the potential's force 1.5 A D0 (ub_a + ub_b) / (rho_l D): with one
  // pair and one pass, ub = (W / 2W) u + (W / 2W) u = u, and D0 / D = 1 / 0.99
  const Vec3 di = initial.particles.force[1] - dry.particles.force[1];
  EXPECT_NEAR(di[0], A * sw / 0.99, 1e-9 * A * sw);
  EXPECT_NEAR(di[1], 0.0, 1e-12 * A * sw);
  EXPECT_NEAR(di[2], 0.0, 1e-12 * A * sw);
}

TEST(PorePressureEngine, CriticalTimeStepIncludesTheWaterStiffness) {
  Simulation sim = satdem::testing::linked_pair();
  sim.settings.law = "saturated";
  const double dry = sim.critical_time_step();
  sim.settings.water_model = model::WaterModel::PorePressure;
  sim.settings.link_density = 4.0;
  EXPECT_EQ(sim.critical_time_step(), dry);  // S_r = 0: no water, no stiffness
  for (auto& s : sim.particles.saturation) s = 1.0;
  sim.links.geometry[0].saturation = 1.0;
  const model::LinkParams& p = sim.settings.params;
  const auto& g = sim.links.geometry[0];
  // the translation of the lighter sphere (b, radius 2 mm) limits both: sqrt(m / (k_n + k_w))
  const double kn = std::max(1.0, p.k_h) * p.E * g.area / g.d0;
  const double tangent = model::mie_gruneisen_tangent(
      p, model::mie_gruneisen_compression_at(p, sim.settings.pore.design_pressure));
  const double kw = model::pore_water_stiffness(g.area, g.d0, tangent, 1.0, p.phi_i, 4.0);
  const double m = sim.particles.mass[1];
  const double wall = 0;  // no walls in the pair
  const double expected_translation = std::sqrt(m / (kn + kw + wall));
  const double wet = sim.critical_time_step();
  EXPECT_LT(wet, dry);
  // the step is the smaller of the translation and rotation limits; the rotation one is unchanged
  EXPECT_LE(wet, expected_translation * (1 + 1e-12));
  EXPECT_NEAR(wet, std::min(dry, expected_translation), 1e-12 * wet);
}

namespace {

/// The water's energy sum_i V_i Phi(e_i) of material.water_pairs = "initial", V_i = W_i /
/// (2 rho_l), Phi(e) = S_r phi_i int_0^eta p(eta') d eta', from the spheres' pressures (eta from
/// p by inverting eq. 27, below the design pressure) and Simpson's rule (2000 intervals: error
/// ~1e-13 relative for this smooth integrand).
double water_energy(Simulation& sim, const std::vector<double>& weight) {
  sim.update_pore_pressure();
  const model::LinkParams& p = sim.settings.params;
  double e = 0;
  const auto& u = sim.pore_pressure();
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (u[i] <= 0) continue;
    const double eta = model::mie_gruneisen_compression_at(p, u[i]);
    const int m = 2000;
    const double h = eta / m;
    double integral = model::mie_gruneisen_pressure(p, 0) + model::mie_gruneisen_pressure(p, eta);
    for (int j = 1; j < m; ++j)
      integral += (j % 2 ? 4 : 2) * model::mie_gruneisen_pressure(p, j * h);
    integral *= h / 3;
    e += weight[i] / (2 * sim.settings.link_density) * sim.particles.saturation[i] * p.phi_i *
         integral;
  }
  return e;
}

}  // namespace

void check_potential(model::PorePairs pairs);

TEST(PorePressureEngine, InitialPairsForcesAreThoseOfThePotential) {
  check_potential(model::PorePairs::Initial);
}

TEST(PorePressureEngine, DeformationForcesAreThoseOfThePotential) {
  check_potential(model::PorePairs::Deformation);
}

TEST(PorePressureEngine, DeformationMeasureIsExactForAHomogeneousCompaction) {
  // F_i = scale I for every sphere: the compaction is -3 ln(scale), the pressure the analytic one
  Simulation sim = compacted_sample(0.988, 1);
  sim.settings.pore.pairs = model::PorePairs::Deformation;
  sim.update_pore_pressure();
  const model::LinkParams p = model::r30a7();
  const double expected =
      model::mie_gruneisen_pressure(p, (-3 * std::log(0.988) - 0.025) / p.phi_i);
  std::vector<int> count(sim.particles.size(), 0);
  for (const auto& pr : sim.links.pair) {
    ++count[pr[0]];
    ++count[pr[1]];
  }
  std::size_t checked = 0;
  for (std::size_t i = 0; i < count.size(); ++i) {
    if (count[i] < 4) continue;  // fewer neighbours may not span 3-D: no F, no water
    ASSERT_NEAR(sim.pore_pressure()[i], expected, 1e-9 * expected) << "sphere " << i;
    ++checked;
  }
  EXPECT_GT(checked, count.size() / 2);
}

void check_potential(model::PorePairs pairs) {
  // A compacted sample with random displacements (a non-uniform pressure), smoothing 1: the water
  // force on a sphere must be minus the gradient of the water's energy. Central differences with
  // h = 1e-8 m (a strain of ~2e-6): truncation ~h^2 relative, rounding of an energy of ~1e3 J
  // over 2h ~1e-5 N against forces of ~1e3 N; the pressures' inversion (1e-12 in eta) adds less.
  // 1e-4 relative (plus 1e-3 of the largest component) is far below the few-% differences a
  // non-potential force shows (the one-way average, or a D0 / D factor left out).
  Simulation sim = compacted_sample(0.985, 1);
  sim.settings.pore.pairs = pairs;
  std::uint64_t state = 7;
  auto next = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return double(state >> 11) / double(1ULL << 53) - 0.5;
  };
  for (Vec3& x : sim.particles.position) x += 2e-5 * Vec3(next(), next(), next());
  std::vector<double> weight(sim.particles.size(), 0.0);
  for (std::size_t k = 0; k < sim.links.size(); ++k)
    for (Index i : sim.links.pair[k])
      weight[i] += sim.links.geometry[k].area * sim.links.geometry[k].d0;
  sim.update_pore_pressure();
  double largest = 0;
  for (double v : sim.pore_pressure()) largest = std::max(largest, v);
  ASSERT_GT(largest, 50e6);
  ASSERT_LT(largest, 1e9);  // below the design pressure: eq. 27 itself
  for (auto& f : sim.particles.force) f.setZero();
  sim.add_pore_pair_forces();
  const std::vector<Vec3> force = sim.particles.force;
  double fmax = 0;
  for (const Vec3& f : force) fmax = std::max(fmax, f.cwiseAbs().maxCoeff());
  ASSERT_GT(fmax, 0.0);
  const double h = 1e-8;
  for (std::size_t i : {std::size_t{0}, sim.particles.size() / 3, sim.particles.size() / 2}) {
    for (int a = 0; a < 3; ++a) {
      Simulation s = sim;
      s.particles.position[i][a] += h;
      const double up = water_energy(s, weight);
      s.particles.position[i][a] -= 2 * h;
      const double down = water_energy(s, weight);
      const double gradient = -(up - down) / (2 * h);
      EXPECT_NEAR(force[i][a], gradient, 1e-4 * std::abs(gradient) + 1e-3 * fmax)
          << "sphere " << i << " axis " << a;
    }
  }
}
