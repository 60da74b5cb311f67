// The shear limit of a link (MODEL.md 7, paper eq. 24 and 28) and the radial return of the shear
// strain onto it. Pure, allocation free.
#pragma once

#include <algorithm>

#include "core/types.hpp"
#include "model/link_params.hpp"

namespace satdem::model {

/// Sliding threshold coefficient lambda(S_r) = (lambda_0 - lambda_100)(1 - S_r) + lambda_100
/// (eq. 28).
inline double sliding_coefficient(const LinkParams& p, double saturation) {
  return (p.lambda_0 - p.lambda_100) * (1 - saturation) + p.lambda_100;
}

/// The lambda a link uses in eq. 24. The water occupies part of the pores and acts only once the
/// free porosity is closed (paper 1 and 3.4), i.e. once the link has reached its consolidation
/// point e_plC (eq. 25); with lambda_gate = 1 the link keeps the dry lambda_0 before that, and its
/// largest compaction e_max (a history variable) decides, so the cap does not jump back on
/// unloading. lambda_gate = 0 applies eq. 28 at every state.
inline double sliding_coefficient(const LinkParams& p, double saturation, double e_max,
                                  double e_plC) {
  const double lambda = sliding_coefficient(p, saturation);
  return e_max < e_plC ? (p.lambda_gate != 0 ? p.lambda_0 : lambda) : lambda;
}

/// sigma_s,max = (1 - omega) C_0 + lambda C_0 t / (t + (lambda + 1 - omega) F_t) (eq. 24) with
/// t = s_eff tan(Phi), s_eff the compressive stress of the skeleton (negative in tension) and
/// F_t = E eps_0. The surface reaches zero exactly at t = -(1 - omega) F_t, where the denominator
/// is still lambda F_t > 0; it stays closed (zero) for any larger tension, which also keeps the
/// pole t = -(lambda + 1 - omega) F_t out of reach. Tends to (1 + lambda - omega) C_0.
/// Written with selects only (every function here is), so that the force loop vectorises.
inline double shear_cap(double C_0, double lambda, double omega, double F_t, double t) {
  const double hyperbola =
      lambda > 0 ? lambda * C_0 * t / (t + (lambda + 1 - omega) * F_t) : 0.0;  // eq. 24
  return t <= -(1 - omega) * F_t ? 0.0 : std::max(0.0, (1 - omega) * C_0 + hyperbola);
}

/// The factor the radial return scales the trial shear strain by: 1 inside the cap, cap/|G eps|
/// above it (eq. 12). `norm` is |G eps_trial|.
inline double radial_return_scale(double norm, double cap) {
  return norm <= cap ? 1.0 : cap / norm;
}

/// The shear state after the radial return onto the cap.
struct ShearState {
  Vec3 stress = Vec3::Zero();  ///< sigma_s [Pa]
  Vec3 strain = Vec3::Zero();  ///< elastic shear strain to store
  double slip = 0;             ///< plastic slip of this evaluation (strain), >= 0
  double dissipation = 0;      ///< energy density dissipated by the slip [J/m^3], >= 0
};

/// The slip and its dissipation density for a return by `scale` (radial_return_scale()) of a
/// trial strain of length `eps_norm` whose stress is `norm`: slip (1 - scale) |eps|, dissipation
/// the slip times the mean of the trial and final stress magnitudes. Both are 0 inside the cap.
inline double radial_return_slip(double scale, double eps_norm) { return (1 - scale) * eps_norm; }
inline double radial_return_dissipation(double norm, double cap, double slip) {
  return 0.5 * (norm + cap) * slip;
}

/// Elastic trial G eps_s (eq. 12); above the cap the strain is scaled back onto it, keeping its
/// direction. The dissipation is the slip times the mean of the trial and final stress
/// magnitudes: exactly the released elastic energy when the cap drops at fixed strain, and the
/// sliding work cap * slip plus G slip^2 / 2 (second order in the step) when the strain advances.
inline ShearState radial_return(const Vec3& eps_trial, double G, double cap) {
  ShearState s;
  const Vec3 trial = G * eps_trial;
  const double norm = trial.norm();
  if (norm <= cap) {
    s.stress = trial;
    s.strain = eps_trial;
    return s;
  }
  const double scale = radial_return_scale(norm, cap);  // norm > cap >= 0
  s.strain = eps_trial * scale;
  s.stress = trial * scale;
  s.slip = radial_return_slip(scale, eps_trial.norm());
  s.dissipation = radial_return_dissipation(norm, cap, s.slip);
  return s;
}

}  // namespace satdem::model
