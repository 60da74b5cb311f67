// The projectile's geometry and contact law (src/model/projectile.hpp) against independent
// computations: closed-form distances for the ball and the flat-nosed cylinder, a dense sampling
// of the ogive's profile, the volumes of revolution by quadrature.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "model/projectile.hpp"

namespace satdem::model {
namespace {

ProjectileShape ogive(double d, double L, double crh) { return {ProjectileNose::Ogive, d, L, crh}; }

/// The upper boundary of the meridian section as a dense polyline (independent of the
/// implementation's pieces): the nose profile rho(xi) sampled finely, then the shank and back.
std::vector<std::array<double, 2>> ogive_outline(const ProjectileShape& s, int samples) {
  const double a = 0.5 * s.diameter, r = s.crh * s.diameter;
  const double l = std::sqrt(2 * r * a - a * a);
  std::vector<std::array<double, 2>> pts;
  for (int k = 0; k <= samples; ++k) {
    // finer near the tip, where the profile is steep
    const double xi = l * std::pow(double(k) / samples, 2);
    pts.push_back({xi, std::sqrt(r * r - (l - xi) * (l - xi)) - (r - a)});
  }
  for (int k = 1; k <= samples; ++k) pts.push_back({l + (s.length - l) * k / samples, a});
  for (int k = 1; k <= samples; ++k) pts.push_back({s.length, a * (1 - double(k) / samples)});
  return pts;
}

double polyline_distance(const std::vector<std::array<double, 2>>& pts, double x, double y) {
  double best = 1e300;
  for (std::size_t k = 0; k + 1 < pts.size(); ++k) {
    const double ex = pts[k + 1][0] - pts[k][0], ey = pts[k + 1][1] - pts[k][1];
    const double len2 = ex * ex + ey * ey;
    double t = len2 > 0 ? ((x - pts[k][0]) * ex + (y - pts[k][1]) * ey) / len2 : 0;
    t = std::clamp(t, 0.0, 1.0);
    best = std::min(best, std::hypot(x - pts[k][0] - t * ex, y - pts[k][1] - t * ey));
  }
  return best;
}

TEST(Projectile, BallDistanceIsTheDistanceToItsCentreLessItsRadius) {
  const ProjectileShape s{ProjectileNose::Sphere, 0.02, 0.02, 3};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.03, 0.05), v(0, 0.04);
  for (int k = 0; k < 1000; ++k) {
    const double xi = u(rng), rho = v(rng);
    const SurfaceDistance d = surface_distance(s, xi, rho);
    const double len = std::hypot(xi - 0.01, rho);
    EXPECT_NEAR(d.distance, len - 0.01, 1e-15);
    if (len > 1e-9) {  // the normal points away from the centre, inside or out
      EXPECT_NEAR(d.n_axial, (xi - 0.01) / len, 1e-12);
      EXPECT_NEAR(d.n_radial, rho / len, 1e-12);
    }
  }
}

TEST(Projectile, FlatNoseIsTheSignedDistanceToARectangle) {
  const ProjectileShape s{ProjectileNose::Flat, 0.02, 0.06, 3};
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.02, 0.08), v(0, 0.03);
  for (int k = 0; k < 2000; ++k) {
    const double xi = u(rng), rho = v(rng);
    // the signed distance to the box [0, L] x [-a, a] of the meridian plane
    const double qx = std::abs(xi - 0.03) - 0.03, qy = rho - 0.01;
    const double expect =
        std::hypot(std::max(qx, 0.0), std::max(qy, 0.0)) + std::min(std::max(qx, qy), 0.0);
    EXPECT_NEAR(surface_distance(s, xi, rho).distance, expect, 1e-15) << xi << " " << rho;
  }
  // ahead of the face: the normal points forward (-xi); beside the shank: radially out
  EXPECT_DOUBLE_EQ(surface_distance(s, -0.001, 0.005).n_axial, -1.0);
  EXPECT_DOUBLE_EQ(surface_distance(s, 0.03, 0.012).n_radial, 1.0);
}

