// ln(1 + u) for small u without a libm call, so that a loop over many links can be vectorised
// (the engine's normal strain eps_n = ln(D / D0) = ln(1 + (D - D0) / D0), eq. 14, is taken per
// link per step).
#pragma once

namespace satdem {

/// log1p_small(u) is accurate for |u| <= kLog1pSmallMax (relative error below 1e-15 against
/// std::log1p, tests/core/test_log1p_small.cpp), i.e. D / D0 in [0.5, 1.5]. Callers use
/// std::log1p outside it.
inline constexpr double kLog1pSmallMax = 0.5;

/// ln(1 + u) for |u| <= 0.5, branch-free.
///
/// ln(1 + u) = 2 atanh(s) with s = u / (2 + u), |s| <= 1/3, z = s^2 <= 1/9:
///   2 atanh(s) = 2 s (1 + z/3 + z^2/5 + ... + z^15/31) + 2 s O(z^16 / 33),
/// the remainder below 1.6e-17 relative. s carries two roundings (2 + u and the division), about
/// 2.2e-16 relative; the correction 2 s z q is at most 1/27 of the result, so the roundings of the
/// polynomial add about 1e-17. There is no cancellation: the result is 0 exactly for u = 0 and
/// keeps its relative accuracy for the smallest strains.
#pragma omp declare simd
inline double log1p_small(double u) {
  const double s = u / (2.0 + u);
  const double z = s * s;
  double q = 1.0 / 31;
  q = q * z + 1.0 / 29;
  q = q * z + 1.0 / 27;
  q = q * z + 1.0 / 25;
  q = q * z + 1.0 / 23;
  q = q * z + 1.0 / 21;
  q = q * z + 1.0 / 19;
  q = q * z + 1.0 / 17;
  q = q * z + 1.0 / 15;
  q = q * z + 1.0 / 13;
  q = q * z + 1.0 / 11;
  q = q * z + 1.0 / 9;
  q = q * z + 1.0 / 7;
  q = q * z + 1.0 / 5;
  q = q * z + 1.0 / 3;
  const double t = 2.0 * s;
  return t + t * (z * q);
}

}  // namespace satdem
