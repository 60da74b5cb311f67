// Reading the summary.json files of child runs: the campaign, the calibration, the rate checks
// and the impact study all read numbers that may be missing (a run that failed) as NaN.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace satdem {

/// The JSON document in `file`; null if the file cannot be opened or does not parse.
inline nlohmann::json read_json_or_null(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return nlohmann::json();
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nlohmann::json();
  }
}

/// j[key] as a double; NaN when j is not an object, lacks the key or holds no number there.
inline double json_number(const nlohmann::json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>()
                                                                : std::nan("");
}

/// v as a JSON number, or null when it is not finite (JSON has no NaN).
inline nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

}  // namespace satdem