TEST(Projectile, OgiveDistanceMatchesADenseSamplingOfItsProfile) {
  // the projectile: 25.4 mm, caliber-radius-head 3
  const ProjectileShape s = ogive(0.0254, 0.1, 3);
  const auto outline = ogive_outline(s, 20000);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.02, 0.12), v(0, 0.03);
  for (int k = 0; k < 300; ++k) {
    const double xi = u(rng), rho = v(rng);
    const SurfaceDistance d = surface_distance(s, xi, rho);
    // the polyline's chords lie within l^2 / (8 r) < 1e-8 m of the arc at this sampling
    EXPECT_NEAR(std::abs(d.distance), polyline_distance(outline, xi, rho), 2e-8)
        << xi << " " << rho;
    // the normal is a unit vector and moving along it by the distance reaches the surface
    EXPECT_NEAR(std::hypot(d.n_axial, d.n_radial), 1.0, 1e-12);
    const double xs = xi - d.distance * d.n_axial, rs = rho - d.distance * d.n_radial;
    EXPECT_NEAR(polyline_distance(outline, xs, std::abs(rs)), 0.0, 2e-8);
  }
  // the nose length sqrt(2 s a - a^2) = 42.12 mm for s = 76.2 mm, a = 12.7 mm
  EXPECT_NEAR(nose_length(s), std::sqrt(2 * 0.0762 * 0.0127 - 0.0127 * 0.0127), 1e-15);
  // a point straight ahead of the sharp tip: the tip is the nearest point
  const SurfaceDistance ahead = surface_distance(s, -0.003, 0.0);
  EXPECT_NEAR(ahead.distance, 0.003, 1e-15);
  EXPECT_NEAR(ahead.n_axial, -1.0, 1e-15);
  // inside the body the distance is negative
  EXPECT_LT(surface_distance(s, 0.05, 0.005).distance, 0.0);
}

TEST(Projectile, HalfCaliberOgiveIsAHemisphericalNose) {
  // psi = 1/2: the ogive's radius is the shank's, centred on the axis: a hemisphere on a cylinder
  const ProjectileShape s = ogive(0.02, 0.05, 0.5);
  EXPECT_NEAR(nose_length(s), 0.01, 1e-15);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-0.01, 0.0095), v(0, 0.02);
  for (int k = 0; k < 500; ++k) {
    const double xi = u(rng), rho = v(rng);
    // in front of the nose's base the nearest point is on the hemisphere (centre (a, 0))
    EXPECT_NEAR(surface_distance(s, xi, rho).distance, std::hypot(xi - 0.01, rho) - 0.01, 1e-14);
  }
}

TEST(Projectile, VolumesAreThoseOfTheBodiesOfRevolution) {
  EXPECT_NEAR(projectile_volume({ProjectileNose::Sphere, 0.02, 0.02, 3}), 4.0 / 3.0 * kPi * 1e-6,
              1e-18);
  EXPECT_NEAR(projectile_volume({ProjectileNose::Flat, 0.02, 0.05, 3}), kPi * 1e-4 * 0.05, 1e-18);
  // the hemispherical nose: 2/3 pi a^3 + pi a^2 (L - a)
  EXPECT_NEAR(projectile_volume(ogive(0.02, 0.05, 0.5)), 2.0 / 3.0 * kPi * 1e-6 + kPi * 1e-4 * 0.04,
              1e-15);
  // the ogive by the midpoint rule on its profile
  const ProjectileShape s = ogive(0.0254, 0.1, 3);
  const double a = 0.0127, r = 3 * 0.0254, l = nose_length(s);
  const int n = 200000;
  double nose = 0;
  for (int k = 0; k < n; ++k) {
    const double xi = (k + 0.5) * l / n;
    const double rho = std::sqrt(r * r - (l - xi) * (l - xi)) - (r - a);
    nose += kPi * rho * rho * l / n;
  }
  EXPECT_NEAR(projectile_volume(s), nose + kPi * a * a * (0.1 - l), 1e-9 * projectile_volume(s));
}

