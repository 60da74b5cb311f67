#include "model/projectile.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace satdem::model {

namespace {

struct Point {
  double x, y;  // (xi, rho)
};

/// The nearest point of a boundary piece to p, and the piece's outward normal there.
struct Nearest {
  double dist2 = std::numeric_limits<double>::infinity();
  Point q{0, 0};
  Point normal{0, 0};
};

void consider(Nearest& best, const Point& p, const Point& q, const Point& normal) {
  const double dx = p.x - q.x, dy = p.y - q.y;
  const double d2 = dx * dx + dy * dy;
  if (d2 < best.dist2) best = {d2, q, normal};
}

/// The segment a-b; `normal` its outward unit normal.
void segment(Nearest& best, const Point& p, const Point& a, const Point& b, const Point& normal) {
  const double ex = b.x - a.x, ey = b.y - a.y;
  const double len2 = ex * ex + ey * ey;
  double t = len2 > 0 ? ((p.x - a.x) * ex + (p.y - a.y) * ey) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  consider(best, p, {a.x + t * ex, a.y + t * ey}, normal);
}

/// The arc of centre c, radius r, between the angles t0 <= t1 (within [0, pi]).
void arc(Nearest& best, const Point& p, const Point& c, double r, double t0, double t1) {
  const double dx = p.x - c.x, dy = p.y - c.y;
  const double len = std::hypot(dx, dy);
  const double t = std::atan2(dy, dx);
  if (len > 0 && t >= t0 && t <= t1) {
    consider(best, p, {c.x + r * dx / len, c.y + r * dy / len}, {dx / len, dy / len});
    return;
  }
  for (double e : {t0, t1})
    consider(best, p, {c.x + r * std::cos(e), c.y + r * std::sin(e)}, {std::cos(e), std::sin(e)});
}

}  // namespace

const char* to_string(ProjectileNose n) {
  switch (n) {
    case ProjectileNose::Sphere:
      return "sphere";
    case ProjectileNose::Flat:
      return "flat";
    case ProjectileNose::Ogive:
      return "ogive";
  }
  return "?";
}

double nose_length(const ProjectileShape& s) {
  const double a = 0.5 * s.diameter;
  switch (s.nose) {
    case ProjectileNose::Sphere:
      return a;
    case ProjectileNose::Flat:
      return 0.0;
    case ProjectileNose::Ogive: {
      const double r = s.crh * s.diameter;
      return std::sqrt(std::max(0.0, 2 * r * a - a * a));
    }
  }
  return 0.0;
}

double projectile_volume(const ProjectileShape& s) {
  const double a = 0.5 * s.diameter;
  switch (s.nose) {
    case ProjectileNose::Sphere:
      return 4.0 / 3.0 * kPi * a * a * a;
    case ProjectileNose::Flat:
      return kPi * a * a * s.length;
    case ProjectileNose::Ogive: {
      // the nose: pi int_0^l rho(xi)^2 dxi with rho = sqrt(r^2 - u^2) - (r - a), u = l - xi
      const double r = s.crh * s.diameter, l = nose_length(s), c = r - a;
      // int_0^l (r^2 - u^2) - 2 c sqrt(r^2 - u^2) + c^2 du
      const double root = l * std::sqrt(r * r - l * l) + r * r * std::asin(l / r);  // 2 int sqrt
      const double nose = kPi * (r * r * l - l * l * l / 3.0 - c * root + c * c * l);
      return nose + kPi * a * a * (s.length - l);
    }
  }
  return 0.0;
}

double bounding_radius(const ProjectileShape& s) {
  // the farthest points from the mid-axis point are the tip and the back's rim
  const double half = 0.5 * s.length, a = 0.5 * s.diameter;
  return std::max(half, std::hypot(half, a)) * (1 + 1e-12);
}

