// The compressive normal law of a link (MODEL.md 5-6, paper eq. 21-23 and 25): the three-phase
// envelope, the unloading/reloading line and the energy it dissipates. Everything here works on
// magnitudes, e = -eps_n >= 0 and s = -sigma_n >= 0 (compression positive), and is pure and
// allocation free: it runs per link per step. The branches are selects (both sides computed), so
// that the engine's loop over links vectorises.
#pragma once

#include <algorithm>

#include "model/link_params.hpp"

namespace satdem::model {

/// Consolidation strain of a link of saturation S_r (eq. 25):
/// e_plC = e_el + (e_pl - e_el)(1 - S_r); e_pl for a dry link, e_el for a saturated one.
inline double consolidation_strain(const LinkParams& p, double saturation) {
  return p.eps_el + (p.eps_pl - p.eps_el) * (1 - saturation);
}

/// The compressive envelope of one link, with the corner values precomputed.
struct CompressionEnvelope {
  double E = 0;      ///< elastic modulus of phase A-B [Pa]
  double E_p = 0;    ///< compaction modulus E / k_p (phase B-C) [Pa]
  double k_h = 1;    ///< consolidated modulus is k_h E (phase C-D)
  double e_el = 0;   ///< elastic limit strain (corner B)
  double e_plC = 0;  ///< consolidation strain (corner C, eq. 25)
  double e_pl = 0;   ///< dry compaction strain (end of the growth of the unloading modulus)
  double s_el = 0;   ///< stress at B, E e_el [Pa]
  double s_plC = 0;  ///< stress at C, the B-C value at e_plC [Pa]
  double w_el = 0;   ///< work density of the envelope from 0 to B [J/m^3]
  double w_plC = 0;  ///< work density of the envelope from 0 to C [J/m^3]
};

inline CompressionEnvelope compression_envelope(const LinkParams& p, double saturation) {
  CompressionEnvelope c;
  c.E = p.E;
  c.E_p = p.E / p.k_p;
  c.k_h = p.k_h;
  c.e_el = p.eps_el;
  c.e_plC = consolidation_strain(p, saturation);
  c.e_pl = p.eps_pl;
  c.s_el = p.E * p.eps_el;                        // eq. 21 at B
  c.s_plC = c.s_el + c.E_p * (c.e_plC - c.e_el);  // eq. 22 at C
  c.w_el = 0.5 * c.s_el * c.e_el;
  c.w_plC = c.w_el + 0.5 * (c.s_el + c.s_plC) * (c.e_plC - c.e_el);
  return c;
}

/// Envelope stress s(e) for monotonic compaction, e >= 0.
inline double envelope_stress(const CompressionEnvelope& c, double e) {
  const double ab = c.E * e;                                // eq. 21
  const double bc = c.s_el + c.E_p * (e - c.e_el);          // eq. 22
  const double cd = c.s_plC + c.k_h * c.E * (e - c.e_plC);  // eq. 23
  return e <= c.e_el ? ab : (e <= c.e_plC ? bc : cd);
}

/// Work density along the envelope from 0 to e, the integral of envelope_stress [J/m^3].
inline double envelope_work(const CompressionEnvelope& c, double e) {
  const double ab = 0.5 * c.E * e * e;
  const double d1 = e - c.e_el;
  const double bc = c.w_el + c.s_el * d1 + 0.5 * c.E_p * d1 * d1;
  const double d2 = e - c.e_plC;
  const double cd = c.w_plC + c.s_plC * d2 + 0.5 * c.k_h * c.E * d2 * d2;
  return e <= c.e_el ? ab : (e <= c.e_plC ? bc : cd);
}

/// Unloading (and reloading) modulus after a largest compaction e_max (MODEL.md 5): E up to e_el,
/// then growing linearly to k_h E at e_pl, k_h E beyond. It is never taken below the steepest
/// envelope slope met on [0, e_max] (E / k_p when k_p < 1, k_h E past the consolidation point of a
/// wet link, which comes before e_pl): that keeps every reloading line under the envelope.
inline double unloading_modulus(const CompressionEnvelope& c, double e_max) {
  const double growing = c.E * (1 + (c.k_h - 1) * (e_max - c.e_el) / (c.e_pl - c.e_el));
  double k = e_max < c.e_pl ? growing : c.k_h * c.E;
  k = std::max(k, c.E_p);
  k = e_max > c.e_plC ? std::max(k, c.k_h * c.E) : k;
  return e_max <= c.e_el ? c.E : k;
}

/// Permanent strain left after unloading from e_max: where the unloading line meets s = 0.
inline double permanent_strain(const CompressionEnvelope& c, double e_max) {
  return std::max(0.0, e_max - envelope_stress(c, e_max) / unloading_modulus(c, e_max));
}

/// Compressive stress at compaction e >= 0 for a link whose largest compaction is e_max >= e:
/// on the envelope at e = e_max, on the unloading line below, zero under the permanent strain.
inline double compressive_stress(const CompressionEnvelope& c, double e, double e_max) {
  const double s_max = envelope_stress(c, e_max);
  return e >= e_max ? s_max : std::max(0.0, s_max - unloading_modulus(c, e_max) * (e_max - e));
}

/// Energy density dissipated by compaction from 0 to e_max: the envelope work less the elastic
/// energy the unloading line gives back. Non-decreasing in e_max (the unloading modulus is never
/// below the envelope slope and never decreases), so differences are never negative.
inline double compaction_dissipation(const CompressionEnvelope& c, double e_max) {
  const double s = envelope_stress(c, e_max);
  return envelope_work(c, e_max) - 0.5 * s * s / unloading_modulus(c, e_max);
}

}  // namespace satdem::model