TEST(Projectile, BoundingSphereHoldsTheBody) {
  for (const ProjectileShape& s :
       {ogive(0.0254, 0.1, 3), ProjectileShape{ProjectileNose::Flat, 0.03, 0.02, 1},
        ProjectileShape{ProjectileNose::Sphere, 0.02, 0.02, 1}}) {
    const double R = bounding_radius(s);
    // every point of the outline lies within R of the mid-axis point
    for (double xi = 0; xi <= s.length; xi += s.length / 400) {
      for (double rho = 0; rho <= s.diameter; rho += s.diameter / 400) {
        if (surface_distance(s, xi, rho).distance <= 0) {
          EXPECT_LE(std::hypot(xi - 0.5 * s.length, rho), R);
        }
      }
    }
  }
}

TEST(Projectile, ValidateNamesWhatIsWrong) {
  EXPECT_THROW(validate({ProjectileNose::Ogive, 0.0, 0.1, 3}), std::invalid_argument);
  EXPECT_THROW(validate({ProjectileNose::Ogive, 0.0254, 0.1, 0.3}), std::invalid_argument);
  // shorter than its nose
  EXPECT_THROW(validate({ProjectileNose::Ogive, 0.0254, 0.03, 3}), std::invalid_argument);
  EXPECT_NO_THROW(validate({ProjectileNose::Ogive, 0.0254, 0.1, 3}));
}

TEST(ProjectileContact, StiffnessIsTheTwoHalvesInSeries) {
  const ProjectileContactLaw law{200e9, 0.2};
  // 1 / k = 1 / (pi R E_s) + 1 / (pi R E)
  const double R = 0.003, E = 30e9;
  EXPECT_NEAR(1 / projectile_normal_stiffness(law, E, R), 1 / (kPi * R * 200e9) + 1 / (kPi * R * E),
              1e-22);
}

TEST(ProjectileContact, ShearSpringSticksBelowTheCapAndSlipsAtIt) {
  const Vec3 n(0, 0, 1);
  Vec3 shear = Vec3::Zero();
  // sticking: -k v dt, nothing dissipated
  double lost = update_projectile_shear(shear, n, Vec3(1, 0, 0), 1e6, 1e-6, 100, 0.5);
  EXPECT_EQ(lost, 0.0);
  EXPECT_NEAR(shear[0], -1.0, 1e-15);
  // slipping: capped at mu F_n = 50 N; dissipated: the trapezoid work of the force over the
  // displacement 20 um, (40 + 50) / 2 x 20e-6 = 9e-4 J, less the spring's energy change
  // (50^2 - 40^2) / (2 k) = 4.5e-4 J
  shear = Vec3(-40, 0, 0);
  lost = update_projectile_shear(shear, n, Vec3(20, 0, 0), 1e6, 1e-6, 100, 0.5);
  EXPECT_NEAR(shear.norm(), 50.0, 1e-12);
  EXPECT_NEAR(lost, 9e-4 - 4.5e-4, 1e-15);
  // steady sliding at the cap: cap x slip
  shear = Vec3(-50, 0, 0);
  lost = update_projectile_shear(shear, n, Vec3(20, 0, 0), 1e6, 1e-6, 100, 0.5);
  EXPECT_NEAR(lost, 50.0 * 20e-6, 1e-15);
  // a new normal: the stored force turns into the new tangent plane, its magnitude kept
  shear = Vec3(-10, 0, 0);
  update_projectile_shear(shear, Vec3(std::sqrt(0.5), 0, std::sqrt(0.5)), Vec3::Zero(), 1e6, 1e-6,
                          100, 0.5);
  EXPECT_NEAR(shear.norm(), 10.0, 1e-12);
  EXPECT_NEAR(shear.dot(Vec3(std::sqrt(0.5), 0, std::sqrt(0.5))), 0.0, 1e-12);
}

}  // namespace
}  // namespace satdem::model
