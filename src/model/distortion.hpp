// The distortion of a neighbourhood, the drive of the shear-enhanced compaction
// (link.shear_compaction, docs/MODEL.md "Shear-enhanced compaction"): pure, no engine.
#pragma once

#include <cmath>
#include <vector>

#include "core/types.hpp"

namespace satdem::model {

/// One pair in the best fit dx = F dX of the neighbourhoods of its spheres a and b (dX its initial
/// and dx its current vector from a to b, w its weight): F_i = A_i M_i^-1 with
/// A_i = sum w dx dX^T and M_i = sum w dX dX^T over sphere i's pairs (the pair's sign cancels in
/// both, so it adds the same to a and b). Used by the pore water's deformation measure and by the
/// shear-enhanced compaction's distortion (Simulation).
inline void add_pair_to_fit(std::vector<Mat3>& A, std::vector<Mat3>& M, Index a, Index b,
                            const Vec3& dx, const Vec3& dX, double w) {
  const Mat3 ax = w * dx * dX.transpose(), mx = w * dX * dX.transpose();
  A[a] += ax;
  A[b] += ax;
  M[a] += mx;
  M[b] += mx;
}

/// Whether a neighbourhood's moment M spans three dimensions well enough to be inverted:
/// det M > rel_tol (tr M / 3)^3 (fewer than three independent pairs, or none, do not).
inline bool fit_spans_3d(const Mat3& M, double rel_tol) {
  const double scale = M.trace() / 3;
  return scale > 0 && M.determinant() > rel_tol * scale * scale * scale;
}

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
