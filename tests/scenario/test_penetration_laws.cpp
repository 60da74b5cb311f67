// The closed forms of the impact study (campaign/penetration.hpp): the Recht-Ipson fit recovers
// known parameters from synthetic runs, says when it cannot fit, and Forrestal's equation gives a
// value computed by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "campaign/penetration.hpp"

using namespace satdem;

namespace {

/// Runs at v_s = 200, 300, ..., 1000 m/s of a target whose true curve is recht_ipson(a, v_bl),
/// each residual shifted by noise[i] (perforating runs only).
std::vector<ResidualPoint> synthetic(double a, double v_bl, const std::vector<double>& noise = {}) {
  std::vector<ResidualPoint> pts;
  for (int i = 0; i < 9; ++i) {
    const double v = 200.0 + 100.0 * i;
    ResidualPoint q;
    q.striking = v;
    q.perforated = v > v_bl;
    q.residual = q.perforated ? recht_ipson(v, a, v_bl) + (noise.empty() ? 0.0 : noise[i]) : 0.0;
    pts.push_back(q);
  }
  return pts;
}

}  // namespace

TEST(RechtIpson, Curve) {
  EXPECT_EQ(recht_ipson(300, 0.8, 400), 0.0);
  EXPECT_EQ(recht_ipson(400, 0.8, 400), 0.0);
  // 0.8 sqrt(500^2 - 300^2) = 0.8 x 400
  EXPECT_DOUBLE_EQ(recht_ipson(500, 0.8, 300), 320.0);
  // p = 1: a straight line of slope a from v_bl
  EXPECT_DOUBLE_EQ(recht_ipson(500, 0.5, 300, 1.0), 100.0);
}

TEST(RechtIpson, FitRecoversExactData) {
  const RechtIpsonFit f = fit_recht_ipson(synthetic(0.85, 340.0));
  ASSERT_TRUE(f.fitted) << f.note;
  EXPECT_EQ(f.points, 9u);
  EXPECT_EQ(f.perforating, 7u);
  EXPECT_EQ(f.bound_low, 300.0);
  EXPECT_EQ(f.bound_high, 400.0);
  EXPECT_TRUE(f.consistent);
  EXPECT_FALSE(f.v_bl_at_bound);
  // the sum of squares is summed term by term, so it is zero to round-off at the true values
  // (about 1e-26 m^2/s^2) and grows as the square of the distance from them (about 1 m^2/s^2 per
  // (m/s)^2 here): the golden sections, which stop at 1e-12 of the 100 m/s interval, resolve
  // v_bl to about 1e-10 m/s; 1e-6 m/s and 1e-9 in a leave four orders of magnitude
  EXPECT_NEAR(f.v_bl, 340.0, 1e-6);
  EXPECT_NEAR(f.a, 0.85, 1e-9);
  EXPECT_LT(f.rms_residual, 1e-6);
}

TEST(RechtIpson, FitRecoversNoisyDataWithinTheLinearisedBound) {
  // +-4 m/s alternating on each perforating run: the least-squares estimate moves by
  // (J^T J)^-1 J^T e to first order (J the model's derivatives in a and v_bl at the true values);
  // the tolerance is the sum of the absolute contributions of the errors, the worst case of
  // errors of that size, times 1.5 for the second-order terms
  const double a = 0.85, v_bl = 340.0, e = 4.0;
  std::vector<double> noise;
  for (int i = 0; i < 9; ++i) noise.push_back(i % 2 ? e : -e);
  const RechtIpsonFit f = fit_recht_ipson(synthetic(a, v_bl, noise));
  ASSERT_TRUE(f.fitted);
  double jaa = 0, jab = 0, jbb = 0;
  std::vector<std::pair<double, double>> J;
  for (int i = 0; i < 9; ++i) {
    const double v = 200.0 + 100.0 * i;
    if (v <= v_bl) continue;
    const double root = std::sqrt(v * v - v_bl * v_bl);
    J.push_back({root, -a * v_bl / root});  // d/da, d/dv_bl
    jaa += J.back().first * J.back().first;
    jab += J.back().first * J.back().second;
    jbb += J.back().second * J.back().second;
  }
  const double det = jaa * jbb - jab * jab;
  double bound_a = 0, bound_v = 0;
  for (const auto& [ja, jb] : J) {
    bound_a += std::abs((jbb * ja - jab * jb) / det) * e;
    bound_v += std::abs((-jab * ja + jaa * jb) / det) * e;
  }
  EXPECT_NEAR(f.a, a, 1.5 * bound_a) << "bound " << bound_a;
  EXPECT_NEAR(f.v_bl, v_bl, 1.5 * bound_v) << "bound " << bound_v;
  // the fit leaves about the noise: at most its size
  EXPECT_LE(f.rms_residual, e);
  EXPECT_GT(f.rms_residual, 0.5 * e);
}

