#include "scenario/run.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>

#include "core/error.hpp"
#include "core/reduce.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"
#include "io/vtk.hpp"
#include "loading/lab_test.hpp"
#include "sample/generator.hpp"
#include "sample/interaction_radius.hpp"
#include "sample/sample_cache.hpp"
#include "sample/sample_file.hpp"
#include "sample/statistics.hpp"
#include "scenario/diagnostics.hpp"

namespace satdem {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

void prepare_out_dir(const fs::path& dir, bool force) {
  if (dir.empty()) throw InputError("--out: an output directory is required");
  if (fs::exists(dir) && !fs::is_directory(dir))
    throw InputError(fmt::format("--out '{}' exists and is not a directory", dir.string()));
  if (!force && (fs::exists(dir / "summary.json") || fs::exists(dir / "history.csv") ||
                 fs::exists(dir / std::string(kCheckpointFileName))))
    throw InputError(fmt::format("--out '{}' already holds a run (summary.json, history.csv or {}); "
                                 "choose another directory, continue it with 'satdem resume {}', or pass --force "
                                 "to overwrite it",
                                 dir.string(), kCheckpointFileName, dir.string()));
  fs::create_directories(dir);
  // the checkpoint of an earlier run there would resume that run, not this one
  fs::remove(dir / std::string(kCheckpointFileName));
}

struct VtkSeries {
  fs::path dir;
  std::vector<std::pair<double, std::string>> spheres, links;
  std::vector<double> initial_links;  ///< per sphere, counted at the first write
};

void write_vtk(VtkSeries& series, const Simulation& sim, bool with_links) {
  const auto& P = sim.particles;
  const std::size_t n = P.size();
  std::vector<double> radius(P.radius), sat(P.saturation), intact(n, 0), damage(n, 0), group(n);
  std::vector<Vec3> disp(n);
  for (std::size_t i = 0; i < n; ++i) {
    disp[i] = P.position[i] - P.initial_position[i];
    group[i] = P.group[i];
  }
  for (std::size_t k = 0; k < sim.links.size(); ++k) {
    if (!(sim.links.state[k] & kActive)) continue;
    for (Index i : sim.links.pair[k]) {
      intact[i] += 1;
      damage[i] += sim.links.damage[k];
    }
  }
  if (series.initial_links.empty()) series.initial_links = intact;
  // damage of a sphere: its broken links count 1, its intact ones their omega, over its initial links
  std::vector<double> sphere_damage(n, 0.0), broken(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double initial = series.initial_links[i];
    broken[i] = initial - intact[i];
    sphere_damage[i] = initial > 0 ? (broken[i] + damage[i]) / initial : 0.0;
    damage[i] = intact[i] > 0 ? damage[i] / intact[i] : 1.0;
  }
  const std::string step = fmt::format("{:09d}", sim.step_count);
  const std::string sname = "spheres_" + step + ".vtp";
  io::write_vtp_points(series.dir / sname, P.position,
                       {{"radius", radius}, {"saturation", sat}, {"intact_links", intact},
                        {"broken_links", broken}, {"damage", sphere_damage}, {"mean_intact_link_damage", damage}, {"boundary_group", group}},
                       {{"displacement", disp}, {"velocity", P.velocity}, {"spin", P.spin}});
  series.spheres.emplace_back(sim.time, sname);
  io::write_pvd(series.dir / "spheres.pvd", series.spheres);
  if (!with_links) return;
  const std::size_t m = sim.links.size();
  std::vector<std::array<Index, 2>> lines;
  std::vector<double> dmg, sig, pw, cap, slip;
  lines.reserve(m);
  for (std::size_t k = 0; k < m; ++k) {
    if (!(sim.links.state[k] & kActive)) continue;
    lines.push_back(sim.links.pair[k]);
    dmg.push_back(sim.links.damage[k]);
    sig.push_back(-1e-6 * sim.links.sigma_n[k]);
    pw.push_back(1e-6 * sim.links.water_pressure[k]);
    cap.push_back((sim.links.state[k] & kAtCap) ? 1.0 : 0.0);
    slip.push_back(sim.links.history[k].plastic_slip);
  }
  const std::string lname = "links_" + step + ".vtp";
  io::write_vtp_lines(series.dir / lname, P.position, lines,
                      {{"damage", dmg}, {"normal_stress_compression_MPa", sig},
                       {"water_pressure_MPa", pw}, {"at_shear_cap", cap}, {"plastic_slip", slip}});
  series.links.emplace_back(sim.time, lname);
  io::write_pvd(series.dir / "links.pvd", series.links);
}

/// Least-squares slope of y against x over the rows where lo <= y <= hi.
double slope(const std::vector<double>& x, const std::vector<double>& y, double lo, double hi) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (y[i] < lo || y[i] > hi) continue;
    n += 1, sx += x[i], sy += y[i], sxx += x[i] * x[i], sxy += x[i] * y[i];
  }
  const double var = sxx - sx * sx / n;
  return (n >= 3 && var > 0) ? (sxy - sx * sy / n) / var : std::nan("");
}

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

// ---------------------------------------------------------------------------------------------
// The run loop's own state: everything besides the Simulation and the LabTest that the outputs
// depend on. A checkpoint stores all of it, so a resumed run writes the same bytes.

struct LoopState {
  nlohmann::json summary;  ///< the part of summary.json written before the loop
  std::string history;     ///< history.csv so far (its header included)
  std::vector<double> h_strain, h_stress, h_lat;
  std::vector<double> h_unbalanced;  ///< per history row: the unbalanced-force ratio (quasi-static measure)
  Measures m;
  double peak_q = -1e300, strain_at_peak_q = 0, peak_axial = -1e300, strain_at_peak_axial = 0;
  double max_mean = 0, max_unbalanced = 0;
  std::int64_t steps = 0;
  std::uint64_t interaction_steps = 0;
  double external_work = 0;          ///< work of the walls and layers on the sample so far [J]
  double energy_floor = 0;           ///< kinetic energy always tolerated by the guard [J]
  std::uint64_t rebuilds_checked = 0;  ///< neighbour rebuilds seen by the time-step guard
  bool time_step_warned = false;
  double max_time_step_ratio = 0;     ///< largest dt / critical estimate seen (timing.json)
  double max_kinetic_over_work = 0;   ///< largest kinetic energy / (work + floor) seen (timing.json)
  VtkSeries vtk;
  CheckpointEvery checkpoint_every;
  double earlier_loop_seconds = 0;  ///< loop wall time of the segments before this one (timing.json)
  std::int64_t segments = 1;        ///< 1 + the number of resumes (timing.json)
};

// ---------------------------------------------------------------------------------------------
// Checkpoint sections (docs/CHECKPOINTS.md). Each array is written whole, with its count.

void put_interactions(io::ByteWriter& w, const Interactions& I) {
  w.put_vector(I.pair);
  w.put_vector(I.geometry);
  w.put_vector(I.normal);
  w.put_vector(I.eps_s);
  w.put_vector(I.theta_b);
  w.put_vector(I.theta_t);
  w.put_vector(I.history);
  w.put_vector(I.force_b);
  w.put_vector(I.torque_a);
  w.put_vector(I.torque_b);
  w.put_vector(I.sigma_n);
  w.put_vector(I.water_pressure);
  w.put_vector(I.damage);
  w.put_vector(I.state);
}