std::vector<std::array<double, 2>> projectile_profile(const ProjectileShape& s, int segments) {
  const double a = 0.5 * s.diameter, L = s.length;
  std::vector<std::array<double, 2>> pts;
  switch (s.nose) {
    case ProjectileNose::Sphere:
      for (int k = 0; k <= segments; ++k) {
        const double t = kPi * k / segments;  // from the tip round to the back
        pts.push_back({a - a * std::cos(t), a * std::sin(t)});
      }
      break;
    case ProjectileNose::Flat:
      pts = {{0, 0}, {0, a}, {L, a}, {L, 0}};
      break;
    case ProjectileNose::Ogive: {
      const double r = s.crh * s.diameter, l = nose_length(s), c = r - a;
      for (int k = 0; k <= segments; ++k) {
        const double xi = l * k / segments;
        pts.push_back({xi, std::sqrt(std::max(0.0, r * r - (l - xi) * (l - xi))) - c});
      }
      if (L > l) pts.push_back({L, a});
      pts.push_back({L, 0});
      break;
    }
  }
  return pts;
}

void validate(const ProjectileShape& s) {
  if (!(s.diameter > 0 && std::isfinite(s.diameter)))
    throw std::invalid_argument("the projectile's diameter must be > 0");
  if (s.nose == ProjectileNose::Sphere) return;
  if (!(s.length > 0 && std::isfinite(s.length)))
    throw std::invalid_argument("the projectile's length must be > 0");
  if (s.nose == ProjectileNose::Ogive) {
    if (!(s.crh >= 0.5 && std::isfinite(s.crh)))
      throw std::invalid_argument(
          "the ogive's caliber-radius-head must be >= 0.5 (0.5 is a hemispherical nose)");
    if (s.length < nose_length(s))
      throw std::invalid_argument(
          "the projectile's length must be at least its ogive nose's length sqrt(2 s a - a^2) "
          "(s = crh d, a = d / 2)");
  }
}

SurfaceDistance surface_distance(const ProjectileShape& s, double xi, double rho) {
  const double a = 0.5 * s.diameter, L = s.length;
  const Point p{xi, rho};
  Nearest best;
  bool inside = false;
  switch (s.nose) {
    case ProjectileNose::Sphere:
      arc(best, p, {a, 0}, a, 0.0, kPi);
      inside = std::hypot(xi - a, rho) < a;
      break;
    case ProjectileNose::Flat:
      segment(best, p, {0, 0}, {0, a}, {-1, 0});
      segment(best, p, {0, a}, {L, a}, {0, 1});
      segment(best, p, {L, a}, {L, 0}, {1, 0});
      inside = xi > 0 && xi < L && rho < a;
      break;
    case ProjectileNose::Ogive: {
      const double r = s.crh * s.diameter, l = nose_length(s), c = r - a;
      // the arc from the shank's junction (angle pi/2 about the centre (l, -c)) to the tip
      arc(best, p, {l, -c}, r, 0.5 * kPi, std::atan2(c, -l));
      segment(best, p, {l, a}, {L, a}, {0, 1});
      segment(best, p, {L, a}, {L, 0}, {1, 0});
      const double profile = xi < l ? std::sqrt(std::max(0.0, r * r - (l - xi) * (l - xi))) - c : a;
      inside = xi > 0 && xi < L && rho < profile;
      break;
    }
  }
  const double dist = std::sqrt(best.dist2);
  SurfaceDistance out;
  out.distance = inside ? -dist : dist;
  if (dist > 1e-12 * s.diameter) {
    const double sign = inside ? -1.0 : 1.0;
    out.n_axial = sign * (p.x - best.q.x) / dist;
    out.n_radial = sign * (p.y - best.q.y) / dist;
  } else {
    out.n_axial = best.normal.x;
    out.n_radial = best.normal.y;
  }
  return out;
}

double update_projectile_shear(Vec3& shear, const Vec3& normal, const Vec3& tangential_velocity,
                               double k_t, double dt, double normal_force, double friction) {
  // carried to the new tangent plane, its magnitude kept
  const double before = shear.norm();
  shear -= normal * shear.dot(normal);
  const double after = shear.norm();
  if (after > 0) shear *= before / after;
  const Vec3 old = shear;
  shear -= k_t * dt * tangential_velocity;
  const double cap = friction * std::max(0.0, normal_force);
  const double mag = shear.norm();
  if (mag <= cap || mag == 0) return 0.0;
  const Vec3 trial = shear;
  shear *= cap / mag;
  // the trapezoid work of the force over the step less the spring's energy change, as the
  // explicit scheme does the work: cap x slip when sliding steadily, the released energy when
  // the cap drops (the normal force falls) at a fixed displacement
  return 0.5 * (old + shear).dot(trial - shear) / k_t;
}

}  // namespace satdem::model
