// The distortion of a neighbourhood, the drive of the shear-enhanced compaction
// (link.shear_compaction, docs/MODEL.md "Shear-enhanced compaction"): pure, no engine.
#pragma once

#include <cmath>

#include "core/types.hpp"

namespace satdem::model {

/// The equivalent deviatoric strain sqrt(2/3 dev E : dev E) of the Green-Lagrange strain
/// E = (F^T F - I) / 2 of a deformation gradient F: 0 for any rigid rotation and any isotropic
/// stretch; for a small pure shear of engineering strain gamma, gamma / sqrt(3); for a small
/// axial strain e with lateral strains -e / 2 (no volume change), e.
inline double equivalent_deviatoric_strain(const Mat3& F) {
  const Mat3 E = 0.5 * (F.transpose() * F - Mat3::Identity());
  const Mat3 dev = E - (E.trace() / 3) * Mat3::Identity();
  return std::sqrt(2.0 / 3.0 * dev.cwiseProduct(dev).sum());
}

}  // namespace satdem::model
