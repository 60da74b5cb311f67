// One declaration per parameter: name, unit, default, allowed range, one line of doc.
// Scenario validation, `satdem params` and docs/PARAMETERS.md are generated from these tables.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace satdem {

struct ParamSpec {
  std::string name;  ///< key as written in files, e.g. "eps_0"
  std::string unit;  ///< SI unit or "-" for dimensionless
  double default_value;
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_inclusive = true;
  bool max_inclusive = true;
  std::string doc;

  bool in_range(double v) const {
    const bool lo = min_inclusive ? v >= min : v > min;
    const bool hi = max_inclusive ? v <= max : v < max;
    return lo && hi;
  }
  /// "[0, 1]", "(0, inf)" ...
  std::string range_text() const;
};

/// Throws InputError "<where>: key '<name>' = <v> is outside the allowed range <range> (<unit>)"
/// when v is not finite or not in range.
void check_in_range(const ParamSpec& spec, double v, std::string_view where);

const ParamSpec* find_spec(const std::vector<ParamSpec>& table, std::string_view name);

/// Closest name by edit distance (for "did you mean"); empty when nothing is close.
std::string closest_name(std::string_view name, const std::vector<std::string>& candidates);

}  // namespace satdem
