// The elastic link law of MODEL.md 3 (eq. 4-12, 17-18) and an elastic, frictional residual
// contact. These are the engine's first laws and the reference of its invariance tests; the
// saturated concrete law (saturated_law.hpp) has the same signature.
#pragma once

#include <algorithm>
#include <cmath>

#include "model/interaction.hpp"
#include "model/link_params.hpp"

namespace satdem::model {

/// K_b = alpha_b K_s A_eq and K_t = alpha_t K_s A_eq with K_s = G A_eq / D0 (eq. 7, 17, 18).
inline double bending_stiffness(const LinkParams& p, const InteractionGeometry& g) {
  return p.alpha_b * p.G * g.area * g.area / g.d0;
}
inline double twisting_stiffness(const LinkParams& p, const InteractionGeometry& g) {
  return p.alpha_t * p.G * g.area * g.area / g.d0;
}

/// Linear elastic link: sigma_n = E eps_n, sigma_s = G eps_s, M = K theta. Never breaks.
inline LinkResponse elastic_link(const LinkParams& p, const InteractionGeometry& g,
                                 const InteractionStrain& k, const LinkHistory& h) {
  LinkResponse r;
  r.sigma_n = p.E * k.eps_n;  // eq. 11
  r.sigma_total = r.sigma_n;
  r.eps_s = k.eps_s;
  r.sigma_s = p.G * k.eps_s;  // eq. 12
  r.shear_cap = std::numeric_limits<double>::infinity();
  r.moment_b = bending_stiffness(p, g) * k.theta_b;  // eq. 15, 17
  r.moment_t = twisting_stiffness(p, g) * k.theta_t; // eq. 16, 18
  r.history = h;
  r.history.kappa = std::max(h.kappa, k.eps_n);
  r.history.max_compaction = std::max(h.max_compaction, -k.eps_n);
  r.history.eps_n_prev = k.eps_n;
  r.history.sigma_n_prev = r.sigma_n;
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
  } else {
    r.eps_s = k.eps_s;
    r.sigma_s = trial;
  }
  r.history.eps_n_prev = k.eps_n;
  r.history.sigma_n_prev = r.sigma_n;
  return r;
}

}  // namespace satdem::model
