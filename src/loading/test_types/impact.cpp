// test.type = "impact": a rigid projectile strikes the target's top face (z = L_z), moving down
// (docs/TUTORIAL_IMPACT.md). No walls; the lateral faces are free or held by a clamped rim of
// fixed spheres. The test follows the nose tip's depth below the struck face; the target is
// perforated once the tip has passed the rear face. It ends when the projectile's whole body has
// left the target through the rear face and touches nothing, when it has rebounded, when it has
// come to rest, or at test.duration_s.
#include <algorithm>
#include <cmath>

#include "loading/test_types/test_types.hpp"

namespace satdem {

namespace test_types::impact {

namespace {
/// The projectile is at rest below this fraction of its striking speed.
constexpr double kRestFraction = 1e-3;
}  // namespace

void start(LabTest& test, Simulation& sim) {
  const ImpactSpec& spec = test.spec().impact;
  const Vec3& lo = test.box_lo();
  const Vec3& hi = test.box_hi();
  auto& P = sim.particles;
  // the clamped rim: spheres within its width of a lateral face (of the cylinder's side) are
  // held fixed, group 3 in the VTK output
  if (spec.clamped_rim > 0) {
    const double cx = 0.5 * (lo[0] + hi[0]), cy = 0.5 * (lo[1] + hi[1]);
    const double radius = 0.5 * std::min(hi[0] - lo[0], hi[1] - lo[1]);
    for (std::size_t i = 0; i < P.size(); ++i) {
      const Vec3& x = P.position[i];
      const bool rim = spec.cylinder
                           ? std::hypot(x[0] - cx, x[1] - cy) > radius - spec.clamped_rim
                           : std::min({x[0] - lo[0], hi[0] - x[0], x[1] - lo[1], hi[1] - x[1]}) <
                                 spec.clamped_rim;
      if (!rim) continue;
      P.group[i] = 3;
      P.blocked[i] = kBlockAll;
      P.velocity[i].setZero();
      P.spin[i].setZero();
    }
  }
  // the projectile: its flight line meets the top face at the impact point; its tip starts
  // `standoff` above that face on the line
  Projectile& pr = sim.projectile;
  const double speed = spec.velocity.norm();
  const Vec3 u = spec.velocity / speed;
  const double x0 = spec.impact_point.size() == 2 ? spec.impact_point[0] : 0.5 * (lo[0] + hi[0]);
  const double y0 = spec.impact_point.size() == 2 ? spec.impact_point[1] : 0.5 * (lo[1] + hi[1]);
  const Vec3 at_face(x0, y0, hi[2]);
  pr.back_axis = -u;
  pr.tip = at_face - u * (spec.standoff / -u[2]);
  pr.velocity = spec.velocity;
  pr.force.setZero();
  pr.shear.assign(P.size(), Vec3::Zero());
  pr.friction_dissipated = 0;
  pr.contact_energy = 0;
  pr.touching = 0;
  ImpactTrack& track = test.impact();
  track = ImpactTrack{};
  track.face_z = hi[2];
  track.rear_z = lo[2];
  track.striking_speed = speed;
  test.set_phase("flight");
}

void control(LabTest& test, Simulation& sim, const Measures&) {
  const ImpactSpec& spec = test.spec().impact;
  const Projectile& pr = sim.projectile;
  ImpactTrack& track = test.impact();
  track.max_depth = std::max(track.max_depth, track.face_z - pr.tip[2]);
  if (pr.touching > 0 && !track.touched) {
    track.touched = true;
    test.set_phase("penetration");
  }
  // the body's highest point: the tip or the back's centre, and the back's rim around it
  const double back_z = pr.tip[2] + pr.shape.length * pr.back_axis[2];
  const double tilt = std::sqrt(std::max(0.0, 1 - pr.back_axis[2] * pr.back_axis[2]));
  const double top_z = std::max(pr.tip[2], back_z) + 0.5 * pr.shape.diameter * tilt;
  if (!track.perforated && pr.tip[2] < track.rear_z) {
    track.perforated = true;
    test.set_phase("perforation");
  }
  if (!track.cleared && top_z < track.rear_z) {
    track.cleared = true;
    test.set_phase("cleared");
  }
  const double speed = pr.velocity.norm();
  if (track.cleared && pr.touching == 0) {
    test.finish("the projectile perforated the target and left it");
  } else if (track.touched && pr.touching == 0 && pr.velocity.dot(pr.back_axis) >= 0) {
    test.set_phase("rebounded");
    test.finish("the projectile rebounded");
  } else if (track.touched && speed < kRestFraction * track.striking_speed) {
    test.finish("the projectile came to rest in the target");
  } else if (sim.time >= spec.duration) {
    test.finish("test.duration_s reached");
  }
}

}  // namespace test_types::impact

}  // namespace satdem
