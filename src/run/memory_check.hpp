// Whether a run fits the memory of its machine, checked before the simulation is built
// (docs/PARALLEL.md, "Memory"): a run that the kernel kills half way through for want of memory
// loses its work, so it is refused up front with the figures. The estimate is the engine's
// footprint per sphere (258 B of sphere arrays, 253 B per link and per contact: 1.78 kB at 10
// links per sphere with one contact each) times measured factors for the set-up's peak: 3.0 for a
// whole sample on one rank, 2.2 for a rank's part on several (each sets up its own region), plus
// rank 0's building of the sample and each rank's slice of a checkpoint.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

namespace satdem {

/// The bytes of one entry of an Interactions' arrays that the estimate counts (a test holds it to
/// the arrays' element sizes).
double interaction_array_bytes();

/// Bytes of the engine per sphere, at links_per_sphere links per sphere (each link stored once).
double engine_bytes_per_sphere(double links_per_sphere);

/// The peak bytes of one rank of a run of `spheres` spheres over `ranks` ranks. One rank: the
/// set-up, 3.0 times the engine's arrays (measured). Several: each rank sets up its own part (its
/// share with a ghost layer of 20 %, 2.2 times the engine's arrays, measured); rank 0 (`root`)
/// builds the sample and hands it out as well (the generator, or the sample file's text, before the
/// parts: whichever is larger); with `checkpoints`, the encoding of the rank's slice of a
/// checkpoint (each rank writes its own). With `by_slices` (sample.generator = "cells", or a
/// sample.file read by slices) no rank holds the whole sample: each makes its share of the
/// packing by cells (0.8 kB per sphere held, measured), or reads and measures its share of the
/// file (less), before its part.
double rank_peak_bytes(double spheres, double links_per_sphere, int ranks, bool checkpoints = false,
                       bool root = false, bool by_slices = false);

/// Null when the ranks on this machine (`ranks_on_node`, rank 0 among them if `root_here`) fit in
/// 90 % of `available_bytes`; otherwise the reason, with the figures and what to do.
std::optional<std::string> memory_shortfall(double spheres, double links_per_sphere, int ranks,
                                            int ranks_on_node, double available_bytes,
                                            bool checkpoints = false, bool root_here = false,
                                            bool by_slices = false);

/// The peak bytes of one rank resuming a checkpoint of `file_bytes` over `ranks` ranks (measured
/// factors of the file's size: of a checkpoint in one file rank 0 reads and decodes the whole
/// state, the others hold their part; of one by slices every rank reads its share of the slices
/// and holds its part), and, as memory_shortfall(), why the ranks on this machine would not fit.
/// The slices of a checkpoint written by slices (`file_bytes` is then its manifest's size): their
/// bytes in all, the largest one's and their count; each of the ranks reads ceil(count / ranks)
/// of them at most.
struct SliceBytes {
  double total = 0, largest = 0;
  std::size_t count = 0;
};
double resume_peak_bytes(double file_bytes, int ranks, bool root, const SliceBytes& slices = {});
std::optional<std::string> resume_memory_shortfall(double file_bytes, int ranks, int ranks_on_node,
                                                   double available_bytes, bool root_here,
                                                   const SliceBytes& slices = {});

/// The memory this process may still use: the smallest of /proc/meminfo's MemAvailable, the room
/// left under its cgroup's limit (memory.max less memory.current) and under its address-space
/// limit (ulimit -v, less what it has mapped), in bytes; infinity where none can be read.
double available_memory_bytes();

}  // namespace satdem
