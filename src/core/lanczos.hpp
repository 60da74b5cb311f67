// The largest eigenvalue of a symmetric positive semi-definite operator, by the Lanczos
// iteration: what the stability limit of the explicit scheme needs (engine/stability.cpp). Generic
// numerics, no knowledge of the engine: the operator is a callable y = A x on flat vectors.
#pragma once

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace satdem {

struct LargestEigenvalue {
  double ritz = 0;      ///< the largest Ritz value: a lower bound of lambda_max
  double residual = 0;  ///< |A y - ritz y| of its Ritz vector y: an eigenvalue lies within it
  /// ritz + residual: the estimate to use where too small a value is unsafe. For the largest Ritz
  /// value of a converged Lanczos run, lambda_max lies in [ritz, ritz + residual] (Parlett, The
  /// Symmetric Eigenvalue Problem, 1998, sec. 13.2; Zhou and Li, Linear Algebra Appl. 435, 2011).
  double upper() const { return ritz + residual; }
  int iterations = 0;
};

/// Lanczos without reorthogonalisation: the extreme Ritz values converge first, and the copies that
/// the loss of orthogonality creates appear only once one has converged, so the largest one is
/// sound without the memory of the basis. The start vector is a fixed pseudo-random one (the same
/// numbers on every machine), the sums run in index order: the same operator gives the same bits.
/// Stops once the residual is below `tolerance` times the Ritz value, or after `max_iterations`.
/// apply(x, y) must set y = A x (both of size n).
template <class Apply>
LargestEigenvalue largest_eigenvalue(std::size_t n, Apply&& apply, int max_iterations = 200,
                                     double tolerance = 1e-3) {
  LargestEigenvalue out;
  if (n == 0) return out;
  std::vector<double> q(n), q_prev(n, 0.0), w(n);
  // splitmix64 of the index, mapped to [-1, 1): no eigenvector of a physical operator is
  // orthogonal to it
  double norm2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t z = static_cast<std::uint64_t>(i) + 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    q[i] = static_cast<double>(z >> 11) * 0x1.0p-52 - 1.0;
    norm2 += q[i] * q[i];
  }
  const double inv = 1.0 / std::sqrt(norm2);
  for (double& v : q) v *= inv;
  std::vector<double> alpha, beta;  // the tridiagonal T: diagonal, then off-diagonal
  double beta_prev = 0;
  for (int k = 0; k < max_iterations; ++k) {
    apply(q, w);
    double a = 0;
    for (std::size_t i = 0; i < n; ++i) a += w[i] * q[i];
    double b2 = 0;
    for (std::size_t i = 0; i < n; ++i) {
      w[i] -= a * q[i] + beta_prev * q_prev[i];
      b2 += w[i] * w[i];
    }
    const double b = std::sqrt(b2);
    alpha.push_back(a);
    out.iterations = k + 1;
    // the largest eigenpair of T_k: its value and the last component of its vector, which gives
    // the Ritz residual b |s_k|
    const std::size_t m = alpha.size();
    Eigen::VectorXd diag(static_cast<Eigen::Index>(m)), sub(static_cast<Eigen::Index>(m));
    for (std::size_t i = 0; i < m; ++i) {
      diag[static_cast<Eigen::Index>(i)] = alpha[i];
      sub[static_cast<Eigen::Index>(i)] = i + 1 < m ? beta[i] : 0.0;
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> t;
    t.computeFromTridiagonal(diag, sub.head(static_cast<Eigen::Index>(m) - 1),
                             Eigen::ComputeEigenvectors);
    const Eigen::Index top = static_cast<Eigen::Index>(m) - 1;  // ascending order
    out.ritz = t.eigenvalues()[top];
    out.residual = b * std::abs(t.eigenvectors()(top, top));
    // converged, or an invariant subspace found (then the Ritz values are exact)
    if (out.residual <= tolerance * std::abs(out.ritz) || !(b > 1e-300 * std::abs(out.ritz))) break;
    beta.push_back(b);
    beta_prev = b;
    const double ib = 1.0 / b;
    for (std::size_t i = 0; i < n; ++i) {
      q_prev[i] = q[i];
      q[i] = w[i] * ib;
    }
  }
  return out;
}

}  // namespace satdem
