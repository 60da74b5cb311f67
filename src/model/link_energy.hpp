// The energy a saturated link or residual contact stores in a given state: what it would give
// back if unloaded along its own unloading paths (the engine's energy balance: stored energy
// plus what the law dissipated equals the work the spheres did on it). Pure functions, as the
// law itself; the densities are per unit of A D0, as the law's dissipation is.
//   normal, tension: the secant line of eq. 19 returns to zero, 1/2 sigma eps;
//   normal, compression: the unloading line of slope unloading_modulus(e_max) (compression.hpp),
//     1/2 s^2 / k_u;
//   water (eq. 26-27): the integral of 3 phi p_w over the compaction past e_plC (the water is
//     elastic), by Simpson's rule on 32 intervals;
//   shear 1/2 G |eps_s|^2 (the stored strain, after the return); bending and twisting
//   1/2 K_b |theta_b|^2 + 1/2 K_t theta_t^2 (links only). A broken link stores nothing.
#pragma once

#include <algorithm>
#include <cmath>

#include "model/compression.hpp"
#include "model/elastic_law.hpp"
#include "model/interaction.hpp"
#include "model/link_params.hpp"
#include "model/tension.hpp"
#include "model/water_eos.hpp"

namespace satdem::model {

/// The water's stored energy density at the normal strain eps_n (< 0 compressed) [J/m^3].
inline double water_energy_density(const LinkParams& p, double saturation, double e_plC,
                                   double eps_n) {
  const double e = -eps_n;
  if (saturation <= 0 || e <= e_plC) return 0.0;
  constexpr int kIntervals = 32;  // even, for Simpson's rule
  const double h = (e - e_plC) / kIntervals;
  double sum = 0;
  for (int k = 0; k <= kIntervals; ++k) {
    const double w = (k == 0 || k == kIntervals) ? 1.0 : (k % 2 ? 4.0 : 2.0);
    sum += w * pore_water_unchecked(p, saturation, e_plC, -(e_plC + k * h)).stress;
  }
  return sum * h / 3.0;
}

/// The normal and shear parts shared by links and contacts: the skeleton's normal energy at
/// eps_n with the history h, the water's, and the stored shear strain's. rate_effect (the
/// tensile DIF, model/rate_effect.hpp): the damage is the one h's kappa gives (kappa is then the
/// largest eps_n / dif, not comparable with eps_n); else that of max(kappa, eps_n).
inline double normal_and_shear_energy_density(const LinkParams& p, double saturation, double eps_n,
                                              const Vec3& eps_s, const LinkHistory& h, bool tension,
                                              bool rate_effect = false) {
  double w = 0.5 * p.G * eps_s.squaredNorm();
  if (eps_n >= 0) {
    if (tension) {
      const double omega = tension_damage(p, rate_effect ? h.kappa : std::max(h.kappa, eps_n));
      w += 0.5 * tensile_stress(p, omega, eps_n) * eps_n;
    }
    return w;
  }
  const CompressionEnvelope c = compression_envelope(p, saturation);
  const double e = -eps_n;
  const double e_max = std::max(h.max_compaction, e);
  const double s = compressive_stress(c, e, e_max);
  w += 0.5 * s * s / unloading_modulus(c, e_max);
  return w + water_energy_density(p, saturation, c.e_plC, eps_n);
}

/// A saturated link's stored energy [J]; 0 once broken (kappa >= eps_f).
inline double saturated_link_energy(const LinkParams& p, const InteractionGeometry& g, double eps_n,
                                    const Vec3& eps_s, const Vec3& theta_b, double theta_t,
                                    const LinkHistory& h, bool rate_effect = false) {
  if (h.kappa >= p.eps_f) return 0.0;
  const double volume = g.area * g.d0;
  return normal_and_shear_energy_density(p, g.saturation, eps_n, eps_s, h, true, rate_effect) *
             volume +
         0.5 * bending_stiffness(p, g) * theta_b.squaredNorm() +
         0.5 * twisting_stiffness(p, g) * theta_t * theta_t;
}

/// A residual contact's stored energy [J]: compression only, no moments; 0 when apart.
inline double residual_contact_energy(const LinkParams& p, const InteractionGeometry& g,
                                      double eps_n, const Vec3& eps_s, const LinkHistory& h) {
  if (eps_n >= 0) return 0.0;
  return normal_and_shear_energy_density(p, g.saturation, eps_n, eps_s, h, false) * g.area * g.d0;
}

}  // namespace satdem::model