Interactions get_interactions(io::ByteReader& r, std::size_t spheres, const std::string& which) {
  Interactions I;
  auto name = [&](const char* field) { return which + "." + field; };
  I.pair = r.get_vector<std::array<Index, 2>>(name("pair"));
  const std::size_t m = I.pair.size();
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
    const auto [a, b] = I.pair[k];
    if (a < 0 || b <= a || static_cast<std::size_t>(b) >= spheres)
      r.fail(fmt::format("damaged: {} {} joins spheres {} and {} (there are {} spheres; a < b is required)", which, k,
                         a, b, spheres));
    if (k > 0 && !(I.pair[k - 1] < I.pair[k]))
      r.fail(fmt::format("damaged: {} {} is out of order (pairs must be sorted)", which, k));
    if (I.state[k] > (kActive | kAtCap | kBroken))
      r.fail(fmt::format("damaged: {} {} has state {}", which, k, I.state[k]));
    if (!(I.geometry[k].d0 > 0) || !(I.geometry[k].area > 0))
      r.fail(fmt::format("damaged: {} {} has a non-positive reference distance or area", which, k));
  }
  return I;
}

void put_simulation(io::ByteWriter& w, const Simulation& sim) {
  const EngineSettings& e = sim.settings;
  w.put<std::uint8_t>(static_cast<std::uint8_t>(e.law));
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
  const Particles& P = sim.particles;
  w.put_vector(P.position);
  w.put_vector(P.velocity);
  w.put_vector(P.spin);
  w.put_vector(P.force);
  w.put_vector(P.torque);
  w.put_vector(P.initial_position);
  w.put_vector(P.radius);
  w.put_vector(P.mass);
  w.put_vector(P.inertia);
  w.put_vector(P.saturation);
  w.put_vector(P.blocked);
  w.put_vector(P.group);
  put_interactions(w, sim.links);
  put_interactions(w, sim.contacts);
  const Simulation::NeighborState ns = sim.neighbor_state();
  w.put_flag(ns.valid);
  w.put_vector(ns.position_at_rebuild);
  w.put<std::uint64_t>(ns.rebuilds);
  w.put<std::uint64_t>(ns.broken_total);
  w.put_flag(ns.links_broke);
}

void get_simulation(io::ByteReader& r, Simulation& sim) {
  EngineSettings& e = sim.settings;
  const auto law = r.get<std::uint8_t>("settings.law");
  if (law > static_cast<std::uint8_t>(LawKind::Saturated)) r.fail(fmt::format("damaged: law {}", law));
  e.law = static_cast<LawKind>(law);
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
    if (mode > static_cast<std::uint8_t>(WallMode::Stress)) r.fail(fmt::format("damaged: wall mode {}", mode));
    wall.mode = static_cast<WallMode>(mode);
    wall.target_stress = r.get<double>("wall.target_stress");
    wall.force = r.get<double>("wall.force");
  }
  Particles& P = sim.particles;
  P.position = r.get_vector<Vec3>("particles.position");
  const std::size_t n = P.position.size();
  if (n == 0 || n > static_cast<std::size_t>(std::numeric_limits<Index>::max()))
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
    if (name.empty() || name.find('/') != std::string::npos || name.find("..") != std::string::npos)
      r.fail(fmt::format("damaged: {} entry '{}' is not a plain file name", what, name));
    series.emplace_back(t, std::move(name));
  }
  return series;
}

/// The scenario as given: its text, where it came from, the overrides.
struct ScenarioSource {
  std::string text, origin, dir, file;
  std::vector<std::string> overrides;
};

void put_run(io::ByteWriter& w, const Scenario& s, const LoopState& st) {
  w.put_string(SATDEM_VERSION);
  w.put_string(s.source_text);
  w.put_string(s.source_origin);
  w.put_string(s.source_dir.string());
  w.put_string(s.file.string());
  w.put<std::uint64_t>(s.source_overrides.size());
  for (const auto& o : s.source_overrides) w.put_string(o);
  w.put_string(st.summary.dump());
  w.put_string(st.history);
  w.put_vector(st.h_strain);
  w.put_vector(st.h_stress);
  w.put_vector(st.h_lat);
  w.put_vector(st.h_unbalanced);
  w.put(st.m);
  for (double v : {st.peak_q, st.strain_at_peak_q, st.peak_axial, st.strain_at_peak_axial, st.max_mean,
                   st.max_unbalanced, st.external_work, st.energy_floor})
    w.put(v);
  w.put(st.steps);
  w.put(st.interaction_steps);
  w.put(st.rebuilds_checked);
  w.put_flag(st.time_step_warned);
  w.put(st.max_time_step_ratio);
  w.put(st.max_kinetic_over_work);
  put_series(w, st.vtk.spheres);
  put_series(w, st.vtk.links);
  w.put_vector(st.vtk.initial_links);
  w.put(st.checkpoint_every.steps);
  w.put(st.checkpoint_every.seconds);
  w.put(st.earlier_loop_seconds);
  w.put(st.segments);
}

void get_run(io::ByteReader& r, ScenarioSource& src, LoopState& st) {
  (void)r.get_string("satdem_version");
  src.text = r.get_string("scenario.text");
  src.origin = r.get_string("scenario.origin");
  src.dir = r.get_string("scenario.dir");
  src.file = r.get_string("scenario.file");
  const auto overrides = r.get<std::uint64_t>("scenario.overrides");
  for (std::uint64_t k = 0; k < overrides; ++k) src.overrides.push_back(r.get_string("scenario.override"));
  const std::string summary = r.get_string("summary");
  st.summary = nlohmann::json::parse(summary, nullptr, false);
  if (st.summary.is_discarded() || !st.summary.is_object()) r.fail("damaged: the summary is not a JSON object");
  st.history = r.get_string("history");
  st.h_strain = r.get_vector<double>("history.axial_strain");
  st.h_stress = r.get_vector<double>("history.axial_stress", st.h_strain.size());
  st.h_lat = r.get_vector<double>("history.lateral_strain", st.h_strain.size());
  st.h_unbalanced = r.get_vector<double>("history.unbalanced_force_ratio", st.h_strain.size());
  st.m = r.get<Measures>("measures");
  for (double* v : {&st.peak_q, &st.strain_at_peak_q, &st.peak_axial, &st.strain_at_peak_axial, &st.max_mean,
                    &st.max_unbalanced, &st.external_work, &st.energy_floor})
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
  st.vtk.initial_links = r.get_vector<double>("vtk.initial_links");
  st.checkpoint_every.steps = r.get<std::int64_t>("checkpoint_every.steps");
  st.checkpoint_every.seconds = r.get<double>("checkpoint_every.seconds");
  st.earlier_loop_seconds = r.get<double>("earlier_loop_seconds");
  st.segments = r.get<std::int64_t>("segments");
}

/// The checkpoint file's bytes, built in `buffer` (whose capacity is reused: a state of the same
/// size is serialised again without allocating).
std::string encode_state(const Scenario& s, const Simulation& sim, const LabTest& test, const LoopState& st,
                         std::string buffer = {}) {
  io::CheckpointWriter w(std::move(buffer));
  w.begin_section("run");
  put_run(w.data(), s, st);
  w.end_section();
  w.begin_section("simulation");
  put_simulation(w.data(), sim);
  w.end_section();
  w.begin_section("lab_test");
  put_lab_test(w.data(), test.state());
  w.end_section();
  return w.finish();
}

struct DecodedState {
  ScenarioSource source;
  Simulation sim;
  LabTest::State test;
  LoopState st;
};

