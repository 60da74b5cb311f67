#include "campaign/penetration.hpp"

#include "core/types.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace satdem {

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();

/// (v_s^p - v_bl^p)^(1/p) for v_s > v_bl, else 0: the curve for a = 1.
double shape(double v_s, double v_bl, double p) {
  if (!(v_s > v_bl)) return 0.0;
  return std::pow(std::pow(v_s, p) - std::pow(std::max(v_bl, 0.0), p), 1.0 / p);
}

struct Objective {
  const std::vector<ResidualPoint>& pts;
  double p;
  /// The best a for this v_bl (the model is linear in a) and the sum of squares it leaves, summed
  /// term by term (not as sum r^2 - a sum r g, whose cancellation near an exact fit would hide
  /// the minimum under round-off).
  std::pair<double, double> operator()(double v_bl) const {
    double rg = 0, gg = 0;
    for (const auto& q : pts) {
      const double g = shape(q.striking, v_bl, p);
      rg += q.residual * g;
      gg += g * g;
    }
    const double a = gg > 0 ? rg / gg : 0.0;
    double s = 0;
    for (const auto& q : pts) {
      const double e = q.residual - a * shape(q.striking, v_bl, p);
      s += e * e;
    }
    return {a, s};
  }
};
}  // namespace

double recht_ipson(double v_s, double a, double v_bl, double p) { return a * shape(v_s, v_bl, p); }

RechtIpsonFit fit_recht_ipson(const std::vector<ResidualPoint>& points, double p) {
  RechtIpsonFit f;
  f.p = p;
  f.points = points.size();
  f.bound_low = kNaN;
  f.bound_high = kNaN;
  for (const auto& q : points) {
    if (q.perforated) {
      ++f.perforating;
      if (!(q.striking >= f.bound_high)) f.bound_high = q.striking;  // NaN: the first
    } else if (!(q.striking <= f.bound_low)) {
      f.bound_low = q.striking;
    }
  }
  f.consistent = !(f.bound_low >= f.bound_high);
  if (f.perforating < 2) {
    f.note =
        fmt::format("{} perforating run{}: the fit (two parameters, a and v_bl) is not possible",
                    f.perforating, f.perforating == 1 ? "" : "s");
    return f;
  }
  std::vector<ResidualPoint> pts(points.begin(), points.end());
  for (auto& q : pts)
    if (!q.perforated) q.residual = 0;
  const double lo = f.consistent && std::isfinite(f.bound_low) ? f.bound_low : 0.0;
  const double hi = f.bound_high;
  const Objective sse{pts, p};
  // the scan: 1000 cells, so that a sum of squares with several minima is bracketed at its
  // lowest; then golden sections on the two cells around the best node
  constexpr int kCells = 1000;
  int best = 0;
  double best_sse = std::numeric_limits<double>::infinity();
  for (int k = 0; k <= kCells; ++k) {
    const double s = sse(lo + (hi - lo) * k / kCells).second;
    if (s < best_sse) best_sse = s, best = k;
  }
  double x0 = lo + (hi - lo) * std::max(0, best - 1) / kCells;
  double x1 = lo + (hi - lo) * std::min(kCells, best + 1) / kCells;
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double c = x1 - g * (x1 - x0), d = x0 + g * (x1 - x0);
  double fc = sse(c).second, fd = sse(d).second;
  // to 1e-12 of the interval: the scan cell is 1e-3 of it, and each section keeps 0.618 of it
  while (x1 - x0 > 1e-12 * std::max(1.0, hi)) {
    if (fc <= fd) {
      x1 = d, d = c, fd = fc;
      c = x1 - g * (x1 - x0);
      fc = sse(c).second;
    } else {
      x0 = c, c = d, fc = fd;
      d = x0 + g * (x1 - x0);
      fd = sse(d).second;
    }
  }
  double v_bl = 0.5 * (x0 + x1);
  // the ends themselves, where the minimum of a monotone sum of squares lies
  for (double end : {lo, hi})
    if (sse(end).second < sse(v_bl).second) v_bl = end;
  const auto [a, s] = sse(v_bl);
  f.fitted = true;
  f.a = a;
  f.v_bl = v_bl;
  f.rms_residual = std::sqrt(s / double(pts.size()));
  for (const auto& q : pts)
    f.max_residual =
        std::max(f.max_residual, std::abs(q.residual - recht_ipson(q.striking, a, v_bl, p)));
  const double span = hi - lo;
  f.v_bl_at_bound =
      v_bl - lo <= 1e-9 * std::max(1.0, span) || hi - v_bl <= 1e-9 * std::max(1.0, span);
  if (!f.consistent)
    f.note = fmt::format(
        "the runs contradict a single limit (no perforation at {:g} m/s, perforation at {:g} m/s): "
        "v_bl searched in [0, {:g}] m/s",
        f.bound_low, f.bound_high, f.bound_high);
  else if (f.v_bl_at_bound)
    f.note = fmt::format(
        "the best v_bl lies on an end of the interval [{:g}, {:g}] m/s the runs allow", lo, hi);
  else if (!std::isfinite(f.bound_low))
    f.note =
        fmt::format("every run perforated: v_bl is extrapolated below the slowest run ({:g} m/s)",
                    f.bound_high);
  else if (f.perforating == 2)
    f.note = "two perforating runs for two parameters: the curve passes through both";
  return f;
}

double forrestal_ogive_N(double crh) { return (8 * crh - 1) / (24 * crh * crh); }

double forrestal_S(double fc_MPa) { return 82.6 * std::pow(fc_MPa, -0.544); }

ForrestalResult forrestal_penetration(const ForrestalInput& in, double v_s) {
  ForrestalResult r;
  const double a = 0.5 * in.diameter, m = in.mass, rho = in.density, fc = in.fc;
  r.N = forrestal_ogive_N(in.crh);
  r.S = forrestal_S(1e-6 * fc);
  const double Sfc = r.S * fc;
  const double a3 = 4 * kPi * a * a * a;
  const double v1_sq = (m * v_s * v_s - a3 * Sfc) / (m + a3 * rho * r.N);
  if (!(v1_sq > 0)) {
    r.v1 = r.depth = r.time = kNaN;
    return r;
  }
  r.v1 = std::sqrt(v1_sq);
  r.depth = m / (2 * kPi * a * a * rho * r.N) * std::log1p(r.N * rho * v1_sq / Sfc) + 4 * a;
  // the time: in the cratering region F = c z with c 4a = pi a^2 (S f_c + N rho V1^2), a harmonic
  // motion from V_s at z = 0 to V1 at z = 4a; in the tunnel m dV/dt = -pi a^2 (S f_c + N rho V^2)
  const double c = kPi * a * (Sfc + r.N * rho * v1_sq) / 4;
  const double w = std::sqrt(c / m);
  const double t_crater = std::asin(std::min(1.0, 4 * a * w / v_s)) / w;
  const double t_tunnel =
      m / (kPi * a * a * std::sqrt(Sfc * r.N * rho)) * std::atan(r.v1 * std::sqrt(r.N * rho / Sfc));
  r.time = t_crater + t_tunnel;
  return r;
}

double depth_at_speed(const std::vector<double>& speeds, const std::vector<double>& depths,
                      double speed) {
  const std::size_t n = std::min(speeds.size(), depths.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (!(speeds[i] <= speed)) continue;
    if (i == 0 || speeds[i - 1] == speeds[i]) return depths[i];
    const double w = (speeds[i - 1] - speed) / (speeds[i - 1] - speeds[i]);
    return depths[i - 1] + w * (depths[i] - depths[i - 1]);
  }
  return kNaN;
}

}  // namespace satdem
