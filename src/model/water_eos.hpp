// Free water in the pores of a link (MODEL.md 6, paper eq. 26-27): Mie-Grueneisen pressure of the
// water compressed beyond the consolidation point, weighted by the current porosity. Pure,
// allocation free; compression positive throughout.
#pragma once

#include <fmt/format.h>

#include <algorithm>

#include "core/error.hpp"
#include "model/link_params.hpp"

namespace satdem::model {

/// The Mie-Grueneisen expression of eq. 27 for 0 < eta with 1 - s eta > 0, unchecked and
/// branch free (the vectorised force loop calls it; water_pressure() is the checked form):
/// rho_0 C_0^2 eta (1 - Gamma_0 eta / 2) / (1 - s eta)^2, never negative.
inline double mie_gruneisen_pressure(const LinkParams& p, double eta) {
  const double d = 1 - p.s_w * eta;
  return std::max(0.0, p.rho_w * p.C_w * p.C_w * eta * (1 - 0.5 * p.Gamma_w * eta) / (d * d));
}

/// Whether compression eta has reached the pole s eta >= 1 of eq. 27.
inline bool at_water_pole(const LinkParams& p, double eta) { return !(1 - p.s_w * eta > 0); }

/// Mie-Grueneisen pressure of water at compression measure eta >= 0 (eq. 27):
/// p_w = rho_0 C_0^2 eta (1 - Gamma_0 eta / 2) / (1 - s eta)^2, never negative (water adds no
/// tension). The pole s eta = 1 is a state the law must never reach: validate() rejects parameter
/// sets that could reach it with open pores, so meeting it here is a NumericalError.
inline double water_pressure(const LinkParams& p, double eta) {
  if (eta <= 0) return 0;
  if (at_water_pole(p, eta)) {
    throw NumericalError(fmt::format(
        "water EOS: compression eta = {:g} reached the Mie-Grueneisen pole s eta >= 1 (s = {:g})",
        eta, p.s_w));
  }
  return mie_gruneisen_pressure(p, eta);
}

/// The pore water of one link at normal strain eps_n (tension positive).
struct PoreWater {
  double eta = 0;       ///< compression measure eps_v,ps - eps_v >= 0 (0 before consolidation)
  double porosity = 0;  ///< phi = max(0, phi_i + eps_v)
  double pressure = 0;  ///< p_w (eq. 27) [Pa]; 0 once phi = 0 (no pore space, no pore water)
  double stress = 0;    ///< compressive contribution 3 phi p_w to the total stress (eq. 26) [Pa]
  double pole = 0;      ///< 1: eta reached the pole of eq. 27 (pore_water_unchecked() only)
};

/// eps_v = 3 eps_n, eps_v,ps = -3 e_plC, eta = eps_v,ps - eps_v, phi = max(0, phi_i + eps_v)
/// (MODEL.md 6). Dry links (S_r = 0) carry no water at all. Branch free and unchecked (nested
/// selects on doubles only, so that a loop over links vectorises): `pole` is 1 (and the pressure
/// meaningless) when the water reached the pole of eq. 27; pore_water() throws then.
inline PoreWater pore_water_unchecked(const LinkParams& p, double saturation, double e_plC,
                                      double eps_n) {
  PoreWater w;
  const double eps_v = 3 * eps_n;
  w.porosity = std::max(0.0, p.phi_i + eps_v);
  w.eta = saturation > 0 ? std::max(0.0, -3 * e_plC - eps_v) : 0.0;
  const double pressure = mie_gruneisen_pressure(p, w.eta);  // eq. 27
  const double pole = at_water_pole(p, w.eta) ? 1.0 : 0.0;
  w.pressure = w.eta > 0 ? (w.porosity > 0 ? pressure : 0.0) : 0.0;
  w.pole = w.eta > 0 ? (w.porosity > 0 ? pole : 0.0) : 0.0;
  w.stress = 3 * w.porosity * w.pressure;  // eq. 26, water term
  return w;
}

/// pore_water_unchecked(), throwing a NumericalError at the pole of eq. 27.
inline PoreWater pore_water(const LinkParams& p, double saturation, double e_plC, double eps_n) {
  const PoreWater w = pore_water_unchecked(p, saturation, e_plC, eps_n);
  if (w.pole != 0) (void)water_pressure(p, w.eta);  // throws, naming eta
  return w;
}

}  // namespace satdem::model
