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
}

TEST(RunOutputs, SampleScenarioWritesItsStatistics) {
  const fs::path out = fresh_dir("sample_stats");
  const fs::path scenario = fs::path(SATDEM_SOURCE_DIR) / "scenarios" / "sample.toml";
  const auto r = run_satdem("run " + scenario.string() + " --out " + out.string() + kSmall);
  ASSERT_EQ(r.status, 0) << r.output;
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json"));
  for (const char* key : {"spheres", "compacity", "links_per_sphere", "anisotropy"}) EXPECT_TRUE(summary.contains(key)) << key;
  EXPECT_NEAR(summary["links_per_sphere"].get<double>(), 12.0, 0.5);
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
  const auto r = run_satdem("run " + scenario.string() + " --out " + out.string() + " --quiet --set sample.seed=99");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(read_file(out / "history.csv"), outputs[0][0]);
}

TEST(RunOutputs, ExistingRunIsNotOverwrittenWithoutForce) {
  const fs::path scenario = fs::path(SATDEM_SOURCE_DIR) / "scenarios" / "sample.toml";
  const fs::path out = fresh_dir("no_overwrite");
  ASSERT_EQ(run_satdem("run " + scenario.string() + " --out " + out.string() + kSmall).status, 0);
  const std::string before = read_file(out / "summary.json");
  auto r = run_satdem("run " + scenario.string() + " --out " + out.string() + kSmall + " --set sample.seed=5");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--force"), std::string::npos) << r.output;
  EXPECT_EQ(read_file(out / "summary.json"), before);
  r = run_satdem("run " + scenario.string() + " --out " + out.string() + kSmall + " --set sample.seed=5 --force");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(read_file(out / "summary.json"), before);
}
