// The reduction layer of an MPI run (docs/PARALLEL.md): every global quantity a run needs (wall
// forces, stresses, energies, counts) goes through one of these calls, so that a run gives the
// same bits on any number of ranks. Sums are exact (ExactSum) and read once, rounded: the result
// depends on the terms only, not on how they are spread over ranks or in which order they
// arrive. Built without MPI (SATDEM_MPI=OFF) the communicator is one rank and the calls are
// local; the code that uses them is the same.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/exact_sum.hpp"

namespace satdem::parallel {

/// Starts MPI (with MPI_THREAD_FUNNELED: OpenMP threads inside a rank, MPI calls from the main
/// thread) for the life of the object, if satdem was built with MPI and nothing started it; ends
/// it at destruction if it started it. Without MPI it does nothing.
class Environment {
 public:
  Environment(int* argc, char*** argv);
  ~Environment();
  Environment(const Environment&) = delete;
  Environment& operator=(const Environment&) = delete;

 private:
  [[maybe_unused]] bool started_ = false;
};

/// Whether satdem was built with MPI.
bool built_with_mpi();

/// How many ranks the MPI launcher started this process among (OpenMPI's OMPI_COMM_WORLD_SIZE,
/// else PMI_SIZE of MPICH and Slurm's PMI, else the tasks of a Slurm job step that `srun`
/// started, SLURM_STEP_NUM_TASKS), 1 when none did. Read from the environment before MPI starts:
/// the command starts MPI for `run` and `resume` and refuses the others on several ranks
/// (docs/PARALLEL.md).
int launched_rank_count();

/// A communicator: MPI_COMM_WORLD once MPI runs, else a single rank.
class Comm {
 public:
  static Comm world();
  /// This process alone, whatever launched it: one rank, no MPI call (a one-rank reference
  /// computed beside a decomposed one, or work a rank does by itself).
  static Comm single() { return Comm(0, 1, false); }
  int rank() const { return rank_; }
  int size() const { return size_; }

  /// The exact sum of every rank's accumulator, the same on every rank.
  ExactSum sum(const ExactSum& local) const;
  /// The correctly rounded sum of every rank's terms, the same bits on every rank whatever the
  /// number of ranks and the terms' distribution over them.
  double sum(std::span<const double> local_terms) const;
  /// The exact sums of every rank's accumulators, entry by entry, in place: one reduction for
  /// all of them (a step's global sums travel together).
  void sum(std::span<ExactSum> accumulators) const;
  /// Integer sums and extrema (exact by nature); the span form sums entry by entry, in place.
  std::int64_t sum(std::int64_t local) const;
  void sum(std::span<std::int64_t> values) const;
  double max(double local) const;
  double min(double local) const;
  /// Extrema entry by entry, in place (one reduction for all).
  void max(std::span<double> values) const;
  void min(std::span<double> values) const;
  /// Whether `value` is the same bits on every rank (a determinism check).
  bool same_on_every_rank(double value) const;
  /// Point to point: sends out[q] to every rank q with a non-empty out[q] and fills in[q] from
  /// every rank q with a non-empty in[q] (the caller sizes in[q] to what q sends: the halo plans
  /// agree on it). out and in hold size() entries; one rank has nobody to exchange with.
  void exchange(const std::vector<std::vector<double>>& out,
                std::vector<std::vector<double>>& in) const;
  /// Every rank's `local` values, concatenated in rank order, on every rank.
  std::vector<double> all_gather(std::span<const double> local) const;
  /// Point to point with sizes the receivers do not know: sends out[q] to rank q (out holds
  /// size() entries, empty ones send nothing) and returns what every rank sent this one, by
  /// sender. A rank's message to itself is copied.
  std::vector<std::vector<std::byte>> exchange_bytes(
      const std::vector<std::vector<std::byte>>& out) const;
  /// The same, taking the messages: the one to itself is moved, not copied (a migration whose
  /// spheres mostly stay where they are holds them once, not twice). `out` is left emptied or
  /// unspecified.
  std::vector<std::vector<std::byte>> exchange_bytes(
      std::vector<std::vector<std::byte>>&& out) const;
  /// The message of the lowest rank whose `mine` is not empty, on every rank (collective; empty
  /// when no rank has one): how the ranks agree on the first defect any of them found.
  std::string first_message(const std::string& mine) const;
  void barrier() const;
  /// How many ranks of this communicator share this rank's machine (its memory; collective).
  int ranks_on_this_node() const;
  /// The bitwise or of `words` over the ranks on this rank's machine, in place (collective); on
  /// one rank, as they are. (The cores that a machine's ranks may run on: the union of their
  /// affinity masks, run/thread_placement.hpp.)
  void or_on_this_node(std::span<std::uint64_t> words) const;

 private:
  // the MPI build's exchange_bytes (not defined in a build without MPI)
  std::vector<std::vector<std::byte>> exchange_bytes_impl(
      const std::vector<std::vector<std::byte>>& out, std::vector<std::byte>* movable_self) const;
  Comm(int rank, int size, bool mpi) : rank_(rank), size_(size), mpi_(mpi) {}
  int rank_ = 0;
  int size_ = 1;
  [[maybe_unused]] bool mpi_ = false;
};

}  // namespace satdem::parallel
