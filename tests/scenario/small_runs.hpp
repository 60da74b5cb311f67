// Runs of the shipped lab scenarios on a small sample (30 x 30 x 60 mm, about 400 spheres), for
// the tests that check a curve's shape or the quasi-static machinery, not the campaign's numbers.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "cli_helpers.hpp"
#include "run/history.hpp"
#include "run/run_scenario.hpp"
#include "sample/sample_cache.hpp"
#include "scenario/scenario.hpp"

namespace satdem::testing {

/// The small sample's keys (and no links in the VTK files), as `--set` values.
inline std::vector<std::string> small_sample_keys(int history_every) {
  return {"sample.size_m=[0.03,0.03,0.06]", "sample.compacity=0.55", "sample.seed=3",
          "output.vtk_links=false", "output.history_every=" + std::to_string(history_every)};
}

/// Runs scenarios/<file> on the small sample with `overrides` after its keys, into a fresh
/// directory named `dir` (its path into `out_dir` if given); the summary and the history.
inline std::pair<nlohmann::json, History> run_small(const std::string& file, const std::string& dir,
                                                    std::vector<std::string> overrides,
                                                    int history_every = 10,
                                                    std::filesystem::path* out_dir = nullptr) {
  std::vector<std::string> keys = small_sample_keys(history_every);
  keys.insert(keys.end(), overrides.begin(), overrides.end());
  const Scenario s =
      load_scenario(std::filesystem::path(SATDEM_SOURCE_DIR) / "scenarios" / file, keys);
  RunOptions opt;
  opt.sample_cache_dir = sample::sample_cache_dir_from_environment();
  opt.out_dir = fresh_dir(dir);
  if (out_dir) *out_dir = opt.out_dir;
  opt.quiet = true;
  const nlohmann::json summary = run_scenario(s, opt);
  return {summary, History::read_csv(opt.out_dir / "history.csv")};
}

}  // namespace satdem::testing