TEST(RechtIpson, FewerThanTwoPerforatingRunsGiveBounds) {
  std::vector<ResidualPoint> pts = {{200, 0, false}, {400, 0, false}, {600, 150, true}};
  RechtIpsonFit f = fit_recht_ipson(pts);
  EXPECT_FALSE(f.fitted);
  EXPECT_EQ(f.perforating, 1u);
  EXPECT_EQ(f.bound_low, 400.0);
  EXPECT_EQ(f.bound_high, 600.0);
  EXPECT_NE(f.note.find("not possible"), std::string::npos) << f.note;
  // none perforates: a lower bound only
  f = fit_recht_ipson({{200, 0, false}, {400, 0, false}});
  EXPECT_FALSE(f.fitted);
  EXPECT_EQ(f.bound_low, 400.0);
  EXPECT_TRUE(std::isnan(f.bound_high));
  // all perforate: no lower bound; the fit may still find v_bl in [0, 200]
  f = fit_recht_ipson(synthetic(0.9, 150.0));
  ASSERT_TRUE(f.fitted);
  EXPECT_TRUE(std::isnan(f.bound_low));
  EXPECT_NEAR(f.v_bl, 150.0, 1e-6);
}

TEST(RechtIpson, ContradictoryRunsAreSaidSo) {
  // no perforation at 500 but perforation at 400: no single limit separates them
  const std::vector<ResidualPoint> pts = {
      {300, 0, false}, {400, 100, true}, {500, 0, false}, {600, 300, true}, {800, 500, true}};
  const RechtIpsonFit f = fit_recht_ipson(pts);
  ASSERT_TRUE(f.fitted);
  EXPECT_FALSE(f.consistent);
  EXPECT_GE(f.v_bl, 0.0);
  EXPECT_LE(f.v_bl, 400.0);
  EXPECT_NE(f.note.find("contradict"), std::string::npos) << f.note;
}