DecodedState decode_state(std::string_view bytes, const std::string& name) {
  const auto sections = io::decode_checkpoint(bytes, name);
  DecodedState d;
  io::ByteReader run = io::section_reader(sections, "run", name);
  get_run(run, d.source, d.st);
  run.expect_end();
  io::ByteReader simulation = io::section_reader(sections, "simulation", name);
  get_simulation(simulation, d.sim);
  simulation.expect_end();
  io::ByteReader lab = io::section_reader(sections, "lab_test", name);
  d.test = get_lab_test(lab);
  lab.expect_end();
  const std::size_t n = d.sim.particles.size();
  if (!d.st.vtk.initial_links.empty() && d.st.vtk.initial_links.size() != n)
    run.fail(fmt::format("inconsistent sizes: initial links of {} spheres, the state has {}",
                         d.st.vtk.initial_links.size(), n));
  if (d.st.steps > d.sim.step_count)
    run.fail(fmt::format("inconsistent: {} loop steps but {} simulation steps", d.st.steps, d.sim.step_count));
  return d;
}

// ---------------------------------------------------------------------------------------------
// SIGINT / SIGTERM: the handler only records the signal; the loop saves and stops.

volatile std::sig_atomic_t g_stop_signal = 0;

void record_stop_signal(int signal) { g_stop_signal = signal; }

class StopSignals {
 public:
  explicit StopSignals(bool install) : installed_(install) {
    if (!installed_) return;
    g_stop_signal = 0;
    struct sigaction action {};
    action.sa_handler = record_stop_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = 0;
    ::sigaction(SIGINT, &action, &old_int_);
    ::sigaction(SIGTERM, &action, &old_term_);
  }
  ~StopSignals() {
    if (!installed_) return;
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  bool installed_;
  struct sigaction old_int_ {}, old_term_ {};
};

// ---------------------------------------------------------------------------------------------
// Numerical guards (docs/ERRORS.md). Each returns a Failure that names the sphere or the link,
// the step, the likely cause and what to change.

constexpr std::int64_t kEnergyCheckEvery = 10;
constexpr std::int64_t kTimeStepCheckEvery = 10000;  ///< besides every neighbour rebuild
constexpr std::int64_t kSnapshotEvery = 1000;        ///< in-memory last good state without checkpoints
/// Kinetic energy may not exceed this multiple of the work the loading has done: damping and
/// plasticity only dissipate, so more kinetic energy than work means the integration creates it.
constexpr double kEnergyFactor = 10;
/// Quasi-static: the median unbalanced-force ratio over the loading (quasi_static_summary()). At
/// or below it, halving the loading rate moved every judged value of the campaign's tests by less
/// than 1 % (docs/CALIBRATION.md, "Rates"); `satdem run` warns above kQuasiStaticWarning.
constexpr double kQuasiStaticLimit = 0.01;
constexpr double kQuasiStaticWarning = 3 * kQuasiStaticLimit;
/// History rows of the loading the warning waits for before it judges.
constexpr std::size_t kQuasiStaticWarningRows = 20;

struct Failure {
  std::string guard;  ///< non_finite, outside_walls, time_step, kinetic_energy
  std::string what;   ///< the diagnostic
  std::string advice; ///< what to change
  nlohmann::json detail = nlohmann::json::object();
};

std::string vec_text(const Vec3& v) { return fmt::format("[{:.6g}, {:.6g}, {:.6g}]", v[0], v[1], v[2]); }

class Guards {
 public:
  Guards(const Scenario& s, const Simulation& sim, const LoopState& st) : s_(s), energy_floor_(st.energy_floor) {
    for (std::size_t i = 0; i < sim.particles.size(); ++i)
      if (sim.particles.blocked[i]) blocked_.push_back(i);
    // Leapfrog on the stiffest sphere is stable up to about sqrt(2) times the estimate (the
    // estimate sums every stiffness on the sphere); a scenario may ask for more (up to 1.5).
    time_step_limit_ = std::max(std::sqrt(2.0), 1.05 * s.safety_factor);
  }

  /// The work the walls and the driven layers did on the sample during the last step.
  void add_work(const Simulation& sim, LoopState& st) const {
    double w = 0;
    if (sim.walls.enabled)
      for (int a = 0; a < 3; ++a)
        w += sim.walls.at(a, 0).force * sim.walls.at(a, 0).velocity - sim.walls.at(a, 1).force * sim.walls.at(a, 1).velocity;
    const auto& P = sim.particles;
    for (std::size_t i : blocked_)
      for (int a = 0; a < 3; ++a) {
        if (P.blocked[i] & (1u << a)) w -= P.force[i][a] * P.velocity[i][a];
        if (P.blocked[i] & (8u << a)) w -= P.torque[i][a] * P.spin[i][a];
      }
    st.external_work += w * sim.settings.dt;
  }

  std::optional<Failure> check(const Simulation& sim, LoopState& st) const {
    if (auto f = check_state(sim)) return f;
    if (sim.neighbor_rebuilds() != st.rebuilds_checked || st.steps % kTimeStepCheckEvery == 0) {
      st.rebuilds_checked = sim.neighbor_rebuilds();
      if (auto f = check_time_step(sim, st)) return f;
    }
    if (st.steps % kEnergyCheckEvery == 0)
      if (auto f = check_energy(sim, st)) return f;
    return std::nullopt;
  }

 private:
  std::string step_text(const Simulation& sim) const {
    return fmt::format("step {} (time {:.6g} s)", sim.step_count, sim.time);
  }
  std::string stability_advice() const {
    return fmt::format("lower time.safety_factor (now {:g}), or raise time.damping (now {:g})", s_.safety_factor,
                       s_.damping);
  }

