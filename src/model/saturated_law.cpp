#include "model/saturated_law.hpp"

#include <algorithm>
#include <cmath>

#include "model/compression.hpp"
#include "model/elastic_law.hpp"
#include "model/shear_cap.hpp"
#include "model/tension.hpp"
#include "model/water_eos.hpp"

namespace satdem::model {

namespace {

/// The compressive part shared by links and contacts, eps_n < 0: skeleton stress on the envelope
/// or on the unloading line (eq. 21-23), the new largest compaction and the dissipated density.
struct Compaction {
  double sigma_n = 0;      ///< skeleton stress, tension positive (so <= 0 here) [Pa]
  double e_max = 0;        ///< largest compaction after this evaluation
  double dissipation = 0;  ///< energy density dissipated by compaction [J/m^3], >= 0
};

Compaction compact(const CompressionEnvelope& c, double eps_n, double e_max_old) {
  Compaction out;
  const double e = -eps_n;
  out.e_max = std::max(e_max_old, e);
  out.sigma_n = -compressive_stress(c, e, out.e_max);
  out.dissipation =
      std::max(0.0, compaction_dissipation(c, out.e_max) - compaction_dissipation(c, e_max_old));
  return out;
}

}  // namespace

LinkResponse saturated_link(const LinkParams& p, const InteractionGeometry& g,
                            const InteractionStrain& k, const LinkHistory& h) {
  LinkResponse r;
  r.history = h;
  r.history.eps_n_prev = k.eps_n;
  const double volume = g.area * g.d0;              // energies: stress x strain x A x D0
  const double kappa = std::max(h.kappa, k.eps_n);  // eq. 19: largest normal strain
  r.history.kappa = kappa;

  if (kappa >= p.eps_f) {  // eq. 20: omega = 1, the link is gone for good
    r.broken = true;
    r.damage = 1;
    r.history.sigma_n_prev = 0;
    if (h.kappa < p.eps_f) {  // it breaks now: damage up to eps_f, and the stored shear and
                              // rotation energy is released with the link
      const double damage_work =
          std::max(0.0, tension_dissipation(p, p.eps_f) - tension_dissipation(p, h.kappa));
      r.dissipated = (damage_work + 0.5 * p.G * k.eps_s.squaredNorm()) * volume +
                     0.5 * bending_stiffness(p, g) * k.theta_b.squaredNorm() +
                     0.5 * twisting_stiffness(p, g) * k.theta_t * k.theta_t;
    }
    return r;
  }

  const double omega = tension_damage(p, kappa);  // eq. 20
  const CompressionEnvelope c = compression_envelope(p, g.saturation);
  double density = std::max(0.0, tension_dissipation(p, kappa) - tension_dissipation(p, h.kappa));
  if (k.eps_n >= 0) {
    r.sigma_n = tensile_stress(p, omega, k.eps_n);  // eq. 19, secant to the origin
  } else {  // damage acts on tension only: a cracked link closes with its intact law
    const Compaction cp = compact(c, k.eps_n, h.max_compaction);
    r.sigma_n = cp.sigma_n;
    r.history.max_compaction = cp.e_max;
    density += cp.dissipation;
  }

  const PoreWater w = pore_water(p, g.saturation, c.e_plC, k.eps_n);  // eq. 27
  r.water_pressure = w.pressure;
  r.sigma_total = r.sigma_n - w.stress;  // eq. 26, tension positive

  // eq. 24 with the skeleton's compressive stress (effective stress), eq. 28 for lambda
  const double t = -r.sigma_n * cached_tan(p.link_friction_angle());
  const double lambda =
      sliding_coefficient(p, g.saturation, r.history.max_compaction, c.e_plC);  // eq. 28
  r.shear_cap = shear_cap(p.C_0, lambda, omega, p.E * p.eps_0, t);
  const ShearState s = radial_return(k.eps_s, p.G, r.shear_cap);  // eq. 12, radial return
  r.sigma_s = s.stress;
  r.eps_s = s.strain;
  r.history.plastic_slip += s.slip;

  r.moment_b = bending_stiffness(p, g) * k.theta_b;   // eq. 15, 17
  r.moment_t = twisting_stiffness(p, g) * k.theta_t;  // eq. 16, 18
  r.damage = omega;
  r.dissipated = (density + s.dissipation) * volume;
  r.history.sigma_n_prev = r.sigma_n;
  return r;
}

LinkResponse residual_contact(const LinkParams& p, const InteractionGeometry& g,
                              const InteractionStrain& k, const LinkHistory& h) {
  LinkResponse r;
  r.history = h;
  r.history.eps_n_prev = k.eps_n;
  r.history.sigma_n_prev = 0;
  const double volume = g.area * g.d0;
  if (k.eps_n >= 0) {  // apart: no tension, the shear spring lets its energy go
    r.dissipated = 0.5 * p.G * k.eps_s.squaredNorm() * volume;
    return r;
  }
  const CompressionEnvelope c = compression_envelope(p, g.saturation);
  const Compaction cp = compact(c, k.eps_n, h.max_compaction);  // eq. 21-23, 25
  r.sigma_n = cp.sigma_n;
  r.history.max_compaction = cp.e_max;
  const PoreWater w = pore_water(p, g.saturation, c.e_plC, k.eps_n);  // eq. 27
  r.water_pressure = w.pressure;
  r.sigma_total = r.sigma_n - w.stress;  // eq. 26

  r.shear_cap = cached_tan(p.Phi_c) * (-r.sigma_n);  // Coulomb on the skeleton stress, no cohesion
  const ShearState s = radial_return(k.eps_s, p.G, r.shear_cap);
  r.sigma_s = s.stress;
  r.eps_s = s.strain;
  r.history.plastic_slip += s.slip;
  r.dissipated = (cp.dissipation + s.dissipation) * volume;
  r.history.sigma_n_prev = r.sigma_n;
  return r;
}

}  // namespace satdem::model
