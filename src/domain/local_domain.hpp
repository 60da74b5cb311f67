// One rank's part of a decomposed run (docs/PARALLEL.md): a Simulation of the spheres the rank
// owns and of their ghosts, in global-index order, and the halo exchange that keeps the ghosts at
// their owners' state. Interactions across a boundary are held and evaluated on both ranks, each
// rank gathers its own spheres' forces over their interactions in the one-rank order, so an owned
// sphere moves by the same bits as in the one-rank run.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/simulation.hpp"
#include "parallel/comm.hpp"
#include "parallel/halo.hpp"
#include "parallel/partition.hpp"

namespace satdem {

/// How a rank's Simulation sits in the decomposed run: its plan, the exchange's buffers, and
/// when to plan again.
struct Decomposition {
  parallel::HaloPlan plan;
  std::vector<std::vector<double>> out, in;  ///< the exchange's buffers, 9 doubles per sphere
  /// The plan's cut-off, and the part of it left for the spheres' motion: the plan holds every
  /// pair that can interact while no sphere has moved more than margin / 2 since it was made
  /// (plan_position); then redistribute_if_moved() makes a new one.
  double cutoff = 0;
  double margin = 0;
  std::vector<Vec3> plan_position;  ///< per local entry, where it was at the plan
  std::int64_t replans = 0;         ///< plans made after the first
  std::int64_t moved_in = 0;        ///< spheres that came to be owned here from another rank
};

/// A rank's part: its decomposition and its Simulation (particles in plan.local order; links and
/// contacts among them).
struct LocalDomain : Decomposition {
  Simulation sim;
};

/// What every rank of a decomposed run holds whole, from one Simulation to another: the
/// settings, reference volume, clock, walls, projectile (its per-sphere shear springs are the
/// caller's to remap) and the law's dissipation totals (global sums, the same on every rank).
/// The one list of them: the parts, the gathered state and a resumed run's globals use it.
void copy_global_objects(const Simulation& from, Simulation& to);

/// The rank's domain of the one-rank simulation `whole` (its particles, settings, clock, walls and
/// projectile, which every rank holds; its links are not copied but created again among the
/// rank's spheres with `interaction_radius`, as Simulation::create_links() made them, so call it
/// before the first step), without the links between two ghosts. Contacts among ghosts are still
/// searched and evaluated (the search knows no owners yet). The domain's Simulation owns the
/// plan's owned spheres and sums its global quantities over `comm` (Simulation::Part; null: this
/// part alone, for parts run in one process without global sums); `comm` must outlive it.
LocalDomain make_local_domain(const Simulation& whole, const parallel::Partition& partition,
                              int rank, double cutoff, double interaction_radius,
                              const parallel::Comm* comm = nullptr, double margin = 0);

/// The rank's part of a run about to start from a sample that rank 0 alone holds, without a whole
/// Simulation (the set-up by regions, docs/PARALLEL.md; collective): `centers` and `radii` are
/// every sphere's in global order on rank 0 and empty on the other ranks. The partition is cut
/// over the ranks from rank 0's centres (rcb_partition_over_ranks: rcb_partition's cuts), rank 0
/// sends each sphere's index, centre and radius to the ranks that hold it (its owner and every
/// rank whose region is within `cutoff`), and each rank makes its plan of what it received
/// (halo_plan_of_held): the plan of halo_plan() of all the centres, the exchange's buffers, and a
/// Simulation with the plan's spheres (entry k is sphere plan.local[k]) at their positions and its
/// part set over `comm`, every other field of theirs left for the caller to set
/// (setup_simulation() with the part); `held_radii` the held spheres' radii in plan order. No rank
/// but rank 0 holds the sample.
LocalDomain make_local_domain_from_root(std::span<const Vec3> centers,
                                        std::span<const double> radii, const parallel::Comm& comm,
                                        double cutoff, double margin,
                                        std::vector<double>& held_radii);

/// The rank's domain of a running simulation `whole` (read from a checkpoint, or gathered): as
/// make_local_domain(), but its links and contacts are `whole`'s, with their history, those
/// between a sphere the rank owns and one it holds, in the same order; the neighbour search runs
/// again at the next step. The count of links broken so far is carried by rank 0 (global counts
/// sum the ranks'). Refused (std::invalid_argument) with the pore-pressure water.
LocalDomain make_local_domain_of_state(const Simulation& whole,
                                       const parallel::Partition& partition, int rank,
                                       double cutoff, const parallel::Comm* comm = nullptr,
                                       double margin = 0);

/// The whole simulation of a decomposed run, on rank 0 (collective; an empty Simulation on the
/// other ranks): every sphere in global order with its state, each link and contact once (as the
/// owner of its first sphere holds it) in global pair order, the settings, clock, walls and
/// projectile, the global count of broken links, the neighbour search due at the next step. What
/// a checkpoint stores of a one-rank run, so that it resumes on any number of ranks.
Simulation gather_simulation(const Decomposition& d, const Simulation& sim,
                             const parallel::Comm& comm);

/// After a step: every ghost takes its owner's position, velocity and spin (the state the next
/// step's forces read); a ghost's own integration, from an incomplete set of interactions, is
/// overwritten.
void exchange_ghosts(Decomposition& d, Simulation& sim, const parallel::Comm& comm);
inline void exchange_ghosts(LocalDomain& d, const parallel::Comm& comm) {
  exchange_ghosts(d, d.sim, comm);
}

/// Migration (collective, between steps, after the exchange): a new partition by recursive
/// bisection of the current positions, every rank's plan for it, and each sphere with its state
/// (and the projectile's shear spring with it) sent to the ranks that hold it under the new plan,
/// each interaction (links and contact candidates, with their history) to the owners of its two
/// spheres by the rank that owns its first sphere. Each rank's arrays are rebuilt in global order
/// and its contact list searched again at the next step; no number of the run changes. The
/// positions of all spheres are gathered on every rank for the partition (24 bytes per sphere).
/// Refused (std::invalid_argument) with the pore-pressure water, whose per-sphere arrays do not
/// migrate yet.
void redistribute(Decomposition& d, Simulation& sim, const parallel::Comm& comm);

/// Whether a sphere of any rank has moved more than margin / 2 since the plan (collective); if so
/// redistribute(). Returns whether it did. Nothing with margin 0.
bool redistribute_if_moved(Decomposition& d, Simulation& sim, const parallel::Comm& comm);
inline bool redistribute_if_moved(LocalDomain& d, const parallel::Comm& comm) {
  return redistribute_if_moved(d, d.sim, comm);
}

}  // namespace satdem
