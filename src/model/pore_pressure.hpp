// Per-sphere pore pressure (material.water_model = "pore_pressure", docs/CALIBRATION.md,
// "Saturation"): an alternative to the printed water term of eq. 26-27. Each sphere's compaction
// is the volumetric strain of the links and contacts around it; once it passes the closure strain
// (the free porosity is closed) the water, which fills S_r phi_i of the volume, is compressed and
// its pressure u follows the Mie-Grueneisen curve of eq. 27; every link and contact carries the
// water stress 1.5 (u_a + u_b) / rho_l, so that the links together carry u of the mean stress.
// Pure, allocation free; compression positive throughout.
#pragma once

#include <algorithm>
#include <cmath>

#include "model/link_params.hpp"
#include "model/water_eos.hpp"

namespace satdem::model {

/// The water models (the choices of material.water_model).
/// Printed: eq. 26-27 inside each link. PorePressure: a pressure per sphere from its compaction.
/// Undrained: one pressure for the whole sample from its volume change (the lab tests with
/// walls), carried at the walls: the skeleton feels the effective stress (docs/CALIBRATION.md).
enum class WaterModel { Printed, PorePressure, Undrained };

/// What measures a sphere's compaction: the mean log strain of its intact links and touching
/// contacts now (Intact), or of the links it had at the start, broken or not (Initial: a fixed set
/// of neighbours, so that a link breaking in tension does not raise the compaction of its
/// spheres), or -ln det F of the best-fit deformation gradient of those initial neighbours
/// (Deformation: the volume change of the neighbourhood, also under shear).
enum class PorePairs { Intact, Initial, Deformation };

struct PorePressureParams {
  PorePairs pairs = PorePairs::Initial;  ///< Intact: the earlier prototype's (not a potential)
  double closure = 0.020;  ///< compaction at which the free porosity is closed [-], calibrated on
                           ///< the 600 MPa hydrostatic test (docs/CALIBRATION.md, "Saturation")
  int smoothing = 1;       ///< neighbour averages of the compaction (0: purely local)
  /// WaterModel::Undrained: the sample's volume loss at which its free porosity is closed [-]
  double sample_closure = 0.032;   ///< docs/CALIBRATION.md, "Saturation", row 16b
  double design_pressure = 1.0e9;  ///< eq. 27 up to this pressure, its tangent beyond; that
                                   ///< tangent enters the time step [Pa]
  /// the share of the air's volume (1 - S_r) phi_i that closes before the water carries pressure
  /// (material.water_air_first): 0, a closure the same at any S_r; 1, the air closes first
  double air_first = 0;
  /// where a link uses lambda(S_r) of eq. 28 (material.water_lambda_gate): false, where either
  /// sphere's water carries pressure; true, where either sphere's compaction is past `closure`,
  /// whatever its air (the free porosity closed, the paper's consolidation point)
  bool lambda_on_compaction = false;
};

/// The compaction at which a neighbourhood's water starts to carry pressure: the closure, plus
/// the share air_first of the air's volume (1 - S_r) phi_i (a partly saturated pore space is
/// closed only once its air is).
inline double water_closure(double closure, double air_first, double saturation, double phi_i) {
  return air_first > 0 ? closure + air_first * (1 - saturation) * phi_i : closure;
}

/// A sphere's compaction (volumetric, compression positive) from the weighted sums of its
/// interactions: -3 sum(w eps_n) / sum(w), with w = A D0; 0 without interactions.
inline double sphere_compaction(double weighted_eps_sum, double weight_sum) {
  return weight_sum > 0 ? -3.0 * weighted_eps_sum / weight_sum : 0.0;
}

/// The water's compression measure: the volume lost beyond the closure, over the water's volume
/// S_r phi_i (a fraction of the sample's volume); 0 while the free porosity is open or when dry.
inline double pore_water_compression(double compaction, double closure, double saturation,
                                     double phi_i) {
  return saturation > 0 && phi_i > 0 ? std::max(0.0, compaction - closure) / (saturation * phi_i)
                                     : 0.0;
}

/// The sample's volume loss 1 - V / V0 from its three engineering strains (compression positive).
inline double volume_loss(double ex, double ey, double ez) {
  return 1.0 - (1.0 - ex) * (1.0 - ey) * (1.0 - ez);
}

/// d p / d eta of eq. 27 (exact derivative of mie_gruneisen_pressure() for 0 <= eta < 1/s).
inline double mie_gruneisen_tangent(const LinkParams& p, double eta) {
  const double d = 1 - p.s_w * eta;
  const double num = (1 - p.Gamma_w * eta) * d + 2 * p.s_w * eta * (1 - 0.5 * p.Gamma_w * eta);
  return p.rho_w * p.C_w * p.C_w * num / (d * d * d);
}

/// The compression eta at which eq. 27 gives `pressure` (>= 0), by bisection on [0, 1/s): the
/// curve is increasing there for the validated parameters. Accurate to 1e-12 in eta.
inline double mie_gruneisen_compression_at(const LinkParams& p, double pressure) {
  if (pressure <= 0) return 0;
  double lo = 0, hi = p.s_w > 0 ? 1.0 / p.s_w : 1.0;
  if (p.s_w <= 0) {  // no pole: widen until the pressure is bracketed
    while (mie_gruneisen_pressure(p, hi) < pressure && hi < 1e6) hi *= 2;
  }
  for (int i = 0; i < 200 && hi - lo > 1e-12; ++i) {
    const double mid = 0.5 * (lo + hi);
    (mie_gruneisen_pressure(p, mid) < pressure ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// The water's pressure in the pore-pressure model: eq. 27 up to the compression eta_cap of the
/// design pressure, its tangent there beyond it (continuous, with a continuous slope). The
/// explicit integration is stable only for a bounded stiffness, and eq. 27's tangent grows without
/// bound towards its pole s eta = 1; the time step includes the tangent at eta_cap, the largest
/// this curve has.
inline double capped_water_pressure(const LinkParams& p, double eta, double eta_cap) {
  if (eta <= 0) return 0.0;
  if (eta <= eta_cap) return mie_gruneisen_pressure(p, eta);
  return mie_gruneisen_pressure(p, eta_cap) + mie_gruneisen_tangent(p, eta_cap) * (eta - eta_cap);
}

/// The water stress a link or contact between spheres a and b carries [Pa], compression positive:
/// 1.5 (u_a + u_b) / rho_l, with rho_l = sum(A D0) / V the links' volume density. With every
/// interaction carrying 3 u / rho_l the Love-Weber mean stress of the links is exactly u.
inline double pore_link_stress(double u_a, double u_b, double link_density) {
  return link_density > 0 ? 1.5 * (u_a + u_b) / link_density : 0.0;
}

/// The normal stiffness [N/m] the water adds to one interaction of area A and length D0 for the
/// time-step estimate (the form of the link's E A / D0): 9 A B / (rho_l D0) with
/// B = (d p / d eta) / (S_r phi_i), the water's undrained bulk stiffness per unit compaction.
/// Derivation: a sphere's pressure depends on its compaction with du = B de, de = -3 sum_m
/// (w_m / W) d eps_m, so the absolute row sum of d u over every sphere's displacement is at most
/// 6 B / D0; each interaction carries 1.5 (u_a + u_b) / rho_l over A, which gives a row sum of
/// 18 A B / (rho_l D0) per interaction, and the engine's estimate takes half the row sum (the
/// diagonal) as a link's E A / D0 is.
inline double pore_water_stiffness(double area, double d0, double tangent, double saturation,
                                   double phi_i, double link_density) {
  if (!(saturation > 0 && phi_i > 0 && link_density > 0)) return 0.0;
  const double B = tangent / (saturation * phi_i);
  return 9.0 * area * B / (link_density * d0);
}

}  // namespace satdem::model
