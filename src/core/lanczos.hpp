// The largest eigenvalue of a symmetric positive semi-definite operator, by the Lanczos
// iteration: what the stability limit of the explicit scheme needs (engine/stability.cpp). Generic
// numerics, no knowledge of the engine: the operator is a callable y = A x on flat vectors.
#pragma once

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/exact_sum.hpp"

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

/// The sum of x_i y_i over a vector's entries, correctly rounded (an exact sum of the rounded
/// products): the same bits in any order, so a vector split over threads or ranks gives the
/// one-process answer (largest_eigenvalue's default dot product).
inline double exact_dot(const std::vector<double>& x, const std::vector<double>& y) {
  ExactSum s;
  for (std::size_t i = 0; i < x.size(); ++i) s.add(x[i] * y[i]);
  return s.value();
}

/// The start vector's entry for index i: splitmix64 of i, mapped to [-1, 1). No eigenvector of a
/// physical operator is orthogonal to it, and the same index gives the same entry in any part of
/// a split vector.
inline double lanczos_start_entry(std::uint64_t i) {
  std::uint64_t z = i + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-52 - 1.0;
}

/// Lanczos without reorthogonalisation: the extreme Ritz values converge first, and the copies that
/// the loss of orthogonality creates appear only once one has converged, so the largest one is
/// sound without the memory of the basis. The start vector is a fixed pseudo-random one (the same
/// numbers on every machine), every dot product is exact (exact_dot): the same operator gives the
/// same bits, whatever order or split its entries are summed in.
/// Stops once the residual is below `tolerance` times the Ritz value, or after `max_iterations`.
/// apply(x, y) must set y = A x (both of size n).
///
/// largest_eigenvalue_split() is for an operator whose vector is split over processes (each holds n
/// entries, some of them copies of another's), `dot(x, y)` gives the dot product over the whole
/// vector, each entry counted once, and `start_index(i)` the global index of entry i; apply(x, y)
/// may then first make its copies equal to their owners' entries (it gets x non-const).
template <class Apply, class Dot, class StartIndex>
LargestEigenvalue largest_eigenvalue_split(std::size_t n, Apply&& apply, Dot&& dot,
                                           StartIndex&& start_index, int max_iterations = 200,
                                           double tolerance = 1e-3) {
  LargestEigenvalue out;
  std::vector<double> q(n), q_prev(n, 0.0), w(n);
  for (std::size_t i = 0; i < n; ++i)
    q[i] = lanczos_start_entry(static_cast<std::uint64_t>(start_index(i)));
  const double norm2 = dot(q, q);
  if (!(norm2 > 0)) return out;  // an empty vector (every part empty)
  const double inv = 1.0 / std::sqrt(norm2);
  for (double& v : q) v *= inv;
  std::vector<double> alpha, beta;  // the tridiagonal T: diagonal, then off-diagonal
  double beta_prev = 0;
  for (int k = 0; k < max_iterations; ++k) {
    apply(q, w);
    const double a = dot(w, q);
    for (std::size_t i = 0; i < n; ++i) w[i] -= a * q[i] + beta_prev * q_prev[i];
    const double b = std::sqrt(dot(w, w));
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

/// The operator's vector held whole in one process.
template <class Apply>
LargestEigenvalue largest_eigenvalue(std::size_t n, Apply&& apply, int max_iterations = 200,
                                     double tolerance = 1e-3) {
  return largest_eigenvalue_split(
      n, std::forward<Apply>(apply), exact_dot, [](std::size_t i) { return i; }, max_iterations,
      tolerance);
}

}  // namespace satdem
