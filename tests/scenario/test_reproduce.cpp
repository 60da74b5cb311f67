// satdem reproduce --set: overrides checked before anything runs, and applied to every run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_helpers.hpp"

namespace fs = std::filesystem;
using namespace satdem::testing;

TEST(Reproduce, SetIsCheckedBeforeAnythingRuns) {
  const fs::path out = fresh_dir("reproduce_bad_set");
  auto r =
      run_satdem("reproduce --quick --out " + out.string() + " --set sample.links_per_sphere=100");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("reproduce --set"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("sample.links_per_sphere"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[1, 40]"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "runs")) << "nothing may run before the overrides are checked";

  r = run_satdem("reproduce --quick --out " + out.string() + " --set test.no_such_key=1");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("no_such_key"), std::string::npos) << r.output;

  // a relative parameter file is the user's: resolved against the working directory
  r = run_satdem("reproduce --quick --out " + out.string() +
                 " --set material.params_file=no_such_params.toml");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find((fs::current_path() / "no_such_params.toml").string()), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out / "runs"));
}

// A campaign run (named LabTests.* so that the sanitizer stage, which skips the long runs, skips
// it).
TEST(LabTests, ReproduceSetReachesEveryRun) {
  const fs::path out = fresh_dir("reproduce_set");
  // The plot script is run with $SATDEM_PYTHON: here a stand-in that records its arguments and
  // fails, so the report must say the plots failed with its status.
  const fs::path fake = fresh_dir("reproduce_fake_python");
  fs::create_directories(fake);
  std::ofstream(fake / "python") << "#!/bin/sh\necho \"$@\" >> '" << (fake / "args").string()
                                 << "'\nexit 3\n";
  fs::permissions(fake / "python", fs::perms::owner_all);
  ::setenv("SATDEM_PYTHON", (fake / "python").c_str(), 1);
  // Short runs: what is checked is that the overrides reach every run, not the targets; the
  // strain, stress and rate keys apply to every run after its own (the hydrostatic runs' 660 MPa).
  const auto r = run_satdem("reproduce --quick -j2 --out " + out.string() +
                            " --set sample.links_per_sphere=10 --set test.strain_rate_per_s=20"
                            " --set test.max_axial_strain=0.001 --set test.max_mean_stress_MPa=50"
                            " --set time.damping=0.3");
  ::unsetenv("SATDEM_PYTHON");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto summary = read_json(out / "summary.json");
  ASSERT_EQ(summary["overrides"].size(), 5u);
  EXPECT_EQ(summary["overrides"][0], "sample.links_per_sphere=10");
  const std::string report = read_file(out / "report.md");
  EXPECT_NE(report.find("`sample.links_per_sphere=10`"), std::string::npos);
  // the report states the damping the runs used, not the shipped scenarios' 0.4
  EXPECT_NE(report.find("Cundall local damping: 0.3 on every run."), std::string::npos) << report;
  EXPECT_EQ(report.find("0.4 on every run"), std::string::npos);
  // the figures: the interpreter of SATDEM_PYTHON, given the script, the campaign and its targets
  EXPECT_NE(report.find("The plot script failed (status 3)"), std::string::npos) << report;
  const std::string args = read_file(fake / "args");
  EXPECT_NE(args.find("scripts/plot_campaign.py " + out.string()), std::string::npos) << args;
  EXPECT_NE(args.find("validation/targets.toml"), std::string::npos) << args;
  // both laws by default: the printed law's campaign in printed_law/ with its variant's keys
  // before the user's (so the user's 10 links reach it too), and the comparison script given the
  // two campaigns, whose failure the report states
  EXPECT_NE(args.find("scripts/plot_campaign.py " + (out / "printed_law").string()),
            std::string::npos)
      << args;
  EXPECT_NE(args.find("scripts/compare_campaigns.py " + (out / "printed_law").string() + " " +
                      out.string() + " " + out.string()),
            std::string::npos)
      << args;
  EXPECT_NE(report.find("## The printed law beside it"), std::string::npos) << report;
  EXPECT_NE(report.find("The comparison script failed (status 3)"), std::string::npos) << report;
  EXPECT_EQ(summary["law"], "recommended model");
  EXPECT_TRUE(summary["law_keys"].empty());
  const auto printed = read_json(out / "printed_law" / "summary.json");
  EXPECT_EQ(printed["law"], "printed law");
  std::string keys;
  for (const auto& k : printed["law_keys"]) keys += k.get<std::string>() + " ";
  for (const char* k : {"material.water_model=\"printed\"", "link.shear_compaction=0.0",
                        "sample.links_per_sphere=12.0", "params/r30a7.toml"})
    EXPECT_NE(keys.find(k), std::string::npos) << k << " in " << keys;
  EXPECT_EQ(
      summary["printed_law"]["judged"],
      printed["targets"].size() -
          std::count_if(printed["targets"].begin(), printed["targets"].end(),
                        [](const auto& t) { return t["pass"].is_null() || t["value"].is_null(); }));
  for (const auto& run : printed["runs"]) {
    const auto s =
        read_json(out / "printed_law" / "runs" / run["name"].get<std::string>() / "summary.json");
    EXPECT_NEAR(s["links_per_sphere"].get<double>(), 10.0, 0.1) << run["name"];
    EXPECT_FALSE(s.contains("pore_water")) << run["name"] << ": the printed water";
  }
  std::size_t runs = 0;
  for (const auto& run : summary["runs"]) {
    const auto s = read_json(out / "runs" / run["name"].get<std::string>() / "summary.json");
    // I_r is searched for the target count; the sample's count is within a few hundredths of it
    // (12.00 for the default target on this sample)
    EXPECT_NEAR(s["links_per_sphere"].get<double>(), 10.0, 0.1) << run["name"];
    EXPECT_NEAR(s["strain_rate_per_s"].get<double>(), 20.0, 1e-9) << run["name"];
    EXPECT_EQ(s["damping"].get<double>(), 0.3) << run["name"];
    EXPECT_EQ(s["pore_water"]["water_model"], "pore_pressure") << run["name"];
    ++runs;
  }
  EXPECT_GE(runs, 6u);
}
