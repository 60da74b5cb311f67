// Shared pieces of the checkpoint tests: small scenarios and in-process runs.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../scenario/cli_helpers.hpp"
#include "run/run_scenario.hpp"
#include "scenario/scenario.hpp"

namespace satdem::testing {

/// The small sample every test here uses: about 250 spheres, runs of a fraction of a second.
inline std::vector<std::string> small_sample() {
  return {"sample.size_m=[0.03,0.03,0.06]", "sample.compacity=0.55", "output.progress=false"};
}

inline std::filesystem::path scenario_file(const std::string& name) {
  return std::filesystem::path(SATDEM_SOURCE_DIR) / "scenarios" / name;
}

inline std::filesystem::path short_compression() {
  return std::filesystem::path(SATDEM_TEST_DATA) / "scenario" / "short_compression.toml";
}

inline Scenario load(const std::filesystem::path& file, std::vector<std::string> extra = {}) {
  std::vector<std::string> o = small_sample();
  o.insert(o.end(), extra.begin(), extra.end());
  return load_scenario(file, o);
}

}  // namespace satdem::testing
