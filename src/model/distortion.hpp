// The distortion of a neighbourhood, the drive of the shear-enhanced compaction
// (link.shear_compaction, docs/MODEL.md "Shear-enhanced compaction"): pure, no engine.
#pragma once

#include <cmath>
#include <cstddef>
#include <span>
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

/// One pair of a sphere's best fit (the distortion and the pore water's deformation measure):
/// the other sphere j and the pair's weighted initial vector w (X_j - X_i).
struct FitEntry {
  Index j = 0;
  double w[3] = {0, 0, 0};
};

/// A = sum over sphere i's entries of dx dX_w^T, dx = x_j - x_i (the current pair vector from i),
/// dX_w = w (X_j - X_i) (its weighted initial vector, stored): the best fit's first moment. The
/// best-fit deformation gradient of the neighbourhood is F = A M^-1 (add_fit_entries gives M).
inline Mat3 fit_moment(std::span<const FitEntry> entries, const std::vector<Vec3>& x,
                       const Vec3& xi) {
  double a[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  for (const FitEntry& f : entries) {
    const Vec3& xj = x[static_cast<std::size_t>(f.j)];
    const double d[3] = {xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]};
    for (int r = 0; r < 3; ++r) {
      a[3 * r] += d[r] * f.w[0];
      a[3 * r + 1] += d[r] * f.w[1];
      a[3 * r + 2] += d[r] * f.w[2];
    }
  }
  Mat3 A;
  A << a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8];
  return A;
}

/// Sphere i's fit entries from its pairs ((j, w): the other sphere and the pair's weight) at the
/// initial positions X, appended to `out`; returns the second moment M = sum w dX dX^T.
template <class Pairs>
Mat3 add_fit_entries(std::size_t i, const Pairs& pairs, const std::vector<Vec3>& X,
                     std::vector<FitEntry>& out) {
  Mat3 M = Mat3::Zero();
  for (const auto& [j, w] : pairs) {
    const Vec3 dX = X[static_cast<std::size_t>(j)] - X[i];
    const Mat3 mx = w * dX * dX.transpose();
    M += mx;
    out.push_back({j, {w * dX[0], w * dX[1], w * dX[2]}});
  }
  return M;
}

}  // namespace satdem::model
