// Whether a run fits the memory of its machine, checked before the simulation is built
// (docs/PARALLEL.md, "Memory"): a run that the kernel kills half way through for want of memory
// loses its work, so it is refused up front with the figures. The estimate is the engine's
// measured footprint at the default 12 links per sphere, 1.65-1.69 kB per sphere at 1e6 spheres
// (bench/RESULTS.md: 258 B of sphere arrays and 6 links per sphere of 237 B, 253 B since the link
// history holds 40 B), with one contact of 253 B per sphere allowed for (2.0 kB per sphere in
// all), and the set-up's peak, 2.4 times that (measured: 4.8 kB per sphere). On
// several MPI ranks each rank sets up the whole simulation before it keeps its part (the
// generator by regions is not there yet), so the peak of a rank is the whole sample plus its part.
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

/// The peak bytes of one rank of a run of `spheres` spheres over `ranks` ranks: the set-up of the
/// whole sample (2.4 times the engine's arrays, measured), plus on several ranks the rank's part
/// (its share and a ghost layer of 20 %).
double rank_peak_bytes(double spheres, double links_per_sphere, int ranks);

/// Null when `ranks_on_node` ranks of that peak fit in 90 % of `available_bytes`; otherwise the
/// reason, with the figures and what to do.
std::optional<std::string> memory_shortfall(double spheres, double links_per_sphere, int ranks,
                                            int ranks_on_node, double available_bytes);

/// The memory this process may still use: the smallest of /proc/meminfo's MemAvailable, the room
/// left under its cgroup's limit (memory.max less memory.current) and under its address-space
/// limit (ulimit -v, less what it has mapped), in bytes; infinity where none can be read.
double available_memory_bytes();

}  // namespace satdem
