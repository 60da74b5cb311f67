#include "model/saturated_law.hpp"

#include <algorithm>
#include <cmath>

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
  const SaturatedLinkState s = saturated_link_state(
      p, cached_tan(p.link_friction_angle()), g.area, g.d0, g.saturation, k.eps_n, k.eps_s[0],
      k.eps_s[1], k.eps_s[2], k.theta_b[0], k.theta_b[1], k.theta_b[2], k.theta_t, h.kappa,
      h.max_compaction, -1, k.dif, 1.0 / k.dif, h.shear_compaction, k.distortion, h.distortion_max);
  if (s.pole != 0)
    (void)pore_water(p, g.saturation, consolidation_strain(p, g.saturation), k.eps_n);  // throws
  LinkResponse r;
  r.sigma_n = s.sigma_n;
  r.water_pressure = s.water_pressure;
  r.sigma_total = s.sigma_total;
  r.sigma_s = Vec3(s.sx, s.sy, s.sz);
  r.eps_s = Vec3(s.ex, s.ey, s.ez);
  r.shear_cap = s.shear_cap;
  r.moment_b = Vec3(s.mbx, s.mby, s.mbz);
  r.moment_t = s.mt;
  r.damage = s.damage;
  r.dissipated = s.dissipated;
  r.dissipated_damage = s.dissipated_damage;
  r.dissipated_compaction = s.dissipated_compaction;
  r.dissipated_slip = s.dissipated_slip;
  r.broken = s.broken != 0;
  r.history = saturated_link_history(h, s);
  return r;
}

LinkResponse residual_contact(const LinkParams& p, const InteractionGeometry& g,
                              const InteractionStrain& k, const LinkHistory& h) {
  LinkResponse r;
  r.history = h;
  const double volume = g.area * g.d0;
  if (k.eps_n >= 0) {  // apart: no tension, the shear spring lets its energy go
    r.dissipated = 0.5 * p.G * k.eps_s.squaredNorm() * volume;
    r.dissipated_slip = r.dissipated;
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
  r.dissipated_compaction = cp.dissipation * volume;
  r.dissipated_slip = s.dissipation * volume;
  return r;
}

}  // namespace satdem::model
