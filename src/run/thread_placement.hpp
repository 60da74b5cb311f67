// Whether the OpenMP threads of the MPI ranks on one machine outnumber the cores they may run on
// while OpenMP spins at its barriers (docs/PARALLEL.md, "Choosing ranks and threads"). OpenMP's
// threads wait for each other at a barrier by spinning first (libgomp's default, OMP_WAIT_POLICY
// unset); a process alone with more threads than its cores is throttled by OpenMP itself, but
// OpenMP does not see the other ranks: 2 ranks x 2 threads on 2 cores spin for the cores that the
// rank with work needs (the triaxial run of tests/scenario/mpi_run.sh took 55.7 s against 2.8 s
// with OMP_WAIT_POLICY=passive, the same numbers either way; bench/RESULTS.md). So a run placed so
// warns once, with what to do.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace satdem {

struct ThreadPlacement {
  int ranks_on_node = 1;  ///< the MPI ranks on this machine, this one included
  int threads = 1;        ///< OpenMP threads per rank
  int cores = 1;          ///< the cores these ranks may run on: the union of their affinity masks
  bool wait_policy_set = false;  ///< OMP_WAIT_POLICY or GOMP_SPINCOUNT given by the user
};

/// Null unless several ranks of several threads each outnumber their cores with OpenMP's default
/// wait; otherwise the warning (the figures, the cost, and the two remedies).
std::optional<std::string> oversubscription_warning(const ThreadPlacement& p);

/// This process's affinity mask (sched_getaffinity) as 64-bit words, bit c of word c / 64 for
/// core c; all the online cores where it cannot be read.
std::vector<std::uint64_t> affinity_mask_words();
/// The cores a mask holds.
int cores_in(std::span<const std::uint64_t> words);
/// Whether the user chose OpenMP's wait: OMP_WAIT_POLICY or GOMP_SPINCOUNT set, not empty.
bool wait_policy_given();

}  // namespace satdem