  std::optional<Failure> check_state(const Simulation& sim) const {
    for (int w = 0; w < 6; ++w) {
      const Wall& wall = sim.walls.wall[w];
      if (std::isfinite(wall.position) && std::isfinite(wall.velocity) && std::isfinite(wall.force)) continue;
      Failure f;
      f.guard = "non_finite";
      f.what = fmt::format("{}: wall {} ({} {}) has a non-finite position, velocity or force (position {:g}, velocity "
                           "{:g}, force {:g}): the servo or the sample became unstable",
                           step_text(sim), w, w % 2 ? "high" : "low", "xyz"[w / 2], wall.position, wall.velocity,
                           wall.force);
      f.advice = stability_advice() + fmt::format(", or raise test.servo_response_steps (now {:g})",
                                                  s_.test.servo_response_steps);
      f.detail["wall"] = w;
      return f;
    }
    const auto& P = sim.particles;
    const std::size_t n = P.size();
    const bool walls = sim.walls.enabled;
    auto finite = [&](std::size_t i) {
      return P.position[i].allFinite() && P.velocity[i].allFinite() && P.force[i].allFinite() &&
             P.spin[i].allFinite() && P.torque[i].allFinite();
    };
    auto inside = [&](std::size_t i) {
      if (!walls) return true;
      for (int a = 0; a < 3; ++a)
        if (P.position[i][a] < sim.walls.at(a, 0).position || P.position[i][a] > sim.walls.at(a, 1).position)
          return false;
      return true;
    };
    // Every step, so first a pass that vectorises: 0 * x is 0 for a finite x and NaN otherwise, so
    // the sum `probe` is 0 exactly when every value is finite, in any order of summation; `margin`
    // is the smallest distance of a centre inside the walls. Only a failed pass looks for the first
    // sphere at fault (3-4 % of a triaxial run before, with Eigen's allFinite per vector).
    double probe = 0, margin = std::numeric_limits<double>::infinity();
    const double* X = P.position.data()->data();
    const double* V = P.velocity.data()->data();
    const double* F = P.force.data()->data();
    const double* W = P.spin.data()->data();
    const double* T = P.torque.data()->data();
    const double lo[3] = {sim.walls.at(0, 0).position, sim.walls.at(1, 0).position, sim.walls.at(2, 0).position};
    const double hi[3] = {sim.walls.at(0, 1).position, sim.walls.at(1, 1).position, sim.walls.at(2, 1).position};
#pragma omp parallel for simd schedule(static) reduction(+ : probe) reduction(min : margin) if (n > kParallelMin)
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t a = 0; a < 3; ++a) {
        const std::size_t k = 3 * i + a;
        probe += 0 * X[k] + 0 * V[k] + 0 * F[k] + 0 * W[k] + 0 * T[k];
        margin = std::min(margin, std::min(X[k] - lo[a], hi[a] - X[k]));
      }
    }
    if (probe == 0 && (!walls || margin >= 0)) return std::nullopt;
    std::size_t first = n;
    for (std::size_t i = 0; i < n && first == n; ++i)
      if (!finite(i) || !inside(i)) first = i;
    if (first == n) return std::nullopt;
    // the first sphere with a non-finite value, else the first outside the walls
    std::size_t i = first;
    while (i < n && finite(i)) ++i;
    Failure f;
    if (i < n) {
      const char* quantity = !P.position[i].allFinite() ? "position"
                             : !P.velocity[i].allFinite() ? "velocity"
                             : !P.force[i].allFinite()    ? "force"
                             : !P.spin[i].allFinite()     ? "spin"
                                                          : "torque";
      f.guard = "non_finite";
      f.detail["sphere"] = i;
      f.detail["quantity"] = quantity;
      std::string link;
      for (const auto* inter : {&sim.links, &sim.contacts}) {
        for (std::size_t k = 0; k < inter->size() && link.empty(); ++k) {
          const auto [a, b] = inter->pair[k];
          if ((static_cast<std::size_t>(a) != i && static_cast<std::size_t>(b) != i) ||
              (inter->force_b[k].allFinite() && inter->torque_a[k].allFinite() && inter->torque_b[k].allFinite()))
            continue;
          const char* kind = inter == &sim.links ? "link" : "contact";
          link = fmt::format("; its {} {} (spheres {} and {}) has a non-finite force", kind, k, a, b);
          f.detail[kind] = k;
        }
      }
      f.what = fmt::format("{}: sphere {} has a non-finite {} (position {}, velocity {}, force {}){}: the state "
                           "is no longer usable, usually after an instability (time step too large for the "
                           "stiffness) or from parameters the law cannot evaluate",
                           step_text(sim), i, quantity, vec_text(P.position[i]), vec_text(P.velocity[i]),
                           vec_text(P.force[i]), link);
      f.advice = stability_advice() + "; check the [link] parameters";
      return f;
    }
    i = first;
    int axis = 0, side = 0;
    for (int a = 0; a < 3; ++a) {
      if (P.position[i][a] < sim.walls.at(a, 0).position) axis = a, side = 0;
      if (P.position[i][a] > sim.walls.at(a, 1).position) axis = a, side = 1;
    }
    f.guard = "outside_walls";
    f.detail["sphere"] = i;
    f.detail["wall"] = 2 * axis + side;
    f.what = fmt::format("{}: sphere {} (centre {}, radius {:g} m) is outside the walls: {} = {:.6g} m is {} the {} "
                         "{} wall at {:.6g} m; it passed through the wall (too soft for the load, or moved too "
                         "far in one step)",
                         step_text(sim), i, vec_text(P.position[i]), P.radius[i], "xyz"[axis], P.position[i][axis],
                         side ? "above" : "below", side ? "high" : "low", "xyz"[axis],
                         sim.walls.at(axis, side).position);
    f.advice = fmt::format("raise walls.stiffness_factor (now {:g}), lower test.strain_rate_per_s (now {:g}) or "
                           "time.safety_factor (now {:g})",
                           s_.wall_stiffness_factor, s_.test.strain_rate, s_.safety_factor);
    return f;
  }

  std::optional<Failure> check_time_step(const Simulation& sim, LoopState& st) const {
    const double critical = sim.critical_time_step();
    const double ratio = sim.settings.dt / critical;
    st.max_time_step_ratio = std::max(st.max_time_step_ratio, ratio);
    // a scenario may ask for up to 1.5 times the estimate: warn only when the ratio grew past it
    if (!(ratio > std::max(1.0, s_.safety_factor) * (1 + 1e-9))) return std::nullopt;
    const double suggestion = 0.9 * s_.safety_factor / ratio;
    if (ratio <= time_step_limit_) {
      if (!st.time_step_warned)
        fmt::print(stderr,
                   "satdem: warning: {}: the time step is {:.3f} times the critical estimate (the contacts added "
                   "stiffness); the run goes on, and stops above {:.3f} (time.safety_factor <= {:.2g} avoids it)\n",
                   step_text(sim), ratio, time_step_limit_, suggestion);
      st.time_step_warned = true;
      return std::nullopt;
    }
    Failure f;
    f.guard = "time_step";
    f.detail["time_step_s"] = sim.settings.dt;
    f.detail["critical_time_step_estimate_s"] = critical;
    f.detail["ratio"] = ratio;
    f.what = fmt::format("{}: the time step {:.4g} s is {:.3f} times the critical estimate {:.4g} s recomputed at "
                         "neighbour rebuild {} ({} links, {} contact candidates add their stiffness); above {:.3f} "
                         "times it the integration is not stable",
                         step_text(sim), sim.settings.dt, ratio, critical, sim.neighbor_rebuilds(), sim.links.size(),
                         sim.contacts.size(), time_step_limit_);
    f.advice = fmt::format("lower time.safety_factor (now {:g}) to {:.2g} or less", s_.safety_factor, suggestion);
    return f;
  }

  std::optional<Failure> check_energy(const Simulation& sim, LoopState& st) const {
    const auto& P = sim.particles;
    const double kinetic = deterministic_sum<double>(P.size(), 0.0, [&](std::size_t i) {
      double e = 0;
      for (int a = 0; a < 3; ++a) {
        if (!(P.blocked[i] & (1u << a))) e += 0.5 * P.mass[i] * P.velocity[i][a] * P.velocity[i][a];
        if (!(P.blocked[i] & (8u << a))) e += 0.5 * P.inertia[i] * P.spin[i][a] * P.spin[i][a];
      }
      return e;
    });
    const double work = std::max(st.external_work, 0.0);
    st.max_kinetic_over_work = std::max(st.max_kinetic_over_work, kinetic / (work + energy_floor_));
    if (!(kinetic > kEnergyFactor * work + energy_floor_)) return std::nullopt;
    std::size_t fastest = 0;
    for (std::size_t i = 1; i < P.size(); ++i)
      if (P.velocity[i].squaredNorm() > P.velocity[fastest].squaredNorm()) fastest = i;
    Failure f;
    f.guard = "kinetic_energy";
    f.detail["kinetic_energy_J"] = kinetic;
    f.detail["external_work_J"] = st.external_work;
    f.detail["sphere"] = fastest;
    f.what = fmt::format("{}: the kinetic energy of the free spheres ({:.4g} J) exceeds {:g} times the work the "
                         "loading has done on the sample ({:.4g} J): the integration creates energy, it is unstable "
                         "(fastest sphere {}, |v| = {:.4g} m/s)",
                         step_text(sim), kinetic, kEnergyFactor, st.external_work, fastest, P.velocity[fastest].norm());
    f.advice = stability_advice();
    return f;
  }

  const Scenario& s_;
  std::vector<std::size_t> blocked_;
  double energy_floor_ = 0;
  double time_step_limit_ = 0;
};

// ---------------------------------------------------------------------------------------------

