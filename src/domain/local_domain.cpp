#include "domain/local_domain.hpp"

#include "parallel/message.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "parallel/partition_over_ranks.hpp"

namespace satdem {

void copy_global_objects(const Simulation& from, Simulation& to) {
  to.settings = from.settings;
  to.dissipation = from.dissipation;
  to.reference_volume = from.reference_volume;
  to.time = from.time;
  to.step_count = from.step_count;
  to.walls = from.walls;
  to.projectile = from.projectile;
}

namespace {

/// The undrained water's one pressure for the sample, on every sphere of `to` (sized after its
/// particles).
void copy_uniform_pore_pressure(const Simulation& from, Simulation& to) {
  if (from.settings.water_model == model::WaterModel::Undrained && !from.pore_pressure().empty())
    to.set_uniform_pore_pressure(from.pore_pressure().front());
}

[[noreturn]] void pore_pair_beyond_cutoff(const char* where, std::int64_t a, std::int64_t b) {
  throw std::runtime_error(fmt::format(
      "{}: the pore water's pair of spheres {} and {} (a link at the start, broken since) is "
      "farther apart than the ghost layer; run this state on fewer ranks",
      where, a, b));
}

/// The halo exchange's buffers for d's plan: 9 doubles per sphere sent or received.
void size_exchange_buffers(Decomposition& d) {
  const std::size_t peers = d.plan.send.size();
  d.out.resize(peers);
  d.in.resize(peers);
  for (std::size_t q = 0; q < peers; ++q) {
    d.out[q].assign(9 * d.plan.send[q].size(), 0.0);
    d.in[q].assign(9 * d.plan.receive[q].size(), 0.0);
  }
}

/// The rank's spheres and everything but the interactions (make_local_domain*).
LocalDomain local_part(const Simulation& whole, const parallel::Partition& partition, int rank,
                       double cutoff, const parallel::Comm* comm, double margin) {
  LocalDomain d;
  const Particles& P = whole.particles;
  d.plan = parallel::halo_plan(std::span<const Vec3>(P.position), partition, rank, cutoff);
  const std::size_t n = d.plan.local.size();
  Particles& L = d.sim.particles;
  L.resize(n);
  for (std::size_t k = 0; k < n; ++k) L.copy_entry(k, P, d.plan.local[k]);
  copy_global_objects(whole, d.sim);
  if (whole.projectile.shear.size() == P.size()) {  // its shear spring with each sphere
    d.sim.projectile.shear.resize(n);
    for (std::size_t k = 0; k < n; ++k)
      d.sim.projectile.shear[k] = whole.projectile.shear[d.plan.local[k]];
  }
  if (whole.wall_pushes().size() == P.size()) {
    std::vector<std::array<double, 6>> pushes(n);
    for (std::size_t k = 0; k < n; ++k) pushes[k] = whole.wall_pushes()[d.plan.local[k]];
    d.sim.set_wall_pushes(std::move(pushes));
  }
  d.sim.set_part({d.plan.owned, comm, d.plan.local, d.plan.send, d.plan.receive});
  copy_uniform_pore_pressure(whole, d.sim);
  d.cutoff = cutoff;
  d.margin = margin;
  d.plan_position = L.position;
  size_exchange_buffers(d);
  return d;
}

}  // namespace

LocalDomain make_local_domain(const Simulation& whole, const parallel::Partition& partition,
                              int rank, double cutoff, double interaction_radius,
                              const parallel::Comm* comm, double margin) {
  LocalDomain d = local_part(whole, partition, rank, cutoff, comm, margin);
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
  return d;
}

LocalDomain make_local_domain_of_state(const Simulation& whole,
                                       const parallel::Partition& partition, int rank,
                                       double cutoff, const parallel::Comm* comm, double margin) {
  LocalDomain d = local_part(whole, partition, rank, cutoff, comm, margin);
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> local_of(whole.particles.size(), kNone);
  for (std::size_t k = 0; k < d.plan.local.size(); ++k) local_of[d.plan.local[k]] = k;
  const auto take = [&](const Interactions& from, Interactions& to, bool is_link) {
    std::vector<std::size_t> kept;
    for (std::size_t j = 0; j < from.size(); ++j) {
      const std::size_t a = local_of[static_cast<std::size_t>(from.pair[j][0])],
                        b = local_of[static_cast<std::size_t>(from.pair[j][1])];
      if (a != kNone && b != kNone && (d.plan.owned[a] || d.plan.owned[b])) {
        kept.push_back(j);
      } else if (is_link && (from.state[j] & kActive) &&
                 ((a != kNone && d.plan.owned[a]) || (b != kNone && d.plan.owned[b]))) {
        throw std::logic_error("make_local_domain_of_state: the plan misses a sphere of a link");
      }
    }
    to.resize(kept.size());
    for (std::size_t k = 0; k < kept.size(); ++k) {
      to.copy_entry(k, from, kept[k]);
      to.pair[k] = {static_cast<Index>(local_of[static_cast<std::size_t>(from.pair[kept[k]][0])]),
                    static_cast<Index>(local_of[static_cast<std::size_t>(from.pair[kept[k]][1])])};
    }
  };
  take(whole.links, d.sim.links, true);
  take(whole.contacts, d.sim.contacts, false);
  {  // the pore water's pairs with a sphere owned here (both held: the ghost layer covers them)
    const Simulation::PoreWaterPairs pp = whole.pore_water_pairs();
    Simulation::PoreWaterPairs mine;
    for (std::size_t j = 0; j < pp.pair.size(); ++j) {
      const std::size_t a = local_of[static_cast<std::size_t>(pp.pair[j][0])],
                        b = local_of[static_cast<std::size_t>(pp.pair[j][1])];
      const bool a_here = a != kNone && d.plan.owned[a], b_here = b != kNone && d.plan.owned[b];
      if (!a_here && !b_here) continue;
      if (a == kNone || b == kNone)
        pore_pair_beyond_cutoff("make_local_domain_of_state", pp.pair[j][0], pp.pair[j][1]);
      mine.pair.push_back({static_cast<Index>(a), static_cast<Index>(b)});
      mine.d0.push_back(pp.d0[j]);
      mine.w.push_back(pp.w[j]);
    }
    d.sim.set_pore_water_pairs(std::move(mine));
  }
  Simulation::NeighborState ns = whole.neighbor_state();
  ns.valid = false;  // a search at the next step (which pairs are candidates changes no force)
  ns.position_at_rebuild.clear();
  ns.half_skin.clear();
  if (rank != 0) ns.broken_total = 0;  // the global count is the sum of the ranks'
  d.sim.set_neighbor_state(std::move(ns));
  return d;
}

void exchange_ghosts(Decomposition& d, Simulation& sim, const parallel::Comm& comm) {
  Particles& L = sim.particles;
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

namespace {

using parallel::Reader;
using parallel::Writer;

void put_sphere(Writer& w, const Simulation& sim, std::size_t k, std::int64_t global) {
  const Particles& P = sim.particles;
  w.put(global);
  for (const Vec3* v : {&P.position[k], &P.velocity[k], &P.spin[k], &P.force[k], &P.torque[k],
                        &P.initial_position[k]})
    w.put_vec(*v);
  w.put(P.radius[k]);
  w.put(P.mass[k]);
  w.put(P.inertia[k]);
  w.put(P.saturation[k]);
  w.put(P.blocked[k]);
  w.put(P.group[k]);
  w.put(P.initial_links[k]);
  const auto& pushes = sim.wall_pushes();
  w.put(pushes.size() == P.size() ? pushes[k] : std::array<double, 6>{});
  const auto& shear = sim.projectile.shear;
  w.put_vec(shear.size() == P.size() ? shear[k] : Vec3::Zero().eval());
}

/// A sphere put_sphere() wrote (after its global index, which the caller read), into entry k.
void get_sphere(Reader& r, Particles& P, std::size_t k, std::array<double, 6>& pushes,
                Vec3& shear) {
  P.position[k] = r.get_vec();
  P.velocity[k] = r.get_vec();
  P.spin[k] = r.get_vec();
  P.force[k] = r.get_vec();
  P.torque[k] = r.get_vec();
  P.initial_position[k] = r.get_vec();
  P.radius[k] = r.get<double>();
  P.mass[k] = r.get<double>();
  P.inertia[k] = r.get<double>();
  P.saturation[k] = r.get<double>();
  P.blocked[k] = r.get<std::uint8_t>();
  P.group[k] = r.get<std::uint8_t>();
  P.initial_links[k] = r.get<double>();
  pushes = r.get<std::array<double, 6>>();
  shear = r.get_vec();
}

void put_interaction(Writer& w, const Interactions& in, std::size_t j, std::int64_t ga,
                     std::int64_t gb) {
  w.put(ga);
  w.put(gb);
  w.put(in.geometry[j]);
  for (const Vec3* v : {&in.normal[j], &in.eps_s[j], &in.theta_b[j]}) w.put_vec(*v);
  w.put(in.theta_t[j]);
  w.put(in.history[j]);
  for (const Vec3* v : {&in.force_b[j], &in.torque_a[j], &in.torque_b[j]}) w.put_vec(*v);
  w.put(in.sigma_n[j]);
  w.put(in.water_pressure[j]);
  w.put(in.damage[j]);
  w.put(in.state[j]);
}

/// Interactions as they arrive from other ranks, in arrival order: their spheres' global indices
/// and their state in one list of arrays (not one list per interaction: 14 small allocations
/// each, about 900 B per interaction where the list holds 237 B).
struct Arrived {
  std::vector<std::int64_t> a, b;
  Interactions list;  ///< the pairs unset
  std::size_t size() const { return a.size(); }
};

/// Appends `count` interactions read from r (put_interaction()'s fields).
void get_interactions(Reader& r, std::uint64_t count, Arrived& to) {
  const std::size_t first = to.size(), n = first + static_cast<std::size_t>(count);
  to.a.resize(n);
  to.b.resize(n);
  Interactions& in = to.list;
  in.resize(n);
  for (std::size_t k = first; k < n; ++k) {
    to.a[k] = r.get<std::int64_t>();
    to.b[k] = r.get<std::int64_t>();
    in.geometry[k] = r.get<model::InteractionGeometry>();
    in.normal[k] = r.get_vec();
    in.eps_s[k] = r.get_vec();
    in.theta_b[k] = r.get_vec();
    in.theta_t[k] = r.get<double>();
    in.history[k] = r.get<model::LinkHistory>();
    in.force_b[k] = r.get_vec();
    in.torque_a[k] = r.get_vec();
    in.torque_b[k] = r.get_vec();
    in.sigma_n[k] = r.get<float>();
    in.water_pressure[k] = r.get<float>();
    in.damage[k] = r.get<float>();
    in.state[k] = r.get<std::uint8_t>();
  }
}

/// The pore water's pairs (Simulation::pore_water_pairs()) travel as (global a, global b, D0, w).
void put_pore_pair(Writer& w, const Simulation::PoreWaterPairs& pp, std::size_t j, std::int64_t ga,
                   std::int64_t gb) {
  w.put(ga);
  w.put(gb);
  w.put(pp.d0[j]);
  w.put(pp.w[j]);
}

struct ArrivedPorePair {
  std::int64_t a = 0, b = 0;
  double d0 = 0, w = 0;
};

ArrivedPorePair get_pore_pair(Reader& r) {
  ArrivedPorePair x;
  x.a = r.get<std::int64_t>();
  x.b = r.get<std::int64_t>();
  x.d0 = r.get<double>();
  x.w = r.get<double>();
  return x;
}

/// The pairs in (a, b) order with the indices `index_of` gives (the caller has checked them).
template <class IndexOf>
Simulation::PoreWaterPairs assemble_pore_pairs(std::vector<ArrivedPorePair>& arrived,
                                               IndexOf index_of) {
  std::sort(arrived.begin(), arrived.end(), [&](const auto& x, const auto& y) {
    return std::pair(index_of(x.a), index_of(x.b)) < std::pair(index_of(y.a), index_of(y.b));
  });
  Simulation::PoreWaterPairs pp;
  for (const auto& x : arrived) {
    pp.pair.push_back({static_cast<Index>(index_of(x.a)), static_cast<Index>(index_of(x.b))});
    pp.d0.push_back(x.d0);
    pp.w.push_back(x.w);
  }
  return pp;
}

}  // namespace

void redistribute(Decomposition& d, Simulation& sim, const parallel::Comm& comm) {
  const auto& local = d.plan.local;
  const auto& owned = d.plan.owned;
  const std::size_t n = local.size();
  // the new partition, cut over the ranks from their owned spheres (no rank gathers them all)
  const auto& position = sim.particles.position;
  std::vector<Vec3> xo;
  std::vector<std::size_t> go;
  for (std::size_t k = 0; k < n; ++k) {
    if (!owned[k]) continue;
    xo.push_back(position[k]);
    go.push_back(local[k]);
  }
  const int ranks = comm.size();
  const auto nr = static_cast<std::size_t>(ranks);
  const parallel::Partition p = parallel::rcb_partition_over_ranks(xo, go, ranks, comm);
  // a held sphere's new owner, from its position (a ghost's is its owner's, bit for bit)
  auto owner_of = [&](std::size_t k) {
    return static_cast<std::size_t>(p.part_of(position[k], local[k]));
  };
  // the ranks that hold owned sphere k under the new plan (halo_plan's rule)
  std::vector<std::vector<std::size_t>> holders(n);  // per owned local entry
  {
    std::vector<int> near;
    for (std::size_t k = 0; k < n; ++k) {
      if (!owned[k]) continue;
      p.holders_of(position[k], local[k], d.cutoff, near);
      holders[k].assign(near.begin(), near.end());
    }
  }
  // first every rank learns the spheres it will hold (index and position) and makes its plan
  parallel::HaloPlan plan;
  {
    std::vector<std::vector<std::byte>> out(nr);
    for (std::size_t k = 0; k < n; ++k) {
      if (!owned[k]) continue;
      for (const std::size_t q : holders[k]) {
        Writer w(out[q]);
        w.put(static_cast<std::int64_t>(local[k]));
        w.put_vec(position[k]);
      }
    }
    const std::vector<std::vector<std::byte>> in = comm.exchange_bytes(out);
    std::vector<std::size_t> held;
    std::vector<Vec3> held_x;
    for (const auto& message : in) {
      Reader r(message);
      while (!r.done()) {
        held.push_back(static_cast<std::size_t>(r.get<std::int64_t>()));
        held_x.push_back(r.get_vec());
      }
    }
    plan = parallel::halo_plan_of_held(held, held_x, p, comm.rank(), d.cutoff);
  }

  // the messages: the spheres to every rank that holds them, then the links and the contacts to
  // the owners of their spheres (sent by the owner of the first one), each section counted. Two
  // passes over each section, one counting and one writing, so each message is written once into
  // a buffer of its exact size (no pieces joined, no buffer grown by doubling: the part is held
  // once more while it moves, not two or three times)
  const Simulation::PoreWaterPairs pp = sim.pore_water_pairs();
  auto spheres_to = [&](auto&& visit) {
    for (std::size_t k = 0; k < n; ++k)
      if (owned[k])
        for (const std::size_t q : holders[k]) visit(q, k);
  };
  auto pairs_to = [&](const std::vector<std::array<Index, 2>>& pair, auto&& visit) {
    for (std::size_t j = 0; j < pair.size(); ++j) {
      const auto [a, b] = pair[j];
      if (!owned[static_cast<std::size_t>(a)]) continue;
      const std::size_t qa = owner_of(static_cast<std::size_t>(a)),
                        qb = owner_of(static_cast<std::size_t>(b));
      visit(qa, j);
      if (qb != qa) visit(qb, j);  // one copy when one rank owns both
    }
  };
  auto global_of = [&](Index a) {
    return static_cast<std::int64_t>(local[static_cast<std::size_t>(a)]);
  };
  auto put_sphere_to = [&](Writer& w, std::size_t k) {
    put_sphere(w, sim, k, static_cast<std::int64_t>(local[k]));
  };
  auto put_link_to = [&](const Interactions& in) {
    return [&in, &global_of](Writer& w, std::size_t j) {
      put_interaction(w, in, j, global_of(in.pair[j][0]), global_of(in.pair[j][1]));
    };
  };
  auto put_pore_to = [&](Writer& w, std::size_t j) {
    put_pore_pair(w, pp, j, global_of(pp.pair[j][0]), global_of(pp.pair[j][1]));
  };
  // the bytes of one record of each kind (fixed: put_*() write fixed-size fields)
  auto record_bytes = [](std::size_t count, auto&& put) -> std::size_t {
    if (count == 0) return 0;
    std::vector<std::byte> probe;
    Writer w(probe);
    put(w, 0);
    return probe.size();
  };
  std::size_t first_owned = 0;
  while (first_owned < n && !owned[first_owned]) ++first_owned;
  const std::size_t sphere_bytes = record_bytes(
      first_owned < n ? 1 : 0, [&](Writer& w, std::size_t) { put_sphere_to(w, first_owned); });
  const std::size_t link_bytes = record_bytes(sim.links.size(), put_link_to(sim.links));
  const std::size_t contact_bytes = record_bytes(sim.contacts.size(), put_link_to(sim.contacts));
  const std::size_t pore_bytes = record_bytes(pp.pair.size(), put_pore_to);
  std::vector<std::uint64_t> sphere_count(nr, 0), link_count(nr, 0), contact_count(nr, 0),
      pore_count(nr, 0);
  spheres_to([&](std::size_t q, std::size_t) { ++sphere_count[q]; });
  pairs_to(sim.links.pair, [&](std::size_t q, std::size_t) { ++link_count[q]; });
  pairs_to(sim.contacts.pair, [&](std::size_t q, std::size_t) { ++contact_count[q]; });
  pairs_to(pp.pair, [&](std::size_t q, std::size_t) { ++pore_count[q]; });
  std::vector<std::vector<std::byte>> out(nr);
  std::vector<std::size_t> expected(nr);
  for (std::size_t q = 0; q < nr; ++q) {
    expected[q] = 4 * sizeof(std::uint64_t) + sphere_count[q] * sphere_bytes +
                  link_count[q] * link_bytes + contact_count[q] * contact_bytes +
                  pore_count[q] * pore_bytes;
    out[q].reserve(expected[q]);
  }
  auto counts = [&](const std::vector<std::uint64_t>& c) {
    for (std::size_t q = 0; q < nr; ++q) Writer(out[q]).put(c[q]);
  };
  counts(sphere_count);
  spheres_to([&](std::size_t q, std::size_t k) {
    Writer w(out[q]);
    put_sphere_to(w, k);
  });
  counts(link_count);
  pairs_to(sim.links.pair, [&, put = put_link_to(sim.links)](std::size_t q, std::size_t j) {
    Writer w(out[q]);
    put(w, j);
  });
  counts(contact_count);
  pairs_to(sim.contacts.pair, [&, put = put_link_to(sim.contacts)](std::size_t q, std::size_t j) {
    Writer w(out[q]);
    put(w, j);
  });
  counts(pore_count);
  pairs_to(pp.pair, [&](std::size_t q, std::size_t j) {
    Writer w(out[q]);
    put_pore_to(w, j);
  });
  for (std::size_t q = 0; q < nr; ++q)
    if (out[q].size() != expected[q])
      throw std::logic_error("redistribute: a message's size is not its records'");
  // the old arrays are all in the messages now: freed before the new ones arrive (a resumed run's
  // ranks send every sphere they read, so the part is held once, not twice, while it moves)
  sim.links = Interactions();
  sim.contacts = Interactions();
  sim.particles = Particles();
  std::vector<std::vector<std::byte>> in = comm.exchange_bytes(std::move(out));
  out = {};

  // this rank's new arrays, in global order
  const std::size_t m = plan.local.size();
  auto entry_of = [&](std::int64_t g) -> std::size_t {
    const auto it =
        std::lower_bound(plan.local.begin(), plan.local.end(), static_cast<std::size_t>(g));
    return (it != plan.local.end() && *it == static_cast<std::size_t>(g))
               ? static_cast<std::size_t>(it - plan.local.begin())
               : m;
  };
  Particles L;
  L.resize(m);
  std::vector<std::array<double, 6>> pushes(m);
  std::vector<Vec3> shear(m, Vec3::Zero());
  std::vector<std::uint8_t> filled(m, 0);
  Arrived arrived_links, arrived_contacts;
  std::vector<ArrivedPorePair> arrived_pore;
  for (std::size_t sender = 0; sender < in.size(); ++sender) {
    auto& message = in[sender];
    if (message.empty()) continue;
    Reader r(message);
    for (auto c = r.get<std::uint64_t>(); c > 0; --c) {
      const auto g = r.get<std::int64_t>();
      const std::size_t k = entry_of(g);
      if (k == m || filled[k]) throw std::logic_error("redistribute: a sphere not in the plan");
      filled[k] = 1;
      if (plan.owned[k] && sender != static_cast<std::size_t>(comm.rank())) ++d.moved_in;
      get_sphere(r, L, k, pushes[k], shear[k]);
    }
    get_interactions(r, r.get<std::uint64_t>(), arrived_links);
    get_interactions(r, r.get<std::uint64_t>(), arrived_contacts);
    for (auto c = r.get<std::uint64_t>(); c > 0; --c) arrived_pore.push_back(get_pore_pair(r));
    if (!r.done()) throw std::logic_error("redistribute: a migration message is too long");
    message = {};  // read: freed before the next one is
  }
  for (std::size_t k = 0; k < m; ++k)
    if (!filled[k]) throw std::logic_error("redistribute: a sphere of the plan did not arrive");
  // the interactions in (a, b) order, as every list is; a contact candidate whose partner the new
  // plan does not hold cannot touch before the next search and is left out; a link must be held
  auto assemble = [&](const Arrived& arrived, bool is_link) {
    std::vector<std::array<std::size_t, 3>> order;  // local a, local b, arrival
    for (std::size_t j = 0; j < arrived.size(); ++j) {
      const std::size_t a = entry_of(arrived.a[j]), b = entry_of(arrived.b[j]);
      if (a == m || b == m) {
        if (is_link && (arrived.list.state[j] & kActive))
          throw std::logic_error("redistribute: the plan misses a sphere of an intact link");
        continue;
      }
      order.push_back({a, b, j});
    }
    std::sort(order.begin(), order.end());
    Interactions out_list;
    out_list.resize(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) {
      out_list.copy_entry(k, arrived.list, order[k][2]);
      out_list.pair[k] = {static_cast<Index>(order[k][0]), static_cast<Index>(order[k][1])};
    }
    return out_list;
  };
  sim.links = assemble(arrived_links, true);
  sim.contacts = assemble(arrived_contacts, false);
  sim.forget_spring_sums();  // other lists: tracked_critical_time_step() starts again
  for (const auto& x : arrived_pore)
    if (entry_of(x.a) == m || entry_of(x.b) == m) pore_pair_beyond_cutoff("redistribute", x.a, x.b);
  sim.set_pore_water_pairs(assemble_pore_pairs(arrived_pore, entry_of));
  const double uniform_u = sim.pore_pressure().empty() ? 0.0 : sim.pore_pressure().front();
  sim.particles = std::move(L);
  sim.set_wall_pushes(std::move(pushes));
  if (sim.settings.water_model == model::WaterModel::Undrained)
    sim.set_uniform_pore_pressure(uniform_u);  // one pressure for the sample, on every sphere
  // on every rank of an impact, also one that held no sphere before (a resumed run's)
  if (sim.projectile.enabled) sim.projectile.shear = std::move(shear);
  sim.set_part({plan.owned, sim.part().comm, plan.local, plan.send, plan.receive});
  Simulation::NeighborState ns = sim.neighbor_state();
  ns.valid = false;  // a search at the next step (which pairs are candidates changes no force)
  ns.position_at_rebuild.clear();
  ns.half_skin.clear();
  sim.set_neighbor_state(std::move(ns));
  d.plan = std::move(plan);
  size_exchange_buffers(d);
  d.plan_position = sim.particles.position;
  ++d.replans;
}

LocalDomain make_local_domain_from_slices(std::size_t first, std::span<const Vec3> centers,
                                          std::span<const double> radii, const parallel::Comm& comm,
                                          double cutoff, double margin,
                                          std::vector<double>& held_radii) {
  if (centers.size() != radii.size())
    throw std::invalid_argument("make_local_domain_from_slices: centres and radii differ in count");
  const std::size_t n = centers.size();
  std::vector<std::size_t> index(n);
  for (std::size_t i = 0; i < n; ++i) index[i] = first + i;
  const parallel::Partition p =
      parallel::rcb_partition_over_ranks(centers, index, comm.size(), comm);
  // each sphere to its holders, in index order: a received list is sorted, and so are the lists
  // of the senders in rank order, one after the other (the slices follow the ranks)
  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(comm.size()));
  std::vector<int> near;
  for (std::size_t i = 0; i < n; ++i) {
    p.holders_of(centers[i], index[i], cutoff, near);
    for (const int q : near) {
      Writer w(out[static_cast<std::size_t>(q)]);
      w.put(static_cast<std::int64_t>(index[i]));
      w.put_vec(centers[i]);
      w.put(radii[i]);
    }
  }
  std::vector<std::vector<std::byte>> in = comm.exchange_bytes(out);
  out = {};
  std::vector<std::size_t> held;
  std::vector<Vec3> held_x;
  held_radii.clear();
  for (auto& message : in) {
    Reader r(message);
    while (!r.done()) {
      held.push_back(static_cast<std::size_t>(r.get<std::int64_t>()));
      held_x.push_back(r.get_vec());
      held_radii.push_back(r.get<double>());
    }
    message = {};
  }
  LocalDomain d;
  d.plan = parallel::halo_plan_of_held(held, held_x, p, comm.rank(), cutoff);
  if (d.plan.local != held)
    throw std::logic_error(
        "make_local_domain_from_slices: the plan is not the spheres received (slices out of "
        "order)");
  Particles& L = d.sim.particles;
  L.resize(held.size());
  L.position = std::move(held_x);
  d.sim.set_part({d.plan.owned, &comm, d.plan.local, d.plan.send, d.plan.receive});
  d.cutoff = cutoff;
  d.margin = margin;
  d.plan_position = L.position;
  size_exchange_buffers(d);
  return d;
}

Simulation gather_simulation(const Decomposition& d, const Simulation& sim,
                             const parallel::Comm& comm) {
  const auto& local = d.plan.local;
  const auto& owned = d.plan.owned;
  const auto nr = static_cast<std::size_t>(comm.size());
  // rank 0's message: this rank's owned spheres, then the links and contacts whose first sphere
  // it owns, each section counted
  std::vector<std::vector<std::byte>> out(nr);
  {
    std::vector<std::byte>& m = out[0];
    Writer w(m);
    std::uint64_t count = 0;
    for (std::size_t k = 0; k < local.size(); ++k) count += owned[k] ? 1 : 0;
    w.put(count);
    for (std::size_t k = 0; k < local.size(); ++k)
      if (owned[k]) put_sphere(w, sim, k, static_cast<std::int64_t>(local[k]));
    for (const Interactions* in : {&sim.links, &sim.contacts}) {
      count = 0;
      for (std::size_t j = 0; j < in->size(); ++j)
        count += owned[static_cast<std::size_t>(in->pair[j][0])] ? 1 : 0;
      w.put(count);
      for (std::size_t j = 0; j < in->size(); ++j) {
        const auto [a, b] = in->pair[j];
        if (!owned[static_cast<std::size_t>(a)]) continue;
        put_interaction(w, *in, j, static_cast<std::int64_t>(local[static_cast<std::size_t>(a)]),
                        static_cast<std::int64_t>(local[static_cast<std::size_t>(b)]));
      }
    }
    const Simulation::PoreWaterPairs pp = sim.pore_water_pairs();
    count = 0;
    for (const auto& pr : pp.pair) count += owned[static_cast<std::size_t>(pr[0])] ? 1 : 0;
    w.put(count);
    for (std::size_t j = 0; j < pp.pair.size(); ++j) {
      const auto [a, b] = pp.pair[j];
      if (!owned[static_cast<std::size_t>(a)]) continue;
      put_pore_pair(w, pp, j, static_cast<std::int64_t>(local[static_cast<std::size_t>(a)]),
                    static_cast<std::int64_t>(local[static_cast<std::size_t>(b)]));
    }
  }
  std::vector<std::vector<std::byte>> in = comm.exchange_bytes(out);
  out = {};  // rank 0 holds every rank's message now: nothing held twice
  Simulation::NeighborState ns = neighbor_state_to_store(sim, comm);  // collective
  Simulation whole;
  if (comm.rank() != 0) return whole;
  std::size_t total = 0;
  for (const auto& message : in)
    if (!message.empty()) {
      Reader r(message);
      total += r.get<std::uint64_t>();
    }
  Particles& P = whole.particles;
  P.resize(total);
  std::vector<std::array<double, 6>> pushes(total);
  std::vector<Vec3> shear(total, Vec3::Zero());
  std::vector<std::uint8_t> filled(total, 0);
  Arrived links, contacts;
  std::vector<ArrivedPorePair> pore;
  for (auto& message : in) {
    if (message.empty()) continue;
    Reader r(message);
    for (auto c = r.get<std::uint64_t>(); c > 0; --c) {
      const auto g = static_cast<std::size_t>(r.get<std::int64_t>());
      if (g >= total || filled[g]) throw std::logic_error("gather_simulation: a sphere twice");
      filled[g] = 1;
      get_sphere(r, P, g, pushes[g], shear[g]);
    }
    get_interactions(r, r.get<std::uint64_t>(), links);
    get_interactions(r, r.get<std::uint64_t>(), contacts);
    for (auto c = r.get<std::uint64_t>(); c > 0; --c) pore.push_back(get_pore_pair(r));
    if (!r.done()) throw std::logic_error("gather_simulation: a message is too long");
    message = {};  // read: freed before the next one is
  }
  if (std::find(filled.begin(), filled.end(), 0) != filled.end())
    throw std::logic_error("gather_simulation: a sphere is owned by no rank");
  const auto assemble = [](Arrived& arrived) {
    std::vector<std::size_t> order(arrived.size());
    for (std::size_t j = 0; j < order.size(); ++j) order[j] = j;
    std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
      return std::pair(arrived.a[x], arrived.b[x]) < std::pair(arrived.a[y], arrived.b[y]);
    });
    Interactions list;
    list.resize(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) {
      list.copy_entry(k, arrived.list, order[k]);
      list.pair[k] = {static_cast<Index>(arrived.a[order[k]]),
                      static_cast<Index>(arrived.b[order[k]])};
    }
    arrived = Arrived();  // freed before the next list is assembled
    return list;
  };
  whole.links = assemble(links);
  whole.contacts = assemble(contacts);
  whole.set_pore_water_pairs(assemble_pore_pairs(pore, [](std::int64_t g) { return g; }));
  copy_global_objects(sim, whole);
  if (!sim.projectile.shear.empty()) whole.projectile.shear = std::move(shear);
  whole.set_wall_pushes(std::move(pushes));
  copy_uniform_pore_pressure(sim, whole);
  whole.set_neighbor_state(std::move(ns));
  return whole;
}

Simulation::NeighborState neighbor_state_to_store(const Simulation& sim,
                                                  const parallel::Comm& comm) {
  Simulation::NeighborState ns = sim.neighbor_state();
  ns.broken_total =
      static_cast<std::size_t>(sim.global_count(static_cast<std::int64_t>(ns.broken_total)));
  ns.links_broke = comm.max(ns.links_broke ? 1.0 : 0.0) > 0;
  ns.valid = false;  // the ranks searched on their own schedules: a search at the next step
  ns.position_at_rebuild.clear();
  ns.half_skin.clear();
  return ns;
}

bool redistribute_if_moved(Decomposition& d, Simulation& sim, const parallel::Comm& comm) {
  if (!(d.margin > 0)) return false;
  double moved = 0;
  const auto& x = sim.particles.position;
  for (std::size_t k = 0; k < x.size(); ++k)
    moved = std::max(moved, (x[k] - d.plan_position[k]).squaredNorm());
  if (!(comm.max(std::sqrt(moved)) > 0.5 * d.margin)) return false;
  redistribute(d, sim, comm);
  return true;
}

}  // namespace satdem
