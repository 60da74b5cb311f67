// The tensile damage law of a link (MODEL.md 4, paper eq. 19-20): damage from the largest normal
// strain kappa, secant unloading, and the energy dissipated as kappa grows. Pure, allocation free.
#pragma once

#include <algorithm>

#include "model/link_params.hpp"

namespace satdem::model {

/// Damage omega(kappa) (eq. 20, with the Heaviside of eq. 19): 0 up to eps_0, then
/// (1 - eps_0/kappa) / (1 - eps_0/eps_f), reaching 1 at eps_f. kappa is the largest eps_n reached.
/// (Selects only, here and below: the force loop vectorises over links.)
inline double tension_damage(const LinkParams& p, double kappa) {
  // eq. 20, (1 - eps_0/kappa) / (1 - eps_0/eps_f) written with one division
  const double omega = (kappa - p.eps_0) * p.eps_f / (kappa * (p.eps_f - p.eps_0));
  return kappa <= p.eps_0 ? 0.0 : (kappa >= p.eps_f ? 1.0 : omega);
}

/// Tensile normal stress at eps_n >= 0 with damage omega: (1 - omega) E eps_n (eq. 19). On the
/// envelope (eps_n = kappa) this is the linear softening E eps_0 (eps_f - kappa)/(eps_f - eps_0).
inline double tensile_stress(const LinkParams& p, double omega, double eps_n) {
  return (1 - omega) * p.E * eps_n;  // eq. 19
}

/// Energy density dissipated by damage from kappa = 0 to kappa [J/m^3]. The energy release rate
/// E kappa^2 / 2 times d omega / d kappa is the constant E eps_0 / (2 (1 - eps_0 / eps_f)), so this
/// is linear in kappa beyond eps_0; at eps_f it equals the area E eps_0 eps_f / 2 of the envelope.
inline double tension_dissipation(const LinkParams& p, double kappa) {
  const double k = std::min(kappa, p.eps_f);
  return kappa <= p.eps_0 ? 0.0 : 0.5 * p.E * p.eps_0 * (k - p.eps_0) / (1 - p.eps_0 / p.eps_f);
}

}  // namespace satdem::model
