#include "run/memory_check.hpp"

#include <fmt/format.h>
#include <sys/resource.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <limits>
#include <sstream>

namespace satdem {

namespace {
constexpr double kSphereArrays = 258;  ///< B per sphere (bench/RESULTS.md, section 3)
/// B per link: the 14 arrays of an interaction (237 B, 221 before the link history gained the
/// shear-enhanced compaction's two values) and its two entries in the gather's adjacency (2 x 8 B):
/// 253 B, the 237 B of capacity per link bench/RESULTS.md measured plus those 16 B
constexpr double kInteractionArrays = 237;
constexpr double kBytesPerLink = kInteractionArrays + 2 * sizeof(std::int64_t);
/// contact entries per sphere allowed for: none at the start (the engine measured 1,648-1,688 B
/// per sphere at 1e6, against 258 + 6 x 237 = 1,680 for the spheres and links alone, with the
/// history of that date), about one
/// per sphere once a compressed sample has cracked
constexpr double kContactsPerSphere = 1;
constexpr double kGhostShare = 0.2;  ///< a rank's ghosts, against its own spheres
/// A run's peak against the engine's arrays: the set-up (the generator's structures, the link
/// search, the stability limit's Lanczos vectors, the first VTK files' text) holds more than the
/// engine alone. Measured (2026-12-20, `/usr/bin/time -v satdem run scenarios/triaxial.toml
/// --set time.max_steps=1`, 2 threads, maximum resident set): 370 MB at 76,287 spheres and
/// 1,233 MB at 257,658, 4.76 kB per sphere between them, 2.35 times the 2.03 kB of
/// engine_bytes_per_sphere(12) (before the 40-byte link history: 357 and 1,190 MB, 4.58 kB).
constexpr double kSetupFactor = 2.4;
constexpr double kUsable = 0.9;  ///< of the available memory

/// A number read from the first line of a file, or a negative value.
double read_number(const char* path) {
  std::ifstream f(path);
  std::string word;
  if (!(f >> word)) return -1;
  try {
    return std::stod(word);
  } catch (...) {
    return -1;  // "max" (no limit) or not a number
  }
}
}  // namespace

double interaction_array_bytes() { return kInteractionArrays; }

double engine_bytes_per_sphere(double links_per_sphere) {
  return kSphereArrays + 0.5 * links_per_sphere * kBytesPerLink +
         kContactsPerSphere * kBytesPerLink;
}

double rank_peak_bytes(double spheres, double links_per_sphere, int ranks) {
  const double per_sphere = engine_bytes_per_sphere(links_per_sphere);
  const double setup = kSetupFactor * spheres * per_sphere;  // the whole sample, on every rank
  if (ranks <= 1) return setup;
  return setup + (1 + kGhostShare) * spheres * per_sphere / ranks;
}

std::optional<std::string> memory_shortfall(double spheres, double links_per_sphere, int ranks,
                                            int ranks_on_node, double available_bytes) {
  const double peak = rank_peak_bytes(spheres, links_per_sphere, ranks);
  const double need = peak * std::max(1, ranks_on_node);
  if (!(need > kUsable * available_bytes)) return std::nullopt;
  const double gb = 1e-9;
  std::string where = ranks > 1
                          ? fmt::format(
                                " on each of the {} ranks on this machine (each sets up the whole "
                                "sample before it keeps its part)",
                                ranks_on_node)
                          : std::string();
  return fmt::format(
      "the run needs about {:.1f} GB{} ({:.3g} spheres at about {:.1f} kB each while it is set "
      "up, {:.0f} links per sphere), {:.1f} GB in all, but {:.1f} GB of memory is available (90 % "
      "of it may be used): use a smaller sample, larger spheres{}",
      gb * peak, where, spheres, 1e-3 * kSetupFactor * engine_bytes_per_sphere(links_per_sphere),
      links_per_sphere, gb * need, gb * available_bytes,
      ranks > 1 ? ", or fewer ranks per machine (more threads each)" : ", or a larger machine");
}

double available_memory_bytes() {
  double available = std::numeric_limits<double>::infinity();
  std::ifstream meminfo("/proc/meminfo");
  for (std::string line; std::getline(meminfo, line);) {
    if (line.rfind("MemAvailable:", 0) != 0) continue;
    std::istringstream in(line.substr(13));
    double kb = 0;
    if (in >> kb) available = 1024 * kb;
    break;
  }
  // an address-space limit (ulimit -v) less what this process has mapped already
  rlimit as{};
  if (::getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY) {
    std::ifstream status("/proc/self/status");
    double mapped = 0;
    for (std::string line; std::getline(status, line);)
      if (line.rfind("VmSize:", 0) == 0) {
        std::istringstream in(line.substr(7));
        in >> mapped;
        mapped *= 1024;
      }
    available = std::min(available, std::max(0.0, double(as.rlim_cur) - mapped));
  }
  const double limit = read_number("/sys/fs/cgroup/memory.max");
  const double used = read_number("/sys/fs/cgroup/memory.current");
  if (limit > 0 && used >= 0) available = std::min(available, std::max(0.0, limit - used));
  return available;
}

}  // namespace satdem