/// The history rows of the loading that the quasi-static measure judges: after the ramp, up to
/// the row of the largest axial stress (the peak) for the uniaxial and triaxial tests, to the end
/// for the hydrostatic and oedometric ones. Rows are at steps 0, every, 2 every, ...
std::size_t first_loading_row(const Scenario& s, const LabTest& test, double dt) {
  // row 0 is the state before any loading; row k is at step k every
  const double ramp_steps = test.ramp_time() / dt;
  return std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(ramp_steps / double(s.history_every))));
}

std::pair<std::size_t, std::size_t> loading_rows(const Scenario& s, const LabTest& test, const LoopState& st,
                                                 double dt) {
  const std::size_t rows = st.h_stress.size();
  const std::size_t first = first_loading_row(s, test, dt);
  std::size_t last = rows;
  const TestType t = s.test.type;
  if (t == TestType::UniaxialTension || t == TestType::UniaxialCompression || t == TestType::Triaxial) {
    const double sign = t == TestType::UniaxialTension ? -1.0 : 1.0;
    std::size_t peak = 0;
    for (std::size_t i = 0; i < rows; ++i)
      if (sign * st.h_stress[i] > sign * st.h_stress[peak]) peak = i;
    last = std::min(rows, peak + 1);
  }
  return {std::min(first, last), last};
}

/// summary.json's "quasi_static": how far the loading was from static (docs/OUTPUTS.md). The
/// judged measure is the median unbalanced-force ratio over the loading rows; the rate study of
/// docs/CALIBRATION.md found that halving the rate changes every judged value by less than 1 %
/// where it is at most kQuasiStaticLimit.
nlohmann::json quasi_static_summary(const Scenario& s, const Simulation& sim, const LabTest& test, const LoopState& st) {
  const auto [first, last] = loading_rows(s, test, st, sim.settings.dt);
  const double median = median_of(st.h_unbalanced, first, last);
  double peak_unbalanced = 0;
  for (std::size_t i = first; i < last && i < st.h_unbalanced.size(); ++i)
    peak_unbalanced = std::max(peak_unbalanced, st.h_unbalanced[i]);
  // inertial number I = rate d sqrt(rho / p), p the largest mean stress magnitude of the loading
  double p = 0;
  for (std::size_t i = 0; i < last && i < st.h_stress.size(); ++i) p = std::max(p, std::abs(st.h_stress[i]) / 3);
  if (test.uses_walls()) p = std::max(p, st.max_mean);
  double diameter = 0, mass = 0;
  const auto& P = sim.particles;
  for (std::size_t i = 0; i < P.size(); ++i) diameter += 2 * P.radius[i], mass += P.mass[i];
  diameter /= double(std::max<std::size_t>(1, P.size()));
  const auto& l0 = test.state().length0;
  const double bulk_density = mass / (l0[0] * l0[1] * l0[2]);
  const double inertial = p > 0 ? s.test.strain_rate * diameter * std::sqrt(bulk_density / p) : 0.0;
  const double loading_time = double(last > 0 ? last - 1 : 0) * double(s.history_every) * sim.settings.dt;
  nlohmann::json q;
  q["unbalanced_force_ratio_median"] = median;
  q["unbalanced_force_ratio_max"] = peak_unbalanced;
  q["accepted_median"] = kQuasiStaticLimit;
  q["quasi_static"] = last > first && median <= kQuasiStaticLimit;
  q["loading_rows"] = last - first;
  q["inertial_number"] = inertial;
  q["loading_time_in_wave_transits"] =
      test.wave_transit_time() > 0 ? loading_time / test.wave_transit_time() : 0.0;
  return q;
}

/// Once, when the loading has kQuasiStaticWarningRows history rows past the ramp: a warning on
/// stderr if their median unbalanced-force ratio is above kQuasiStaticWarning (a rate set too
/// fast by mistake), with the rate that would bring it to the accepted value.
void warn_if_not_quasi_static(const Scenario& s, const Simulation& sim, const LabTest& test, const LoopState& st) {
  if (s.test.type == TestType::Relax) return;
  const std::size_t first = first_loading_row(s, test, sim.settings.dt);
  const std::size_t rows = st.h_unbalanced.size();
  if (rows != first + kQuasiStaticWarningRows) return;
  const double median = median_of(st.h_unbalanced, first, rows);
  if (!(median > kQuasiStaticWarning)) return;
  fmt::print(stderr,
             "satdem: warning: step {}: the loading is far from quasi-static: the median unbalanced-force ratio of "
             "the first {} history rows of the loading is {:.3g} (quasi-static: at most {:g}); results will depend "
             "on the rate. Lower test.strain_rate_per_s (now {:g}) to about {:.3g}\n",
             sim.step_count, kQuasiStaticWarningRows, median, kQuasiStaticLimit, s.test.strain_rate,
             s.test.strain_rate * kQuasiStaticLimit / median);
}

/// summary.json: the part written before the loop plus the end of the run.
nlohmann::json end_summary(const Scenario& s, const Simulation& sim, const LabTest& test, const LoopState& st,
                           const std::string& status, const std::string& end_reason) {
  nlohmann::json summary = st.summary;
  const Measures& m = st.m;
  summary["status"] = status;
  summary["end_reason"] = end_reason;
  summary["steps"] = st.steps;
  summary["simulated_time_s"] = sim.time;
  summary["interaction_steps"] = st.interaction_steps;
  summary["neighbor_rebuilds"] = sim.neighbor_rebuilds();
  summary["broken_links"] = sim.total_broken_links();
  summary["max_unbalanced_force_ratio"] = st.max_unbalanced;
  summary["max_mean_stress_MPa"] = 1e-6 * st.max_mean;
  summary["final_volumetric_strain"] = m.volumetric_strain;
  summary["final_axial_strain"] = m.axial_strain;
  const bool deviatoric = s.test.type == TestType::Triaxial || s.test.type == TestType::Oedometric ||
                          s.test.type == TestType::UniaxialCompression;
  if (deviatoric) {
    summary["peak_deviatoric_stress_MPa"] = 1e-6 * st.peak_q;
    summary["axial_strain_at_peak"] = st.strain_at_peak_q;
  }
  if (test.uses_layers()) {
    const bool tension = s.test.type == TestType::UniaxialTension;
    const double peak = test.peak_stress();
    summary[tension ? "tensile_strength_MPa" : "compressive_strength_MPa"] = 1e-6 * peak;
    if (!tension) summary["axial_strain_at_peak"] = st.strain_at_peak_axial;
    std::vector<double> sig = st.h_stress, eps = st.h_strain;
    if (tension) {
      for (auto& v : sig) v = -v;
      for (auto& v : eps) v = -v;
    }
    // Elastic constants: a linear fit over the part of the curve between 5 % and 40 % of the
    // peak (compression positive); an elastic law has no peak, so there the fit takes 30 % to
    // 100 % of the final stress, after the start-up transient of the layers.
    const bool elastic = s.law == LawKind::Elastic;
    const double lo = (elastic ? 0.3 : 0.05) * peak, hi = (elastic ? 1.0 : 0.4) * peak;
    // rows up to the peak row only: the softening branch also crosses the window
    const std::size_t rising =
        sig.empty() ? 0 : static_cast<std::size_t>(std::max_element(sig.begin(), sig.end()) - sig.begin()) + 1;
    sig.resize(rising);
    eps.resize(rising);
    const double young = slope(eps, sig, lo, hi);
    double nu = std::nan("");
    {
      double n = 0, sxy = 0, sxx = 0;
      for (std::size_t i = 0; i < rising; ++i) {
        if (sig[i] < lo || sig[i] > hi) continue;
        n += 1, sxy += st.h_strain[i] * st.h_lat[i], sxx += st.h_strain[i] * st.h_strain[i];
      }
      if (n >= 3 && sxx > 0) nu = -sxy / sxx;
    }
    summary["young_modulus_GPa"] = finite_or_null(1e-9 * young);
    summary["poisson_ratio"] = finite_or_null(nu);
  }
  if (s.test.type != TestType::Relax) summary["quasi_static"] = quasi_static_summary(s, sim, test, st);
  if (test.uses_layers() && !st.vtk.initial_links.empty()) {
    const int ax = s.test.axis;
    const double lo = sim.walls.at(ax, 0).position;
    const DamageLocalisation d = damage_localisation(sim.particles, sim.links, st.vtk.initial_links, ax, lo,
                                                     test.state().length0[ax]);
    summary["localisation"] = {{"band_thickness_m", d.band_thickness},
                               {"band_low_m", d.band_low},
                               {"broken_share_in_band", d.share},
                               {"uniform_share", d.uniform_share},
                               {"broken_links", d.broken_links},
                               {"broken_links_per_tenth", d.broken_profile},
                               {"damage_per_tenth", d.damage_profile}};
  }
  return summary;
}

