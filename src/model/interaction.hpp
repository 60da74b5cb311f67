// The narrow, typed interface between the engine and an interaction law.
//
// The engine measures the kinematics of one interaction (strains and rotations, tension
// positive, see docs/MODEL.md) and hands them with the immutable parameters and the
// interaction's history to a law; the law returns stresses, moments, the updated history and
// the energy it dissipated. Laws know nothing of the engine, and the engine nothing of a law's
// internals: LinkHistory is opaque to it (copied, stored in a flat array, checkpointed as bytes).
#pragma once

#include <type_traits>

#include "core/types.hpp"

namespace satdem::model {

/// What a link or contact is made of, beyond its law parameters. Fixed for its lifetime.
struct InteractionGeometry {
  double area = 0;        ///< A_eq = pi min(R_a, R_b)^2 [m^2] (eq. 8)
  double d0 = 0;          ///< reference distance D0 [m] (eq. 3; R_a + R_b for a contact)
  double saturation = 0;  ///< S_r of the interaction, in [0, 1]
};

/// The kinematics the engine measured this step (tension positive).
struct InteractionStrain {
  double eps_n = 0;           ///< ln(D / D0) (eq. 14, MODEL.md 2)
  Vec3 eps_s = Vec3::Zero();  ///< trial shear strain: stored vector carried with the pair +
                              ///< increment, perpendicular to n
  Vec3 theta_b =
      Vec3::Zero();  ///< accumulated bending rotation of b relative to a, perpendicular to n [rad]
  double theta_t = 0;  ///< accumulated twisting rotation of b relative to a about n [rad]
  /// the tensile strength's dynamic increase factor at this step's opening rate (>= 1;
  /// model/rate_effect.hpp); 1: the printed, rate-independent law
  double dif = 1;
  /// the distortion of the pair's neighbourhood: the mean over its two spheres of the equivalent
  /// deviatoric strain of their best-fit deformation gradient (the drive of the shear-enhanced
  /// compaction, link.shear_compaction; the engine measures it only when that is on)
  double distortion = 0;
};

/// Per-interaction history of the laws. Trivially copyable: stored as a flat array, written to
/// checkpoints as bytes.
struct LinkHistory {
  double kappa = 0;  ///< largest normal strain ever reached, >= 0 (eq. 19); the
                     ///< saturated link is broken for good once kappa >= eps_f
  double max_compaction =
      0;  ///< largest compaction e_max = max(-eps_n) ever reached, >= 0 (MODEL.md 5);
          ///< fixes the unloading line and the permanent strain (compression.hpp)
  double plastic_slip = 0;  ///< accumulated plastic shear slip (strain), >= 0
  /// shear-enhanced compaction e_c >= 0 (link.shear_compaction, docs/MODEL.md): the rest length
  /// of the skeleton's compressive law shortened to D0 exp(-e_c); 0 in the printed law
  double shear_compaction = 0;
  double distortion_max = 0;  ///< largest distortion of the pair's neighbourhood met, >= 0
};
static_assert(std::is_trivially_copyable_v<LinkHistory>);

/// What a law returns. Stresses tension positive; the engine turns them into forces:
/// force on b = -(sigma_total A) n - sigma_s A; moments on b = -moment_b - moment_t n.
struct LinkResponse {
  double sigma_n = 0;            ///< normal stress of the solid skeleton [Pa]
  double water_pressure = 0;     ///< pore water pressure p_w >= 0 (compression positive) [Pa]
  double sigma_total = 0;        ///< total normal stress including the water term (eq. 26) [Pa]
  Vec3 sigma_s = Vec3::Zero();   ///< shear stress vector [Pa]
  Vec3 eps_s = Vec3::Zero();     ///< shear strain to store (after plastic return)
  double shear_cap = 0;          ///< sigma_s,max at this state (eq. 24) [Pa]
  Vec3 moment_b = Vec3::Zero();  ///< bending moment K_b theta_b [N m]
  double moment_t = 0;           ///< twisting moment K_t theta_t [N m]
  double damage = 0;             ///< omega in [0, 1]
  double dissipated = 0;         ///< energy dissipated by this evaluation [J], >= 0
  /// `dissipated` by mechanism: tensile damage (with what a link lets go when it breaks),
  /// compaction, plastic shear slip (and a separating contact's shear energy) [J]
  double dissipated_damage = 0, dissipated_compaction = 0, dissipated_slip = 0;
  bool broken = false;  ///< the link has failed for good (kappa >= eps_f)
  LinkHistory history;  ///< updated history
};

}  // namespace satdem::model
