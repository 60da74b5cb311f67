// The distortion of a neighbourhood, the drive of the shear-enhanced compaction
// (link.shear_compaction, docs/MODEL.md "Shear-enhanced compaction"): pure, no engine.
#pragma once

#include <cmath>
#include <vector>

#include "core/types.hpp"

namespace satdem::model {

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
  // E = (C - I) / 2 with C = F^T F (symmetric: six entries), and dev E : dev E = E : E - tr(E)^2 /
  // 3
  double c[3][3];
  for (int r = 0; r < 3; ++r)
    for (int q = r; q < 3; ++q) c[r][q] = F(0, r) * F(0, q) + F(1, r) * F(1, q) + F(2, r) * F(2, q);
  const double e00 = 0.5 * (c[0][0] - 1), e11 = 0.5 * (c[1][1] - 1), e22 = 0.5 * (c[2][2] - 1);
  const double e01 = 0.5 * c[0][1], e02 = 0.5 * c[0][2], e12 = 0.5 * c[1][2];
  const double m = (e00 + e11 + e22) / 3;
  const double d0 = e00 - m, d1 = e11 - m, d2 = e22 - m;
  const double dd = d0 * d0 + d1 * d1 + d2 * d2 + 2 * (e01 * e01 + e02 * e02 + e12 * e12);
  return std::sqrt(2.0 / 3.0 * dd);
}

}  // namespace satdem::model