const char* signal_name(int signal) {
  return signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : "signal";
}

/// The loop from st.steps to the end of the test, then the outputs. Shared by a fresh run and
/// a resumed one, so that both take exactly the same path.
nlohmann::json run_loop(const Scenario& s, const RunOptions& opt, Simulation& sim, LabTest& test, LoopState& st,
                        Clock::time_point wall_start, bool resumed) {
  const bool files = opt.write_files;
  const fs::path checkpoint_path = opt.out_dir / std::string(kCheckpointFileName);
  // a checkpoint rebuilds the scenario from its text: one built in code cannot be saved
  const bool can_save = files && !s.source_text.empty();
  const StopSignals signals(files);
  const Guards guards(s, sim, st);
  const bool tty = !opt.quiet && s.progress && ::isatty(STDERR_FILENO);
  bool want_row = false;
  Observation obs;
  const Simulation::Observer observer = [&](const Simulation& sm) {
    st.m = test.measure(sm);
    if (want_row) obs = sm.observe();
  };
  auto last_flush = Clock::now(), last_progress = Clock::now(), last_checkpoint = Clock::now();
  // The last good state: the checkpoint on disk when checkpoints are on, else a copy in memory.
  std::string last_good;
  std::int64_t last_good_step = -1;
  bool last_good_on_disk = false;
  std::int64_t checkpoints_written = 0;
  std::string buffer;  // reused by every save: a checkpoint does not allocate the state again
  auto save_checkpoint = [&] {
    buffer = encode_state(s, sim, test, st, std::move(buffer));
    io::write_file_atomic(checkpoint_path, buffer);
    ++checkpoints_written;
    last_good_step = st.steps;
    last_good_on_disk = true;
    last_checkpoint = Clock::now();
  };
  if (can_save) {
    if (!st.checkpoint_every.enabled()) {
      last_good = encode_state(s, sim, test, st, std::move(last_good));
      last_good_step = st.steps;
    } else if (resumed) {
      last_good_step = st.steps;
      last_good_on_disk = true;
    } else {
      save_checkpoint();
    }
  }
  const auto loop_start = Clock::now();
  auto loop_seconds = [&] { return std::chrono::duration<double>(Clock::now() - loop_start).count(); };
  auto write_timing = [&] {
    nlohmann::json timing;
    const double loop = loop_seconds();
    timing["wall_time_s"] = std::chrono::duration<double>(Clock::now() - wall_start).count();
    timing["loop_wall_time_s"] = st.earlier_loop_seconds + loop;
    timing["interaction_steps_per_s"] =
        st.earlier_loop_seconds + loop > 0 ? double(st.interaction_steps) / (st.earlier_loop_seconds + loop) : 0.0;
    timing["segments"] = st.segments;
    timing["checkpoints_written"] = checkpoints_written;
    // where the steps of this segment spent their wall time (Simulation::stage_times); "other"
    // is the rest of the loop: measures, history rows, guards, outputs, checkpoints
    const StageTimes& stg = sim.stage_times;
    timing["stages_s"] = {{"neighbors", stg.neighbors},
                          {"forces", stg.forces},
                          {"integrate", stg.integrate},
                          {"walls", stg.walls},
                          {"other", std::max(0.0, loop - stg.neighbors - stg.forces - stg.integrate - stg.walls)},
                          {"steps", stg.steps}};
    timing["guards"] = {{"max_time_step_over_critical_estimate", st.max_time_step_ratio},
                        {"max_kinetic_energy_over_external_work", st.max_kinetic_over_work}};
    if (files) io::write_file_atomic(opt.out_dir / "timing.json", timing.dump(2) + "\n");
    return timing;
  };
  auto fail = [&](const Failure& f) {
    std::string saved;
    if (can_save) {
      if (!last_good_on_disk && !last_good.empty()) {
        io::write_file_atomic(checkpoint_path, last_good);
        last_good_on_disk = true;
      }
      if (last_good_on_disk)
        saved = fmt::format("; the last good state (step {}) is saved in {}", last_good_step, checkpoint_path.string());
    }
    if (files) {
      io::write_file_atomic(opt.out_dir / "history.csv", st.history);
      nlohmann::json summary = end_summary(s, sim, test, st, "failed", "numerical failure: " + f.guard);
      nlohmann::json failure = f.detail;
      failure["guard"] = f.guard;
      failure["step"] = sim.step_count;
      failure["message"] = f.what;
      failure["advice"] = f.advice;
      failure["last_good_checkpoint"] = last_good_on_disk ? nlohmann::json(checkpoint_path.string()) : nlohmann::json();
      failure["last_good_step"] = last_good_on_disk ? nlohmann::json(last_good_step) : nlohmann::json();
      summary["failure"] = failure;
      io::write_file_atomic(opt.out_dir / "summary.json", summary.dump(2) + "\n");
      write_timing();
    }
    if (tty) std::fprintf(stderr, "\n");
    throw NumericalError(fmt::format("{}. What to do: {}{}", f.what, f.advice, saved));
  };
  auto interrupt = [&](int signal) {
    if (tty) std::fprintf(stderr, "\n");
    if (can_save) save_checkpoint();
    io::write_file_atomic(opt.out_dir / "history.csv", st.history);
    nlohmann::json summary = end_summary(s, sim, test, st, "interrupted", fmt::format("interrupted by {}", signal_name(signal)));
    summary["interrupted"] = {{"signal", signal_name(signal)},
                              {"step", st.steps},
                              {"checkpoint", can_save ? nlohmann::json(checkpoint_path.string()) : nlohmann::json()}};
    io::write_file_atomic(opt.out_dir / "summary.json", summary.dump(2) + "\n");
    write_timing();
    throw RunInterrupted(signal, can_save ? fmt::format("interrupted at step {}; resume with: satdem resume {}",
                                                        st.steps, opt.out_dir.string())
                                          : fmt::format("interrupted at step {} (no checkpoint: the scenario was not "
                                                        "read from a file)",
                                                        st.steps));
  };

  // One history row: the wall measures and the observation of one state, labelled with its step
  // and time; the elastic fit's per-row arrays follow the rows.
  std::int64_t last_row_step = -1;
  auto append_row = [&](const Measures& m, const Observation& o, std::int64_t step, double time) {
    const int ax = s.test.axis;
    st.history += fmt::format(
        "{},{:.9g},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.6g},{:.6g},{},{},{},{}\n",
        step, time, test.phase(), m.axial_strain, m.deviatoric_axial_strain, m.strain[0], m.strain[1], m.strain[2],
        m.volumetric_strain, 1e-6 * m.stress[0], 1e-6 * m.stress[1], 1e-6 * m.stress[2], 1e-6 * m.mean_stress,
        1e-6 * m.deviatoric_stress, -1e-6 * o.stress(0, 0), -1e-6 * o.stress(1, 1), -1e-6 * o.stress(2, 2),
        o.kinetic_energy, o.unbalanced_force, o.intact_links, o.broken_links, o.active_contacts, o.links_at_cap);
    st.h_strain.push_back(m.axial_strain);
    st.h_stress.push_back(m.stress[ax]);
    st.h_lat.push_back(0.5 * (m.strain[(ax + 1) % 3] + m.strain[(ax + 2) % 3]));
    st.h_unbalanced.push_back(o.unbalanced_force);
    last_row_step = step;
  };

  while (st.steps < s.max_steps && !test.finished()) {
    const std::int64_t steps_before = st.steps;
    want_row = sim.step_count % s.history_every == 0;
    st.interaction_steps += sim.links.size() + sim.contacts.size();
    sim.step(&observer);
    ++st.steps;
    if (opt.after_step) opt.after_step(sim, st.steps);
    guards.add_work(sim, st);
    if (auto f = guards.check(sim, st)) fail(*f);
    test.control(sim, st.m);
    const Measures& m = st.m;
    const int ax = s.test.axis;
    if (m.deviatoric_stress > st.peak_q) st.peak_q = m.deviatoric_stress, st.strain_at_peak_q = m.deviatoric_axial_strain;
    if (m.stress[ax] > st.peak_axial) st.peak_axial = m.stress[ax], st.strain_at_peak_axial = m.axial_strain;
    st.max_mean = std::max(st.max_mean, m.mean_stress);
    if (want_row) {
      if (test.phase() != "hydrostatic" || s.test.type == TestType::Hydrostatic)
        st.max_unbalanced = std::max(st.max_unbalanced,
                                     double(steps_before) > std::max(10.0 * double(s.history_every),
                                                                     test.ramp_time() / sim.settings.dt)
                                         ? obs.unbalanced_force
                                         : 0.0);
      append_row(m, obs, sim.step_count - 1, sim.time - sim.settings.dt);
    }
    if (want_row) warn_if_not_quasi_static(s, sim, test, st);
    if (files && s.vtk_every > 0 && sim.step_count % s.vtk_every == 0) write_vtk(st.vtk, sim, s.vtk_links);
    const auto now = Clock::now();
    if (files && now - last_flush > std::chrono::seconds(30)) {
      io::write_file_atomic(opt.out_dir / "history.csv", st.history);
      last_flush = now;
    }
    if (tty && now - last_progress > std::chrono::milliseconds(500)) {
      double frac = double(steps_before) / double(s.max_steps);
      if (s.test.max_axial_strain > 0) frac = std::max(frac, std::abs(m.axial_strain) / s.test.max_axial_strain);
      if (s.test.max_mean_stress > 0 && test.phase() == "hydrostatic" && s.test.type != TestType::Triaxial)
        frac = std::max(frac, m.mean_stress / s.test.max_mean_stress);
      const double elapsed = std::chrono::duration<double>(now - loop_start).count();
      const double eta = frac > 1e-6 ? elapsed * (1 - frac) / frac : 0;
      std::fprintf(stderr, "\r[%s] step %lld  axial strain %.4f  mean %.1f MPa  q %.1f MPa  %3.0f%%  ETA %.0f s   ",
                   test.phase().c_str(), static_cast<long long>(sim.step_count), m.axial_strain, 1e-6 * m.mean_stress,
                   1e-6 * m.deviatoric_stress, 100 * frac, eta);
      last_progress = now;
    }
    if (can_save) {
      const CheckpointEvery& every = st.checkpoint_every;
      if (every.enabled()) {
        if ((every.steps > 0 && st.steps % every.steps == 0) ||
            (every.seconds > 0 && std::chrono::duration<double>(now - last_checkpoint).count() >= every.seconds))
          save_checkpoint();
      } else if (st.steps % kSnapshotEvery == 0) {
        last_good = encode_state(s, sim, test, st, std::move(last_good));
        last_good_step = st.steps;
      }
    }
    if (g_stop_signal != 0) interrupt(g_stop_signal);
  }
  if (tty) std::fprintf(stderr, "\n");
  // The last row is the final state, whatever history_every (a bound such as the campaign's
  // volumetric strain at 650 MPa must not depend on where the rows fall): wall measures and
  // observation after the last step. Its forces are those of the last evaluation, its positions
  // one step later, a difference of O(v dt) that the in-loop rows do not have.
  // summary.json's final values are those of this row.
  if (sim.step_count != last_row_step) {
    st.m = test.measure(sim);
    append_row(st.m, sim.observe(), sim.step_count, sim.time);
  }
  const std::string status = test.finished() ? "completed" : "max_steps reached";
  if (files) {
    write_vtk(st.vtk, sim, s.vtk_links);
    io::write_file_atomic(opt.out_dir / "history.csv", st.history);
  }
  nlohmann::json summary =
      end_summary(s, sim, test, st, status, test.finished() ? test.end_reason() : "time.max_steps reached");
  if (files) io::write_file_atomic(opt.out_dir / "summary.json", summary.dump(2) + "\n");
  // Timings vary from run to run: they live apart, so summary.json is byte-identical for the
  // same input, seed and thread count.
  summary["timing"] = write_timing();
  return summary;
}

}  // namespace

