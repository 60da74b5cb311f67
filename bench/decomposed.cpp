// satdem_mpi_bench: the decomposed engine's cost against ranks (docs/PARALLEL.md, item 4). Each
// rank builds the one-rank simulation of a sample file, keeps its RCB part and its ghosts
// (LocalDomain) and steps it with the halo exchange; rank 0 prints one line with the time per
// step (the slowest rank's), the exchange's share and the interactions each rank evaluates
// (those across a boundary count on both sides), the halo's bytes per step and its time, apart
// from the wait for the slowest rank (a barrier before each exchange, timed on its own). With
// --halo-table P1,P2,... it steps nothing: one process computes the RCB partition and every
// rank's halo plan of the sample for each part count and prints the ghosts, the bytes each rank
// sends per step and its peers (the input of the scaling model in bench/RESULTS.md).
//   mpirun -np 2 build/satdem_mpi_bench --sample FILE [--steps N] [--warmup N]
//   build/satdem_mpi_bench --sample FILE --halo-table 2,4,8,16,32,64
#include <fmt/format.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "domain/local_domain.hpp"
#include "model/link_params.hpp"
#include "parallel/comm.hpp"
#include "sample/interaction_radius.hpp"
#include "sample/sample_file.hpp"

using namespace satdem;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
}  // namespace

