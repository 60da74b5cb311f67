// The parameters of the link and contact laws (paper Tables 1 and 2, MODEL.md 10).
// Keys are the paper's symbols in ASCII; each one is declared once in link_param_specs().
#pragma once

#include <cmath>
#include <string_view>
#include <vector>

#include "core/param_spec.hpp"
#include "core/types.hpp"

namespace satdem::model {

struct LinkParams {
  double E = 30e9;    ///< link Young modulus [Pa] (eq. 6, 11)
  double G = 12.5e9;  ///< link shear modulus [Pa] (eq. 7, 12)
  double alpha_b =
      0.190986;  ///< bending coefficient (eq. 17); (1 + nu)/(2 pi) for a circular beam, nu = 0.2
  double alpha_t = 0.159155;  ///< twisting coefficient (eq. 18); 1/(2 pi) for a circular beam
  double eps_0 = 1e-4;        ///< tensile elastic limit strain (eq. 19)
  double eps_f = 2e-3;        ///< tensile failure strain (eq. 20)
  double eps_el = 2e-3;       ///< compressive elastic limit strain, magnitude (eq. 21)
  double eps_pl = 2e-2;       ///< compaction (pore closure) strain, magnitude (eq. 22)
  double k_p = 2;             ///< strain hardening modulus ratio: compaction modulus E/k_p (eq. 22)
  double k_h = 1;             ///< consolidated stiffness ratio k_h E (eq. 23)
  double C_0 = 4e6;           ///< shear cohesion [Pa] (eq. 24)
  double Phi_c = 0.8;         ///< contact friction angle [rad] (paper 3.1.2, Table 1)
  double Phi = -1;            ///< link friction angle in eq. 24 [rad]; negative: use Phi_c
  double lambda_0 = 5;        ///< dry sliding threshold coefficient (eq. 28)
  double lambda_100 = 1;      ///< saturated sliding threshold coefficient (eq. 28)
  double phi_i = 0.12;        ///< initial porosity (eq. 26)
  double rho_w = 1000;        ///< water density rho_0 [kg/m^3] (eq. 27)
  double C_w = 1483;          ///< water sound speed C_w0 [m/s] (eq. 27)
  double s_w = 1.75;          ///< Mie-Grueneisen slope s (eq. 27)
  double Gamma_w = 0.28;      ///< Grueneisen coefficient Gamma_0 (eq. 27)
  double lambda_gate =
      1;  ///< 1: lambda(S_r) of eq. 28 acts once the link has reached its
          ///< consolidation point (free pores closed), lambda_0 before;
          ///< 0: lambda(S_r) always (docs/MODEL.md, "When the water lowers the cap")
  /// beta of the shear-enhanced compaction (not in the paper; docs/MODEL.md, "Shear-enhanced
  /// compaction"): a link whose skeleton stress is at least E eps_el compacts by beta times the
  /// growth of its neighbourhood's largest distortion; 0, the default: the printed law
  double shear_compaction = 0;
  double shear_compaction_max = 0.04;  ///< the most e_c can reach: the rate falls linearly to 0
                                       ///< there (phi_i / 3 of R30A7: a link's pores, closed)

  double link_friction_angle() const { return Phi >= 0 ? Phi : Phi_c; }
};

/// tan(angle), remembered for the last angle asked on this thread: the laws ask for the same
/// friction angle at every evaluation, and tan was 16 % of a step of the saturated law
/// (bench/RESULTS.md).
inline double cached_tan(double angle) {
  thread_local double last_angle = -1, last_tan = 0;
  if (angle != last_angle) {
    last_angle = angle;
    last_tan = std::tan(angle);
  }
  return last_tan;
}

/// The declaration table: name, unit, default (the R30A7 preset), range, doc.
const std::vector<ParamSpec>& link_param_specs();

/// The R30A7 preset of MODEL.md 10 (link moduli equal to the macroscopic targets; calibrate them).
LinkParams r30a7();

/// Sets a parameter by its key. Throws InputError naming `where` and the key if unknown or out of
/// range.
void set_param(LinkParams& p, std::string_view key, double value, std::string_view where);
double get_param(const LinkParams& p, std::string_view key);

/// Checks every range and every relation between parameters; throws InputError naming the key.
/// Relations: 0 < eps_0 < eps_f; 0 < eps_el < eps_pl; lambda_0 >= lambda_100 >= 0; and, for the
/// water EOS with open pores, s_w (phi_i - 3 eps_el) <= 1 and Gamma_w (phi_i - 3 eps_el) < 2.
void validate(const LinkParams& p, std::string_view where);

}  // namespace satdem::model
