#include "state/interactions.hpp"

namespace satdem {

namespace {
template <class T>
void compact_array(std::vector<T>& v, const std::vector<std::uint8_t>& keep) {
  std::size_t out = 0;
  for (std::size_t k = 0; k < v.size(); ++k)
    if (keep[k]) v[out++] = v[k];
  v.resize(out);
}
}  // namespace

void Interactions::compact(const std::vector<std::uint8_t>& keep) {
  compact_array(pair, keep);
  compact_array(geometry, keep);
  compact_array(normal, keep);
  compact_array(eps_s, keep);
  compact_array(theta_b, keep);
  compact_array(theta_t, keep);
  compact_array(history, keep);
  compact_array(force_b, keep);
  compact_array(torque_a, keep);
  compact_array(torque_b, keep);
  compact_array(sigma_n, keep);
  compact_array(water_pressure, keep);
  compact_array(damage, keep);
  compact_array(state, keep);
}

}  // namespace satdem