TEST(Forrestal, HandComputedValue) {
  // The shipped projectile (0.5 kg, 25.4 mm, CRH 3) into f_c = 34 MPa, rho = 2300 kg/m^3, at
  // 800 m/s. By hand, 7 significant digits:
  //   N = (8 x 3 - 1) / (24 x 9) = 23 / 216 = 0.1064815
  //   S = 82.6 x 34^-0.544 = 82.6 x exp(-0.544 x 3.526361) = 82.6 x 0.1468505 = 12.12985
  //   S f_c = 412.4150 MPa;  a = 0.0127 m, 4 pi a^3 = 2.574074e-5 m^3
  //   4 pi a^3 S f_c = 10615.87 J;  4 pi a^3 rho N = 6.304098e-3 kg
  //   V1^2 = (0.5 x 800^2 - 10615.87) / (0.5 + 0.006304098) = 309384.1 / 0.5063041 = 611063.9
  //   N rho V1^2 / (S f_c) = 0.1064815 x 2300 x 611063.9 / 4.124150e8 = 0.3628725
  //   m / (2 pi a^2 rho N) = 0.5 / (2 pi x 1.6129e-4 x 2300 x 0.1064815) = 2.014563 m
  //   P = 2.014563 x ln(1.3628725) + 4 x 0.0127 = 2.014563 x 0.3095906 + 0.0508 = 0.6744978 m
  const ForrestalInput in{0.5, 0.0254, 3.0, 2300.0, 34e6};
  const ForrestalResult r = forrestal_penetration(in, 800.0);
  // relative 1e-6: the hand computation's 7 digits
  EXPECT_NEAR(r.N, 0.1064815, 1e-6 * 0.1064815);
  EXPECT_NEAR(r.S, 12.12985, 1e-6 * 12.12985);
  EXPECT_NEAR(r.v1 * r.v1, 611063.9, 1e-6 * 611063.9);
  EXPECT_NEAR(r.depth, 0.6744978, 1e-6 * 0.6744978);
  // the time to rest lies between P / V_s (no deceleration) and the time of the tunnel's drag
  // alone from V_s: positive and finite
  EXPECT_GT(r.time, r.depth / 800.0);
  EXPECT_LT(r.time, 10 * r.depth / 800.0);
}

TEST(Forrestal, BelowTheCrateringRegionThereIsNoValue) {
  // m V_s^2 <= 4 pi a^3 S f_c: the projectile stops within 4a, where the equation does not apply
  // (10615.87 / 0.5 = 21231.7 m^2/s^2, V_s = 145.7 m/s)
  const ForrestalInput in{0.5, 0.0254, 3.0, 2300.0, 34e6};
  EXPECT_TRUE(std::isnan(forrestal_penetration(in, 140.0).depth));
  const ForrestalResult r = forrestal_penetration(in, 150.0);
  EXPECT_GT(r.depth, 4 * 0.0127);
  EXPECT_LT(r.depth, 4 * 0.0127 + 0.005);
  // deeper when faster, and the time from the force law integrates back to the depth: a check of
  // the time's two closed forms against a direct integration of the same force law
  double z = 0, v = 800, t = 0;
  const double a = 0.0127, m = 0.5, Sfc = r.S * 34e6, Nrho = r.N * 2300;
  const ForrestalResult f = forrestal_penetration(in, 800.0);
  const double c = 3.14159265358979323846 * a * (Sfc + Nrho * f.v1 * f.v1) / 4;
  const double dt = 1e-8;
  while (v > 0) {
    const double force = z < 4 * a ? c * z : 3.14159265358979323846 * a * a * (Sfc + Nrho * v * v);
    v -= force / m * dt;
    z += v * dt;
    t += dt;
  }
  // semi-implicit Euler at 1e-8 s over about 2e5 steps: first order, errors of order v dt per
  // step summed, a few 1e-5 relative; 1e-4 leaves a margin
  EXPECT_NEAR(z, f.depth, 1e-4 * f.depth);
  EXPECT_NEAR(t, f.time, 1e-4 * f.time);
}

TEST(Penetration, DepthWhereTheProjectileHasSlowed) {
  const std::vector<double> speed = {300, 200, 100, 20, 15, 12};
  const std::vector<double> depth = {0.0, 0.04, 0.07, 0.09, 0.095, 0.1};
  // 30 m/s lies between the rows at 100 and 20 m/s, 7/8 of the way: from 0.07 to 0.09, 0.0875
  EXPECT_DOUBLE_EQ(depth_at_speed(speed, depth, 30), 0.0875);
  EXPECT_DOUBLE_EQ(depth_at_speed(speed, depth, 20), 0.09);
  EXPECT_DOUBLE_EQ(depth_at_speed(speed, depth, 400), 0.0);
  EXPECT_TRUE(std::isnan(depth_at_speed(speed, depth, 10)));
  EXPECT_TRUE(std::isnan(depth_at_speed({}, {}, 10)));
}
