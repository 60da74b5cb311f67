// Engine benchmark: microseconds per step and million interaction-steps per second on the
// default sample (elastic links with moments, six walls, local damping) and on larger ones.
//   satdem_bench [--scale S] [--steps N] [--warmup N] [--law elastic|saturated]
//                [--sample FILE] [--write-sample FILE] [--forces-only] [--observe-every N]
//                [--rebuild-every N]
//   satdem_bench --stream [--stream-mib M] [--reps R]     (memory bandwidth, see stream.cpp)
//   satdem_bench --exact-sum [--reps R]                   (an exact sum's cost, exact_sum.cpp)
// Prints one line per run, in the format of ../shared/anchors/yade_cpm_bench.py, so that
// bench/compare_yade.sh can put both side by side; the fields after pack_s are satdem's own:
// the interaction counts (links, contact candidates, touching contacts), the generation and
// set-up times, peak memory and the bytes per sphere and per link of the engine's arrays, and
// the wall time per step of each stage of Simulation::step() (stage_*_us: neighbour updates,
// the force stage, the integration, the walls; from Simulation::stage_times).
//
// "interactions" counts every entry the force loop visits (links + contact candidates of the
// Verlet list, as before); "real" counts links + touching contacts, which is what YADE's
// countReal() counts (YADE's collider also holds potential, non-touching pairs, not counted).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <exception>
#include <fstream>
#include <limits>
#include <string>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "bench_common.hpp"
#include "engine/law_table.hpp"
#include "loading/lab_test.hpp"
#include "run/run_scenario.hpp"
#include "sample/generator.hpp"
#include "sample/interaction_radius.hpp"
#include "sample/sample_file.hpp"

using namespace satdem;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

/// CPU time of the whole process (all threads) [s]. On a loaded machine the wall time of a
/// one-thread run includes the time it waited for a core; its CPU time does not.
double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// VmHWM or VmRSS of this process from /proc/self/status [bytes]; 0 if unavailable.
double proc_status_bytes(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  const std::size_t len = std::strlen(key);
  while (std::getline(f, line)) {
    if (line.compare(0, len, key) == 0 && line.size() > len && line[len] == ':')
      return 1024.0 * std::stod(line.substr(len + 1));  // "VmHWM:   1234 kB"
  }
  return 0;
}

/// Resets VmHWM to the current RSS (Linux: write 5 to clear_refs), so the peak measured after it
/// is the engine's, not the sample generator's.
void reset_peak_rss() {
  if (std::FILE* f = std::fopen("/proc/self/clear_refs", "w")) {
    std::fputs("5", f);
    std::fclose(f);
  }
}

template <class T>
double bytes_of(const std::vector<T>& v) {
  return double(v.capacity()) * sizeof(T);
}

/// Bytes held by the public per-sphere arrays, plus the engine's private per-sphere arrays
/// (position_at_rebuild_ 24 B, adjacency_offset_ 8 B, wall_force_of_particle_ 48 B), counted from
/// their declared types in engine/simulation.hpp.
double particle_bytes(const Particles& P) {
  const double pub = bytes_of(P.position) + bytes_of(P.velocity) + bytes_of(P.spin) +
                     bytes_of(P.force) + bytes_of(P.torque) + bytes_of(P.initial_position) +
                     bytes_of(P.radius) + bytes_of(P.mass) + bytes_of(P.inertia) +
                     bytes_of(P.saturation) + bytes_of(P.blocked) + bytes_of(P.group);
  return pub + double(P.size()) * (sizeof(Vec3) + sizeof(std::int64_t) + 6 * sizeof(double));
}

/// Bytes held by the 14 arrays of an Interactions, by capacity (what is allocated, not size()).
double interactions_capacity_bytes(const Interactions& I) {
  return bytes_of(I.pair) + bytes_of(I.geometry) + bytes_of(I.normal) + bytes_of(I.eps_s) +
         bytes_of(I.theta_b) + bytes_of(I.theta_t) + bytes_of(I.history) + bytes_of(I.force_b) +
         bytes_of(I.torque_a) + bytes_of(I.torque_b) + bytes_of(I.sigma_n) +
         bytes_of(I.water_pressure) + bytes_of(I.damage) + bytes_of(I.state);
}

