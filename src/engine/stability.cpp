// The stability limit of the explicit scheme: the largest eigenvalue of the mass-scaled stiffness
// M^-1/2 K M^-1/2 of the linearised sample, by Lanczos (Simulation::stability_limit()).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "core/lanczos.hpp"
#include "core/reduce.hpp"
#include "engine/simulation.hpp"
#include "model/elastic_law.hpp"
#include "model/projectile.hpp"

namespace satdem {

Simulation::StabilityLimit Simulation::stability_limit(bool over_ranks) const {
  const std::size_t n = particles.size();
  const auto& p = settings.params;
  const auto& P = particles;
  // the scaling D^-1/2, D = diag(m, m, m, I, I, I): the operator is symmetric in these coordinates
  std::vector<double> inv_sqrt_m(n), inv_sqrt_i(n), diag_t(n, 0.0), diag_r(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    inv_sqrt_m[i] = P.mass[i] > 0 ? 1.0 / std::sqrt(P.mass[i]) : 0.0;
    inv_sqrt_i[i] = P.inertia[i] > 0 ? 1.0 / std::sqrt(P.inertia[i]) : 0.0;
    // A wall pushes along its own axis, one wall per axis at most: k_w I bounds any set of wall
    // contacts. The projectile's contact (normal k_p, tangential k_t = (G / E) k_p at the arm R):
    // its 6 x 6 stiffness B^T K B, B = [I, R N], is at most 2 K on the translation plus 2 R^2 K on
    // the rotation ((a + b)^T K (a + b) <= 2 a^T K a + 2 b^T K b). Every sphere is given both.
    if (walls.enabled) diag_t[i] += wall_stiffness(static_cast<Index>(i));
    if (projectile.enabled) {
      const double kp = projectile_stiffness(static_cast<Index>(i));
      const double kt = (p.E > 0 ? p.G / p.E : 0.0) * kp;
      const double r = P.radius[i];
      diag_t[i] += 2.0 * std::max(kp, kt);
      diag_r[i] += 2.0 * r * r * std::max(kp, kt);
    }
    diag_t[i] *= inv_sqrt_m[i] * inv_sqrt_m[i];
    diag_r[i] *= inv_sqrt_i[i] * inv_sqrt_i[i];
  }
  // Each interaction's springs once (springs_of(): the stiffest branch, as critical_time_step()
  // counts them), not at every product
  auto springs = [&](const Interactions& inter) {
    std::vector<Springs> out(inter.size());
    for (std::size_t k = 0; k < inter.size(); ++k) out[k] = springs_of(inter.geometry[k]);
    return out;
  };
  const std::vector<Springs> link_springs = springs(links), contact_springs = springs(contacts);
  // y = A x, x and y as [u_0 (3), theta_0 (3), u_1, ...] in the scaled coordinates
  const bool split = over_ranks && decomposed();
  auto apply = [&](std::vector<double>& x, std::vector<double>& y) {
    if (split)  // the ghosts' entries of x take their owners' (the rows of owned spheres read them)
      exchange_ghost_values(
          6, [&](std::size_t k, double* out) { std::copy_n(&x[6 * k], 6, out); },
          [&](std::size_t k, const double* in) { std::copy_n(in, 6, &x[6 * k]); });
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) {
        y[6 * i + c] = diag_t[i] * x[6 * i + c];
        y[6 * i + 3 + c] = diag_r[i] * x[6 * i + 3 + c];
      }
    auto add = [&](const Interactions& inter, const std::vector<Springs>& sp, bool with_moments) {
      for (std::size_t k = 0; k < inter.size(); ++k) {
        if (inter.state[k] & kBroken) continue;  // as critical_time_step(): candidates count
        const auto& g = inter.geometry[k];
        const std::size_t a = static_cast<std::size_t>(inter.pair[k][0]);
        const std::size_t b = static_cast<std::size_t>(inter.pair[k][1]);
        const Vec3& nrm = inter.normal[k];
        const double kn = sp[k].normal, ks = sp[k].shear;
        const double h = 0.5 * g.d0;  // the contact point's arm from either centre
        const Vec3 ua(x[6 * a] * inv_sqrt_m[a], x[6 * a + 1] * inv_sqrt_m[a],
                      x[6 * a + 2] * inv_sqrt_m[a]);
        const Vec3 ub(x[6 * b] * inv_sqrt_m[b], x[6 * b + 1] * inv_sqrt_m[b],
                      x[6 * b + 2] * inv_sqrt_m[b]);
        const Vec3 ta(x[6 * a + 3] * inv_sqrt_i[a], x[6 * a + 4] * inv_sqrt_i[a],
                      x[6 * a + 5] * inv_sqrt_i[a]);
        const Vec3 tb(x[6 * b + 3] * inv_sqrt_i[b], x[6 * b + 4] * inv_sqrt_i[b],
                      x[6 * b + 5] * inv_sqrt_i[b]);
        // the relative displacement of the contact point, b's material point less a's
        const Vec3 delta = ub - ua + h * nrm.cross(ta + tb);
        const double dn = nrm.dot(delta);
        const Vec3 f = kn * dn * nrm + ks * (delta - dn * nrm);  // the energy's gradient in delta
        // d delta / d theta = h [n]x: the gradient in either rotation is h (f x n)
        const Vec3 tf = h * f.cross(nrm);
        Vec3 ma = -f, mb = f;
        Vec3 ra = tf, rb = tf;
        if (with_moments) {
          const Vec3 phi = tb - ta;
          const double pn = nrm.dot(phi);
          const Vec3 m = model::bending_stiffness(p, g) * (phi - pn * nrm) +
                         model::twisting_stiffness(p, g) * pn * nrm;
          ra -= m;
          rb += m;
        }
        for (int c = 0; c < 3; ++c) {
          y[6 * a + c] += ma[c] * inv_sqrt_m[a];
          y[6 * b + c] += mb[c] * inv_sqrt_m[b];
          y[6 * a + 3 + c] += ra[c] * inv_sqrt_i[a];
          y[6 * b + 3 + c] += rb[c] * inv_sqrt_i[b];
        }
      }
    };
    add(links, link_springs, true);
    add(contacts, contact_springs, false);
  };
  // Over the ranks, each owned sphere's six entries once (a ghost's row lacks the interactions its
  // rank does not hold); in one process, every entry. Exact either way: the same bits on any
  // number of ranks.
  // Threads share the terms (exact_sums: any thread count gives the same bits).
  auto dot = [&](const std::vector<double>& x, const std::vector<double>& y) {
    std::array<ExactSum, 6> part = exact_sums<6>(n, [&](std::size_t i, std::array<double, 6>& t) {
      if (split && !owns(i)) return;
      for (std::size_t c = 0; c < 6; ++c) t[c] = x[6 * i + c] * y[6 * i + c];
    });
    for (std::size_t c = 1; c < 6; ++c) part[0] += part[c];
    return split ? global_values<1>({part[0]})[0] : part[0].value();
  };
  const LargestEigenvalue e = largest_eigenvalue_split(
      6 * n, apply, dot, [&](std::size_t j) { return 6 * global_index(j / 6) + j % 6; });
  StabilityLimit out;
  out.lambda = e.upper();
  out.iterations = e.iterations;
  out.residual = e.ritz > 0 ? e.residual / e.ritz : 0.0;
  out.dt = out.lambda > 0 ? 2.0 / std::sqrt(out.lambda) : std::numeric_limits<double>::infinity();
  return out;
}

}  // namespace satdem