int main(int argc, char** argv) {
  parallel::Environment mpi(&argc, &argv);
  const parallel::Comm comm = parallel::Comm::world();
  std::string file, table;
  long steps = 200, warmup = 20;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sample" && i + 1 < argc)
      file = argv[++i];
    else if (a == "--steps" && i + 1 < argc)
      steps = std::atol(argv[++i]);
    else if (a == "--warmup" && i + 1 < argc)
      warmup = std::atol(argv[++i]);
    else if (a == "--halo-table" && i + 1 < argc)
      table = argv[++i];
    else {
      if (comm.rank() == 0)
        fmt::print(stderr,
                   "usage: satdem_mpi_bench --sample FILE [--steps N] [--warmup N] "
                   "[--halo-table P1,P2,...]\n");
      return 2;
    }
  }
  if (file.empty() || steps <= 0 || warmup < 0) {
    if (comm.rank() == 0) fmt::print(stderr, "satdem_mpi_bench: --sample FILE is required\n");
    return 2;
  }
  sample::Sample smp = sample::load_sample(file);
  smp.interaction_radius = sample::find_interaction_radius(smp, 12);
  // the one-rank simulation: saturated law, R30A7, damping 0.4, the end layers (2 r_max thick)
  // driven together at a strain rate of 1 /s
  Simulation whole;
  const std::size_t n = smp.centers.size();
  double r_min = 1e300, r_max = 0;
  for (double r : smp.radii) r_min = std::min(r_min, r), r_max = std::max(r_max, r);
  const double height = smp.box_size().z();
  whole.particles.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    whole.particles.position[i] = smp.centers[i];
    whole.particles.radius[i] = smp.radii[i];
    const double z = smp.centers[i].z() - smp.box_lo.z();
    const bool low = z<2 * r_max, high = z> height - 2 * r_max;
    if (low || high) {
      whole.particles.blocked[i] = kBlockAll;
      whole.particles.velocity[i] = Vec3(0, 0, (low ? 0.5 : -0.5) * height);
    }
  }
  whole.particles.initial_position = whole.particles.position;
  whole.set_density(2300);
  whole.settings.law = "saturated";
  whole.settings.params = model::r30a7();
  whole.settings.damping = 0.4;
  whole.settings.skin = 0.2 * r_min;
  // the ghost cut-off of `satdem run` (run.cpp): the interaction reach and a motion margin of one
  // largest radius
  const double cutoff = smp.interaction_radius * 2 * r_max + whole.settings.skin + r_min + r_max;
  constexpr double kBytesPerGhost = 9 * sizeof(double);  // position, velocity, spin
  if (!table.empty()) {
    if (comm.rank() != 0) return 0;
    std::stringstream list(table);
    for (std::string item; std::getline(list, item, ',');) {
      const int parts = std::atoi(item.c_str());
      if (parts < 1) continue;
      const auto t = Clock::now();
      const parallel::Partition p = parallel::rcb_partition(whole.particles.position, parts);
      double ghosts_sum = 0, ghosts_max = 0, bytes_sum = 0, bytes_max = 0, peers_max = 0;
      double peers_sum = 0, owned_max = 0;
      for (int r = 0; r < parts; ++r) {
        const parallel::HaloPlan h =
            parallel::halo_plan(std::span<const Vec3>(whole.particles.position), p, r, cutoff);
        double ghosts = 0, sent = 0, peers = 0, owned = 0;
        for (unsigned char o : h.owned) owned += o;
        for (std::size_t q = 0; q < h.send.size(); ++q) {
          ghosts += double(h.receive[q].size());
          sent += double(h.send[q].size());
          peers += h.send[q].empty() && h.receive[q].empty() ? 0 : 1;
        }
        ghosts_sum += ghosts, ghosts_max = std::max(ghosts_max, ghosts);
        bytes_sum += kBytesPerGhost * sent, bytes_max = std::max(bytes_max, kBytesPerGhost * sent);
        peers_sum += peers, peers_max = std::max(peers_max, peers);
        owned_max = std::max(owned_max, owned);
      }
      fmt::print(
          "SATDEM_HALO parts={} spheres={} spheres_per_part={:.0f} largest_part={:.0f} "
          "ghosts_per_part_mean={:.0f} ghosts_per_part_max={:.0f} ghost_fraction_mean={:.4f} "
          "bytes_sent_per_step_mean={:.0f} bytes_sent_per_step_max={:.0f} peers_mean={:.1f} "
          "peers_max={:.0f} cutoff_m={:.5g} seconds={:.1f}\n",
          parts, n, double(n) / parts, owned_max, ghosts_sum / parts, ghosts_max,
          ghosts_sum / double(n), bytes_sum / parts, bytes_max, peers_sum / parts, peers_max,
          cutoff, since(t));
    }
    return 0;
  }
  whole.create_links(smp.interaction_radius);
  whole.settings.dt = 0.7 * whole.critical_time_step();
  const parallel::Partition p = parallel::rcb_partition(whole.particles.position, comm.size());
  LocalDomain d = make_local_domain(whole, p, comm.rank(), cutoff, smp.interaction_radius);
  whole = Simulation();  // only the domain is kept
  for (long s = 0; s < warmup; ++s) {
    d.sim.step();
    exchange_ghosts(d, comm);
  }
  comm.barrier();
  double exchange = 0, wait = 0;
  std::int64_t interactions = 0;
  const auto t0 = Clock::now();
  for (long s = 0; s < steps; ++s) {
    interactions += static_cast<std::int64_t>(d.sim.links.size() + d.sim.contacts.size());
    d.sim.step();
    const auto tw = Clock::now();
    if (comm.size() > 1) comm.barrier();  // the wait for the slowest rank, timed apart
    const auto te = Clock::now();
    wait += std::chrono::duration<double>(te - tw).count();
    exchange_ghosts(d, comm);
    exchange += since(te);
  }
  const double wall = comm.max(since(t0));
  std::int64_t ghosts = 0;
  for (unsigned char o : d.plan.owned) ghosts += !o;
  const std::int64_t all_ghosts = comm.sum(ghosts);
  const std::int64_t all_interactions = comm.sum(interactions);
  const double most = comm.max(static_cast<double>(interactions));
  const double exchange_max = comm.max(exchange);
  const double wait_max = comm.max(wait);
  double sent = 0;
  std::int64_t peers = 0;
  for (std::size_t q = 0; q < d.plan.send.size(); ++q) {
    sent += kBytesPerGhost * double(d.plan.send[q].size());
    peers += d.plan.send[q].empty() && d.plan.receive[q].empty() ? 0 : 1;
  }
  const double sent_all = comm.sum(std::span<const double>(&sent, 1));
  const double sent_max = comm.max(sent);
  const auto peers_max = static_cast<std::int64_t>(comm.max(double(peers)));
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  if (comm.rank() == 0)
    fmt::print(
        "SATDEM_MPI_BENCH ranks={} threads={} spheres={} ghosts={} ms_per_step={:.3f} "
        "exchange_ms_per_step={:.3f} interactions_per_step={:.0f} "
        "largest_rank_share={:.3f} interaction_steps_per_s={:.4g} wait_ms_per_step={:.3f} "
        "halo_bytes_per_step={:.0f} halo_bytes_per_step_max_rank={:.0f} peers_max={}\n",
        comm.size(), threads, n, all_ghosts, 1e3 * wall / double(steps),
        1e3 * exchange_max / double(steps), double(all_interactions) / double(steps),
        most / double(all_interactions), double(all_interactions) / wall,
        1e3 * wait_max / double(steps), sent_all, sent_max, peers_max);
  return 0;
}
