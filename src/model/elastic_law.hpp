// The elastic link law of MODEL.md 3 (eq. 4-12, 17-18) and an elastic, frictional residual
// contact. These are the engine's first laws and the reference of its invariance tests; the
// saturated concrete law (saturated_law.hpp) has the same signature.
#pragma once

#include <algorithm>
#include <cmath>

#include "model/interaction.hpp"
#include "model/link_params.hpp"

namespace satdem::model {

/// A_eq^2 / D0, the geometric factor of both beam stiffnesses (one division for the two).
inline double beam_factor(const InteractionGeometry& g) { return g.area * g.area / g.d0; }

/// K_b = alpha_b K_s A_eq and K_t = alpha_t K_s A_eq with K_s = G A_eq / D0 (eq. 7, 17, 18).
inline double bending_stiffness(const LinkParams& p, const InteractionGeometry& g) {
  return p.alpha_b * p.G * beam_factor(g);
}
inline double twisting_stiffness(const LinkParams& p, const InteractionGeometry& g) {
  return p.alpha_t * p.G * beam_factor(g);
}

/// The stresses and moments of the elastic link, component by component (see elastic_link()).
struct ElasticLinkStress {
  double sigma_n = 0;                ///< E eps_n (eq. 11) [Pa]
  double sx = 0, sy = 0, sz = 0;     ///< sigma_s = G eps_s (eq. 12) [Pa]
  double mbx = 0, mby = 0, mbz = 0;  ///< M_b = K_b theta_b (eq. 15, 17) [N m]
  double mt = 0;                     ///< M_t = K_t theta_t (eq. 16, 18) [N m]
};

/// The stresses and moments of elastic_link() on plain doubles (no Eigen temporaries, no
/// history), so that the engine can evaluate many links in one vectorised loop. The elastic link
/// never slides (the shear strain to store is the trial one) and never breaks.
inline ElasticLinkStress elastic_link_stress(const LinkParams& p, const InteractionGeometry& g,
                                             double eps_n, double esx, double esy, double esz,
                                             double tbx, double tby, double tbz, double theta_t) {
  const double kb = bending_stiffness(p, g), kt = twisting_stiffness(p, g);
  ElasticLinkStress r;
  r.sigma_n = p.E * eps_n;  // eq. 11
  r.sx = p.G * esx;         // eq. 12
  r.sy = p.G * esy;
  r.sz = p.G * esz;
  r.mbx = kb * tbx;  // eq. 15, 17
  r.mby = kb * tby;
  r.mbz = kb * tbz;
  r.mt = kt * theta_t;  // eq. 16, 18
  return r;
}

/// The history update of elastic_link(), in place, given its strain.
inline void elastic_link_history(LinkHistory& h, double eps_n) {
  h.kappa = std::max(h.kappa, eps_n);
  h.max_compaction = std::max(h.max_compaction, -eps_n);
}

/// Linear elastic link: sigma_n = E eps_n, sigma_s = G eps_s, M = K theta. Never breaks.
inline LinkResponse elastic_link(const LinkParams& p, const InteractionGeometry& g,
                                 const InteractionStrain& k, const LinkHistory& h) {
  LinkResponse r;
  const ElasticLinkStress s =
      elastic_link_stress(p, g, k.eps_n, k.eps_s[0], k.eps_s[1], k.eps_s[2], k.theta_b[0],
                          k.theta_b[1], k.theta_b[2], k.theta_t);
  r.history = h;
  elastic_link_history(r.history, k.eps_n);
  r.sigma_n = s.sigma_n;
  r.sigma_total = r.sigma_n;
  r.eps_s = k.eps_s;
  r.sigma_s = Vec3(s.sx, s.sy, s.sz);
  r.shear_cap = std::numeric_limits<double>::infinity();
  r.moment_b = Vec3(s.mbx, s.mby, s.mbz);
  r.moment_t = s.mt;
  return r;
}

/// Elastic residual contact: compression only (stiffness E), Coulomb friction tan(Phi_c),
/// no cohesion, no moments (MODEL.md 8 with the elastic normal law).
inline LinkResponse elastic_contact(const LinkParams& p, const InteractionGeometry& g,
                                    const InteractionStrain& k, const LinkHistory& h) {
  (void)g;
  LinkResponse r;
  r.history = h;
  if (k.eps_n >= 0) return r;  // separated: no force, shear forgotten
  r.sigma_n = p.E * k.eps_n;
  r.sigma_total = r.sigma_n;
  r.shear_cap = cached_tan(p.Phi_c) * (-r.sigma_n);
  const Vec3 trial = p.G * k.eps_s;
  const double norm = trial.norm();
  if (norm > r.shear_cap && norm > 0) {
    const double scale = r.shear_cap / norm;  // radial return onto the Coulomb cone
    r.eps_s = k.eps_s * scale;
    r.sigma_s = trial * scale;
    const double slip = (k.eps_s - r.eps_s).norm();
    r.history.plastic_slip += slip;
    r.dissipated = r.shear_cap * slip * g.area * g.d0;
    r.dissipated_slip = r.dissipated;
  } else {
    r.eps_s = k.eps_s;
    r.sigma_s = trial;
  }
  return r;
}

}  // namespace satdem::model
