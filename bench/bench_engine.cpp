// Engine benchmark: microseconds per step and million interaction-steps per second on the
// default sample (elastic links with moments, six walls, local damping) and on larger ones.
//   satdem_bench [--scale S] [--steps N] [--law elastic|saturated] [--sample FILE]
// Prints one line per run, in the format of ../shared/anchors/yade_cpm_bench.py, so that
// bench/compare_yade.sh can put both side by side.
#include <fmt/format.h>

#include <chrono>
#include <cstring>
#include <string>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "loading/lab_test.hpp"
#include "sample/sample_file.hpp"
#include "scenario/run.hpp"

using namespace satdem;

int main(int argc, char** argv) {
  double scale = 1.0;
  long steps = 2000;
  std::string law = "elastic", sample_file;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--scale")) scale = std::stod(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--steps")) steps = std::stol(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--law")) law = argv[i + 1];
    else if (!std::strcmp(argv[i], "--sample")) sample_file = argv[i + 1];
  }
  Scenario sc;
  sc.size *= scale;
  sc.law = law == "saturated" ? LawKind::Saturated : LawKind::Elastic;
  sc.sample_file = sample_file;
  const auto t0 = std::chrono::steady_clock::now();
  const sample::Sample smp = build_sample(sc);
  const double pack_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Simulation sim;
  setup_simulation(sim, sc, smp);
  // compress along z with the walls so that the law does real work, as the YADE anchor does
  sc.test.type = TestType::Oedometric;
  sc.test.strain_rate = 1.0;
  sc.test.max_axial_strain = 1;
  LabTest test(sc.test);
  test.setup(sim, smp.box_lo, smp.box_hi);
  Measures m;
  const Simulation::Observer obs = [&](const Simulation& s) { m = test.measure(s); };
  for (int i = 0; i < 200; ++i) {
    sim.step(&obs);
    test.control(sim, m);
  }
  std::uint64_t isteps = 0;
  const auto t1 = std::chrono::steady_clock::now();
  for (long i = 0; i < steps; ++i) {
    isteps += sim.links.size() + sim.contacts.size();
    sim.step(&obs);
    test.control(sim, m);
  }
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  const double interactions = double(isteps) / double(steps);
  fmt::print("SATDEM law={} threads={} spheres={} interactions={:.0f} links_per_sphere={:.2f} steps={} wall_s={:.3f} "
             "us_per_step={:.1f} Minteraction_steps_per_s={:.3f} pack_s={:.1f}\n",
             law, threads, sim.particles.size(), interactions, 2.0 * sim.links.size() / sim.particles.size(), steps,
             dt, 1e6 * dt / steps, double(isteps) / dt / 1e6, pack_s);
  return 0;
}
