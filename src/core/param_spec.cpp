#include "core/param_spec.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace satdem {

namespace {
std::string bound_text(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{:g}", v);
}
}  // namespace

std::string ParamSpec::range_text() const {
  return fmt::format("{}{}, {}{}", min_inclusive && std::isfinite(min) ? "[" : "(", bound_text(min),
                     bound_text(max), max_inclusive && std::isfinite(max) ? "]" : ")");
}

void check_in_range(const ParamSpec& spec, double v, std::string_view where) {
  if (!std::isfinite(v) || !spec.in_range(v)) {
    throw InputError(fmt::format("{}: key '{}' = {:g} is outside the allowed range {} ({}): {}",
                                 where, spec.name, v, spec.range_text(), spec.unit, spec.doc));
  }
}

const ParamSpec* find_spec(const std::vector<ParamSpec>& table, std::string_view name) {
  for (const auto& s : table)
    if (s.name == name) return &s;
  return nullptr;
}

std::string closest_name(std::string_view name, const std::vector<std::string>& candidates) {
  auto distance = [](std::string_view a, std::string_view b) {
    std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
      cur[0] = i;
      for (size_t j = 1; j <= b.size(); ++j) {
        const size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
        cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
      }
      std::swap(prev, cur);
    }
    return prev[b.size()];
  };
  std::string best;
  size_t best_d = std::max<size_t>(3, name.size() / 3) + 1;
  for (const auto& c : candidates) {
    const size_t d = distance(name, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

}  // namespace satdem
