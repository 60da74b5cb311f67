// The saturated concrete link law (MODEL.md 3-8, paper eq. 11-28) and the residual contact law,
// with the signature of the elastic laws in elastic_law.hpp. Both are pure: parameters, the
// interaction's geometry, this step's kinematics and the stored history go in; stresses, moments,
// the updated history and the dissipated energy come out. No allocation, no exception except for
// truly invalid states (the water EOS pole, excluded by validate()).
#pragma once

#include <algorithm>
#include <cmath>

#include "model/compression.hpp"
#include "model/elastic_law.hpp"
#include "model/interaction.hpp"
#include "model/link_params.hpp"
#include "model/shear_cap.hpp"
#include "model/tension.hpp"
#include "model/water_eos.hpp"

namespace satdem::model {

/// The response of saturated_link_state(), component by component, with what of the history
/// changes. Flags are doubles (0 or 1), so that a loop of doubles over links keeps one vector
/// width.
struct SaturatedLinkState {
  double sigma_n = 0;                ///< skeleton normal stress [Pa]
  double water_pressure = 0;         ///< p_w [Pa] (compression positive)
  double sigma_total = 0;            ///< sigma_n - 3 phi p_w (eq. 26) [Pa]
  double sx = 0, sy = 0, sz = 0;     ///< sigma_s [Pa]
  double ex = 0, ey = 0, ez = 0;     ///< shear strain to store
  double shear_cap = 0;              ///< sigma_s,max (eq. 24) [Pa]
  double mbx = 0, mby = 0, mbz = 0;  ///< bending moment [N m]
  double mt = 0;                     ///< twisting moment [N m]
  double damage = 0;                 ///< omega
  double dissipated = 0;             ///< energy dissipated by this evaluation [J]
  /// `dissipated` by mechanism: tensile damage (and the energy a link lets go when it breaks),
  /// compaction, plastic shear slip [J]
  double dissipated_damage = 0, dissipated_compaction = 0, dissipated_slip = 0;
  double kappa = 0;             ///< new largest normal strain
  double max_compaction = 0;    ///< new largest compaction
  double shear_compaction = 0;  ///< new shear-enhanced compaction e_c
  double distortion_max = 0;    ///< new largest distortion of the pair's neighbourhood
  double slip = 0;              ///< plastic slip of this evaluation
  double broken = 0;            ///< 1: kappa >= eps_f, every force and moment is 0
  double pole = 0;              ///< 1: the water reached the pole of eq. 27 (the response is
                                ///< meaningless; saturated_link() throws)
};

/// The saturated link law (see saturated_link()) on plain doubles: geometry, strain and the
/// history values it reads in, the response out. Every branch is a select, nothing throws and no
/// Eigen type is used, so that the engine evaluates it in a vectorised loop over links; terms the
/// caller does not use (the dissipation) are removed by the compiler. saturated_link() is this
/// function, so the analytic tests of the law test it. tan_phi = tan(link_friction_angle()).
/// lambda_override < 0 (the default) is the printed law; >= 0 is the lambda of eq. 24 to use.
/// dif >= 1 is the tensile strength's dynamic increase factor (model/rate_effect.hpp;
/// 1, the default, is the printed law to the bit): the damage follows the largest eps_n / dif, so
/// the tensile envelope is the static one stretched by dif in stress and strain, and the energies
/// of damage by dif^2. inv_dif is 1 / dif.
/// Shear-enhanced compaction (p.shear_compaction = beta > 0; 0 is the printed law to the bit):
/// the skeleton's compressive law sees eps_n + e_c (its rest length D0 exp(-e_c)), tension is
/// still measured from D0; a link whose skeleton stress is at least E eps_el compacts by
/// de_c = beta max(0, distortion - distortion_max) (1 - e_c / e_c,max), distortion the pair's
/// neighbourhood's (InteractionStrain::distortion); the skeleton stress works through de_c
/// (dissipated, counted as compaction).
/// Always inlined: GCC's heuristics keep a function this size out of line, and a call in the loop
/// stops its vectorisation.
#if defined(__GNUC__)
[[gnu::always_inline]]
#endif
inline SaturatedLinkState
saturated_link_state(const LinkParams& p, double tan_phi, double area, double d0, double saturation,
                     double eps_n, double esx, double esy, double esz, double tbx, double tby,
                     double tbz, double theta_t, double kappa_old, double e_max_old,
                     double lambda_override = -1, double dif = 1, double inv_dif = 1,
                     double e_c_old = 0, double distortion = 0, double distortion_max_old = 0) {
  SaturatedLinkState r;
  // the skeleton's compressive law sees eps_n + e_c (e_c = 0: eps_n itself, to the bit); the
  // tension, the damage and the water keep eps_n, measured from D0
  const double eps_skel = e_c_old > 0 ? eps_n + e_c_old : eps_n;
  const InteractionGeometry g{area, d0, saturation};
  const double volume = area * d0;  // energies: stress x strain x A x D0
  // eq. 19: largest normal strain (over the dynamic increase factor, 1 in the printed law)
  const double kappa = std::max(kappa_old, eps_n * inv_dif);
  const double dif2 = dif * dif;         // the tensile envelope's energies scale with dif^2
  const bool broken = kappa >= p.eps_f;  // eq. 20: omega = 1, gone for good
  const double kb = bending_stiffness(p, g), kt = twisting_stiffness(p, g);
  const double es2 = esx * esx + esy * esy + esz * esz;

  const double omega = tension_damage(p, kappa);  // eq. 20
  const CompressionEnvelope c = compression_envelope(p, saturation);
  const double density_t =
      dif2 * std::max(0.0, tension_dissipation(p, kappa) - tension_dissipation(p, kappa_old));
  // compression (eq. 21-23): damage acts on tension only, a cracked link closes with its intact law
  const bool compressed = eps_skel < 0;
  const double e = -eps_skel;
  const double e_max = compressed ? std::max(e_max_old, e) : e_max_old;
  const double sigma_c = -compressive_stress(c, e, e_max);
  const double density_c =
      compressed
          ? std::max(0.0, compaction_dissipation(c, e_max) - compaction_dissipation(c, e_max_old))
          : 0.0;
  // eq. 19, secant; between D0 exp(-e_c) and D0 (a compacted link pulled back) no stress
  const double sigma_n =
      compressed ? sigma_c : (eps_n > 0 || e_c_old == 0 ? tensile_stress(p, omega, eps_n) : 0.0);

  const PoreWater w = pore_water_unchecked(p, saturation, c.e_plC, eps_n);  // eq. 27

  // eq. 24 with the skeleton's compressive stress (effective stress), eq. 28 for lambda
  const double t = -sigma_n * tan_phi;
  // eq. 28; lambda_override >= 0 replaces it (material.water_model = "pore_pressure": the engine
  // gives lambda(S_r) where the sphere water carries pressure, lambda_0 elsewhere)
  const double lambda_printed = sliding_coefficient(p, saturation, e_max, c.e_plC);
  const double lambda = lambda_override >= 0 ? lambda_override : lambda_printed;
  const double cap = shear_cap(p.C_0, lambda, omega, p.E * p.eps_0, t);
  const double gx = p.G * esx, gy = p.G * esy, gz = p.G * esz;  // elastic trial (eq. 12)
  const double eps_norm = std::sqrt(es2);
  const double norm = p.G * eps_norm;                   // |G eps|
  const double scale = radial_return_scale(norm, cap);  // radial return
  const double slip = radial_return_slip(scale, eps_norm);
  const double density_s = radial_return_dissipation(norm, cap, slip);
  // shear-enhanced compaction: past the elastic limit stress, by the growth of the distortion
  const double s_c = compressed ? -sigma_c : 0.0;
  const double room = std::max(0.0, 1 - e_c_old / p.shear_compaction_max);
  const double de_c =
      s_c >= p.E * p.eps_el
          ? p.shear_compaction * std::max(0.0, distortion - distortion_max_old) * room
          : 0.0;
  const double density_sc = s_c * de_c;

  // breaking now: damage up to eps_f, and the stored shear and rotation energy goes with the link
  const double breaking_work =
      (dif2 * std::max(0.0, tension_dissipation(p, p.eps_f) - tension_dissipation(p, kappa_old)) +
       0.5 * p.G * es2) *
          volume +
      0.5 * kb * (tbx * tbx + tby * tby + tbz * tbz) + 0.5 * kt * theta_t * theta_t;

  // a broken link: every force and moment exactly +0 (selects, not products, keep the sign of 0)
  const auto live = [broken](double x) { return broken ? 0.0 : x; };
  r.sigma_n = live(sigma_n);
  r.water_pressure = live(w.pressure);
  r.sigma_total = live(sigma_n - w.stress);  // eq. 26, tension positive
  r.sx = live(gx * scale);
  r.sy = live(gy * scale);
  r.sz = live(gz * scale);
  r.ex = live(esx * scale);
  r.ey = live(esy * scale);
  r.ez = live(esz * scale);
  r.shear_cap = live(cap);
  r.mbx = live(kb * tbx);  // eq. 15, 17
  r.mby = live(kb * tby);
  r.mbz = live(kb * tbz);
  r.mt = live(kt * theta_t);  // eq. 16, 18
  r.damage = broken ? 1.0 : omega;
  r.dissipated = broken ? (kappa_old < p.eps_f ? breaking_work : 0.0)
                        : (density_t + density_c + density_sc + density_s) * volume;
  r.dissipated_damage = broken ? (kappa_old < p.eps_f ? breaking_work : 0.0) : density_t * volume;
  r.dissipated_compaction = broken ? 0.0 : (density_c + density_sc) * volume;
  r.dissipated_slip = broken ? 0.0 : density_s * volume;
  r.kappa = kappa;
  r.max_compaction = broken ? e_max_old : e_max;
  r.shear_compaction = broken ? e_c_old : e_c_old + de_c;
  r.distortion_max = broken ? distortion_max_old : std::max(distortion_max_old, distortion);
  r.slip = live(slip);
  r.broken = broken ? 1.0 : 0.0;
  r.pole = broken ? 0.0 : w.pole;
  return r;
}

/// The history after saturated_link_state() returned `s`.
inline LinkHistory saturated_link_history(const LinkHistory& h, const SaturatedLinkState& s) {
  LinkHistory out = h;
  out.kappa = s.kappa;
  out.max_compaction = s.max_compaction;
  out.plastic_slip += s.slip;
  out.shear_compaction = s.shear_compaction;
  out.distortion_max = s.distortion_max;
  return out;
}

/// A cohesive link: tensile damage and breakage (eq. 19-20), three-phase compression with
/// unloading/reloading (eq. 21-23, 25), pore water (eq. 26-27), the shear cap with radial return
/// (eq. 24, 28) and elastic bending and twisting (eq. 15-18). Once kappa >= eps_f the response is
/// broken with zero forces, now and for any later call with that history. Throws a NumericalError
/// if the water reaches the pole of its equation of state.
LinkResponse saturated_link(const LinkParams& p, const InteractionGeometry& g,
                            const InteractionStrain& k, const LinkHistory& h);

/// A residual contact (MODEL.md 8), g.d0 = R_a + R_b: the compressive law of the link (with the
/// pair's S_r, water included) and no tension, Coulomb friction |sigma_s| <= tan(Phi_c) s with s
/// the skeleton's compressive stress, no cohesion, no moments. Separated (eps_n >= 0): no force,
/// the shear strain is forgotten.
LinkResponse residual_contact(const LinkParams& p, const InteractionGeometry& g,
                              const InteractionStrain& k, const LinkHistory& h);

}  // namespace satdem::model
