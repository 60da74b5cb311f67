// A rigid projectile's shape and its contact with a sphere (issue: impact on a slab). Pure
// geometry and the contact law, no knowledge of the engine: the engine (Simulation) keeps the
// projectile's state and calls these per sphere.
//
// The projectile is a body of revolution about its axis. Its surface is described in the
// meridian half-plane by (xi, rho): xi the distance along the axis from the nose tip towards the
// back, rho >= 0 the distance from the axis. Three shapes (docs/TUTORIAL_IMPACT.md):
//   sphere  a ball of the given diameter (its length is the diameter);
//   flat    a flat-nosed cylinder: the front face xi = 0, the shank rho = a, the back xi = L;
//   ogive   a tangent-ogive nose of caliber-radius-head psi (ogive radius s = psi d) on a
//           cylindrical shank: the nose's arc has its centre at (l_n, -(s - a)), radius s, and
//           meets the shank tangentially at (l_n, a); l_n = sqrt(2 s a - a^2) is the nose length.
// Every shape is convex, so the signed distance from a point to the surface is the distance to
// the nearest point of the upper boundary of the meridian section (the lower half is its mirror
// image, never nearer to a point with rho >= 0), negative inside.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace satdem::model {

enum class ProjectileNose { Sphere, Flat, Ogive };

struct ProjectileShape {
  ProjectileNose nose = ProjectileNose::Ogive;
  double diameter = 0.0254;  ///< d [m]
  double length = 0.1;       ///< L, tip to back [m] (the diameter for a sphere)
  double crh = 3;            ///< caliber-radius-head psi of the ogive (ogive radius psi d)
};

/// "sphere", "flat", "ogive".
const char* to_string(ProjectileNose n);

/// The nose length l_n [m]: d / 2 for the sphere, 0 for the flat nose, sqrt(2 s a - a^2) for
/// the ogive (s = psi d, a = d / 2).
double nose_length(const ProjectileShape& s);

/// The projectile's volume [m^3] (reported beside its mass: mass / volume is its mean density).
double projectile_volume(const ProjectileShape& s);

/// A sphere about the point of the axis at xi = L / 2 that holds the whole body [m].
double bounding_radius(const ProjectileShape& s);

/// The nearest point of the surface to the point (xi, rho), rho >= 0.
struct SurfaceDistance {
  double distance = 0;  ///< signed: > 0 outside, < 0 inside [m]
  /// The outward unit normal there, its axial (along +xi, towards the back) and radial parts.
  double n_axial = 0, n_radial = 0;
};
SurfaceDistance surface_distance(const ProjectileShape& s, double xi, double rho);

/// The upper boundary of the meridian section from the tip (xi = 0 on the axis) to the back's
/// centre (xi = L, rho = 0), as (xi, rho) points: `segments` per curved part (the drawing of the
/// projectile in the VTK output and the figures).
std::vector<std::array<double, 2>> projectile_profile(const ProjectileShape& s, int segments);

/// Checks the shape (diameter, length, psi); throws std::invalid_argument naming the quantity.
void validate(const ProjectileShape& s);

/// The contact of the projectile's steel with one sphere: a linear normal spring, the sphere's
/// half and the steel's half in series as for a link to its mirror image (k = pi R E_s E /
/// (E_s + E), E the link modulus of the concrete), and a tangential spring k_t = (G / E) k capped
/// by Coulomb friction mu F_n.
struct ProjectileContactLaw {
  double steel_modulus = 200e9;  ///< E_s [Pa]
  double friction = 0.2;         ///< mu, steel on concrete
};

/// The normal stiffness of the contact with a sphere of radius R [N/m].
inline double projectile_normal_stiffness(const ProjectileContactLaw& law, double concrete_E,
                                          double R) {
  return kPi * R * law.steel_modulus * concrete_E / (law.steel_modulus + concrete_E);
}

/// One evaluation of the contact's tangential spring: the shear force `shear` (on the sphere,
/// tangent to the contact) is carried to the new normal, incremented by -k_t v_t dt, and capped
/// at mu F_n. Returns the energy the cap dissipated in the step [J]: the work of the mean of the
/// old and new force over the step's relative displacement less the spring's energy change,
/// (F_old + F_new) . (F_trial - F_new) / (2 k_t) (mu F_n times the slip when sliding steadily).
double update_projectile_shear(Vec3& shear, const Vec3& normal, const Vec3& tangential_velocity,
                               double k_t, double dt, double normal_force, double friction);

}  // namespace satdem::model
