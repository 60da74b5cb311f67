#include "state/interactions.hpp"

#include <algorithm>
#include <array>
#include <vector>

namespace satdem {

namespace {

/// The runs of kept entries after the first dropped one: [begin, end) of the source, moved down
/// to the running output position. Links break a few at a time, in the impact's region of the
/// Morton order, so the entries before the first dropped one stay where they are and the rest
/// move as a few long blocks (memmove) instead of one entry at a time.
struct KeptRuns {
  std::vector<std::array<std::size_t, 2>> runs;  ///< source ranges, in order
  std::size_t first_dropped = 0;                 ///< everything before it stays in place
  std::size_t kept = 0;
};

KeptRuns kept_runs(const std::vector<std::uint8_t>& keep) {
  KeptRuns r;
  const std::size_t m = keep.size();
  std::size_t k = 0;
  while (k < m && keep[k]) ++k;
  r.first_dropped = k;
  r.kept = k;
  while (k < m) {
    while (k < m && !keep[k]) ++k;
    const std::size_t begin = k;
    while (k < m && keep[k]) ++k;
    if (k > begin) {
      r.runs.push_back({begin, k});
      r.kept += k - begin;
    }
  }
  return r;
}

template <class T>
void compact_array(std::vector<T>& v, const KeptRuns& r) {
  std::size_t out = r.first_dropped;
  for (const auto& [begin, end] : r.runs) {
    // out <= begin: a move down, which std::copy allows for overlapping ranges
    std::copy(v.begin() + static_cast<std::ptrdiff_t>(begin),
              v.begin() + static_cast<std::ptrdiff_t>(end),
              v.begin() + static_cast<std::ptrdiff_t>(out));
    out += end - begin;
  }
  v.resize(r.kept);
}

}  // namespace

void Interactions::compact(const std::vector<std::uint8_t>& keep) {
  const KeptRuns r = kept_runs(keep);
  compact_array(pair, r);
  compact_array(geometry, r);
  compact_array(normal, r);
  compact_array(eps_s, r);
  compact_array(theta_b, r);
  compact_array(theta_t, r);
  compact_array(history, r);
  compact_array(force_b, r);
  compact_array(torque_a, r);
  compact_array(torque_b, r);
  compact_array(sigma_n, r);
  compact_array(water_pressure, r);
  compact_array(damage, r);
  compact_array(state, r);
}

}  // namespace satdem