/// Bytes per entry of an Interactions (all 14 arrays), plus its two adjacency entries (2 x 8 B).
double interaction_entry_bytes() {
  return sizeof(std::array<Index, 2>) + sizeof(model::InteractionGeometry) + 3 * sizeof(Vec3) +
         sizeof(double) + sizeof(model::LinkHistory) + 3 * sizeof(Vec3) + 3 * sizeof(float) +
         sizeof(std::uint8_t) + 2 * sizeof(std::int64_t);
}

struct Options {
  double scale = 1.0;
  long steps = 2000;
  long warmup = 200;
  std::string law = "elastic", sample_file, write_sample;
  bool forces_only = false;
  long observe_every = 0;  ///< also call Simulation::observe() every N steps (0: never), to time it
  long rebuild_every = 0;  ///< force a full neighbour rebuild every N steps (0: never), to time it
  bool stream = false;
  bool exact_sum = false;
  double stream_mib = 256;
  int reps = 10;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        fmt::print(stderr, "satdem_bench: {} needs a value\n", a);
        std::exit(2);
      }
      return argv[++i];
    };
    // a whole number in [least, most], or a positive number: anything else names the option and
    // exits 2
    auto whole = [&](long least, long most = std::numeric_limits<long>::max()) -> long {
      const std::string v = value();
      std::size_t used = 0;
      long n = -1;
      try {
        n = std::stol(v, &used);
      } catch (const std::exception&) {
      }
      if (used != v.size() || n < least || n > most) {
        const std::string range = most == std::numeric_limits<long>::max()
                                      ? fmt::format(">= {}", least)
                                      : fmt::format("in [{}, {}]", least, most);
        fmt::print(stderr, "satdem_bench: {} needs a whole number {}, not '{}'\n", a, range, v);
        std::exit(2);
      }
      return n;
    };
    auto positive = [&]() -> double {
      const std::string v = value();
      std::size_t used = 0;
      double x = 0;
      try {
        x = std::stod(v, &used);
      } catch (const std::exception&) {
      }
      if (used != v.size() || !(x > 0) || !std::isfinite(x)) {
        fmt::print(stderr, "satdem_bench: {} needs a positive number, not '{}'\n", a, v);
        std::exit(2);
      }
      return x;
    };
    if (a == "--scale")
      o.scale = positive();
    else if (a == "--steps")
      o.steps = whole(1);
    else if (a == "--warmup")
      o.warmup = whole(0);
    else if (a == "--law")
      o.law = value();
    else if (a == "--sample")
      o.sample_file = value();
    else if (a == "--write-sample")
      o.write_sample = value();
    else if (a == "--forces-only")
      o.forces_only = true;
    else if (a == "--observe-every")
      o.observe_every = whole(0);
    else if (a == "--rebuild-every")
      o.rebuild_every = whole(0);
    else if (a == "--stream")
      o.stream = true;
    else if (a == "--exact-sum")
      o.exact_sum = true;
    else if (a == "--stream-mib")
      o.stream_mib = positive();
    else if (a == "--reps")
      o.reps = static_cast<int>(whole(1, 1000000));
    else {
      fmt::print(
          stderr,
          "usage: satdem_bench [--scale S] [--steps N] [--warmup N] [--law elastic|saturated] "
          "[--sample FILE] [--write-sample FILE] [--forces-only] [--observe-every N] "
          "[--rebuild-every N]\n"
          "       satdem_bench --stream [--stream-mib M] [--reps R]\n"
          "       satdem_bench --exact-sum [--reps R]\n");
      std::exit(2);
    }
  }
  if (!find_law(o.law)) {
    fmt::print(stderr, "satdem_bench: --law must be one of {}, not '{}'\n",
               fmt::join(law_keys(), ", "), o.law);
    std::exit(2);
  }
  return o;
}

}  // namespace

