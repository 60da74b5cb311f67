// End-to-end runs of the satdem binary: outputs exist, are deterministic, and are not
// overwritten by accident.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_helpers.hpp"

namespace fs = std::filesystem;
using namespace satdem::testing;

namespace {
// A small sample and a short elastic compression: seconds, not minutes.
const std::string kSmall =
    " --set sample.size_m=[0.03,0.03,0.06] --set sample.compacity=0.55 --quiet";
}  // namespace

TEST(RunOutputs, SampleScenarioWritesItsStatistics) {
  const fs::path out = fresh_dir("sample_stats");
  const fs::path scenario = fs::path(SATDEM_SOURCE_DIR) / "scenarios" / "sample.toml";
  const auto r = run_satdem("run " + scenario.string() + " --out " + out.string() + kSmall);
  ASSERT_EQ(r.status, 0) << r.output;
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json"));
  for (const char* key : {"spheres", "compacity", "links_per_sphere", "anisotropy"})
    EXPECT_TRUE(summary.contains(key)) << key;
  // the shipped sample's key (the recommended model's 10 links per sphere): I_r is searched for
  // it to 0.5 (docs/SAMPLE_FORMAT.md)
  EXPECT_NEAR(summary["links_per_sphere"].get<double>(), 10.0, 0.5);
  EXPECT_TRUE(fs::exists(out / "sample.satdem"));
  EXPECT_TRUE(fs::exists(out / "spheres.pvd"));
  EXPECT_TRUE(fs::exists(out / "links.pvd"));
}

TEST(RunOutputs, SameSeedGivesByteIdenticalOutputs) {
  const fs::path scenario = fs::path(SATDEM_TEST_DATA) / "scenario" / "short_compression.toml";
  std::string outputs[2][3];
  for (int k = 0; k < 2; ++k) {
    const fs::path out = fresh_dir("repeat" + std::to_string(k));
    const auto r = run_satdem("run " + scenario.string() + " --out " + out.string() + " --quiet");
    ASSERT_EQ(r.status, 0) << r.output;
    outputs[k][0] = read_file(out / "history.csv");
    outputs[k][1] = read_file(out / "summary.json");
    outputs[k][2] = read_file(out / "sample.satdem");
  }
  EXPECT_GT(outputs[0][0].size(), 1000u);
  for (int f = 0; f < 3; ++f) EXPECT_EQ(outputs[0][f], outputs[1][f]) << "file " << f;
  // ... and a different seed gives a different run
  const fs::path out = fresh_dir("repeat_seed");
  const auto r = run_satdem("run " + scenario.string() + " --out " + out.string() +
                            " --quiet --set sample.seed=99");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(read_file(out / "history.csv"), outputs[0][0]);
}

TEST(RunOutputs, ExistingRunIsNotOverwrittenWithoutForce) {
  const fs::path scenario = fs::path(SATDEM_SOURCE_DIR) / "scenarios" / "sample.toml";
  const fs::path out = fresh_dir("no_overwrite");
  ASSERT_EQ(run_satdem("run " + scenario.string() + " --out " + out.string() + kSmall).status, 0);
  const std::string before = read_file(out / "summary.json");
  auto r = run_satdem("run " + scenario.string() + " --out " + out.string() + kSmall +
                      " --set sample.seed=5");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--force"), std::string::npos) << r.output;
  EXPECT_EQ(read_file(out / "summary.json"), before);
  r = run_satdem("run " + scenario.string() + " --out " + out.string() + kSmall +
                 " --set sample.seed=5 --force");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(read_file(out / "summary.json"), before);
}

// The last history row is the final state, whatever history_every: with rows every 10^6 steps
// a short run writes the initial row and the final one, and summary.json's final strains are
// that row's (same decimal rounding: the row prints 9 digits).
TEST(RunOutputs, HistoryEndsWithTheFinalState) {
  const fs::path scenario = fs::path(SATDEM_TEST_DATA) / "scenario" / "short_compression.toml";
  const fs::path out = fresh_dir("final_row");
  const auto r = run_satdem("run " + scenario.string() + " --out " + out.string() +
                            " --quiet --set output.history_every=1000000");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string h = read_file(out / "history.csv");
  std::vector<std::string> lines;
  for (std::size_t a = 0, b; (b = h.find('\n', a)) != std::string::npos; a = b + 1)
    lines.push_back(h.substr(a, b - a));
  ASSERT_EQ(lines.size(), 3u) << h;  // header, step 0, final state
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json"));
  EXPECT_EQ(lines[2].substr(0, lines[2].find(',')),
            std::to_string(summary["steps"].get<long long>()));
  // axial_strain is the 4th column
  std::size_t p = 0;
  for (int k = 0; k < 3; ++k) p = lines[2].find(',', p) + 1;
  const double axial = std::stod(lines[2].substr(p, lines[2].find(',', p) - p));
  EXPECT_NEAR(axial, summary["final_axial_strain"].get<double>(), 1e-8 * std::abs(axial));
  EXPECT_NEAR(axial, 0.0004, 0.0004 * 0.01);  // the scenario's max_axial_strain, reached
}
