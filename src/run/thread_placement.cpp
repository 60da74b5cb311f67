#include "run/thread_placement.hpp"

#include <fmt/format.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cstdlib>

namespace satdem {

std::optional<std::string> oversubscription_warning(const ThreadPlacement& p) {
  // one rank: OpenMP counts its threads against its cores itself and spins less (libgomp's
  // throttled spin); one thread per rank: no OpenMP barrier to spin at
  if (p.ranks_on_node < 2 || p.threads < 2 || p.wait_policy_set) return std::nullopt;
  const int cores = std::max(1, p.cores);
  if (static_cast<long>(p.ranks_on_node) * p.threads <= cores) return std::nullopt;
  const int fit = std::max(1, cores / p.ranks_on_node);
  return fmt::format(
      "{} ranks x {} threads on this machine's {} cores: OpenMP's threads spin at its barriers "
      "and take the cores from the ranks with work (2 ranks x 2 threads on 2 cores ran 20 times "
      "slower than with OMP_WAIT_POLICY=passive; the results are the same either way). Set "
      "OMP_WAIT_POLICY=passive, or give each rank {} thread{} (--threads {})",
      p.ranks_on_node, p.threads, cores, fit, fit == 1 ? "" : "s", fit);
}

std::vector<std::uint64_t> affinity_mask_words() {
  std::vector<std::uint64_t> words((CPU_SETSIZE + 63) / 64, 0);
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) {
    for (int c = 0; c < CPU_SETSIZE; ++c)
      if (CPU_ISSET(c, &set))
        words[static_cast<std::size_t>(c / 64)] |= std::uint64_t{1} << (c % 64);
    return words;
  }
  const long online = std::clamp<long>(sysconf(_SC_NPROCESSORS_ONLN), 1, CPU_SETSIZE);
  for (long c = 0; c < online; ++c)
    words[static_cast<std::size_t>(c / 64)] |= std::uint64_t{1} << (c % 64);
  return words;
}

int cores_in(std::span<const std::uint64_t> words) {
  int n = 0;
  for (const std::uint64_t w : words) n += std::popcount(w);
  return n;
}

bool wait_policy_given() {
  const auto given = [](const char* name) {
    const char* v = std::getenv(name);
    return v != nullptr && *v != '\0';
  };
  return given("OMP_WAIT_POLICY") || given("GOMP_SPINCOUNT");
}

}  // namespace satdem