CheckpointEvery parse_checkpoint_every(const std::string& text) {
  CheckpointEvery every;
  auto bad = [&]() -> CheckpointEvery {
    throw InputError(fmt::format("--checkpoint-every '{}': expected a number of steps (e.g. 10000), a number of "
                                 "wall-clock seconds (e.g. 300s), or 0 for none",
                                 text));
  };
  if (text.empty()) return bad();
  const bool seconds = text.back() == 's';
  const std::string number = seconds ? text.substr(0, text.size() - 1) : text;
  if (number.empty() || number.find_first_not_of("0123456789.") != std::string::npos) return bad();
  if (seconds) {
    char* end = nullptr;
    const double v = std::strtod(number.c_str(), &end);
    if (end != number.c_str() + number.size() || !std::isfinite(v) || v <= 0) return bad();
    every.seconds = v;
  } else {
    if (number.find('.') != std::string::npos || number.size() > 18) return bad();
    every.steps = std::stoll(number);
  }
  return every;
}

sample::Sample build_sample(const Scenario& s) {
  sample::Sample smp;
  if (!s.sample_file.empty()) {
    smp = sample::load_sample(s.sample_file);
  } else {
    sample::PackingSpec spec;
    spec.size = s.size;
    spec.r_min = s.r_min;
    spec.r_max = s.r_max;
    spec.compacity = s.compacity;
    spec.seed = s.seed;
    spec.target_links_per_sphere = s.links_per_sphere;
    // SATDEM_SAMPLE_CACHE: a folder of generated samples (docs/SAMPLE_FORMAT.md, "Sample cache")
    smp = sample::cached_generate_sample(spec, sample::sample_cache_dir_from_environment());
  }
  smp.interaction_radius = s.interaction_radius > 0 ? s.interaction_radius
                                                    : sample::find_interaction_radius(smp, s.links_per_sphere);
  return smp;
}

