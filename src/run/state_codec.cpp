#include "run/state_codec.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "domain/local_domain.hpp"
#include "engine/law_table.hpp"

namespace satdem {

namespace {
/// A column whole, or its rows `rows` (a slice's).
template <class T>
void put_column(io::ByteWriter& w, const std::vector<T>& v, const std::vector<std::size_t>* rows) {
  if (rows)
    w.put_rows(v, *rows);
  else
    w.put_vector(v);
}
}  // namespace

void put_particle_columns(io::ByteWriter& w, const Particles& P,
                          const std::vector<std::size_t>* rows) {
  put_column(w, P.position, rows);
  put_column(w, P.velocity, rows);
  put_column(w, P.spin, rows);
  put_column(w, P.force, rows);
  put_column(w, P.torque, rows);
  put_column(w, P.initial_position, rows);
  put_column(w, P.radius, rows);
  put_column(w, P.mass, rows);
  put_column(w, P.inertia, rows);
  put_column(w, P.saturation, rows);
  put_column(w, P.blocked, rows);
  put_column(w, P.group, rows);
}

void get_particle_columns(io::ByteReader& r, Particles& P, std::size_t expected) {
  P.position = r.get_vector<Vec3>("particles.position", expected);
  const std::size_t n = P.position.size();
  if (n > static_cast<std::size_t>(std::numeric_limits<Index>::max()))
    r.fail(fmt::format("damaged: {} spheres", n));
  P.velocity = r.get_vector<Vec3>("particles.velocity", n);
  P.spin = r.get_vector<Vec3>("particles.spin", n);
  P.force = r.get_vector<Vec3>("particles.force", n);
  P.torque = r.get_vector<Vec3>("particles.torque", n);
  P.initial_position = r.get_vector<Vec3>("particles.initial_position", n);
  P.radius = r.get_vector<double>("particles.radius", n);
  P.mass = r.get_vector<double>("particles.mass", n);
  P.inertia = r.get_vector<double>("particles.inertia", n);
  P.saturation = r.get_vector<double>("particles.saturation", n);
  P.blocked = r.get_vector<std::uint8_t>("particles.blocked", n);
  P.group = r.get_vector<std::uint8_t>("particles.group", n);
  for (std::size_t i = 0; i < n; ++i)
    if (!(P.radius[i] > 0 && P.mass[i] > 0 && P.inertia[i] > 0))
      r.fail(fmt::format("damaged: sphere {} has a non-positive radius, mass or inertia", i));
}

void put_interaction_columns(io::ByteWriter& w, const Interactions& I,
                             const std::vector<std::size_t>* rows) {
  put_column(w, I.geometry, rows);
  put_column(w, I.normal, rows);
  put_column(w, I.eps_s, rows);
  put_column(w, I.theta_b, rows);
  put_column(w, I.theta_t, rows);
  put_column(w, I.history, rows);
  put_column(w, I.force_b, rows);
  put_column(w, I.torque_a, rows);
  put_column(w, I.torque_b, rows);
  put_column(w, I.sigma_n, rows);
  put_column(w, I.water_pressure, rows);
  put_column(w, I.damage, rows);
  put_column(w, I.state, rows);
}

void get_interaction_columns(io::ByteReader& r, Interactions& I, std::size_t m,
                             const std::string& which) {
  auto name = [&](const char* field) { return which + "." + field; };
  I.pair.resize(m);
  I.geometry = r.get_vector<model::InteractionGeometry>(name("geometry"), m);
  I.normal = r.get_vector<Vec3>(name("normal"), m);
  I.eps_s = r.get_vector<Vec3>(name("eps_s"), m);
  I.theta_b = r.get_vector<Vec3>(name("theta_b"), m);
  I.theta_t = r.get_vector<double>(name("theta_t"), m);
  I.history = r.get_vector<model::LinkHistory>(name("history"), m);
  I.force_b = r.get_vector<Vec3>(name("force_b"), m);
  I.torque_a = r.get_vector<Vec3>(name("torque_a"), m);
  I.torque_b = r.get_vector<Vec3>(name("torque_b"), m);
  I.sigma_n = r.get_vector<float>(name("sigma_n"), m);
  I.water_pressure = r.get_vector<float>(name("water_pressure"), m);
  I.damage = r.get_vector<float>(name("damage"), m);
  I.state = r.get_vector<std::uint8_t>(name("state"), m);
  for (std::size_t k = 0; k < m; ++k) {
    if (I.state[k] > (kActive | kAtCap | kBroken | kRetired))
      r.fail(fmt::format("damaged: {} {} has state {}", which, k, I.state[k]));
    if (!(I.geometry[k].d0 > 0) || !(I.geometry[k].area > 0))
      r.fail(fmt::format("damaged: {} {} has a non-positive reference distance or area", which, k));
  }
}

namespace {

void put_interactions(io::ByteWriter& w, const Interactions& I) {
  w.put_vector(I.pair);
  put_interaction_columns(w, I);
}

Interactions get_interactions(io::ByteReader& r, std::size_t spheres, const std::string& which) {
  Interactions I;
  I.pair = r.get_vector<std::array<Index, 2>>(which + ".pair");
  const std::size_t m = I.pair.size();
  get_interaction_columns(r, I, m, which);
  for (std::size_t k = 0; k < m; ++k) {
    const auto [a, b] = I.pair[k];
    if (a < 0 || b <= a || static_cast<std::size_t>(b) >= spheres)
      r.fail(fmt::format(
          "damaged: {} {} joins spheres {} and {} (there are {} spheres; a < b is required)", which,
          k, a, b, spheres));
    if (k > 0 && !(I.pair[k - 1] < I.pair[k]))
      r.fail(fmt::format("damaged: {} {} is out of order (pairs must be sorted)", which, k));
  }
  return I;
}

void put_simulation(io::ByteWriter& w, const Simulation& sim) {
  const EngineSettings& e = sim.settings;
  w.put_string(e.law);  // the law by its key (format 5)
  w.put(e.params);
  w.put(e.damping);
  w.put(e.dt);
  w.put(e.skin);
  w.put(sim.time);
  w.put(sim.step_count);
  w.put(sim.reference_volume);
  w.put_flag(sim.walls.enabled);
  w.put(sim.walls.stiffness_factor);
  for (const Wall& wall : sim.walls.wall) {
    w.put(wall.position);
    w.put(wall.velocity);
    w.put<std::uint8_t>(static_cast<std::uint8_t>(wall.mode));
    w.put(wall.target_stress);
    w.put(wall.force);
  }
  put_particle_columns(w, sim.particles);
  put_interactions(w, sim.links);
  put_interactions(w, sim.contacts);
  const Simulation::NeighborState ns = sim.neighbor_state();
  w.put_flag(ns.valid);
  w.put_vector(ns.position_at_rebuild);
  w.put<std::uint64_t>(ns.rebuilds);
  w.put<std::uint64_t>(ns.broken_total);
  w.put_flag(ns.links_broke);
}

void get_simulation(io::ByteReader& r, Simulation& sim, bool may_be_empty) {
  EngineSettings& e = sim.settings;
  const std::string law = r.get_string("settings.law");
  if (!find_law(law)) r.fail(fmt::format("damaged: unknown law '{}'", law));
  e.law = law;
  e.params = r.get<model::LinkParams>("settings.params");
  e.damping = r.get<double>("settings.damping");
  e.dt = r.get<double>("settings.dt");
  e.skin = r.get<double>("settings.skin");
  if (!(e.dt > 0 && std::isfinite(e.dt))) r.fail(fmt::format("damaged: time step {}", e.dt));
  sim.time = r.get<double>("time");
  sim.step_count = r.get<std::int64_t>("step_count");
  if (sim.step_count < 0) r.fail(fmt::format("damaged: step count {}", sim.step_count));
  sim.reference_volume = r.get<double>("reference_volume");
  sim.walls.enabled = r.get_flag("walls.enabled");
  sim.walls.stiffness_factor = r.get<double>("walls.stiffness_factor");
  for (Wall& wall : sim.walls.wall) {
    wall.position = r.get<double>("wall.position");
    wall.velocity = r.get<double>("wall.velocity");
    const auto mode = r.get<std::uint8_t>("wall.mode");
    if (mode > static_cast<std::uint8_t>(WallMode::Stress))
      r.fail(fmt::format("damaged: wall mode {}", mode));
    wall.mode = static_cast<WallMode>(mode);
    wall.target_stress = r.get<double>("wall.target_stress");
    wall.force = r.get<double>("wall.force");
  }
  Particles& P = sim.particles;
  get_particle_columns(r, P);
  const std::size_t n = P.size();
  if (n == 0 && !may_be_empty) r.fail(fmt::format("damaged: {} spheres", n));
  P.initial_links.assign(n, 0.0);  // from the run section (decode_state)
  sim.links = get_interactions(r, n, "link");
  sim.contacts = get_interactions(r, n, "contact");
  Simulation::NeighborState ns;
  ns.valid = r.get_flag("neighbors.valid");
  ns.position_at_rebuild = r.get_vector<Vec3>("neighbors.position_at_rebuild");
  if (ns.valid && ns.position_at_rebuild.size() != n)
    r.fail(fmt::format("inconsistent sizes: {} positions at the last rebuild for {} spheres",
                       ns.position_at_rebuild.size(), n));
  ns.rebuilds = r.get<std::uint64_t>("neighbors.rebuilds");
  ns.broken_total = r.get<std::uint64_t>("neighbors.broken_total");
  ns.links_broke = r.get_flag("neighbors.links_broke");
  sim.set_neighbor_state(std::move(ns));
}

void put_lab_test(io::ByteWriter& w, const LabTest::State& t) {
  w.put_string(t.phase);
  w.put_string(t.end_reason);
  w.put_flag(t.finished);
  w.put(t.length0);
  w.put(t.layer_length0);
  w.put(t.deviatoric_start_strain);
  w.put(t.area0);
  w.put(t.peak);
  for (const ServoController& c : t.servo) {
    w.put(c.gain());
    w.put(c.integral_time());
    w.put(c.max_speed());
    w.put(c.integral());
  }
}

LabTest::State get_lab_test(io::ByteReader& r) {
  LabTest::State t;
  t.phase = r.get_string("phase");
  t.end_reason = r.get_string("end_reason");
  t.finished = r.get_flag("finished");
  t.length0 = r.get<std::array<double, 3>>("length0");
  t.layer_length0 = r.get<double>("layer_length0");
  t.deviatoric_start_strain = r.get<double>("deviatoric_start_strain");
  t.area0 = r.get<double>("area0");
  t.peak = r.get<double>("peak");
  for (ServoController& c : t.servo) {
    const double gain = r.get<double>("servo.gain");
    const double integral_time = r.get<double>("servo.integral_time");
    const double max_speed = r.get<double>("servo.max_speed");
    c = ServoController(gain, integral_time, max_speed);
    c.set_integral(r.get<double>("servo.integral"));
  }
  return t;
}

void put_series(io::ByteWriter& w, const std::vector<std::pair<double, std::string>>& series);
std::vector<std::pair<double, std::string>> get_series(io::ByteReader& r, const char* what);

/// The impact test's section: the projectile (its shape, contact law, motion and the shear
/// spring of its contact with each sphere), what the test tracked, the target's box, and
/// projectile.csv so far. Written only for a run with a projectile.
void put_impact(io::ByteWriter& w, const Simulation& sim, const LabTest::State& t,
                const RunState& st) {
  const Projectile& p = sim.projectile;
  w.put<std::uint8_t>(static_cast<std::uint8_t>(p.shape.nose));
  w.put(p.shape.diameter);
  w.put(p.shape.length);
  w.put(p.shape.crh);
  w.put(p.law.steel_modulus);
  w.put(p.law.friction);
  w.put(p.mass);
  w.put(p.tip);
  w.put(p.back_axis);
  w.put(p.velocity);
  w.put(p.force);
  w.put_vector(p.shear);
  w.put(p.friction_dissipated);
  w.put(p.contact_energy);
  w.put<std::uint64_t>(p.touching);
  const ImpactTrack& k = t.impact;
  for (double v : {k.face_z, k.rear_z, k.striking_speed, k.max_depth}) w.put(v);
  w.put_flag(k.perforated);
  w.put_flag(k.cleared);
  w.put_flag(k.touched);
  w.put(t.box_lo);
  w.put(t.box_hi);
  w.put_string(st.projectile_csv);
  w.put(sim.dissipation.damage);
  w.put(sim.dissipation.compaction);
  w.put(sim.dissipation.slip);
  put_series(w, st.vtk.projectile);
  w.put_vector(sim.neighbor_state().half_skin);
}

void get_impact(io::ByteReader& r, Simulation& sim, LabTest::State& t, RunState& st) {
  Projectile& p = sim.projectile;
  p.enabled = true;
  const auto nose = r.get<std::uint8_t>("projectile.nose");
  if (nose > static_cast<std::uint8_t>(model::ProjectileNose::Ogive))
    r.fail(fmt::format("damaged: projectile nose {}", nose));
  p.shape.nose = static_cast<model::ProjectileNose>(nose);
  p.shape.diameter = r.get<double>("projectile.diameter");
  p.shape.length = r.get<double>("projectile.length");
  p.shape.crh = r.get<double>("projectile.crh");
  try {
    model::validate(p.shape);
  } catch (const std::invalid_argument& e) {
    r.fail(fmt::format("damaged: {}", e.what()));
  }
  p.law.steel_modulus = r.get<double>("projectile.steel_modulus");
  p.law.friction = r.get<double>("projectile.friction");
  p.mass = r.get<double>("projectile.mass");
  if (!(p.mass > 0 && std::isfinite(p.mass) && p.law.steel_modulus > 0 && p.law.friction >= 0))
    r.fail("damaged: the projectile's mass, modulus or friction");
  p.tip = r.get<Vec3>("projectile.tip");
  p.back_axis = r.get<Vec3>("projectile.back_axis");
  if (!(std::abs(p.back_axis.norm() - 1) < 1e-9))
    r.fail("damaged: the projectile's axis is not a unit vector");
  p.velocity = r.get<Vec3>("projectile.velocity");
  p.force = r.get<Vec3>("projectile.force");
  p.shear = r.get_vector<Vec3>("projectile.shear", sim.particles.size());
  p.friction_dissipated = r.get<double>("projectile.friction_dissipated");
  p.contact_energy = r.get<double>("projectile.contact_energy");
  p.touching = r.get<std::uint64_t>("projectile.touching");
  ImpactTrack& k = t.impact;
  for (double* v : {&k.face_z, &k.rear_z, &k.striking_speed, &k.max_depth})
    *v = r.get<double>("impact.track");
  k.perforated = r.get_flag("impact.perforated");
  k.cleared = r.get_flag("impact.cleared");
  k.touched = r.get_flag("impact.touched");
  t.box_lo = r.get<Vec3>("impact.box_lo");
  t.box_hi = r.get<Vec3>("impact.box_hi");
  st.projectile_csv = r.get_string("impact.projectile_csv");
  sim.dissipation.damage = r.get<double>("impact.dissipated_damage");
  sim.dissipation.compaction = r.get<double>("impact.dissipated_compaction");
  sim.dissipation.slip = r.get<double>("impact.dissipated_slip");
  sim.settings.track_energy = true;
  st.vtk.projectile = get_series(r, "vtk.projectile");
  // the half-skin of each sphere at the last rebuild (EngineSettings::adaptive_skin)
  sim.settings.adaptive_skin = true;
  auto ns = sim.neighbor_state();
  ns.half_skin = r.get_vector<double>("neighbors.half_skin");
  if (ns.valid && ns.half_skin.size() != sim.particles.size())
    r.fail(fmt::format("inconsistent sizes: {} half-skins at the last rebuild for {} spheres",
                       ns.half_skin.size(), sim.particles.size()));
  for (double h : ns.half_skin)
    if (!(h > 0 && std::isfinite(h))) r.fail(fmt::format("damaged: a half-skin of {} m", h));
  sim.set_neighbor_state(std::move(ns));
}

void put_series(io::ByteWriter& w, const std::vector<std::pair<double, std::string>>& series) {
  w.put<std::uint64_t>(series.size());
  for (const auto& [t, name] : series) {
    w.put(t);
    w.put_string(name);
  }
}

std::vector<std::pair<double, std::string>> get_series(io::ByteReader& r, const char* what) {
  const auto count = r.get<std::uint64_t>(what);
  std::vector<std::pair<double, std::string>> series;
  for (std::uint64_t k = 0; k < count; ++k) {
    const double t = r.get<double>(what);
    std::string name = r.get_string(what);
    // a name relative to the checkpoint's folder ("spheres_000000100.vtp", or
    // "../first/spheres_000000100.vtp" for an earlier segment written elsewhere), written into a
    // ParaView collection as it is: nothing absolute, nothing XML would read as markup
    const bool markup = name.find_first_of("\"<>&\\") != std::string::npos;
    const bool control = std::any_of(name.begin(), name.end(),
                                     [](char c) { return static_cast<unsigned char>(c) < 0x20; });
    if (name.empty() || name.front() == '/' || markup || control)
      r.fail(fmt::format("damaged: {} entry '{}' is not a relative file name", what, name));
    series.emplace_back(t, std::move(name));
  }
  return series;
}

// `initial_links`: every sphere's (Particles::initial_links), in the run section where the format
// has always kept them
void put_run(io::ByteWriter& w, const ScenarioSource& s, const RunState& st,
             const std::vector<double>& initial_links) {
  w.put_string(SATDEM_VERSION);
  w.put_string(s.text);
  w.put_string(s.origin);
  w.put_string(s.dir);
  w.put_string(s.file);
  w.put<std::uint64_t>(s.overrides.size());
  for (const auto& o : s.overrides) w.put_string(o);
  w.put_string(st.summary.dump());
  st.history.put(w);
  w.put_vector(st.h_strain);
  w.put_vector(st.h_stress);
  w.put_vector(st.h_lat);
  w.put_vector(st.h_unbalanced);
  w.put(st.m);
  for (double v : {st.peak_q, st.strain_at_peak_q, st.peak_axial, st.strain_at_peak_axial,
                   st.max_mean, st.max_unbalanced, st.external_work, st.energy_floor})
    w.put(v);
  w.put(st.steps);
  w.put(st.interaction_steps);
  w.put(st.rebuilds_checked);
  w.put_flag(st.time_step_warned);
  w.put(st.max_time_step_ratio);
  w.put(st.max_kinetic_over_work);
  put_series(w, st.vtk.spheres);
  put_series(w, st.vtk.links);
  w.put_vector(initial_links);
  w.put(st.checkpoint_every.steps);
  w.put(st.checkpoint_every.seconds);
  w.put(st.earlier_loop_seconds);
  w.put(st.segments);
}

void get_run(io::ByteReader& r, ScenarioSource& src, RunState& st,
             std::vector<double>& initial_links) {
  (void)r.get_string("satdem_version");
  src.text = r.get_string("scenario.text");
  src.origin = r.get_string("scenario.origin");
  src.dir = r.get_string("scenario.dir");
  src.file = r.get_string("scenario.file");
  const auto overrides = r.get<std::uint64_t>("scenario.overrides");
  for (std::uint64_t k = 0; k < overrides; ++k)
    src.overrides.push_back(r.get_string("scenario.override"));
  const std::string summary = r.get_string("summary");
  st.summary = nlohmann::json::parse(summary, nullptr, false);
  if (st.summary.is_discarded() || !st.summary.is_object())
    r.fail("damaged: the summary is not a JSON object");
  st.history = History::get(r);
  st.h_strain = r.get_vector<double>("history.axial_strain", st.history.rows());
  st.h_stress = r.get_vector<double>("history.axial_stress", st.h_strain.size());
  st.h_lat = r.get_vector<double>("history.lateral_strain", st.h_strain.size());
  st.h_unbalanced = r.get_vector<double>("history.unbalanced_force_ratio", st.h_strain.size());
  st.m = r.get<Measures>("measures");
  for (double* v : {&st.peak_q, &st.strain_at_peak_q, &st.peak_axial, &st.strain_at_peak_axial,
                    &st.max_mean, &st.max_unbalanced, &st.external_work, &st.energy_floor})
    *v = r.get<double>("peaks");
  st.steps = r.get<std::int64_t>("steps");
  if (st.steps < 0) r.fail(fmt::format("damaged: {} steps", st.steps));
  st.interaction_steps = r.get<std::uint64_t>("interaction_steps");
  st.rebuilds_checked = r.get<std::uint64_t>("rebuilds_checked");
  st.time_step_warned = r.get_flag("time_step_warned");
  st.max_time_step_ratio = r.get<double>("max_time_step_ratio");
  st.max_kinetic_over_work = r.get<double>("max_kinetic_over_work");
  st.vtk.spheres = get_series(r, "vtk.spheres");
  st.vtk.links = get_series(r, "vtk.links");
  initial_links = r.get_vector<double>("vtk.initial_links");
  st.checkpoint_every.steps = r.get<std::int64_t>("checkpoint_every.steps");
  st.checkpoint_every.seconds = r.get<double>("checkpoint_every.seconds");
  st.earlier_loop_seconds = r.get<double>("earlier_loop_seconds");
  st.segments = r.get<std::int64_t>("segments");
}

}  // namespace

/// The pore water (material.water_model = "pore_pressure", format 7): its own pairs (the links at
/// the start, which the links' list drops as they break), rho_l and pore_pressure.csv so far.
void put_pore_water(io::ByteWriter& w, const Simulation& sim, const RunState& st) {
  const Simulation::PoreWaterPairs pp = sim.pore_water_pairs();
  w.put(sim.settings.link_density);
  w.put_vector(pp.pair);
  w.put_vector(pp.d0);
  w.put_vector(pp.w);
  w.put_string(st.pore_csv);
}

void get_pore_water(io::ByteReader& r, Simulation& sim, RunState& st) {
  const double rho = r.get<double>("pore_water.link_density");
  if (!(rho > 0 && std::isfinite(rho)))
    r.fail(fmt::format("damaged: pore water link volume density {}", rho));
  sim.settings.link_density = rho;
  Simulation::PoreWaterPairs pp;
  pp.pair = r.get_vector<std::array<Index, 2>>("pore_water.pair");
  const std::size_t m = pp.pair.size(), n = sim.particles.size();
  pp.d0 = r.get_vector<double>("pore_water.d0", m);
  pp.w = r.get_vector<double>("pore_water.w", m);
  for (std::size_t k = 0; k < m; ++k) {
    const auto [a, b] = pp.pair[k];
    if (a < 0 || b <= a || static_cast<std::size_t>(b) >= n)
      r.fail(fmt::format("damaged: pore water pair {} joins spheres {} and {} ({} spheres)", k, a,
                         b, n));
    if (k > 0 && !(pp.pair[k - 1] < pp.pair[k]))
      r.fail(fmt::format("damaged: pore water pair {} is out of order", k));
    if (!(pp.d0[k] > 0 && std::isfinite(pp.d0[k])) || !(pp.w[k] > 0 && std::isfinite(pp.w[k])))
      r.fail(fmt::format("damaged: pore water pair {} has a non-positive D0 or weight", k));
  }
  sim.set_pore_water_pairs(std::move(pp));
  st.pore_csv = r.get_string("pore_water.csv");
}

namespace {

void put_slice_list(io::ByteWriter& w, const SliceList& list) {
  w.put(list.spheres);
  w.put<std::uint64_t>(list.slices.size());
  for (const SliceEntry& e : list.slices) {
    w.put_string(e.file);
    w.put(e.bytes);
    w.put(e.checksum);
    w.put(e.spheres);
  }
}

SliceList get_slice_list(io::ByteReader& r) {
  SliceList list;
  list.spheres = r.get<std::uint64_t>("slices.spheres");
  const auto count = r.get<std::uint64_t>("slices.count");
  if (count == 0 || list.spheres == 0 ||
      list.spheres > static_cast<std::uint64_t>(std::numeric_limits<Index>::max()))
    r.fail(fmt::format("damaged: {} slices of {} spheres", count, list.spheres));
  std::uint64_t sum = 0;
  for (std::uint64_t k = 0; k < count; ++k) {
    SliceEntry e;
    e.file = r.get_string("slices.file");
    // a file in a folder beside the manifest: relative, no "..", nothing but plain characters
    const bool plain = !e.file.empty() && e.file.front() != '/' &&
                       e.file.find("..") == std::string::npos &&
                       std::all_of(e.file.begin(), e.file.end(), [](char c) {
                         return std::isalnum(static_cast<unsigned char>(c)) || c == '.' ||
                                c == '-' || c == '_' || c == '/';
                       });
    if (!plain) r.fail(fmt::format("damaged: slice {} is named '{}'", k, e.file));
    e.bytes = r.get<std::uint64_t>("slices.bytes");
    e.checksum = r.get<std::uint64_t>("slices.checksum");
    e.spheres = r.get<std::uint64_t>("slices.spheres");
    if (e.spheres > list.spheres - sum)
      r.fail(fmt::format("damaged: the slices hold more than {} spheres", list.spheres));
    sum += e.spheres;
    list.slices.push_back(std::move(e));
    if (list.slices.size() > (std::size_t{1} << 20)) r.fail("damaged: more than 2^20 slices");
  }
  if (sum != list.spheres)
    r.fail(fmt::format("inconsistent sizes: the slices hold {} spheres, the run {}", sum,
                       list.spheres));
  return list;
}

}  // namespace

/// The checkpoint file's bytes, built in `buffer` (whose capacity is reused: a state of the same
/// size is serialised again without allocating).
std::string encode_state(const ScenarioSource& source, const Simulation& sim,
                         const LabTest::State& test, const RunState& st, std::string buffer,
                         const SliceList* slices) {
  io::CheckpointWriter w(std::move(buffer));
  w.begin_section("run");
  put_run(w.data(), source, st, sim.particles.initial_links);
  w.end_section();
  w.begin_section("simulation");
  put_simulation(w.data(), sim);
  w.end_section();
  w.begin_section("lab_test");
  put_lab_test(w.data(), test);
  w.end_section();
  if (sim.projectile.enabled) {
    w.begin_section("impact");
    put_impact(w.data(), sim, test, st);
    w.end_section();
  }
  if (sim.uses_pore_pressure()) {
    w.begin_section("pore_water");
    put_pore_water(w.data(), sim, st);
    w.end_section();
  }
  if (slices) {
    w.begin_section("slices");
    put_slice_list(w.data(), *slices);
    w.end_section();
  }
  return w.finish();
}

ScenarioSource source_of(const Scenario& s) {
  return {s.source_text, s.source_origin, s.source_dir.string(), s.file.string(),
          s.source_overrides};
}

std::string encode_state(const Scenario& s, const Simulation& sim, const LabTest& test,
                         const RunState& st, std::string buffer) {
  return encode_state(source_of(s), sim, test.state(), st, std::move(buffer));
}

std::string encode_globals(const DecodedState& d) {
  const Simulation& whole = d.sim;
  Simulation g;
  copy_global_objects(whole, g);
  g.projectile.shear.clear();
  // the water model is the scenario's, not the state's: the pore water's section (its link
  // density and pore_pressure.csv) is written where the checkpoint had one
  if (d.pore_water) g.settings.water_model = model::WaterModel::PorePressure;
  Simulation::NeighborState ns = whole.neighbor_state();
  ns.valid = false;
  ns.position_at_rebuild.clear();
  ns.half_skin.clear();
  ns.broken_total = 0;  // the global count is the sum of the ranks': rank 0 carries it
  g.set_neighbor_state(std::move(ns));
  return encode_state(d.source, g, d.test, d.st);
}

DecodedState decode_state(std::string_view bytes, const std::string& name, bool globals) {
  const auto sections = io::decode_checkpoint(bytes, name);
  DecodedState d;
  io::ByteReader run = io::section_reader(sections, "run", name);
  std::vector<double> initial_links;
  get_run(run, d.source, d.st, initial_links);
  run.expect_end();
  io::ByteReader simulation = io::section_reader(sections, "simulation", name);
  const bool manifest = std::any_of(sections.begin(), sections.end(),
                                    [](const auto& sec) { return sec.first == "slices"; });
  get_simulation(simulation, d.sim, globals || manifest);
  simulation.expect_end();
  io::ByteReader lab = io::section_reader(sections, "lab_test", name);
  d.test = get_lab_test(lab);
  lab.expect_end();
  // the impact test's section, for a run with a projectile (absent otherwise)
  for (const auto& [section, data] : sections) {
    if (section != "impact") continue;
    io::ByteReader impact = io::section_reader(sections, "impact", name);
    get_impact(impact, d.sim, d.test, d.st);
    impact.expect_end();
    break;
  }
  // a checkpoint written by slices: this file is its manifest, the spheres are in the slices
  for (const auto& [section, data] : sections) {
    if (section != "slices") continue;
    io::ByteReader list = io::section_reader(sections, "slices", name);
    d.slices = get_slice_list(list);
    list.expect_end();
    if (d.sim.particles.size() != 0)
      list.fail("damaged: a checkpoint's manifest holds spheres besides its slices");
    globals = true;
    break;
  }
  // the pore water's section, for a run with material.water_model = "pore_pressure"
  for (const auto& [section, data] : sections) {
    if (section != "pore_water") continue;
    io::ByteReader pore = io::section_reader(sections, "pore_water", name);
    get_pore_water(pore, d.sim, d.st);
    pore.expect_end();
    d.pore_water = true;
    break;
  }
  const std::size_t n = d.sim.particles.size();
  if (!globals && !initial_links.empty() && initial_links.size() != n)
    run.fail(fmt::format("inconsistent sizes: initial links of {} spheres, the state has {}",
                         initial_links.size(), n));
  if (initial_links.size() == n) d.sim.particles.initial_links = std::move(initial_links);
  if (d.st.steps > d.sim.step_count)
    run.fail(fmt::format("inconsistent: {} loop steps but {} simulation steps", d.st.steps,
                         d.sim.step_count));
  return d;
}

std::int64_t validate_checkpoint(std::string_view bytes, const std::string& name) {
  return decode_state(bytes, name).st.steps;
}

}  // namespace satdem
