#include "loading/lab_test.hpp"

#include <algorithm>
#include <cmath>

#include "core/reduce.hpp"
#include "loading/test_types/test_types.hpp"

namespace satdem {

const std::vector<TestTypeInfo>& test_type_table() {
  // The motion of each type is in its file under src/loading/test_types/.
  namespace t = test_types;
  // clang-format off
  // type, key, walls, layers, deviatoric, tension, loading, to_peak, layer_direction, staged, start, control
  static const std::vector<TestTypeInfo> table = {
      {TestType::Sample, "sample", false, false, false, false, false, false, 0, false, t::sample::start, t::sample::control},
      {TestType::Relax, "relax", true, false, false, false, false, false, 0, false, t::relax::start, t::relax::control},
      {TestType::UniaxialTension, "uniaxial_tension", false, true, false, true, true, true, -1, false, t::uniaxial::start<-1>, t::uniaxial::control<-1>},
      {TestType::UniaxialCompression, "uniaxial_compression", false, true, true, false, true, true, 1, false, t::uniaxial::start<1>, t::uniaxial::control<1>},
      {TestType::Hydrostatic, "hydrostatic", true, false, false, false, true, false, 0, false, t::hydrostatic::start, t::hydrostatic::control},
      {TestType::Triaxial, "triaxial", true, false, true, false, true, true, 0, true, t::triaxial::start, t::triaxial::control},
      {TestType::Oedometric, "oedometric", true, false, true, false, true, false, 0, false, t::oedometric::start, t::oedometric::control},
      {TestType::Impact, "impact", false, false, false, false, false, false, 0, false, t::impact::start, t::impact::control},
  };
  // clang-format on
  return table;
}

const TestTypeInfo& test_type_info(TestType t) {
  for (const TestTypeInfo& e : test_type_table())
    if (e.type == t) return e;
  return test_type_table().front();
}

const TestTypeInfo* test_type_from_key(std::string_view key) {
  for (const TestTypeInfo& e : test_type_table())
    if (key == e.key) return &e;
  return nullptr;
}

const char* to_string(TestType t) { return test_type_info(t).key; }

double ramp_factor(double time, double ramp_time) {
  if (!(ramp_time > 0) || time >= ramp_time) return 1.0;
  return 0.5 * (1 - std::cos(kPi * std::max(0.0, time) / ramp_time));
}

void LabTest::derive_transit_time(const Simulation& sim) {
  const double mass = sim.global_values(
      exact_sums<1>(sim.particles.size(), [&](std::size_t i, std::array<double, 1>& t) {
        if (sim.owns(i)) t[0] = sim.particles.mass[i];
      }))[0];
  const double volume = length0_[0] * length0_[1] * length0_[2];
  const double longest = std::max({length0_[0], length0_[1], length0_[2]});
  const double E = sim.settings.params.E;
  transit_time_ = (volume > 0 && E > 0) ? longest * std::sqrt(mass / volume / E) : 0.0;
}

void LabTest::apply_ramp(Simulation& sim) {
  const double f = ramp_factor(sim.time, ramp_time());
  for (int a = 0; a < 3; ++a) {
    if (sim.walls.at(a, 0).mode != WallMode::Velocity) continue;
    const double v = 0.5 * spec_.strain_rate * length0_[a] * f;
    sim.walls.at(a, 0).velocity = v;  // inward
    sim.walls.at(a, 1).velocity = -v;
  }
  const int direction = test_type_info(spec_.type).layer_direction;
  if (direction != 0) set_layer_velocity(sim, direction * layer_speed() * f);
}

bool LabTest::uses_walls() const { return test_type_info(spec_.type).walls; }

bool LabTest::uses_layers() const { return test_type_info(spec_.type).layers; }

void LabTest::setup(Simulation& sim, const Vec3& lo, const Vec3& hi) {
  const int ax = spec_.axis;
  box_lo_ = lo;
  box_hi_ = hi;
  for (int a = 0; a < 3; ++a) length0_[a] = hi[a] - lo[a];
  area0_ = length0_[(ax + 1) % 3] * length0_[(ax + 2) % 3];
  sim.reference_volume = length0_[0] * length0_[1] * length0_[2];
  sim.walls.enabled = uses_walls();
  for (int a = 0; a < 3; ++a) {
    sim.walls.at(a, 0).position = lo[a];
    sim.walls.at(a, 1).position = hi[a];
  }
  if (uses_layers()) {
    auto& P = sim.particles;
    for (std::size_t i = 0; i < P.size(); ++i) {
      const double z = P.position[i][ax];
      P.group[i] =
          z - lo[ax] < spec_.layer_thickness ? 1 : (hi[ax] - z < spec_.layer_thickness ? 2 : 0);
      if (P.group[i]) P.blocked[i] = kBlockAll;
    }
    // the layers' mean coordinates: sums and counts per layer over the owned spheres
    const std::array<double, 4> z =
        sim.global_values(exact_sums<4>(P.size(), [&](std::size_t i, std::array<double, 4>& t) {
          if (!P.group[i] || !sim.owns(i)) return;
          t[P.group[i] - 1] = P.position[i][ax];
          t[P.group[i] + 1] = 1;
        }));
    layer_length0_ = (z[2] > 0 && z[3] > 0) ? z[1] / z[3] - z[0] / z[2] : 0;
  }
  derive_transit_time(sim);
  const double tau = spec_.servo_response_transits > 0
                         ? spec_.servo_response_transits * transit_time_
                         : spec_.servo_response_steps * sim.settings.dt;
  servo_tau_ = tau;
  const double modulus = spec_.servo_modulus > 0 ? spec_.servo_modulus : sim.settings.params.E;
  for (int w = 0; w < 6; ++w) {
    const double length = length0_[w / 2];
    // proportional gain: a stress error e moves the wall by the strain e / E in about tau; the
    // integral term (time 4 tau) removes the steady error of a wall that must keep moving
    // (the sample dilates in the deviatoric phase)
    servo_[w] =
        ServoController(length / (modulus * tau), 4 * tau, 2.0 * spec_.strain_rate * length);
  }
  phase_ = to_string(spec_.type);
  test_type_info(spec_.type).start(*this, sim);
  if (ramp_time() > 0) apply_ramp(sim);
}

void LabTest::set_wall_rates(Simulation& sim, std::array<bool, 3> moving) {
  for (int a = 0; a < 3; ++a) {
    const double v = moving[a] ? 0.5 * spec_.strain_rate * length0_[a] : 0.0;
    sim.walls.at(a, 0).mode = moving[a] ? WallMode::Velocity : WallMode::Fixed;
    sim.walls.at(a, 1).mode = sim.walls.at(a, 0).mode;
    sim.walls.at(a, 0).velocity = v;  // inward
    sim.walls.at(a, 1).velocity = -v;
  }
}

void LabTest::set_layer_velocity(Simulation& sim, double v) {
  // v > 0: the layers move towards each other (compression)
  auto& P = sim.particles;
  const int ax = spec_.axis;
  for (std::size_t i = 0; i < P.size(); ++i) {
    if (!P.group[i]) continue;
    P.velocity[i].setZero();
    P.spin[i].setZero();
    P.velocity[i][ax] = P.group[i] == 1 ? v : -v;
  }
}

Measures LabTest::measure(const Simulation& sim) const {
  Measures m;
  const int ax = spec_.axis;
  if (uses_walls() || !uses_layers()) {
    for (int a = 0; a < 3; ++a) {
      m.strain[a] = (length0_[a] - sim.walls.length(a)) / length0_[a];
      m.stress[a] = sim.walls.enabled ? sim.walls.stress(a) : 0.0;
    }
  } else {
    const auto& P = sim.particles;
    const std::size_t n = P.size();
    // per layer: the force on its spheres, their coordinates and their count (exact sums over
    // the owned spheres and the ranks)
    const std::array<double, 6> sum =
        sim.global_values(exact_sums<6>(n, [&](std::size_t i, std::array<double, 6>& t) {
          if (!P.group[i] || !sim.owns(i)) return;
          const int g = P.group[i] - 1;
          t[g] = P.force[i][ax];
          t[2 + g] = P.position[i][ax];
          t[4 + g] = 1;
        }));
    const double length = sum[3] / sum[5] - sum[2] / sum[4];
    m.strain[ax] = (layer_length0_ - length) / layer_length0_;
    // compression pushes the high layer up (+) and the low one down (-)
    m.stress[ax] = 0.5 * (sum[1] - sum[0]) / area0_;
    // lateral strains: least-squares slope of the displacement against the initial coordinate,
    // over the free spheres of the middle half (away from the layers)
    const double z_lo = sim.walls.at(ax, 0).position + 0.25 * length0_[ax];
    const double z_hi = sim.walls.at(ax, 1).position - 0.25 * length0_[ax];
    for (int lat = 0; lat < 3; ++lat) {
      if (lat == ax) continue;
      // count, sum x0, u, x0^2 and x0 u over those spheres
      const std::array<double, 5> f =
          sim.global_values(exact_sums<5>(n, [&](std::size_t i, std::array<double, 5>& t) {
            const double z0 = P.initial_position[i][ax];
            if (P.group[i] || z0 < z_lo || z0 > z_hi || !sim.owns(i)) return;
            const double x0 = P.initial_position[i][lat];
            const double u = P.position[i][lat] - x0;
            t = {1, x0, u, x0 * x0, x0 * u};
          }));
      const double var = f[3] - f[1] * f[1] / f[0];
      // compression positive
      m.strain[lat] = var > 0 ? -(f[4] - f[1] * f[2] / f[0]) / var : 0.0;
    }
  }
  if (sim.settings.water_model == model::WaterModel::Undrained && uses_walls() &&
      sim.walls.enabled) {
    // one undrained pressure for the sample: the water (S_r phi_i of the volume) takes the
    // volume lost beyond the closure, eq. 27 up to the design pressure and its tangent beyond;
    // the walls feel the skeleton's stress plus u
    const auto& p = sim.settings.params;
    const double eta = model::pore_water_compression(
        model::volume_loss(m.strain[0], m.strain[1], m.strain[2]),
        model::water_closure(sim.settings.pore.sample_closure, sim.settings.pore.air_first,
                             sim.settings.sample_saturation, p.phi_i),
        sim.settings.sample_saturation, p.phi_i);
    const double eta_cap =
        model::mie_gruneisen_compression_at(p, sim.settings.pore.design_pressure);
    m.pore_pressure = model::capped_water_pressure(p, eta, eta_cap);
    for (int a = 0; a < 3; ++a) m.stress[a] += m.pore_pressure;
  }
  m.axial_strain = m.strain[ax];
  if (!test_type_info(spec_.type).staged)
    m.deviatoric_axial_strain = m.axial_strain;
  else if (phase_ == "deviatoric")
    m.deviatoric_axial_strain = m.axial_strain - deviatoric_start_strain_;
  m.volumetric_strain = m.strain[0] + m.strain[1] + m.strain[2];
  m.mean_stress = (m.stress[0] + m.stress[1] + m.stress[2]) / 3.0;
  m.deviatoric_stress = m.stress[ax] - 0.5 * (m.stress[(ax + 1) % 3] + m.stress[(ax + 2) % 3]);
  return m;
}

void LabTest::control(Simulation& sim, const Measures& m) {
  if (sim.settings.water_model == model::WaterModel::Undrained)
    sim.set_uniform_pore_pressure(m.pore_pressure);  // the law's lambda at the next step
  if (finished_) return;
  if (transit_time_ == 0) derive_transit_time(sim);
  // the smooth start: until the ramp is over (and at the step that ends it, which sets full speed)
  if (ramp_time() > 0 && sim.time - sim.settings.dt < ramp_time()) apply_ramp(sim);
  test_type_info(spec_.type).control(*this, sim, m);
  // servo-controlled walls: move outward when the stress exceeds the target
  for (int w = 0; w < 6; ++w) {
    Wall& wall = sim.walls.wall[w];
    if (wall.mode != WallMode::Stress) continue;
    const double out = servo_[w].update(m.stress[w / 2] - wall.target_stress, sim.settings.dt);
    wall.velocity = (w % 2 == 0) ? -out : out;
  }
}

void LabTest::start_deviatoric(Simulation& sim, double axial_strain) {
  const int ax = spec_.axis;
  phase_ = "deviatoric";
  deviatoric_start_strain_ = axial_strain;
  std::array<bool, 3> moving{false, false, false};
  moving[ax] = true;
  set_wall_rates(sim, moving);
  for (int a = 0; a < 3; ++a) {
    if (a == ax) continue;
    for (int s = 0; s < 2; ++s) {
      sim.walls.at(a, s).mode = WallMode::Stress;
      sim.walls.at(a, s).target_stress = spec_.confining_pressure;
    }
  }
}

void LabTest::set_confining_pressure(Simulation& sim, double pressure) {
  spec_.confining_pressure = pressure;
  if (phase_ != "deviatoric") return;
  for (int a = 0; a < 3; ++a) {
    if (a == spec_.axis) continue;
    for (int s = 0; s < 2; ++s)
      if (sim.walls.at(a, s).mode == WallMode::Stress) sim.walls.at(a, s).target_stress = pressure;
  }
}

}  // namespace satdem
