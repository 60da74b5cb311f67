#include "run/run.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <optional>

#include "core/error.hpp"
#include "domain/local_domain.hpp"
#include "engine/law_table.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"
#include "run/checkpoint_policy.hpp"
#include "run/diagnostics.hpp"
#include "run/guards.hpp"
#include "run/memory_check.hpp"
#include "run/recorders.hpp"
#include "run/run_state.hpp"
#include "run/state_codec.hpp"
#include "run/state_slices.hpp"
#include "run/summary.hpp"
#include "sample/interaction_radius.hpp"
#include "sample/packing_over_ranks.hpp"
#include "sample/sample_cache.hpp"
#include "sample/sample_file.hpp"
#include "sample/sample_file_over_ranks.hpp"
#include "sample/statistics.hpp"

namespace satdem {

namespace fs = std::filesystem;

namespace {

void prepare_out_dir(const fs::path& dir, bool force) {
  if (dir.empty()) throw InputError("--out: an output directory is required");
  if (fs::exists(dir) && !fs::is_directory(dir))
    throw InputError(fmt::format("--out '{}' exists and is not a directory", dir.string()));
  if (!force && (fs::exists(dir / "summary.json") || fs::exists(dir / "history.csv") ||
                 fs::exists(dir / std::string(kCheckpointFileName))))
    throw InputError(fmt::format(
        "--out '{}' already holds a run (summary.json, history.csv or {}); "
        "choose another directory, continue it with 'satdem resume {}', or pass --force "
        "to overwrite it",
        dir.string(), kCheckpointFileName, dir.string()));
  fs::create_directories(dir);
  // the checkpoint of an earlier run there would resume that run, not this one
  remove_checkpoint(dir / std::string(kCheckpointFileName));
}

const char* signal_name(int signal) {
  return signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : "signal";
}

/// CPU time of this process so far, all threads [s].
double process_cpu_seconds() {
  timespec t{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

/// What every rank of a run needs of its sample besides its own spheres: rank 0 builds the
/// sample and sends them (broadcast_figures()).
struct SampleFigures {
  std::size_t spheres = 0;
  Vec3 box_lo = Vec3::Zero(), box_hi = Vec3::Zero();
  double interaction_radius = 1;
  double r_min = 0, r_max = 0;
  double sample_saturation = 0;  ///< the volume-weighted S_r (with the undrained water only)
  nlohmann::json statistics;     ///< summary.json's "sample"
};

SampleFigures sample_figures(const Scenario& s, const sample::Sample& smp,
                             const nlohmann::json& statistics) {
  SampleFigures f;
  f.spheres = smp.centers.size();
  f.box_lo = smp.box_lo;
  f.box_hi = smp.box_hi;
  f.interaction_radius = smp.interaction_radius;
  f.r_min = std::numeric_limits<double>::infinity();
  for (double r : smp.radii) f.r_min = std::min(f.r_min, r), f.r_max = std::max(f.r_max, r);
  // only the undrained water reads it (an evaluation of the saturation field per sphere)
  if (s.water_model == model::WaterModel::Undrained)
    f.sample_saturation = sample_saturation_of(s, smp);
  f.statistics = statistics;
  return f;
}

/// Rank 0's figures on every rank, to the bit (collective).
SampleFigures broadcast_figures(const SampleFigures& f, const parallel::Comm& comm) {
  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(comm.size()));
  if (comm.rank() == 0) {
    const double v[11] = {double(f.spheres), f.box_lo[0], f.box_lo[1],        f.box_lo[2],
                          f.box_hi[0],       f.box_hi[1], f.box_hi[2],        f.interaction_radius,
                          f.r_min,           f.r_max,     f.sample_saturation};
    const std::string text = f.statistics.dump();
    std::vector<std::byte> m(sizeof v + text.size());
    std::memcpy(m.data(), v, sizeof v);
    std::memcpy(m.data() + sizeof v, text.data(), text.size());
    for (std::size_t q = 1; q < out.size(); ++q) out[q] = m;
  }
  const std::vector<std::vector<std::byte>> in = comm.exchange_bytes(out);
  if (comm.rank() == 0) return f;
  double v[11];
  const std::vector<std::byte>& m = in[0];
  if (m.size() < sizeof v) throw std::logic_error("broadcast_figures: a short message");
  std::memcpy(v, m.data(), sizeof v);
  SampleFigures g;
  g.spheres = static_cast<std::size_t>(v[0]);
  g.box_lo = Vec3(v[1], v[2], v[3]);
  g.box_hi = Vec3(v[4], v[5], v[6]);
  g.interaction_radius = v[7];
  g.r_min = v[8];
  g.r_max = v[9];
  g.sample_saturation = v[10];
  g.statistics = nlohmann::json::parse(
      std::string(reinterpret_cast<const char*>(m.data()) + sizeof v, m.size() - sizeof v));
  return g;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

struct Run::Impl {
  Scenario s;
  RunOptions opt;
  bool files = false;
  /// on several ranks every rank writes its piece of the VTK files (rank 0 all other files)
  bool vtk_files = false;
  Simulation sim;
  LabTest test;
  /// A run on several MPI ranks (docs/PARALLEL.md): `sim` is this rank's part (its spheres and
  /// their ghosts), `decomposition` its plan; every rank takes the same steps and computes the
  /// same global measures, rank 0 writes the files.
  parallel::Comm comm = parallel::Comm::world();
  bool decomposed = false;
  Decomposition decomposition;
  RunState st;
  bool resumed = false;
  bool sample_only = false;  ///< a "sample" scenario: no loop
  bool done = false;         ///< the final outputs are written
  nlohmann::json final_summary;
  nlohmann::json final_timing;  ///< timing.json as the end wrote it
  RunClock::time_point wall_start = RunClock::now();
  double sample_seconds = -1;  ///< a fresh run's sample: made, measured and written [s]
  RunClock::time_point loop_start = RunClock::now();
  double loop_start_cpu = process_cpu_seconds();
  std::optional<Guards> guards;
  std::optional<CheckpointPolicy> checkpoints;
  std::optional<HistoryFileRecorder> history_file;
  std::optional<ProgressLine> progress;
  std::int64_t last_row_step = -1;  ///< the step of this segment's last history row
  bool want_row = false;
  Observation obs;
  Simulation::Observer observer;

  explicit Impl(const Scenario& scenario, const RunOptions& o)
      : s(scenario),
        opt(o),
        files(o.write_files && parallel::Comm::world().rank() == 0),
        vtk_files(o.write_files),
        test(s.test),
        decomposed(parallel::Comm::world().size() > 1) {}

  /// This rank's share of the VTK files (the whole run on one rank).
  VtkPieces pieces() const {
    if (!decomposed) return {};
    return {&comm, std::span<const std::size_t>(decomposition.plan.local)};
  }
  void vtk() { write_vtk(st.vtk, sim, s.vtk_links, pieces()); }

  /// The ghost layer of a part: the interaction reach of the largest spheres (a link's longest
  /// span), the Verlet skin and a smallest radius; and the motion margin, one largest radius,
  /// which gives a new plan whenever a sphere has moved half of it.
  struct Layer {
    double cutoff = 0, margin = 0;
  };
  static Layer ghost_layer(double r_min, double r_max, double interaction_radius, double skin) {
    const double reach = interaction_radius * 2 * r_max + skin + r_min;
    return {reach + r_max, r_max};
  }

  /// A resumed decomposed run (collective): each rank holds the spheres it read
  /// (read_state_over_ranks(): its share of the slices with their partners, or rank 0 the whole
  /// state of a checkpoint in one file and the others none) and owns them until the migration
  /// (redistribute()) cuts the positions by recursive bisection and sends each rank its part's
  /// spheres and interactions with their history. The part is the one cut from the whole on
  /// every rank (make_local_domain_of_state()), to the bit, however the spheres were read.
  void scatter_state(double interaction_radius, std::vector<std::size_t> held_global,
                     std::vector<std::uint8_t> held_owned) {
    const Particles& P = sim.particles;
    const std::size_t n = P.size();
    Decomposition d;
    if (held_global.empty()) {  // the whole state (rank 0) or none of it
      held_global.resize(n);
      for (std::size_t k = 0; k < n; ++k) held_global[k] = k;
      held_owned.assign(n, 1);
    }
    if (held_global.size() != n || held_owned.size() != n)
      throw std::logic_error("scatter_state: the held spheres are not the state's");
    double r_min = std::numeric_limits<double>::infinity(), r_max = 0;
    for (std::size_t k = 0; k < n; ++k)
      if (held_owned[k]) r_min = std::min(r_min, P.radius[k]), r_max = std::max(r_max, P.radius[k]);
    const Layer g =
        ghost_layer(comm.min(r_min), comm.max(r_max), interaction_radius, sim.settings.skin);
    d.cutoff = g.cutoff;
    d.margin = g.margin;
    d.plan.local = std::move(held_global);
    d.plan.owned = std::move(held_owned);
    d.plan.send.resize(static_cast<std::size_t>(comm.size()));
    d.plan.receive.resize(static_cast<std::size_t>(comm.size()));
    d.plan_position = P.position;
    sim.set_part({d.plan.owned, &comm, d.plan.local, d.plan.send, d.plan.receive});
    redistribute(d, sim, comm);
    d.replans = 0;  // the first plan of this segment, not a migration
    d.moved_in = 0;
    decomposition = std::move(d);
  }

  /// A fresh decomposed run's part, set up by regions (collective): each rank holds a slice of
  /// the sample (`first`, `centers`, `radii`: rank 0 all of a sample it read or generated whole
  /// and the others none, or every rank its slice of the packing by cells) and sends each sphere
  /// to the ranks of its region and ghost layer (make_local_domain_from_slices()), each rank sets
  /// up its spheres alone (setup_simulation()); no rank builds the whole simulation.
  void set_up_part(std::size_t first, std::span<const Vec3> centers, std::span<const double> radii,
                   const SampleFigures& f) {
    // setup_simulation()'s settings.skin
    const Layer g = ghost_layer(f.r_min, f.r_max, f.interaction_radius, s.skin_fraction * s.r_min);
    std::vector<double> held_radii;
    LocalDomain d =
        make_local_domain_from_slices(first, centers, radii, comm, g.cutoff, g.margin, held_radii);
    sample::Sample part;  // the part's spheres, in plan order, in the whole sample's box
    part.box_lo = f.box_lo;
    part.box_hi = f.box_hi;
    part.interaction_radius = f.interaction_radius;
    part.centers = d.sim.particles.position;
    part.radii = std::move(held_radii);
    const SamplePart sp{d.plan.local, f.sample_saturation};
    setup_simulation(d.sim, s, part, &sp);
    sim = std::move(d.sim);
    decomposition = std::move(static_cast<Decomposition&>(d));
  }

  fs::path checkpoint_file() const { return opt.out_dir / std::string(kCheckpointFileName); }

  /// The pieces the loop calls, once the state is set up (a fresh run or a resumed one).
  void start_loop() {
    observer = [this](const Simulation& sm) {
      st.m = test.measure(sm);
      if (want_row) obs = sm.observe();
    };
    // a checkpoint rebuilds the scenario from its text: one built in code cannot be saved. On
    // several ranks every rank writes its slice of the state, rank 0 the manifest.
    const bool can_save = (decomposed ? opt.write_files : files) && !s.source_text.empty();
    checkpoints.emplace(can_save, checkpoint_file(), [this](std::string&& buffer) {
      return encode_state(s, sim, test, st, std::move(buffer));
    });
    if (decomposed)  // by slices: each rank writes its own
      checkpoints->set_ranks(
          [this](const fs::path& file) {
            save_state_by_slices(file, source_of(s), decomposition, sim, test.state(), st, comm);
          },
          [this](bool due) { return comm.max(due ? 1.0 : 0.0) > 0; });
    // a fresh run's step came from a Lanczos run in this state (setup_simulation()): the guard
    // starts from it (at 3e5 spheres one Lanczos run is 2 s of a single core)
    guards.emplace(
        s, sim, st,
        !resumed && s.step_estimate == "eigenvalue" ? sim.settings.dt / s.safety_factor : 0.0);
    if (files) history_file.emplace(opt.out_dir / "history.csv");
    checkpoints->start(st.checkpoint_every, st.steps, resumed);
    loop_start = RunClock::now();
    loop_start_cpu = process_cpu_seconds();
    progress.emplace(!opt.quiet && s.progress && ::isatty(STDERR_FILENO), loop_start);
  }

  bool loop_done() const { return !(st.steps < s.max_steps && !test.finished()); }

  double loop_seconds() const {
    return std::chrono::duration<double>(RunClock::now() - loop_start).count();
  }

  nlohmann::json timing() const {
    nlohmann::json timing;
    const double loop = loop_seconds();
    timing["wall_time_s"] = std::chrono::duration<double>(RunClock::now() - wall_start).count();
    timing["loop_wall_time_s"] = st.earlier_loop_seconds + loop;
    // the process's CPU time over this segment's loop, all threads: unlike the wall time, it
    // does not count the time other programs held the cores (bench/python_overhead.py)
    timing["loop_cpu_time_s"] = process_cpu_seconds() - loop_start_cpu;
    timing["interaction_steps_per_s"] =
        st.earlier_loop_seconds + loop > 0
            ? double(st.interaction_steps) / (st.earlier_loop_seconds + loop)
            : 0.0;
    timing["segments"] = st.segments;
    // the sample's making (generated or read, measured, written) of a fresh run, rank 0's
    if (sample_seconds >= 0) timing["sample_s"] = sample_seconds;
    // how the run was computed, not what it computed: they depend on the ranks (each rank
    // searches its contacts on its own schedule; an interaction across two ranks is evaluated on
    // both), so they are here and not in summary.json; on several ranks, rank 0's
    timing["interaction_steps"] = st.interaction_steps;
    timing["neighbor_rebuilds"] = sim.neighbor_rebuilds();
    timing["neighbor_searches"] = sim.neighbor_searches();  // of those, searches of the sample
    timing["ranks"] = comm.size();
    // the decomposition's new plans (migrations) after the first: the same on every rank
    timing["replans"] = decomposed ? decomposition.replans : 0;
    timing["checkpoints_written"] = checkpoints ? checkpoints->written() : 0;
    // where the steps of this segment spent their wall time (Simulation::stage_times); "other"
    // is the rest of the loop: measures, history rows, guards, outputs, checkpoints
    const StageTimes& stg = sim.stage_times;
    timing["stages_s"] = {
        {"neighbors", stg.neighbors},
        {"forces", stg.forces},
        {"integrate", stg.integrate},
        {"walls", stg.walls},
        {"other", std::max(0.0, loop - stg.neighbors - stg.forces - stg.integrate - stg.walls)},
        {"steps", stg.steps}};
    timing["guards"] = {{"max_time_step_over_critical_estimate", st.max_time_step_ratio},
                        {"max_kinetic_energy_over_external_work", st.max_kinetic_over_work},
                        {"stability_limit_runs", guards ? guards->stability_limit_runs() : 0}};
    return timing;
  }

  nlohmann::json write_timing() const {
    nlohmann::json t = timing();
    if (files) io::write_file_atomic(opt.out_dir / "timing.json", t.dump(2) + "\n");
    return t;
  }

  void write_summary(const nlohmann::json& summary) const {
    if (files) io::write_file_atomic(opt.out_dir / "summary.json", summary.dump(2) + "\n");
  }

  [[noreturn]] void fail(const Failure& f) {
    std::string saved;
    const bool on_disk = checkpoints->keep_last_good();
    if (on_disk)
      saved = fmt::format("; the last good state (step {}) is saved in {}",
                          checkpoints->last_good_step(), checkpoint_file().string());
    // every rank: the summary's global measures are collective
    nlohmann::json summary =
        end_summary(s, sim, test, st, "failed", "numerical failure: " + f.guard);
    if (files) {
      history_file->flush(st.history);
      flush_projectile_csv();
      nlohmann::json failure = f.detail;
      failure["guard"] = f.guard;
      failure["step"] = sim.step_count;
      failure["message"] = f.what;
      failure["advice"] = f.advice;
      failure["last_good_checkpoint"] =
          on_disk ? nlohmann::json(checkpoint_file().string()) : nlohmann::json();
      failure["last_good_step"] =
          on_disk ? nlohmann::json(checkpoints->last_good_step()) : nlohmann::json();
      summary["failure"] = failure;
      write_summary(summary);
      write_timing();
    }
    progress->finish();
    throw NumericalError(fmt::format("{}. What to do: {}{}", f.what, f.advice, saved));
  }

  [[noreturn]] void interrupt(int signal) {
    progress->finish();
    const bool can_save = checkpoints->can_save();
    checkpoints->save(st.steps);
    nlohmann::json summary = end_summary(s, sim, test, st, "interrupted",
                                         fmt::format("interrupted by {}", signal_name(signal)));
    if (files) {
      history_file->flush(st.history);
      flush_projectile_csv();
      summary["interrupted"] = {
          {"signal", signal_name(signal)},
          {"step", st.steps},
          {"checkpoint", can_save ? nlohmann::json(checkpoint_file().string()) : nlohmann::json()}};
      write_summary(summary);
      write_timing();
    }
    throw RunInterrupted(
        signal, can_save
                    ? fmt::format("interrupted at step {}; resume with: satdem resume {}", st.steps,
                                  opt.out_dir.string())
                    : fmt::format("interrupted at step {} (no checkpoint: the scenario was not "
                                  "read from a file)",
                                  st.steps));
  }

  /// One history row: the wall measures and the observation of one state, labelled with its
  /// step and time; the elastic fit's per-row arrays follow the rows.
  void append_row(const Measures& m, const Observation& o, std::int64_t step, double time) {
    const int ax = s.test.axis;
    HistoryRow row;
    row.step = step;
    row.time = time;
    row.phase = &test.phase();
    row.m = &m;
    row.o = &o;
    st.history.append(row);
    st.h_strain.push_back(m.axial_strain);
    st.h_stress.push_back(m.stress[ax]);
    st.h_lat.push_back(0.5 * (m.strain[(ax + 1) % 3] + m.strain[(ax + 2) % 3]));
    st.h_unbalanced.push_back(o.unbalanced_force);
    last_row_step = step;
    if ((files || decomposed) && sim.settings.water_model != model::WaterModel::Printed)
      append_pore_row(m, step);  // collective on several ranks
    if (sim.projectile.enabled) append_projectile_row(o, step, time);
  }

  /// projectile.csv (the impact test): the projectile's motion, its contact force and the
  /// energies at each history row.
  RunClock::time_point last_projectile_flush = RunClock::now();
  void append_projectile_row(const Observation& o, std::int64_t step, double time) {
    std::string& csv = st.projectile_csv;
    if (csv.empty())
      csv =
          "step,time_s,tip_x_m,tip_y_m,tip_z_m,velocity_x_m_s,velocity_y_m_s,velocity_z_m_s,"
          "speed_m_s,force_x_N,force_y_N,force_z_N,touching_spheres,depth_m,"
          "projectile_kinetic_J,spheres_kinetic_J,contact_elastic_J,contact_friction_J,"
          "stored_J,dissipated_damage_J,dissipated_compaction_J,dissipated_slip_J,"
          "energy_balance_error,broken_links\n";
    const Projectile& p = sim.projectile;
    const ImpactEnergies e = impact_energies(sim, test, o.kinetic_energy);
    csv += fmt::format(
        "{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.6g},{:.6g},{:.6g},{},"
        "{:.9g},{:.9g},{:.9g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.4g},{}\n",
        step, time, p.tip[0], p.tip[1], p.tip[2], p.velocity[0], p.velocity[1], p.velocity[2],
        p.velocity.norm(), p.force[0], p.force[1], p.force[2], p.touching,
        test.impact().face_z - p.tip[2], p.kinetic_energy(), o.kinetic_energy, p.contact_energy,
        p.friction_dissipated, e.stored, sim.dissipation.damage, sim.dissipation.compaction,
        sim.dissipation.slip, e.balance_error, o.broken_links);
  }
  void flush_projectile_csv() const {
    if (files && sim.projectile.enabled)
      io::write_file_atomic(opt.out_dir / "projectile.csv", st.projectile_csv);
    if (files && !st.pore_csv.empty())
      io::write_file_atomic(opt.out_dir / "pore_pressure.csv", st.pore_csv);
  }

  /// pore_pressure.csv (material.water_model = "pore_pressure" or "undrained"): the spheres'
  /// pore pressure at each history row, kept in the run's state (a checkpoint carries it) and
  /// written atomically with the history. Collective on several ranks (global sums over the
  /// owned spheres, the same bits on any number of ranks); rank 0 keeps the rows.
  void append_pore_row(const Measures& m, std::int64_t step) {
    // the undrained water's one pressure is the row's own measure (the spheres' copy is that of
    // the last control, one step older at the final row)
    const bool undrained = sim.settings.water_model == model::WaterModel::Undrained;
    const auto& u = sim.pore_pressure();
    ExactSum sum, w, wet, count;
    double top = 0;
    std::size_t where = 0;  // the first sphere (global index) of the largest pressure
    for (std::size_t i = 0; i < u.size(); ++i) {
      if (!sim.owns(i)) continue;
      const double ui = undrained ? m.pore_pressure : u[i];
      const double v = sim.particles.mass[i];  // mass-weighted: proportional to the volume
      sum.add(v * ui);
      w.add(v);
      count.add(1.0);
      const std::size_t g = sim.global_index(i);
      if (ui > top || (ui == top && top > 0 && g < where)) where = g, top = ui;
      wet.add(ui > 0 ? 1.0 : 0.0);
    }
    const auto totals = sim.global_values<4>({sum, w, wet, count});
    if (decomposed) {
      const double best = comm.max(top);
      // the smallest global index among the spheres at the largest pressure (none: sphere 0, as
      // on one rank); collective on every rank, cast only where it names a sphere
      const double first =
          -comm.max(best == top && best > 0 ? -static_cast<double>(where) : -1e300);
      where = best > 0 ? static_cast<std::size_t>(first) : 0;
      top = best;
    }
    // how far the sphere of the largest pressure is from the nearest wall, in its radii (its
    // owner measures it)
    double depth = 0;
    if (totals[3] > 0 && sim.walls.enabled) {
      double mine = 0;
      for (std::size_t i = 0; i < u.size(); ++i) {
        if (!sim.owns(i) || sim.global_index(i) != where) continue;
        const Vec3& x = sim.particles.position[i];
        double d = std::numeric_limits<double>::infinity();
        for (int a = 0; a < 3; ++a)
          d = std::min({d, x[a] - sim.walls.at(a, 0).position, sim.walls.at(a, 1).position - x[a]});
        mine = d / sim.particles.radius[i];
      }
      ExactSum d;
      d.add(mine);
      depth = decomposed ? sim.global_values<1>({d})[0] : mine;
    }
    if (!files) return;
    if (st.pore_csv.empty())
      st.pore_csv =
          "step,axial_strain_compression,volumetric_strain_compression,mean_pore_pressure_MPa,"
          "max_pore_pressure_MPa,wet_sphere_fraction,deviatoric_stress_MPa,mean_stress_MPa,"
          "max_pressure_sphere,its_wall_distance_in_radii\n";
    st.pore_csv += fmt::format("{},{:.6g},{:.6g},{:.6g},{:.6g},{:.4f},{:.6g},{:.6g},{},{:.3g}\n",
                               step, m.axial_strain, m.volumetric_strain,
                               totals[1] > 0 ? 1e-6 * totals[0] / totals[1] : 0.0, 1e-6 * top,
                               totals[3] > 0 ? totals[2] / totals[3] : 0.0,
                               1e-6 * m.deviatoric_stress, 1e-6 * m.mean_stress, where, depth);
  }

  /// One step of the loop and everything after it.
  void step_once() {
    const std::int64_t steps_before = st.steps;
    want_row = sim.step_count % s.history_every == 0;
    st.interaction_steps += sim.links.size() + sim.contacts.size();
    sim.step(&observer);
    ++st.steps;
    if (opt.after_step) opt.after_step(sim, st.steps);
    guards->add_work(sim, st);
    std::optional<Failure> failure = guards->check(sim, st);
    if (decomposed) {
      // a guard that stopped the run on any rank stops every rank at this step, with the failure
      // of the lowest rank that found one (its message, advice and details, the spheres by their
      // number in the run): rank 0 prints it and writes it into summary.json (one reduction per
      // step when nothing failed, as the flag it replaces)
      if (failure) failure->detail["rank"] = comm.rank();
      const std::string first =
          comm.first_message(failure ? nlohmann::json{{"guard", failure->guard},
                                                      {"what", failure->what},
                                                      {"advice", failure->advice},
                                                      {"detail", failure->detail}}
                                           .dump()
                                     : std::string());
      if (!first.empty()) {
        const nlohmann::json j = nlohmann::json::parse(first);
        failure = Failure{j.at("guard").get<std::string>(), j.at("what").get<std::string>(),
                          j.at("advice").get<std::string>(), j.at("detail")};
      }
    }
    if (failure) fail(*failure);
    test.control(sim, st.m);
    if (decomposed) {
      exchange_ghosts(decomposition, sim, comm);
      redistribute_if_moved(decomposition, sim, comm);
    }
    const Measures& m = st.m;
    const int ax = s.test.axis;
    if (m.deviatoric_stress > st.peak_q)
      st.peak_q = m.deviatoric_stress, st.strain_at_peak_q = m.deviatoric_axial_strain;
    if (m.stress[ax] > st.peak_axial)
      st.peak_axial = m.stress[ax], st.strain_at_peak_axial = m.axial_strain;
    st.max_mean = std::max(st.max_mean, m.mean_stress);
    if (want_row) {
      if (test.phase() != "hydrostatic" || s.test.type == TestType::Hydrostatic)
        st.max_unbalanced = std::max(
            st.max_unbalanced, double(steps_before) > std::max(10.0 * double(s.history_every),
                                                               test.ramp_time() / sim.settings.dt)
                                   ? obs.unbalanced_force
                                   : 0.0);
      append_row(m, obs, sim.step_count - 1, sim.time - sim.settings.dt);
      warn_if_not_quasi_static(s, sim, test, st);
    }
    // recorders
    if (vtk_files && s.vtk_every > 0 && sim.step_count % s.vtk_every == 0) vtk();
    const auto now = RunClock::now();
    if (files) history_file->maybe_flush(st.history, now);
    // projectile.csv and pore_pressure.csv on the history file's cadence (a killed run keeps
    // what it had)
    if (files && (sim.projectile.enabled || !st.pore_csv.empty()) &&
        now - last_projectile_flush > std::chrono::seconds(30)) {
      flush_projectile_csv();
      last_projectile_flush = now;
    }
    progress->update(s, sim, test, m, steps_before, now);
    checkpoints->after_step(st.checkpoint_every, st.steps, now);
    int signal = opt.stop_signal != nullptr ? *opt.stop_signal : 0;
    if (decomposed) signal = static_cast<int>(comm.max(signal));  // every rank stops together
    if (signal != 0) interrupt(signal);
  }

  /// The end of the run: the final row, the last VTK files, history.csv and summary.json.
  void finish() {
    progress->finish();
    // The last row is the final state, whatever history_every (a bound such as the campaign's
    // volumetric strain at 650 MPa must not depend on where the rows fall): wall measures and
    // observation after the last step. Its forces are those of the last evaluation, its
    // positions one step later, a difference of O(v dt) that the in-loop rows do not have.
    // summary.json's final values are those of this row.
    if (sim.step_count != last_row_step) {
      st.m = test.measure(sim);
      append_row(st.m, sim.observe(), sim.step_count, sim.time);
    }
    const std::string status = test.finished() ? "completed" : "max_steps reached";
    if (vtk_files) vtk();
    if (files) {
      history_file->flush(st.history);
      flush_projectile_csv();
    }
    final_summary = end_summary(s, sim, test, st, status,
                                test.finished() ? test.end_reason() : "time.max_steps reached");
    write_summary(final_summary);
    // Timings vary from run to run: they live apart, so summary.json is byte-identical for the
    // same input, seed and thread count.
    final_timing = write_timing();
    done = true;
  }
};

// ---------------------------------------------------------------------------------------------

sample::PackingSpec packing_spec(const Scenario& s) {
  sample::PackingSpec spec;
  spec.size = s.size;
  spec.r_min = s.r_min;
  spec.r_max = s.r_max;
  spec.compacity = s.compacity;
  spec.seed = s.seed;
  spec.target_links_per_sphere = s.links_per_sphere;
  return spec;
}

namespace {
/// The impact test's cylindrical target: the spheres whose centre lies within the cylinder
/// inscribed in the box, axis z (the packing's order kept).
void keep_inscribed_cylinder(sample::Sample& smp) {
  std::size_t kept = 0;
  for (std::size_t i = 0; i < smp.centers.size(); ++i) {
    if (!sample::in_inscribed_cylinder(smp.centers[i], smp.box_lo, smp.box_hi)) continue;
    smp.centers[kept] = smp.centers[i];
    smp.radii[kept] = smp.radii[i];
    ++kept;
  }
  smp.centers.resize(kept);
  smp.radii.resize(kept);
}
}  // namespace

sample::CellPackingOptions cell_packing_options(const Scenario& s) {
  sample::CellPackingOptions o;
  o.cylinder = s.test.type == TestType::Impact && s.test.impact.cylinder;
  o.interaction_radius = s.interaction_radius;
  return o;
}

sample::Sample build_sample(const Scenario& s, const fs::path& cache_dir) {
  if (s.sample_file.empty() && s.generator == "cells")
    return sample::whole_sample_of(sample::generate_by_cells(packing_spec(s),
                                                             cell_packing_options(s),
                                                             parallel::Comm::single())
                                       .slice);
  sample::Sample smp;
  if (!s.sample_file.empty()) {
    smp = sample::load_sample(s.sample_file);
  } else {
    // a folder of generated samples (docs/SAMPLE_FORMAT.md, "Sample cache"), from the front end
    smp = sample::cached_generate_sample(packing_spec(s), cache_dir);
  }
  if (s.test.type == TestType::Impact && s.test.impact.cylinder) keep_inscribed_cylinder(smp);
  smp.interaction_radius = s.interaction_radius > 0
                               ? s.interaction_radius
                               : sample::find_interaction_radius(smp, s.links_per_sphere);
  return smp;
}

namespace {
/// material.tensile_dif as the engine takes it: what a fresh run sets up and a resumed one
/// restores (a checkpoint holds the scenario, not this).
model::TensileRateEffect tensile_rate_of(const Scenario& s) {
  return s.tensile_dif == "malvar_ross" ? model::malvar_ross(s.dif_compressive_strength_MPa)
                                        : model::TensileRateEffect{};
}
}  // namespace

namespace {
/// The volume-weighted mean S_r of the spheres the ranks of `comm` hold together (each rank
/// `centers` and `radii`, sphere k being sphere first + k of the sample), as exact sums: the
/// same bits on any number of ranks.
double mean_saturation(const Scenario& s, std::span<const Vec3> centers,
                       std::span<const double> radii, std::size_t first, const Vec3& box_lo,
                       const Vec3& box_hi, const parallel::Comm& comm) {
  const sample::SaturationField field = saturation_field_of(s);
  std::array<ExactSum, 2> sums;  // sum r^3 S_r, sum r^3
  for (std::size_t k = 0; k < centers.size(); ++k) {
    const double r = radii[k];
    sums[0].add(r * r * r *
                sample::sphere_saturation(field, centers[k], box_lo, box_hi, first + k));
    sums[1].add(r * r * r);
  }
  comm.sum(std::span<ExactSum>(sums));
  const double v = sums[1].value();
  return v > 0 ? sums[0].value() / v : 0.0;
}
}  // namespace

double sample_saturation_of(const Scenario& s, const sample::Sample& smp) {
  // the volume-weighted mean of the spheres' S_r (uniform in the campaign)
  return mean_saturation(s, smp.centers, smp.radii, 0, smp.box_lo, smp.box_hi,
                         parallel::Comm::single());
}

double sample_saturation_over_slices(const Scenario& s, const sample::SampleSlice& slice,
                                     const parallel::Comm& comm) {
  return mean_saturation(s, slice.centers, slice.radii, slice.first, slice.box_lo, slice.box_hi,
                         comm);
}

void setup_simulation(Simulation& sim, const Scenario& s, const sample::Sample& smp,
                      const SamplePart* part) {
  // smp's entry k is sphere k of the run, or with `part` sphere part->index[k] (a part may hold
  // no sphere: more ranks than spheres)
  const std::size_t n = smp.centers.size();
  if (part && part->index.size() != n)
    throw std::invalid_argument("setup_simulation: a part's spheres and indices differ in count");
  auto& P = sim.particles;
  P.resize(n);
  const sample::SaturationField field = saturation_field_of(s);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = part ? part->index[k] : k;
    P.position[k] = smp.centers[k];
    P.initial_position[k] = smp.centers[k];
    P.radius[k] = smp.radii[k];
    P.saturation[k] = sample::sphere_saturation(field, smp.centers[k], smp.box_lo, smp.box_hi, i);
  }
  sim.set_density(s.density, s.density_scaling);
  sim.settings.law = s.law;
  sim.settings.params = s.params;
  sim.settings.damping = s.damping;
  sim.settings.skin = s.skin_fraction * s.r_min;
  sim.walls.stiffness_factor = s.wall_stiffness_factor;
  sim.create_links(smp.interaction_radius);
  if (part) {
    // a link between two ghosts moves no owned sphere: not kept (the ghosts' own forces are
    // overwritten at each exchange anyway); the others keep their order
    std::vector<std::uint8_t> keep(sim.links.size());
    for (std::size_t k = 0; k < keep.size(); ++k) {
      const auto [a, b] = sim.links.pair[k];
      keep[k] = sim.owns(static_cast<std::size_t>(a)) || sim.owns(static_cast<std::size_t>(b));
    }
    sim.links.compact(keep);
  }
  // the links each sphere starts with (the VTK damage field, the localisation): a ghost takes
  // its owner's, its rank holding only some of its links
  P.initial_links = intact_links_per_sphere(sim.links, n);
  if (part)
    sim.exchange_ghost_values(
        1, [&](std::size_t k, double* out) { out[0] = P.initial_links[k]; },
        [&](std::size_t k, const double* in) { P.initial_links[k] = in[0]; });
  sim.settings.water_model = s.water_model;
  sim.settings.pore = s.pore;
  sim.settings.tensile_rate = tensile_rate_of(s);
  if (s.water_model == model::WaterModel::PorePressure) {
    // rho_l = sum(A D0) / V over the links at the start, V the box of the sample: each link once
    // (by the owner of its first sphere), an exact sum over the ranks
    ExactSum sum;
    for (std::size_t k = 0; k < sim.links.size(); ++k)
      if (sim.owns(static_cast<std::size_t>(sim.links.pair[k][0])))
        sum.add(sim.links.geometry[k].area * sim.links.geometry[k].d0);
    const double total = sim.global_values<1>({sum})[0];
    const Vec3 edge = smp.box_hi - smp.box_lo;
    const double volume = edge[0] * edge[1] * edge[2];
    sim.settings.link_density = volume > 0 ? total / volume : 0.0;
  }
  if (s.water_model == model::WaterModel::Undrained) {
    // the sample's S_r, over every sphere of the sample (rank 0's, for a part)
    sim.settings.sample_saturation = part ? part->sample_saturation : sample_saturation_of(s, smp);
    sim.set_uniform_pore_pressure(0.0);
  }
  // the impact test's projectile: its contacts stiffen the spheres it may meet (the time step);
  // its place and velocity are set by the test (test_types/impact.cpp)
  const bool impact = s.test.type == TestType::Impact;
  if (impact) {
    sim.projectile.enabled = true;
    sim.projectile.shape = s.test.impact.shape;
    sim.projectile.law = s.test.impact.contact;
    sim.projectile.mass = s.test.impact.mass;
    sim.settings.track_energy = true;   // the energy balance (summary.json, projectile.csv)
    sim.settings.adaptive_skin = true;  // fragments in flight: a half-skin per sphere
  }
  sim.walls.enabled = !impact;  // for the time step estimate (walls add stiffness)
  // both estimates over every rank (collective on a part)
  sim.settings.dt = s.safety_factor * (s.step_estimate == "eigenvalue"
                                           ? sim.stability_limit().dt
                                           : sim.global_minimum(sim.critical_time_step()));
}

const std::vector<std::string>& resumable_keys() {
  static const std::vector<std::string> keys = {
      "test.max_axial_strain", "test.max_mean_stress_MPa", "test.stop_fraction_of_peak",
      "output.history_every",  "output.vtk_every",         "output.progress"};
  return keys;
}

Run::Run(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Run::Run(Run&&) noexcept = default;
Run& Run::operator=(Run&&) noexcept = default;
Run::~Run() = default;

Run::Run(const Scenario& scenario, const RunOptions& opt)
    : impl_(std::make_unique<Impl>(scenario, opt)) {
  Impl& r = *impl_;
  const Scenario& s = r.s;
  const bool files = r.files;
  if (opt.write_files && opt.checkpoint_every.enabled() &&
      s.water_model == model::WaterModel::Undrained)
    throw InputError(
        "--checkpoint-every: material.water_model = \"undrained\" runs cannot be resumed yet (a "
        "diagnostic water: its sample-level state is not in the checkpoint); run it without "
        "checkpoints");
  if (opt.write_files && opt.checkpoint_every.enabled() && s.source_text.empty())
    throw InputError(
        "--checkpoint-every: checkpoints need a scenario read from a file (its text is stored)");
  if (r.decomposed && opt.write_files) {
    // rank 0 prepares the folder the ranks write into; its refusal stops every rank
    std::string refused;
    if (r.comm.rank() == 0) try {
        prepare_out_dir(opt.out_dir, opt.force);
      } catch (const InputError& e) {
        refused = e.what();
      }
    if (r.comm.max(refused.empty() ? 0.0 : 1.0) > 0)
      throw InputError(refused.empty() ? std::string("--out: refused on rank 0") : refused);
  } else if (files) {
    prepare_out_dir(opt.out_dir, opt.force);
  }
  // The packing by cells (sample.generator = "cells") and a sample file (sample.file) are held in
  // slices, no rank holding the whole sample: made or read, measured and written by every rank
  // together, on one rank as on several, the same numbers on any number of them.
  const bool by_cells = !opt.sample && s.sample_file.empty() && s.generator == "cells";
  const bool by_slices = by_cells || (!opt.sample && !s.sample_file.empty());
  // the memory of this machine for the simulation about to be built (on every rank, agreed):
  // before a generated sample is made (its expected size: rank 0 generates it whole, or every rank
  // its share by cells), and once the sample is there
  const auto check_memory = [&](double spheres, double links_per_sphere) {
    std::string shortfall;
    if (std::getenv("SATDEM_NO_MEMORY_CHECK") == nullptr) {
      const int on_node = r.decomposed ? r.comm.ranks_on_this_node() : 1;
      // a checkpoint (--checkpoint-every, or the one a signal writes): each rank encodes its slice
      const bool checkpoints = opt.write_files && !s.source_text.empty();
      // a sample-only run of a whole sample is set up whole on each rank (rank 0 writes it)
      const bool whole_on_each = s.test.type == TestType::Sample && !by_slices;
      const int ranks = whole_on_each ? 1 : r.comm.size();
      if (auto why =
              memory_shortfall(spheres, links_per_sphere, ranks, on_node, available_memory_bytes(),
                               checkpoints, r.comm.rank() == 0, by_slices))
        shortfall = *why;
    }
    const bool refused =
        r.decomposed ? r.comm.max(shortfall.empty() ? 0.0 : 1.0) > 0 : !shortfall.empty();
    if (refused)
      throw InputError(
          fmt::format("{}: {} (SATDEM_NO_MEMORY_CHECK=1 runs it anyway)", s.file.string(),
                      shortfall.empty() ? "another rank's machine has too little memory for the run"
                                        : shortfall));
  };
  if (!opt.sample) check_memory(expected_spheres(s), s.links_per_sphere);
  // On several ranks each rank sets up its own region's part (but a sample-only run of a sample
  // rank 0 holds whole: it is set up whole on each rank, and rank 0 writes it). Rank 0 alone
  // builds a whole sample (the "whole" generator, or one handed in) and measures it: the others
  // get its figures here and their spheres from it when the parts are set up (set_up_part()).
  const bool by_region = r.decomposed && (s.test.type != TestType::Sample || by_slices);
  const bool builds_sample = !by_slices && (!by_region || r.comm.rank() == 0);
  nlohmann::json summary;
  summary["satdem_version"] = SATDEM_VERSION;
  summary["name"] = s.name;
  summary["scenario"] = s.file.string();
  summary["test"] = to_string(s.test.type);
  const auto sample_start = RunClock::now();
  sample::Sample smp;
  sample::SampleSlice slice;  // by slices: this rank's
  SampleFigures figures;
  std::string refused;
  if (by_slices) {
    // collective; a refusal (a jammed packing, a defect of the file, an unreachable I_r) is the
    // same on every rank. A file's I_r is found again for sample.links_per_sphere (as
    // build_sample() does) unless sample.interaction_radius sets it.
    sample::CellPacking packing =
        by_cells ? sample::generate_by_cells(packing_spec(s), cell_packing_options(s), r.comm)
                 : sample::measure_slices(sample::read_sample_over_ranks(s.sample_file, r.comm),
                                          cell_packing_options(s), s.links_per_sphere, r.comm);
    summary["sample"] = sample::to_json(packing.statistics);
    if (opt.write_files) {
      try {
        sample::save_sample_over_ranks(packing.slice, opt.out_dir / "sample.satdem", r.comm);
      } catch (const std::invalid_argument& e) {
        throw InputError(fmt::format("{}: {}", s.file.string(), e.what()));
      }
    }
    slice = std::move(packing.slice);
    figures.spheres = slice.total;
    figures.box_lo = slice.box_lo;
    figures.box_hi = slice.box_hi;
    figures.interaction_radius = slice.interaction_radius;
    figures.r_min = packing.statistics.r_min;
    figures.r_max = packing.statistics.r_max;
    if (s.water_model == model::WaterModel::Undrained)
      figures.sample_saturation = sample_saturation_over_slices(s, slice, r.comm);
    figures.statistics = summary["sample"];
    if (!by_region) smp = sample::whole_sample_of(std::move(slice));
  } else if (builds_sample) {
    try {
      smp = opt.sample ? *opt.sample : build_sample(s, opt.sample_cache_dir);
      const sample::SampleStatistics stats = sample::compute_statistics(smp);
      summary["sample"] = sample::to_json(stats);
      if (files) sample::save_sample(smp, opt.out_dir / "sample.satdem");
      figures = sample_figures(s, smp, summary["sample"]);
    } catch (const InputError& e) {
      if (!by_region) throw;
      refused = e.what();  // every rank stops with it
    }
  }
  if (by_region && !by_slices) {
    if (r.comm.max(refused.empty() ? 0.0 : 1.0) > 0)
      throw InputError(refused.empty() ? s.file.string() + ": rank 0 could not build the sample"
                                       : refused);
    figures = broadcast_figures(figures, r.comm);
    summary["sample"] = figures.statistics;
  }
  r.sample_seconds = std::chrono::duration<double>(RunClock::now() - sample_start).count();
  for (const char* key : {"spheres", "compacity", "links_per_sphere", "anisotropy"})
    summary[key] = summary["sample"][key];
  check_memory(double(figures.spheres), summary.value("links_per_sphere", 12.0));

  Simulation& sim = r.sim;
  if (by_region && by_slices) {
    r.set_up_part(slice.first, slice.centers, slice.radii, figures);
    slice = {};
  } else if (by_region) {
    r.set_up_part(0, smp.centers, smp.radii, figures);
  } else if (by_slices) {
    // one rank: the whole sample as a part of itself, for the S_r summed as over the ranks
    std::vector<std::size_t> index(smp.centers.size());
    for (std::size_t i = 0; i < index.size(); ++i) index[i] = i;
    const SamplePart whole{index, figures.sample_saturation};
    setup_simulation(sim, s, smp, &whole);
  } else {
    setup_simulation(sim, s, smp);
  }
  RunState& st = r.st;
  st.vtk.dir = opt.out_dir;
  if (s.test.type == TestType::Sample) {
    summary["status"] = "completed";
    nlohmann::json timing;
    timing["wall_time_s"] = std::chrono::duration<double>(RunClock::now() - r.wall_start).count();
    timing["sample_s"] = r.sample_seconds;
    // a part on each rank (the packing by cells) writes its piece
    if (by_region ? opt.write_files : files) write_vtk(st.vtk, sim, s.vtk_links, r.pieces());
    if (files) {
      io::write_file_atomic(opt.out_dir / "summary.json", summary.dump(2) + "\n");
      io::write_file_atomic(opt.out_dir / "timing.json", timing.dump(2) + "\n");
    }
    r.final_summary = std::move(summary);
    r.final_timing = std::move(timing);
    r.sample_only = true;
    r.done = true;
    return;
  }

  LabTest& test = r.test;
  const double critical = sim.global_minimum(sim.critical_time_step());
  // each link once, by the owner of its first sphere
  std::int64_t owned_links = 0;
  for (const auto& pr : sim.links.pair) owned_links += sim.owns(static_cast<std::size_t>(pr[0]));
  const auto initial_links = static_cast<std::size_t>(sim.global_count(owned_links));
  test.setup(sim, figures.box_lo, figures.box_hi);
  summary["time_step_s"] = sim.settings.dt;
  summary["critical_time_step_estimate_s"] = critical;
  summary["step_estimate"] = s.step_estimate;
  // the Lanczos limit the step was set from (setup_simulation)
  if (s.step_estimate == "eigenvalue")
    summary["stability_limit_s"] = sim.settings.dt / s.safety_factor;
  summary["safety_factor"] = s.safety_factor;
  summary["density_scaling"] = s.density_scaling;
  summary["damping"] = s.damping;
  if (s.water_model == model::WaterModel::PorePressure)
    summary["pore_water"] = {
        {"water_model", "pore_pressure"},
        {"water_pairs",
         s.pore.pairs == model::PorePairs::Initial
             ? "initial"
             : (s.pore.pairs == model::PorePairs::Deformation ? "deformation" : "intact")},
        {"water_closure", s.pore.closure},
        {"water_lambda_gate", s.pore.lambda_on_compaction ? "compaction" : "pressure"},
        {"water_smoothing", s.pore.smoothing},
        {"water_design_pressure_MPa", 1e-6 * s.pore.design_pressure},
        {"link_volume_density", sim.settings.link_density}};
  if (s.water_model == model::WaterModel::Undrained)
    summary["pore_water"] = {{"water_model", "undrained"},
                             {"undrained_closure", s.pore.sample_closure},
                             {"sample_saturation", sim.settings.sample_saturation},
                             {"water_design_pressure_MPa", 1e-6 * s.pore.design_pressure}};
  if (s.water_model != model::WaterModel::Printed && s.pore.air_first > 0)
    summary["pore_water"]["water_air_first"] = s.pore.air_first;
  if (s.saturation_patches != "none") summary["saturation_patches"] = s.saturation_patches;
  if (s.test.type == TestType::Impact) {
    const ImpactSpec& im = s.test.impact;
    const double volume = model::projectile_volume(im.shape);
    summary["projectile"] = {
        {"shape", model::to_string(im.shape.nose)},
        {"mass_kg", im.mass},
        {"diameter_m", im.shape.diameter},
        {"length_m", im.shape.length},
        {"crh", im.shape.nose == model::ProjectileNose::Ogive ? nlohmann::json(im.shape.crh)
                                                              : nlohmann::json()},
        {"nose_length_m", model::nose_length(im.shape)},
        {"volume_m3", volume},
        {"mean_density_kg_m3", im.mass / volume},
        {"steel_modulus_GPa", 1e-9 * im.contact.steel_modulus},
        {"friction", im.contact.friction},
        {"initial_tip_m", {sim.projectile.tip[0], sim.projectile.tip[1], sim.projectile.tip[2]}},
        {"initial_velocity_m_s", {im.velocity[0], im.velocity[1], im.velocity[2]}}};
    summary["target"] = {{"shape", im.cylinder ? "cylinder" : "slab"},
                         {"clamped_rim_m", im.clamped_rim},
                         {"duration_s", im.duration}};
  } else {
    summary["strain_rate_per_s"] = s.test.strain_rate;
  }
  summary["wave_transit_time_s"] = test.wave_transit_time();
  summary["ramp_time_s"] = test.ramp_time();
  summary["initial_links"] = initial_links;
  summary["interaction_radius"] = figures.interaction_radius;
  st.summary = std::move(summary);
  st.checkpoint_every = opt.checkpoint_every;
  // the kinetic energy a sample at rest may show from round-off: E V (1e-15, a strain of 4e-8)
  const double volume = sim.walls.enabled ? sim.walls.volume() : sim.reference_volume;
  st.energy_floor = 1e-15 * sim.settings.params.E * std::abs(volume);
  if (r.vtk_files) r.vtk();
  r.start_loop();
}

Run Run::resume(const fs::path& checkpoint, const RunOptions& opt,
                const std::vector<std::string>& changes) {
  const auto wall_start = RunClock::now();
  const fs::path file =
      fs::is_directory(checkpoint) ? checkpoint / std::string(kCheckpointFileName) : checkpoint;
  for (const auto& c : changes) {
    const std::string key = c.substr(0, c.find('='));
    const auto& allowed = resumable_keys();
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
      throw InputError(fmt::format(
          "--set {}: a resumed run can change only where it stops and what it writes ({}); "
          "start a new run to change '{}'",
          c, fmt::join(allowed, ", "), key));
  }
  const parallel::Comm world = parallel::Comm::world();
  {  // the memory to read it, agreed over the ranks (a missing file is the reader's to refuse):
     // rank 0's file size, and every collective made by every rank
    CheckpointBytes b = checkpoint_bytes(file);  // the file and its slices: rank 0's figures
    double size = b.file;
    SliceBytes& slices = b.slices;
    if (world.size() > 1) {
      std::array<double, 4> v{size, slices.total, slices.largest, double(slices.count)};
      if (world.rank() != 0) v.fill(0);
      world.max(v);
      size = v[0], slices.total = v[1], slices.largest = v[2];
      slices.count = static_cast<std::size_t>(v[3]);
    }
    const int on_node = world.size() > 1 ? world.ranks_on_this_node() : 1;
    std::string shortfall;
    if (size > 0 && std::getenv("SATDEM_NO_MEMORY_CHECK") == nullptr)
      if (auto why = resume_memory_shortfall(size, world.size(), on_node, available_memory_bytes(),
                                             world.rank() == 0, slices))
        shortfall = *why;
    const bool refused =
        world.size() > 1 ? world.max(shortfall.empty() ? 0.0 : 1.0) > 0 : !shortfall.empty();
    if (refused)
      throw InputError(fmt::format(
          "{}: {} (SATDEM_NO_MEMORY_CHECK=1 resumes it anyway)", file.string(),
          shortfall.empty() ? "another rank's machine has too little memory to resume it"
                            : shortfall));
  }
  DecodedState d = world.size() > 1 ? read_state_over_ranks(file, world) : read_state(file);
  std::vector<std::string> overrides = d.source.overrides;
  overrides.insert(overrides.end(), changes.begin(), changes.end());
  Scenario s = parse_scenario(d.source.text, d.source.origin, overrides, d.source.dir);
  s.file = d.source.file;
  if (s.water_model == model::WaterModel::Undrained)
    throw InputError(fmt::format(
        "{}: material.water_model = \"undrained\" runs cannot be resumed yet (its checkpoint "
        "does not carry the sample's water); start the run again",
        file.string()));
  if ((s.law == "saturated" && s.water_model == model::WaterModel::PorePressure) != d.pore_water)
    throw InputError(fmt::format(
        "{}: the run was written with material.water_model = \"{}\" and is resumed with \"{}\"; "
        "the pore water cannot change in the middle of a run",
        file.string(), d.pore_water ? "pore_pressure" : "printed",
        s.water_model == model::WaterModel::PorePressure ? "pore_pressure" : "printed"));
  // the pore water's settings are the scenario's (a checkpoint stores its pairs and rho_l)
  d.sim.settings.water_model = s.water_model;
  d.sim.settings.pore = s.pore;
  // The scenario's text is the stored one; a parameter file it names is read again: it must
  // give the parameters the run had.
  if (std::memcmp(&s.params, &d.sim.settings.params, sizeof(model::LinkParams)) != 0 ||
      s.law != d.sim.settings.law)
    throw InputError(fmt::format(
        "{}: the scenario '{}' now gives other link parameters than when the checkpoint "
        "was written (was its material.params_file changed?); restore it to resume",
        file.string(), d.source.origin));
  d.sim.settings.tensile_rate = tensile_rate_of(s);
  if ((s.test.type == TestType::Impact) != d.sim.projectile.enabled)
    throw InputError(
        fmt::format("{}: damaged: the scenario is {} impact test but the state {} a "
                    "projectile",
                    file.string(), s.test.type == TestType::Impact ? "an" : "not an",
                    d.sim.projectile.enabled ? "has" : "has no"));
  RunOptions o = opt;
  if (o.write_files && o.out_dir.empty())
    o.out_dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  if (o.write_files) fs::create_directories(o.out_dir);
  auto impl = std::make_unique<Impl>(s, o);
  impl->wall_start = wall_start;
  impl->resumed = true;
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
  impl->test.set_state(state);
  impl->sim = std::move(d.sim);
  impl->st = std::move(d.st);
  impl->st.vtk.dir = o.out_dir;
  // on several ranks: the state written by any number of ranks (or one) cut into this rank's part
  if (impl->decomposed) {
    const double interaction_radius = impl->st.summary.value("interaction_radius", 0.0);
    if (!(interaction_radius >= 1))
      throw InputError(
          fmt::format("{}: damaged: the summary has no interaction_radius, which a "
                      "run on several ranks needs for its ghost layer",
                      file.string()));
    impl->scatter_state(interaction_radius, std::move(d.held_global), std::move(d.held_owned));
  }
  // the VTK files of the earlier segments: the checkpoint names them relative to its folder
  if (o.write_files) {
    rebase_vtk_names(impl->st.vtk, fs::absolute(file).parent_path(), o.out_dir);
    if (impl->files) write_vtk_collections(impl->st.vtk);
  }
  impl->st.segments += 1;
  if (opt.checkpoint_every.enabled()) impl->st.checkpoint_every = opt.checkpoint_every;
  impl->start_loop();
  return Run(std::move(impl));
}

std::int64_t Run::advance(std::int64_t steps) {
  Impl& r = *impl_;
  if (r.done) return 0;
  std::int64_t done = 0;
  while (done < steps && !r.loop_done()) {
    r.step_once();
    ++done;
  }
  if (r.loop_done()) r.finish();
  return done;
}

nlohmann::json Run::run_to_end() {
  advance(std::numeric_limits<std::int64_t>::max());
  nlohmann::json summary = impl_->final_summary;
  summary["timing"] = impl_->final_timing;
  return summary;
}

bool Run::finished() const { return impl_->done; }
std::int64_t Run::step() const { return impl_->st.steps; }
double Run::time() const { return impl_->sim.time; }
const History& Run::history() const { return impl_->st.history; }
const Scenario& Run::scenario() const { return impl_->s; }
const Simulation& Run::simulation() const { return impl_->sim; }
const LabTest& Run::test() const { return impl_->test; }
nlohmann::json Run::timing() const { return impl_->timing(); }

nlohmann::json Run::summary() const {
  const Impl& r = *impl_;
  if (r.done) return r.final_summary;
  return end_summary(r.s, r.sim, r.test, r.st, "running", "");
}

void Run::set_confining_pressure(double pressure_mpa) {
  Impl& r = *impl_;
  if (r.s.test.type != TestType::Triaxial)
    throw InputError(
        fmt::format("set_confining_pressure: the run is a {} test; only a triaxial test has a "
                    "confining pressure",
                    to_string(r.s.test.type)));
  if (!(pressure_mpa > 0 && std::isfinite(pressure_mpa)))
    throw InputError(fmt::format(
        "set_confining_pressure: {:g} MPa; the confining pressure must be > 0", pressure_mpa));
  // as the scenario key would set it, and recorded as one: a checkpoint rebuilds the test from it
  const std::string change =
      fmt::format("test.confining_pressure_MPa={}", pressure_mpa);  // shortest exact text
  r.s.source_overrides.push_back(change);
  r.s.test.confining_pressure = pressure_mpa * 1e6;
  r.test.set_confining_pressure(r.sim, r.s.test.confining_pressure);
  r.st.summary["changed_during_run"].push_back({{"step", r.st.steps}, {"set", change}});
}

void Run::checkpoint(const fs::path& path) const {
  const Impl& r = *impl_;
  if (r.s.source_text.empty())
    throw InputError(
        "checkpoint: the scenario was built in code; a checkpoint needs its text (read it from a "
        "file "
        "or a TOML string)");
  if (r.sample_only) throw InputError("checkpoint: a sample run has no state to continue");
  if (r.decomposed) {  // collective: every rank writes its slice, rank 0 the manifest
    RunState st = r.st;
    if (r.vtk_files) rebase_vtk_names(st.vtk, st.vtk.dir, fs::absolute(path).parent_path());
    save_state_by_slices(path, source_of(r.s), r.decomposition, r.sim, r.test.state(), st, r.comm);
    return;
  }
  if (!r.files) {
    io::write_file_atomic(path, encode_state(r.s, r.sim, r.test, r.st));
    remove_slices(path);
    return;
  }
  // the VTK series named relative to the checkpoint's folder (rebase_vtk_names)
  RunState st = r.st;
  rebase_vtk_names(st.vtk, st.vtk.dir, fs::absolute(path).parent_path());
  io::write_file_atomic(path, encode_state(r.s, r.sim, r.test, st));
  remove_slices(path);
}

}  // namespace satdem
