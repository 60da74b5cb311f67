// The stored energy of a link (model/link_energy.hpp) with the law's dissipation closes the work
// done on it: along strain paths through every branch of the law (compaction past
// consolidation, unloading, reloading, tension, damage, breaking, slip on the shear cap, the
// water of a saturated link), the trapezoid integral of sigma d(eps) A D0 equals the stored energy
// at the end plus the sum of what each evaluation dissipated.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "model/link_energy.hpp"
#include "model/saturated_law.hpp"

namespace satdem::model {
namespace {

struct PathResult {
  double work = 0, stored = 0, dissipated = 0, by_mechanism = 0;
};

/// Drives one link through the normal strain targets `eps` (piecewise linear, `steps` steps per
/// leg) with a shear strain rate `shear_per_step` along x and a bending rate, integrating the work.
PathResult drive(const LinkParams& p, const InteractionGeometry& g, const std::vector<double>& eps,
                 int steps, double shear_per_step, double bend_per_step, bool contact) {
  PathResult out;
  LinkHistory h;
  InteractionStrain k;
  LinkResponse prev;  // zero stresses at the start
  const double volume = g.area * g.d0;
  double e_prev = 0;
  for (std::size_t leg = 0; leg < eps.size(); ++leg) {
    const double from = leg == 0 ? 0.0 : eps[leg - 1];
    for (int s = 1; s <= steps; ++s) {
      const double e = from + (eps[leg] - from) * s / steps;
      const Vec3 d_shear(shear_per_step, 0, 0);
      const Vec3 d_bend(0, bend_per_step, 0);
      k.eps_n = e;
      k.eps_s += d_shear;
      k.theta_b += contact ? Vec3::Zero() : d_bend;
      const LinkResponse r = contact ? residual_contact(p, g, k, h) : saturated_link(p, g, k, h);
      // dW = sigma_total d(eps) V + sigma_s . d(eps_s) V + M_b . d(theta_b), trapezoid
      out.work += 0.5 * (prev.sigma_total + r.sigma_total) * (e - e_prev) * volume;
      out.work += 0.5 * (prev.sigma_s + r.sigma_s).dot(d_shear) * volume;
      if (!contact) out.work += 0.5 * (prev.moment_b + r.moment_b).dot(d_bend);
      out.dissipated += r.dissipated;
      out.by_mechanism += r.dissipated_damage + r.dissipated_compaction + r.dissipated_slip;
      h = r.history;
      k.eps_s = r.eps_s;  // the stored strain after the return
      if (r.broken) {
        k.eps_s.setZero();
        k.theta_b.setZero();
      }
      prev = r;
      e_prev = e;
    }
  }
  out.stored = contact ? residual_contact_energy(p, g, k.eps_n, k.eps_s, h)
                       : saturated_link_energy(p, g, k.eps_n, k.eps_s, k.theta_b, k.theta_t, h);
  return out;
}

LinkParams r30a7_like() {
  LinkParams p;  // the defaults: E 30 GPa, eps_el 2e-3, eps_pl 2e-2, eps_f 2e-3 ...
  return p;
}

}  // namespace

TEST(LinkEnergy, CompactionUnloadingAndReloadingCloseTheWork) {
  const LinkParams p = r30a7_like();
  const InteractionGeometry g{kPi * 9e-6, 0.006, 0.0};
  // into the compaction phase and past consolidation, back, and further again, with slip
  const PathResult r = drive(p, g, {-0.03, -0.01, -0.035, -0.005}, 20000, 2e-7, 1e-7, false);
  ASSERT_GT(r.dissipated, 0.1 * r.work);  // the path does dissipate
  // the trapezoid rule's error is O(h^2) per corner of the path: 1e-6 of the work at 20,000
  // steps per leg; the shear return's dissipation (slip x mean of trial and final stress) is
  // exact to O(slip^2) per step
  EXPECT_NEAR(r.stored + r.dissipated, r.work, 1e-5 * r.work)
      << "stored " << r.stored << " dissipated " << r.dissipated << " work " << r.work;
  EXPECT_NEAR(r.by_mechanism, r.dissipated, 1e-12 * r.dissipated);
}

TEST(LinkEnergy, TensionDamageAndBreakingCloseTheWork) {
  const LinkParams p = r30a7_like();
  const InteractionGeometry g{kPi * 9e-6, 0.006, 0.0};
  // loaded in tension past the peak, unloaded (secant), reloaded to breaking, then closed again
  const PathResult r =
      drive(p, g, {0.4 * p.eps_f, 0.1 * p.eps_f, 1.2 * p.eps_f, -0.001}, 20000, 1e-8, 1e-8, false);
  // the step in which it breaks has a jump of the stress, which the trapezoid halves: an error
  // of half that step's work, O(1 / steps) = 1e-5 of the total here (measured 1.2e-5)
  EXPECT_NEAR(r.stored + r.dissipated, r.work, 5e-5 * std::abs(r.work))
      << "stored " << r.stored << " dissipated " << r.dissipated << " work " << r.work;
  EXPECT_EQ(r.stored, 0.0);  // broken: nothing left
}

TEST(LinkEnergy, SaturatedLinkStoresTheWatersWork) {
  LinkParams p = r30a7_like();
  const InteractionGeometry g{kPi * 9e-6, 0.006, 1.0};
  // a saturated link consolidates at eps_el: the water then carries pressure (eq. 26-27)
  const PathResult r = drive(p, g, {-0.02, -0.004, -0.025}, 20000, 0.0, 0.0, false);
  const double water =
      water_energy_density(p, 1.0, consolidation_strain(p, 1.0), -0.025) * g.area * g.d0;
  EXPECT_GT(water, 0.0);
  EXPECT_NEAR(r.stored + r.dissipated, r.work, 1e-5 * r.work)
      << "stored " << r.stored << " (water " << water << ") dissipated " << r.dissipated << " work "
      << r.work;
}

TEST(LinkEnergy, ResidualContactClosesTheWork) {
  const LinkParams p = r30a7_like();
  const InteractionGeometry g{kPi * 9e-6, 0.006, 0.5};
  // pressed, sheared on its Coulomb cap, released past contact (its shear energy goes)
  const PathResult r = drive(p, g, {-0.01, -0.002, -0.012, 0.001}, 20000, 3e-7, 0.0, true);
  ASSERT_GT(r.dissipated, 0.0);
  // the separation step is a jump of the stress too (as the breaking in the test above): 3e-5
  // of the work measured at 20,000 steps per leg
  EXPECT_NEAR(r.stored + r.dissipated, r.work, 1e-4 * r.work)
      << "stored " << r.stored << " dissipated " << r.dissipated << " work " << r.work;
}

}  // namespace satdem::model
