// satdem impact-study: bad options are refused before anything runs, and a quick study on a tiny
// target writes its summary, report and figures with a fit or the bounds of the ballistic limit.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_helpers.hpp"

namespace fs = std::filesystem;
using namespace satdem::testing;

namespace {

/// The target and projectile of tests/scenario/test_impact.cpp: a 60 x 60 x 30 mm slab (about 440
/// spheres at compacity 0.5) and a 12.7 mm ogive of 20 g.
const std::string kTiny =
    " --set 'sample.size_m=[0.06,0.06,0.03]' --set sample.compacity=0.5 --set sample.seed=3"
    " --set projectile.diameter_m=0.0127 --set projectile.length_m=0.05"
    " --set projectile.mass_kg=0.02 --set test.clamped_rim_m=0";

}  // namespace

TEST(ImpactStudy, BadOptionsNameTheOptionAndRunNothing) {
  const fs::path out = fresh_dir("impact_study_bad");
  struct Case {
    std::string args, expect1, expect2;
  };
  const std::vector<Case> cases = {
      {"--cases sr0,wet", "--cases: unknown saturation case 'wet'", "sr0, sr50, sr100, skin"},
      {"--cases sr0,sr0", "--cases: 'sr0' is given twice", ""},
      {"--velocities 200,-5", "--velocities: -5 is not a striking speed", "(0, inf)"},
      {"--velocities 0", "--velocities: 0 is not a striking speed", "(0, inf)"},
      {"--velocities 200,abc", "--velocities: 'abc' is not a number", "(0, inf)"},
      {"--velocities 300,300", "--velocities: 300 m/s is given twice", ""},
      {"--thick-velocities 100,-1", "--thick-velocities: -1 is not a striking speed", ""},
      {"--thick-m -0.1", "--thick-m: -0.1 is not a thickness", ""},
      {"--set 'projectile.velocity_m_s=[0,0,-100]'", "--set projectile.velocity_m_s",
       "--velocities"},
      {"--set material.saturation=0.3", "--set material.saturation", "--cases"},
      {"--set sample.links_per_sphere=100", "impact-study --set", "[1, 40]"},
      {"--scenario " + std::string(SATDEM_SOURCE_DIR) + "/scenarios/triaxial.toml",
       "the study needs test.type = \"impact\"", ""},
  };
  for (const auto& c : cases) {
    const auto r = run_satdem("impact-study --quick --out " + out.string() + " " + c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find("satdem: error: "), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect1), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect2), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out / "runs")) << c.args << ": nothing may run before the check";
  }
  // a directory that holds a study is kept unless --force
  fs::create_directories(out);
  std::ofstream(out / "summary.json") << "{}\n";
  const auto r = run_satdem("impact-study --quick --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("already holds an impact study"), std::string::npos) << r.output;
  fs::remove_all(out);
}

// End to end (named LabTests.* so that the sanitizer stage, which skips the long runs, skips it):
// 2 cases x 2 speeds against the slab and 2 x 2 against the thick target, 8 small runs.
TEST(LabTests, ImpactStudyQuickOnATinyTarget) {
  const fs::path out = fresh_dir("impact_study_quick");
  const auto r = run_satdem("impact-study --quick -j2 --out " + out.string() +
                            " --velocities 300,600 --cases sr0,sr100" + kTiny);
  ASSERT_EQ(r.status, 0) << r.output;
  // the progress on stderr: runs done of the total, with an ETA
  EXPECT_NE(r.output.find("[ 8/8]"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ETA"), std::string::npos) << r.output;
  const auto s = read_json(out / "summary.json");
  EXPECT_EQ(s["study"], "quick");
  EXPECT_EQ(s["velocities_m_s"], nlohmann::json({300.0, 600.0}));
  EXPECT_EQ(s["thick_velocities_m_s"], nlohmann::json({200.0, 300.0}));
  ASSERT_EQ(s["runs"].size(), 8u);
  // one thick target for the sweep: twice Forrestal's depth at 300 m/s (29.7 mm), 60 mm
  EXPECT_NEAR(s["thick_size_m"][2].get<double>(), 0.06, 1e-12);
  for (const auto& run : s["runs"]) {
    const std::string name = run["name"];
    EXPECT_TRUE(run["completed"].get<bool>()) << name;
    // each run struck at its own speed, with its case's saturation
    const auto rs = read_json(out / "runs" / name / "summary.json");
    EXPECT_DOUBLE_EQ(rs["striking_velocity_m_s"].get<double>(), run["velocity_m_s"].get<double>())
        << name;
    EXPECT_EQ(rs["spheres"], run["spheres"]) << name;
    if (run["sweep"] == "thick") {
      // thick: at least the slab's 30 mm, and a Forrestal depth where the equation applies:
      // m V_s^2 > 4 pi a^3 S f_c, above 258 m/s for this projectile (1327 J / 0.02 kg)
      EXPECT_GE(run["target_thickness_m"].get<double>(), 0.03) << name;
      EXPECT_EQ(run["forrestal_depth_m"].is_number(), run["velocity_m_s"] == 300.0) << name;
    }
  }
  for (const char* c : {"sr0", "sr100"}) {
    const auto& f = s["recht_ipson"][c];
    EXPECT_EQ(f["p"], 2.0) << c;
    EXPECT_EQ(f["runs"], 2) << c;
    if (f["fitted"].get<bool>()) {
      EXPECT_TRUE(f["ballistic_limit_m_s"].is_number()) << c;
      EXPECT_GE(f["ballistic_limit_m_s"].get<double>(), 0.0) << c;
      EXPECT_LE(f["ballistic_limit_m_s"].get<double>(), 300.0) << c;
      EXPECT_TRUE(f["rms_residual_m_s"].is_number()) << c;
    } else {
      EXPECT_TRUE(f["fastest_not_perforating_m_s"].is_number() ||
                  f["slowest_perforating_m_s"].is_number())
          << c;
    }
  }
  EXPECT_TRUE(s["forrestal"]["applies"].get<bool>());
  EXPECT_GT(s["forrestal"]["curve"].size(), 10u);
  const std::string report = read_file(out / "report.md");
  EXPECT_NE(report.find("### sr0"), std::string::npos) << report;
  EXPECT_NE(report.find("### sr100"), std::string::npos) << report;
  EXPECT_TRUE(report.find("Fit (p = 2): **v_bl = ") != std::string::npos ||
              report.find("The ballistic limit ") != std::string::npos)
      << report;
  EXPECT_NE(report.find("p = 2"), std::string::npos);
  EXPECT_NE(report.find("Forrestal"), std::string::npos);
  EXPECT_NE(report.find("200-1200 m/s"), std::string::npos);
  // the figures, drawn by scripts/plot_impact_study.py with Debian's python3-matplotlib
  EXPECT_TRUE(fs::exists(out / "residual_velocity.png")) << read_file(out / "plots.log");
  EXPECT_TRUE(fs::exists(out / "penetration_depth.png")) << read_file(out / "plots.log");
  EXPECT_NE(report.find("![residual_velocity](residual_velocity.png)"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "timing.json"));
  fs::remove_all(out);
}