void setup_simulation(Simulation& sim, const Scenario& s, const sample::Sample& smp) {
  const std::size_t n = smp.centers.size();
  auto& P = sim.particles;
  P.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    P.position[i] = smp.centers[i];
    P.initial_position[i] = smp.centers[i];
    P.radius[i] = smp.radii[i];
    double sr = s.saturation;
    if (s.skin_saturation >= 0) {
      const Vec3 x = smp.centers[i];
      double depth = std::numeric_limits<double>::infinity();
      for (int a = 0; a < 3; ++a) depth = std::min({depth, x[a] - smp.box_lo[a], smp.box_hi[a] - x[a]});
      if (depth < s.skin_thickness) sr = s.skin_saturation;
    }
    P.saturation[i] = sr;
  }
  sim.set_density(s.density, s.density_scaling);
  sim.settings.law = s.law;
  sim.settings.params = s.params;
  sim.settings.damping = s.damping;
  sim.settings.skin = s.skin_fraction * s.r_min;
  sim.walls.stiffness_factor = s.wall_stiffness_factor;
  sim.create_links(smp.interaction_radius);
  sim.walls.enabled = true;  // for the time step estimate (walls add stiffness)
  sim.settings.dt = s.safety_factor * sim.critical_time_step();
}

nlohmann::json run_scenario(const Scenario& s, const RunOptions& opt) {
  const auto wall_start = Clock::now();
  const bool files = opt.write_files;
  if (files && opt.checkpoint_every.enabled() && s.source_text.empty())
    throw InputError("--checkpoint-every: checkpoints need a scenario read from a file (its text is stored)");
  if (files) prepare_out_dir(opt.out_dir, opt.force);
  const sample::Sample smp = opt.sample ? *opt.sample : build_sample(s);
  nlohmann::json summary;
  summary["satdem_version"] = SATDEM_VERSION;
  summary["name"] = s.name;
  summary["scenario"] = s.file.string();
  summary["test"] = to_string(s.test.type);
  const sample::SampleStatistics stats = sample::compute_statistics(smp);
  summary["sample"] = sample::to_json(stats);
  for (const char* key : {"spheres", "compacity", "links_per_sphere", "anisotropy"}) summary[key] = summary["sample"][key];
  if (files) sample::save_sample(smp, opt.out_dir / "sample.satdem");

  Simulation sim;
  setup_simulation(sim, s, smp);
  LoopState st;
  st.vtk.dir = opt.out_dir;
  if (s.test.type == TestType::Sample) {
    summary["status"] = "completed";
    nlohmann::json timing;
    timing["wall_time_s"] = std::chrono::duration<double>(Clock::now() - wall_start).count();
    if (files) {
      write_vtk(st.vtk, sim, s.vtk_links);
      io::write_file_atomic(opt.out_dir / "summary.json", summary.dump(2) + "\n");
      io::write_file_atomic(opt.out_dir / "timing.json", timing.dump(2) + "\n");
    }
    summary["timing"] = timing;
    return summary;
  }

  LabTest test(s.test);
  const double critical = sim.critical_time_step();
  test.setup(sim, smp.box_lo, smp.box_hi);
  summary["time_step_s"] = sim.settings.dt;
  summary["critical_time_step_estimate_s"] = critical;
  summary["safety_factor"] = s.safety_factor;
  summary["density_scaling"] = s.density_scaling;
  summary["damping"] = s.damping;
  summary["strain_rate_per_s"] = s.test.strain_rate;
  summary["wave_transit_time_s"] = test.wave_transit_time();
  summary["ramp_time_s"] = test.ramp_time();
  summary["initial_links"] = sim.links.size();
  summary["interaction_radius"] = smp.interaction_radius;
  st.summary = std::move(summary);
  st.history =
      "step,time_s,phase,axial_strain,deviatoric_axial_strain,strain_x,strain_y,strain_z,volumetric_strain,stress_x_MPa,stress_y_MPa,"
      "stress_z_MPa,mean_stress_MPa,deviatoric_stress_MPa,lw_stress_xx_MPa,lw_stress_yy_MPa,lw_stress_zz_MPa,"
      "kinetic_energy_J,unbalanced_force_ratio,intact_links,broken_links,contacts,links_at_cap\n";
  st.checkpoint_every = opt.checkpoint_every;
  // the kinetic energy a sample at rest may show from round-off: E V (1e-15, a strain of 4e-8)
  const double volume = sim.walls.enabled ? sim.walls.volume() : sim.reference_volume;
  st.energy_floor = 1e-15 * sim.settings.params.E * std::abs(volume);
  // the links each sphere starts with: the VTK damage field and the localisation measure
  st.vtk.initial_links = intact_links_per_sphere(sim.links, sim.particles.size());
  if (files) write_vtk(st.vtk, sim, s.vtk_links);
  return run_loop(s, opt, sim, test, st, wall_start, false);
}

const std::vector<std::string>& resumable_keys() {
  static const std::vector<std::string> keys = {"test.max_axial_strain", "test.max_mean_stress_MPa",
                                                "test.stop_fraction_of_peak", "output.history_every",
                                                "output.vtk_every", "output.progress"};
  return keys;
}

nlohmann::json resume_run(const fs::path& dir, const RunOptions& opt, const std::vector<std::string>& changes) {
  const auto wall_start = Clock::now();
  const fs::path file = dir / std::string(kCheckpointFileName);
  for (const auto& c : changes) {
    const std::string key = c.substr(0, c.find('='));
    const auto& allowed = resumable_keys();
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
      throw InputError(fmt::format("--set {}: a resumed run can change only where it stops and what it writes ({}); "
                                   "start a new run to change '{}'",
                                   c, fmt::join(allowed, ", "), key));
  }
  const std::string bytes = io::read_checkpoint_file(file);
  DecodedState d = decode_state(bytes, file.string());
  std::vector<std::string> overrides = d.source.overrides;
  overrides.insert(overrides.end(), changes.begin(), changes.end());
  Scenario s = parse_scenario(d.source.text, d.source.origin, overrides, d.source.dir);
  s.file = d.source.file;
  // The scenario's text is the stored one; a parameter file it names is read again: it must
  // give the parameters the run had.
  if (std::memcmp(&s.params, &d.sim.settings.params, sizeof(model::LinkParams)) != 0 || s.law != d.sim.settings.law)
    throw InputError(fmt::format("{}: the scenario '{}' now gives other link parameters than when the checkpoint "
                                 "was written (was its material.params_file changed?); restore it to resume",
                                 file.string(), d.source.origin));
  if (d.sim.particles.size() != d.st.summary.value("spheres", std::size_t{0}))
    throw InputError(fmt::format("{}: damaged: the state has {} spheres, its summary says {}", file.string(),
                                 d.sim.particles.size(), d.st.summary.value("spheres", std::size_t{0})));
  LabTest test(s.test);
  LabTest::State state = d.test;
  for (const auto& c : changes) {
    d.st.summary["resumed_with"].push_back(c);
    // a new end criterion (a test.* key): a test that had ended is judged again at the next step;
    // output keys leave an ended test ended
    if (c.rfind("test.", 0) == 0) {
      state.finished = false;
      state.end_reason.clear();
    }
  }
  test.set_state(state);
  RunOptions o = opt;
  o.out_dir = dir;
  o.write_files = true;
  d.st.vtk.dir = dir;
  d.st.segments += 1;
  if (opt.checkpoint_every.enabled()) d.st.checkpoint_every = opt.checkpoint_every;
  return run_loop(s, o, d.sim, test, d.st, wall_start, true);
}

std::int64_t validate_checkpoint(std::string_view bytes, const std::string& name) {
  return decode_state(bytes, name).st.steps;
}

}  // namespace satdem
