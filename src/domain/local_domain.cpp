#include "domain/local_domain.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace satdem {

LocalDomain make_local_domain(const Simulation& whole, const parallel::Partition& partition,
                              int rank, double cutoff, double interaction_radius,
                              const parallel::Comm* comm) {
  LocalDomain d;
  const Particles& P = whole.particles;
  d.plan = parallel::halo_plan(std::span<const Vec3>(P.position), partition, rank, cutoff);
  const std::size_t n = d.plan.local.size();
  Particles& L = d.sim.particles;
  L.resize(n);
  for (std::size_t k = 0; k < n; ++k) L.copy_entry(k, P, d.plan.local[k]);
  d.sim.settings = whole.settings;
  d.sim.reference_volume = whole.reference_volume;
  d.sim.time = whole.time;
  d.sim.step_count = whole.step_count;
  d.sim.walls = whole.walls;
  d.sim.projectile = whole.projectile;
  if (whole.projectile.shear.size() == P.size()) {  // its shear spring with each sphere
    d.sim.projectile.shear.resize(n);
    for (std::size_t k = 0; k < n; ++k)
      d.sim.projectile.shear[k] = whole.projectile.shear[d.plan.local[k]];
  }
  d.sim.set_part({d.plan.owned, comm});
  d.sim.create_links(interaction_radius);
  // a link between two ghosts moves no owned sphere: not kept (the ghosts' own forces are
  // overwritten at each exchange anyway); the others keep their order
  std::vector<std::uint8_t> keep(d.sim.links.size());
  for (std::size_t k = 0; k < keep.size(); ++k) {
    const auto [a, b] = d.sim.links.pair[k];
    keep[k] =
        d.plan.owned[static_cast<std::size_t>(a)] || d.plan.owned[static_cast<std::size_t>(b)];
  }
  d.sim.links.compact(keep);
  const std::size_t peers = d.plan.send.size();
  d.out.resize(peers);
  d.in.resize(peers);
  for (std::size_t q = 0; q < peers; ++q) {
    d.out[q].assign(9 * d.plan.send[q].size(), 0.0);
    d.in[q].assign(9 * d.plan.receive[q].size(), 0.0);
  }
  return d;
}

void exchange_ghosts(LocalDomain& d, const parallel::Comm& comm) {
  Particles& L = d.sim.particles;
  for (std::size_t q = 0; q < d.plan.send.size(); ++q) {
    double* o = d.out[q].data();
    for (const std::size_t k : d.plan.send[q])
      for (const Vec3* v : {&L.position[k], &L.velocity[k], &L.spin[k]})
        for (int c = 0; c < 3; ++c) *o++ = (*v)[c];
  }
  comm.exchange(d.out, d.in);
  for (std::size_t q = 0; q < d.plan.receive.size(); ++q) {
    const double* in = d.in[q].data();
    for (const std::size_t k : d.plan.receive[q])
      for (Vec3* v : {&L.position[k], &L.velocity[k], &L.spin[k]})
        for (int c = 0; c < 3; ++c) (*v)[c] = *in++;
  }
}

}  // namespace satdem
