// Property tests of the saturated law over random strain paths (seeded, reproducible).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "model/compression.hpp"
#include "model/saturated_law.hpp"

using namespace satdem;
using namespace satdem::model;

namespace {

LinkParams random_params(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  LinkParams p = r30a7();
  p.k_p = 0.5 + 3.5 * u(rng);  // includes k_p < 1 (compaction stiffer than E)
  p.k_h = 1 + 2 * u(rng);
  p.lambda_100 = 2 * u(rng);
  p.lambda_0 = p.lambda_100 + 5 * u(rng);
  validate(p, "random");
  return p;
}

}  // namespace

// Thousands of random paths (large random jumps in tension, compression and shear, random S_r and
// parameters): the dissipated energy is never negative, the history variables never go back,
// the shear stress never exceeds the cap, a broken link stays broken with zero forces.
TEST(SaturatedProperties, DissipationNeverNegativeOnRandomPaths) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> gauss(0, 1);
  int broken_paths = 0, slipping = 0;
  for (int path = 0; path < 3000; ++path) {
    const LinkParams p = random_params(rng);
    const InteractionGeometry g{1e-5 + 1e-5 * u(rng), 4e-3 + 4e-3 * u(rng),
                                u(rng) < 0.2 ? 0.0 : u(rng)};
    LinkHistory h;
    Vec3 stored = Vec3::Zero();
    bool was_broken = false;
    double last_damage = 0;
    for (int step = 0; step < 60; ++step) {
      InteractionStrain k;
      // mostly compression down to -0.05, some tension up to 1.2 eps_f
      k.eps_n = u(rng) < 0.7 ? -0.05 * u(rng) * u(rng) : 2.4e-3 * u(rng) * u(rng);
      const double ds = std::pow(10.0, -6 + 3 * u(rng));
      k.eps_s = stored + ds * Vec3(gauss(rng), gauss(rng), gauss(rng));
      k.theta_b = 1e-3 * Vec3(gauss(rng), gauss(rng), gauss(rng));
      k.theta_t = 1e-3 * gauss(rng);
      const LinkResponse r = saturated_link(p, g, k, h);
      ASSERT_GE(r.dissipated, 0.0) << "path " << path << " step " << step;
      ASSERT_TRUE(std::isfinite(r.dissipated) && std::isfinite(r.sigma_total));
      ASSERT_GE(r.history.kappa, h.kappa);
      ASSERT_GE(r.history.max_compaction, h.max_compaction);
      ASSERT_GE(r.history.plastic_slip, h.plastic_slip);
      ASSERT_GE(r.damage, last_damage);
      ASSERT_LE(r.damage, 1.0);
      ASSERT_LE(r.sigma_s.norm(), r.shear_cap * (1 + 1e-12) + 1e-9);
      ASSERT_LE(r.sigma_total, r.sigma_n);  // water only adds compression
      ASSERT_GE(r.water_pressure, 0.0);
      if (was_broken) {
        ASSERT_TRUE(r.broken);
      }
      if (r.broken) {
        ASSERT_EQ(r.sigma_total, 0.0);
        ASSERT_EQ(r.sigma_s.norm(), 0.0);
        ASSERT_EQ(r.moment_b.norm(), 0.0);
      }
      slipping += r.history.plastic_slip > h.plastic_slip;
      was_broken = r.broken;
      last_damage = r.damage;
      h = r.history;
      stored = r.eps_s;
    }
    broken_paths += was_broken;
  }
  // the paths really exercise breakage and sliding
  EXPECT_GT(broken_paths, 100);
  EXPECT_GT(slipping, 1000);
}

// Energy balance over slow random paths: the work of the stresses (trapezoidal rule) equals the
// change of stored elastic energy plus the dissipated energy. Stored energy: tension
// (1 - omega) E eps^2 / 2, compression s^2 / (2 K_u(e_max)), shear G |eps_s|^2 / 2 (unit volume).
// phi_i = 0 removes the water term (its potential is not written here; water is elastic).
// Tolerance: the trapezoidal rule is exact on linear pieces and errs by at most K de^2 / 8 at a
// kink (K <= 90 GPa, de = 2e-6: 0.05 J/m^3) and the radial return counts G ds^2 / 2 extra per
// sliding step (ds ~ 2e-7 per axis: < 1e-3 J/m^3); with < 2e4 steps that is < 100 J/m^3 against
// dissipations of 2e3 (saturated: no compaction phase) to 3e6 J/m^3. Observed: about 1 J/m^3.
TEST(SaturatedProperties, EnergyBalanceOnSlowPaths) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> gauss(0, 1);
  for (int path = 0; path < 12; ++path) {
    LinkParams p = r30a7();
    p.phi_i = 0;
    p.k_h = path % 2 ? 1.0 : 2.5;
    const double sr = (path % 3) * 0.5;
    const InteractionGeometry g{1.0, 1.0, sr};
    const CompressionEnvelope c = compression_envelope(p, sr);
    auto stored = [&](const LinkResponse& r, double eps_n) {
      double w = 0.5 * p.G * r.eps_s.squaredNorm();
      if (eps_n >= 0) return w + 0.5 * r.sigma_n * eps_n;
      return w + 0.5 * r.sigma_n * r.sigma_n / unloading_modulus(c, r.history.max_compaction);
    };
    LinkHistory h;
    LinkResponse prev;
    double eps = 0, work = 0, dissipated = 0;
    for (int leg = 0; leg < 8; ++leg) {
      const double target = leg == 1 ? -0.03 : u(rng) < 0.3 ? 1.6e-3 * u(rng) : -0.035 * u(rng);
      const int n = static_cast<int>(std::abs(target - eps) / 2e-6) + 1;
      const double de = (target - eps) / n;
      for (int i = 0; i < n; ++i) {
        InteractionStrain k;
        k.eps_n = eps + de;
        const Vec3 ds = 2e-7 * Vec3(gauss(rng), gauss(rng), 0.3 * gauss(rng));
        k.eps_s = prev.eps_s + ds;
        const LinkResponse r = saturated_link(p, g, k, h);
        ASSERT_FALSE(r.broken);
        work += 0.5 * (prev.sigma_total + r.sigma_total) * de +
                0.5 * (prev.sigma_s + r.sigma_s).dot(ds);
        dissipated += r.dissipated;
        eps = k.eps_n;
        h = r.history;
        prev = r;
      }
    }
    const double balance = work - stored(prev, eps) - dissipated;
    EXPECT_GT(dissipated, 1e3) << "path " << path;
    EXPECT_NEAR(balance, 0.0, 100.0)
        << "path " << path << " work " << work << " dissipated " << dissipated;
  }
}
