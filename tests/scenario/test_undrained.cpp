// material.water_model = "undrained": one pore pressure for the sample from its volume loss
// beyond material.undrained_closure, carried at the walls. Dry, it is the printed law bit for bit;
// wet, the walls carry the skeleton's stress plus the pressure eq. 27 gives for the water's
// compression, computed here again from the history's strains.
#include <gtest/gtest.h>

#include <cmath>

#include "model/pore_pressure.hpp"
#include "small_runs.hpp"

namespace fs = std::filesystem;
using namespace satdem;
using satdem::testing::run_small;

namespace {

const std::vector<std::string> kHydrostatic = {"test.max_mean_stress_MPa=300"};

}  // namespace

TEST(UndrainedWater, DryRunIsThePrintedLawsBitForBit) {
  fs::path dir_p, dir_u;
  const auto [printed, hp] =
      run_small("hydrostatic.toml", "und_dry_printed", kHydrostatic, 10, &dir_p);
  std::vector<std::string> o = kHydrostatic;
  o.push_back("material.water_model=undrained");
  const auto [undrained, hu] = run_small("hydrostatic.toml", "und_dry_undrained", o, 10, &dir_u);
  ASSERT_EQ(printed["status"], "completed");
  EXPECT_EQ(printed["steps"], undrained["steps"]);
  const std::string a = satdem::testing::read_file(dir_p / "history.csv");
  const std::string b = satdem::testing::read_file(dir_u / "history.csv");
  EXPECT_EQ(a, b) << "no water where S_r = 0: the same run";
}

TEST(UndrainedWater, WallsCarryTheSkeletonAndThePressureOfTheVolumeLost) {
  const double closure = 0.005;  // on this small sample the hydrostatic test passes it near 60 MPa
  std::vector<std::string> o = kHydrostatic;
  o.insert(o.end(), {"material.water_model=undrained", "material.saturation=1",
                     "material.undrained_closure=" + std::to_string(closure)});
  fs::path dir;
  const auto [summary, h] = run_small("hydrostatic.toml", "und_wet", o, 10, &dir);
  ASSERT_EQ(summary["status"], "completed");
  const Scenario sc = load_scenario(fs::path(SATDEM_SOURCE_DIR) / "scenarios" / "hydrostatic.toml",
                                    satdem::testing::small_sample_keys(10));
  const model::LinkParams& p = sc.params;
  const auto pore = satdem::testing::read_csv_columns(dir / "pore_pressure.csv");
  const auto& ex = h.numbers("strain_x");
  const auto& ey = h.numbers("strain_y");
  const auto& ez = h.numbers("strain_z");
  const auto& sx = h.numbers("stress_x_MPa");
  const auto& lw = h.numbers("lw_stress_xx_MPa");
  const auto& u_csv = pore.at("mean_pore_pressure_MPa");
  ASSERT_EQ(u_csv.size(), ex.size());
  std::size_t wet_rows = 0;
  double u_last = 0;
  for (std::size_t r = 0; r < ex.size(); ++r) {
    // the pressure again from the row's strains (9 significant digits in history.csv)
    const double loss = 1 - (1 - ex[r]) * (1 - ey[r]) * (1 - ez[r]);
    const double eta = std::max(0.0, loss - closure) / p.phi_i;
    const double u = 1e-6 * model::mie_gruneisen_pressure(p, eta);
    // pore_pressure.csv has 6 significant digits (5e-6 relative); the strains' 9 digits move
    // eta by about 1e-9, u by about 1e-5 MPa
    EXPECT_NEAR(u_csv[r], u, 1e-5 * u + 1e-4) << "row " << r;
    if (u > 10) {
      ++wet_rows;
      // the skeleton (its Love-Weber stress; history.csv is compression positive) carries the
      // wall's total less u, within the 2 % the LoveWeber.* test allows the skeleton's stress
      // against its walls
      EXPECT_NEAR(lw[r], sx[r] - u, 0.02 * sx[r]) << "row " << r;
    }
    u_last = u;
  }
  EXPECT_GT(wet_rows, 5u) << "the water should carry pressure over the end of the loading";
  EXPECT_GT(u_last, 50.0) << "at 300 MPa past this closure the water carries a good share";
  // the water stiffens the sample: less volume lost at the same total mean stress than dry
  // (0.37 times here, so this only says the water acts) ...
  const auto [dry, hd] = run_small("hydrostatic.toml", "und_wet_dry", kHydrostatic);
  const double ev_wet = summary["final_volumetric_strain"].get<double>();
  EXPECT_LT(ev_wet, 0.95 * dry["final_volumetric_strain"].get<double>());
  // ... and by effective stress: the skeleton (the dry envelope) has lost the volume the dry run
  // has at the mean stress less u. Not to the last digit: the wet skeleton's shear caps use
  // lambda(S_r) once u > 0 and its path is not the dry one's (3.4 % apart, measured); 10 % of a
  // 0.0123 strain is well inside the factor of 2.7 between the total and the effective curve.
  const auto& p_dry = hd.numbers("mean_stress_MPa");
  const auto& ev_dry = hd.numbers("volumetric_strain");
  const double p_eff = h.numbers("mean_stress_MPa").back() - u_last;
  double ev_at = std::nan("");
  for (std::size_t r = 1; r < p_dry.size(); ++r)
    if (p_dry[r] >= p_eff) {
      ev_at = ev_dry[r - 1] +
              (ev_dry[r] - ev_dry[r - 1]) * (p_eff - p_dry[r - 1]) / (p_dry[r] - p_dry[r - 1]);
      break;
    }
  EXPECT_NEAR(ev_wet, ev_at, 0.10 * ev_at) << "effective mean stress " << p_eff << " MPa";
}

TEST(UndrainedWater, CheckpointsAreRefusedWithTheModelsName) {
  // the water's state is not in a checkpoint yet: refused before the run starts, not lost later
  const fs::path out = satdem::testing::fresh_dir("und_ckpt");
  std::string args = "run " +
                     (fs::path(SATDEM_SOURCE_DIR) / "scenarios" / "hydrostatic.toml").string() +
                     " --out " + out.string() +
                     " --quiet --checkpoint-every 10s --set material.water_model=undrained";
  for (const auto& k : satdem::testing::small_sample_keys(10)) args += " --set '" + k + "'";
  const auto r = satdem::testing::run_satdem(args);
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("--checkpoint-every"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"undrained\""), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "history.csv")) << "nothing should have run";
}
