// One rank's part of a decomposed run (docs/PARALLEL.md): a Simulation of the spheres the rank
// owns and of their ghosts, in global-index order, and the halo exchange that keeps the ghosts at
// their owners' state. Interactions across a boundary are held and evaluated on both ranks, each
// rank gathers its own spheres' forces over their interactions in the one-rank order, so an owned
// sphere moves by the same bits as in the one-rank run.
#pragma once

#include <cstddef>
#include <vector>

#include "engine/simulation.hpp"
#include "parallel/comm.hpp"
#include "parallel/halo.hpp"
#include "parallel/partition.hpp"

namespace satdem {

struct LocalDomain {
  parallel::HaloPlan plan;
  Simulation sim;  ///< particles in plan.local order; links and contacts among them
  std::vector<std::vector<double>> out, in;  ///< the exchange's buffers, 9 doubles per sphere
};

/// The rank's domain of the one-rank simulation `whole` (its particles, settings, clock, walls and
/// projectile, which every rank holds; its links are not copied but created again among the
/// rank's spheres with `interaction_radius`, as Simulation::create_links() made them, so call it
/// before the first step), without the links between two ghosts. Contacts among ghosts are still
/// searched and evaluated (the search knows no owners yet). The domain's Simulation owns the
/// plan's owned spheres and sums its global quantities over `comm` (Simulation::Part; null: this
/// part alone, for parts run in one process without global sums); `comm` must outlive it.
LocalDomain make_local_domain(const Simulation& whole, const parallel::Partition& partition,
                              int rank, double cutoff, double interaction_radius,
                              const parallel::Comm* comm = nullptr);

/// After a step: every ghost takes its owner's position, velocity and spin (the state the next
/// step's forces read); a ghost's own integration, from an incomplete set of interactions, is
/// overwritten.
void exchange_ghosts(LocalDomain& d, const parallel::Comm& comm);

}  // namespace satdem
