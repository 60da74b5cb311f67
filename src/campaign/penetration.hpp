// The two closed forms of the impact study (`satdem impact-study`, docs/TUTORIAL_IMPACT.md, "The
// study"), as pure functions: the Recht-Ipson residual-velocity curve and its least-squares fit,
// and Forrestal's empirical penetration equation for an ogive-nosed rigid projectile into
// concrete.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace satdem {

/// Recht and Ipson (1963): v_r = a (v_s^p - v_bl^p)^(1/p) for v_s > v_bl, 0 otherwise [m/s].
double recht_ipson(double v_s, double a, double v_bl, double p = 2);

/// One run of a perforation sweep.
struct ResidualPoint {
  double striking = 0;  ///< v_s [m/s]
  double residual = 0;  ///< v_r [m/s] (0 for a run that did not perforate)
  bool perforated = false;
};

/// The least-squares fit of recht_ipson() with p fixed, over every point of a case (a
/// non-perforating run counts with v_r = 0). With p fixed the model is linear in a, so a is
/// eliminated in closed form and the sum of squares is minimised over v_bl alone: a dense scan of
/// the allowed interval, then golden-section refinement around the best cell. The allowed interval
/// is what the runs say of v_bl: [fastest non-perforating v_s (0 if none), slowest perforating
/// v_s]; when a run did not perforate at a speed above one that did, the runs contradict a single
/// limit, and v_bl is searched in [0, slowest perforating v_s] (`consistent` false).
struct RechtIpsonFit {
  double p = 2;
  std::size_t points = 0;       ///< runs of the case
  std::size_t perforating = 0;  ///< of them, perforating
  /// What the runs alone say: the largest v_s that did not perforate (NaN if none) and the
  /// smallest that did (NaN if none); v_bl lies between them when `consistent`.
  double bound_low = 0, bound_high = 0;
  bool consistent = true;
  bool fitted = false;  ///< at least 2 perforating runs (two parameters)
  double a = 0, v_bl = 0;
  double rms_residual = 0;     ///< sqrt(sum (v_r - model)^2 / points) [m/s]
  double max_residual = 0;     ///< max |v_r - model| [m/s]
  bool v_bl_at_bound = false;  ///< the minimum lies on an end of the allowed interval
  std::string note;            ///< why there is no fit, or what limits it
};

RechtIpsonFit fit_recht_ipson(const std::vector<ResidualPoint>& points, double p = 2);

/// A rigid ogive-nosed projectile and a concrete target, SI units.
struct ForrestalInput {
  double mass = 0;      ///< projectile [kg]
  double diameter = 0;  ///< shank diameter 2a [m]
  double crh = 3;       ///< caliber-radius-head psi of the tangent ogive
  double density = 0;   ///< concrete rho [kg/m^3]
  double fc = 0;        ///< unconfined compressive strength f_c [Pa]
};

/// Forrestal, Altman, Cargile and Hanchak (1994), Int. J. Impact Eng. 15(4) 395-405, with the
/// strength factor of Frew, Hanchak, Green and Forrestal (1998): a cratering region of depth 4a
/// where the force grows linearly with depth, then a tunnel where it is pi a^2 (S f_c + N rho V^2).
///   N = (8 psi - 1) / (24 psi^2),  S = 82.6 f_c[MPa]^-0.544,
///   V1^2 = (m V_s^2 - 4 pi a^3 S f_c) / (m + 4 pi a^3 rho N),
///   P = (m / (2 pi a^2 rho N)) ln(1 + N rho V1^2 / (S f_c)) + 4 a.
/// Valid for P > 4a (V1^2 > 0); below that the projectile stops in the cratering region, which
/// the equation does not describe, and `depth` is NaN. Fitted to normal impacts of non-deforming
/// projectiles at about 200-1200 m/s on concretes of f_c about 13-100 MPa.
struct ForrestalResult {
  double N = 0, S = 0;
  double v1 = 0;     ///< speed at the end of the cratering region [m/s] (NaN if it stops there)
  double depth = 0;  ///< P [m] (NaN when V1^2 <= 0)
  double time = 0;   ///< time from impact to rest under the same force law [s] (NaN likewise)
};

double forrestal_ogive_N(double crh);
double forrestal_S(double fc_MPa);
ForrestalResult forrestal_penetration(const ForrestalInput& in, double striking_velocity);

/// Along a projectile's track (rows of projectile.csv: its speed and the tip's depth), the depth
/// where the speed first falls to `speed` or below, interpolated linearly between the two rows
/// around the crossing; NaN when it never does. The study reads the penetration depth there, at
/// a tenth of the striking speed (99 % of the kinetic energy spent), because a projectile that
/// has stopped in the discrete target creeps on through the loose spheres ahead of its nose.
double depth_at_speed(const std::vector<double>& speeds, const std::vector<double>& depths,
                      double speed);

}  // namespace satdem