int bench_main(const Options& opt) {
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  if (opt.stream) return bench::run_stream(opt.stream_mib, opt.reps, threads);
  if (opt.exact_sum) return bench::run_exact_sum(opt.reps);

  Scenario sc;
  sc.size *= opt.scale;
  sc.law = opt.law;  // checked when the options were read
  sc.sample_file = opt.sample_file;
  // build_sample(), split so that generation and the search for I_r are timed apart
  auto t0 = Clock::now();
  sample::Sample smp;
  if (!opt.sample_file.empty()) {
    smp = sample::load_sample(opt.sample_file);
  } else {
    smp = sample::generate_sample(packing_spec(sc));
  }
  const double pack_s = seconds_since(t0);
  t0 = Clock::now();
  smp.interaction_radius = sc.interaction_radius > 0
                               ? sc.interaction_radius
                               : sample::find_interaction_radius(smp, sc.links_per_sphere);
  const double ir_s = seconds_since(t0);
  if (!opt.write_sample.empty()) {
    sample::save_sample(smp, opt.write_sample);
    fmt::print("SATDEM_SAMPLE file={} spheres={} pack_s={:.1f} interaction_radius_s={:.2f}\n",
               opt.write_sample, smp.size(), pack_s, ir_s);
    return 0;
  }
  const double hwm_sample = proc_status_bytes("VmHWM");
  const double rss_before = proc_status_bytes("VmRSS");
  reset_peak_rss();

  t0 = Clock::now();
  Simulation sim;
  setup_simulation(sim, sc, smp);
  // compress along z with the walls so that the law does real work, as the YADE anchor does
  sc.test.type = TestType::Oedometric;
  sc.test.strain_rate = 1.0;
  sc.test.max_axial_strain = 1;
  LabTest test(sc.test);
  test.setup(sim, smp.box_lo, smp.box_hi);
  const double setup_s = seconds_since(t0);
  Measures m;
  const Simulation::Observer obs = [&](const Simulation& s) { m = test.measure(s); };
  t0 = Clock::now();
  for (long i = 0; i < opt.warmup; ++i) {
    sim.step(&obs);
    test.control(sim, m);
  }
  const double warmup_s = seconds_since(t0);
  std::uint64_t isteps = 0, rsteps = 0, samples = 0;
  double observed_energy = 0;
  const std::size_t rebuilds0 = sim.neighbor_rebuilds();
  const StageTimes stages0 = sim.stage_times;
  const auto t1 = Clock::now();
  const double c1 = process_cpu_seconds();
  for (long i = 0; i < opt.steps; ++i) {
    isteps += sim.links.size() + sim.contacts.size();
    if (i % 16 == 0) {  // sampled: a scan of the contact states every step would be timed too
      std::size_t touching = 0;
      for (std::uint8_t st : sim.contacts.state) touching += st & kActive;
      rsteps += sim.links.size() + touching;
      ++samples;
    }
    // A forced rebuild: the cell search for candidate pairs, the merge with the kept contacts and
    // the per-sphere adjacency, as after a sphere moved more than half the skin.
    if (opt.rebuild_every > 0 && i % opt.rebuild_every == 0) sim.invalidate_neighbors();
    if (opt.forces_only) {
      sim.advance_interactions();  // links, contacts, gather, walls; no neighbour check, no
                                   // integration
    } else {
      sim.step(&obs);
      test.control(sim, m);
    }
    if (opt.observe_every > 0 && i % opt.observe_every == 0)
      observed_energy += sim.observe().kinetic_energy;
  }
  const double dt = seconds_since(t1);
  const double cpu = process_cpu_seconds() - c1;
  // wall time per step of each stage of Simulation::step() (0 with --forces-only)
  const double per_step = 1e6 / double(opt.steps);
  const double st_neighbors = per_step * (sim.stage_times.neighbors - stages0.neighbors);
  const double st_forces = per_step * (sim.stage_times.forces - stages0.forces);
  const double st_integrate = per_step * (sim.stage_times.integrate - stages0.integrate);
  const double st_walls = per_step * (sim.stage_times.walls - stages0.walls);
  const double hwm_engine = proc_status_bytes("VmHWM");
  const double rss_after = proc_status_bytes("VmRSS");

  const double n = double(sim.particles.size());
  const double interactions = double(isteps) / double(opt.steps);
  const double real = double(rsteps) / double(samples);
  std::size_t touching = 0;
  for (std::uint8_t st : sim.contacts.state) touching += st & kActive;
  const double per_sphere = particle_bytes(sim.particles) / n;
  const double per_entry = interaction_entry_bytes();
  fmt::print(
      "SATDEM law={} threads={} spheres={} interactions={:.0f} links_per_sphere={:.2f} steps={} "
      "wall_s={:.3f} "
      "us_per_step={:.1f} Minteraction_steps_per_s={:.3f} pack_s={:.1f} "
      "mode={} links={} contact_candidates={} contacts_touching={} real_interactions={:.0f} "
      "Mreal_interaction_steps_per_s={:.3f} ns_per_interaction_step={:.2f} neighbor_rebuilds={} "
      "interaction_radius_s={:.2f} setup_s={:.2f} warmup_s={:.2f} "
      "rss_before_engine_MiB={:.1f} peak_rss_sample_MiB={:.1f} peak_rss_engine_MiB={:.1f} "
      "rss_engine_delta_MiB={:.1f} engine_bytes_per_sphere={:.0f} array_bytes_per_sphere={:.0f} "
      "array_bytes_per_interaction={:.0f} cpu_s={:.3f} cpu_us_per_step={:.1f} "
      "Minteraction_steps_per_cpu_s={:.3f} "
      "Mreal_interaction_steps_per_cpu_s={:.3f} particles_MiB={:.1f} links_capacity_MiB={:.1f} "
      "contacts_capacity_MiB={:.1f} contacts_capacity_entries={} observe_every={} rebuild_every={} "
      "observed_kinetic_energy_sum_J={:.17g} "
      "final_wall_force_z_N={:.17g} stage_neighbors_us={:.1f} stage_forces_us={:.1f} "
      "stage_integrate_us={:.1f} stage_walls_us={:.1f}\n",
      opt.law, threads, sim.particles.size(), interactions, 2.0 * double(sim.links.size()) / n,
      opt.steps, dt, 1e6 * dt / double(opt.steps), double(isteps) / dt / 1e6, pack_s,
      opt.forces_only ? "forces" : "step", sim.links.size(), sim.contacts.size(), touching, real,
      real * double(opt.steps) / dt / 1e6, 1e9 * dt / double(isteps),
      sim.neighbor_rebuilds() - rebuilds0, ir_s, setup_s, warmup_s, rss_before / 1048576.0,
      hwm_sample / 1048576.0, hwm_engine / 1048576.0, (rss_after - rss_before) / 1048576.0,
      (rss_after - rss_before) / n, per_sphere, per_entry, cpu, 1e6 * cpu / double(opt.steps),
      double(isteps) / cpu / 1e6, real * double(opt.steps) / cpu / 1e6,
      particle_bytes(sim.particles) / 1048576.0, interactions_capacity_bytes(sim.links) / 1048576.0,
      interactions_capacity_bytes(sim.contacts) / 1048576.0, sim.contacts.pair.capacity(),
      opt.observe_every, opt.rebuild_every, observed_energy, sim.walls.at(2, 1).force, st_neighbors,
      st_forces, st_integrate, st_walls);
  return 0;
}

int main(int argc, char** argv) {
  try {
    return bench_main(parse(argc, argv));
  } catch (const std::exception& e) {  // bad input (a number, a sample that cannot be made, a
                                       // file): a message, no abort
    fmt::print(stderr, "satdem_bench: error: {}\n", e.what());
    return 2;
  }
}
