// Short regressions of each laboratory test on a small sample with the calibrated parameters:
// the shape of each curve (MODEL.md 9), not its numbers (those are the campaign's business).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "campaign/calibrate.hpp"
#include "cli_helpers.hpp"
#include "run/history.hpp"
#include "run/run_scenario.hpp"
#include "sample/sample_cache.hpp"
#include "scenario/scenario.hpp"
#include "small_runs.hpp"

namespace fs = std::filesystem;
using namespace satdem;
using satdem::testing::run_small;

namespace {}  // namespace

TEST(LabTests, UniaxialCompressionIsLinearThenPeaks) {
  // past the shipped scenario's end (0.45 %): on this small sample the top is a plateau to about
  // 0.6 %. At 4 times the shipped rate: the shape, not the converged numbers, is what is checked
  // here (the campaign's half-rate runs check the convergence), and the smaller sample's shorter
  // wave transit keeps it about as quasi-static as the default sample at 1.25 /s.
  const auto [summary, h] =
      run_small("uniaxial_compression.toml", "lab_uc",
                {"test.stop_fraction_of_peak=0.9", "test.max_axial_strain=0.012",
                 "test.strain_rate_per_s=2.5"});
  ASSERT_EQ(summary["status"], "completed");
  const auto eps = h.numbers("axial_strain"), sig = h.numbers("stress_z_MPa");
  const double peak = summary["compressive_strength_MPa"].get<double>();
  ASSERT_GT(peak, 1.0);
  // a peak, then softening: the run ends on the fall, or at least well below the peak
  EXPECT_LT(sig.back(), 0.95 * peak);
  EXPECT_LT(summary["axial_strain_at_peak"].get<double>(), eps.back());
  // elastic slope: the secant moduli at 10 % and 30 % of the peak agree within 10 % (the small
  // sample's start-up transient and first damage make them differ by a few %)
  auto secant_at = [&](double fraction) {
    for (std::size_t i = 1; i < sig.size(); ++i)
      if (sig[i] >= fraction * peak) return sig[i] / eps[i];
    return std::nan("");
  };
  EXPECT_NEAR(secant_at(0.1), secant_at(0.3), 0.1 * secant_at(0.3));
  // the sample dilates laterally: strain_x (compression positive) goes negative
  EXPECT_LT(h.numbers("strain_x").back(), 0.0);
}

TEST(LabTests, UniaxialTensionPeaksAndSoftens) {
  // 4 times the shipped rate, as above
  const auto [summary, h] =
      run_small("uniaxial_tension.toml", "lab_ut",
                {"test.stop_fraction_of_peak=0.5", "test.strain_rate_per_s=0.25"});
  EXPECT_EQ(summary["end_reason"], "stress fell below stop_fraction_of_peak of the peak");
  EXPECT_GT(summary["tensile_strength_MPa"].get<double>(), 0.5);
  EXPECT_GT(summary["broken_links"].get<double>(), 0.0);
}

TEST(LabTests, HydrostaticCurveIsMonotone) {
  const auto [summary, h] = run_small(
      "hydrostatic.toml", "hy", {"test.max_mean_stress_MPa=200", "test.strain_rate_per_s=20"});
  EXPECT_EQ(summary["end_reason"], "max_mean_stress reached");
  const auto p = h.numbers("mean_stress_MPa"), ev = h.numbers("volumetric_strain");
  ASSERT_GT(p.size(), 20u);
  for (std::size_t i = 1; i < p.size(); ++i) {
    EXPECT_GE(ev[i], ev[i - 1]);
    // a wave-borne wiggle of the wall stress is allowed, not a fall: 1 MPa in a 200 MPa test
    EXPECT_GE(p[i], p[i - 1] - 1.0) << "row " << i;
  }
  // the three axes are loaded alike
  const auto sx = h.numbers("stress_x_MPa"), sz = h.numbers("stress_z_MPa");
  EXPECT_NEAR(sx.back(), sz.back(), 0.1 * sz.back());
}

TEST(LabTests, TriaxialServoHoldsTheConfiningPressure) {
  const double pc = 50;
  const auto [summary, h] = run_small("triaxial.toml", "lab_tx",
                                      {"test.confining_pressure_MPa=50",
                                       "test.strain_rate_per_s=20", "test.max_axial_strain=0.01"});
  EXPECT_EQ(summary["end_reason"], "max_axial_strain reached");
  const auto phase = h.texts("phase");
  const auto sx = h.numbers("stress_x_MPa"), sy = h.numbers("stress_y_MPa"),
             q = h.numbers("deviatoric_stress_MPa"),
             dev_strain = h.numbers("deviatoric_axial_strain");
  int checked = 0;
  for (std::size_t i = 0; i < phase.size(); ++i) {
    if (phase[i] != "deviatoric" || dev_strain[i] < 0.001) continue;  // the servo's first response
    EXPECT_NEAR(sx[i], pc, 0.01 * pc) << "row " << i;                 // within 1 % of P_c
    EXPECT_NEAR(sy[i], pc, 0.01 * pc) << "row " << i;
    ++checked;
  }
  EXPECT_GT(checked, 10);
  EXPECT_GT(summary["peak_deviatoric_stress_MPa"].get<double>(), 10.0);
  EXPECT_GT(q.back(), 0.0);
}

TEST(LabTests, OedometricKeepsTheLateralWallsFixed) {
  const auto [summary, h] = run_small("oedometric.toml", "lab_oe",
                                      {"test.max_axial_strain=0.01", "test.strain_rate_per_s=20"});
  const auto ex = h.numbers("strain_x"), ey = h.numbers("strain_y"),
             p = h.numbers("mean_stress_MPa");
  for (std::size_t i = 0; i < ex.size(); ++i) {
    EXPECT_EQ(ex[i], 0.0);
    EXPECT_EQ(ey[i], 0.0);
  }
  EXPECT_GT(p.back(), p[p.size() / 2]);
  // uniaxial strain: the axial stress exceeds the lateral ones
  EXPECT_GT(h.numbers("stress_z_MPa").back(), h.numbers("stress_x_MPa").back());
}

// satdem calibrate on a small sample: the parameters it writes must make an independent run of
// the shipped uniaxial compression and tension scenarios (the runs the campaign's report
// measures, with their own output and stop settings) show the values the calibration reports,
// and those must be within the calibration's tolerances of the targets. Up to the peak the
// independent run is the same deterministic computation as the calibration's last run (same
// sample, parameters, rate and row spacing; only the post-peak stop differs), so its E, nu and
// strengths agree to 1e-6 relative (rounding of the summary's decimal output only). Targets are
// deliberately not R30A7's, so the test cannot pass on the shipped parameters.
TEST(LabTests, CalibrationReachesTheTargetsTheReportMeasures) {
  // Faster than the shipped quasi-static rates (the test is about the calibration and the report
  // measuring the same thing, which holds at any rate): compression 5/s, tension 1/s.
  const std::vector<std::string> small = {"sample.size_m=[0.03,0.03,0.06]", "sample.compacity=0.55",
                                          "sample.seed=3", "output.vtk_links=false"};
  std::vector<std::string> small_uc = small, small_ut = small;
  small_uc.push_back("test.strain_rate_per_s=5");
  small_ut.push_back("test.strain_rate_per_s=1");
  const fs::path scenarios = fs::path(SATDEM_SOURCE_DIR) / "scenarios";
  const Scenario base = load_scenario(scenarios / "uniaxial_compression.toml", small_uc);
  const sample::Sample smp = build_sample(base, sample::sample_cache_dir_from_environment());
  CalibrationTargets t;
  t.young_modulus = 24e9;
  t.poisson_ratio = 0.2;
  t.tensile_strength = 2.6e6;
  t.compressive_strength = 28e6;
  const CalibrationOptions opt;
  const Scenario tension = load_scenario(scenarios / "uniaxial_tension.toml", small_ut);
  const CalibrationResult r = calibrate(base, tension, smp, t, opt);
  EXPECT_NEAR(r.achieved.young_modulus / t.young_modulus, 1, opt.modulus_tolerance);
  EXPECT_NEAR(r.achieved.compressive_strength / t.compressive_strength, 1, opt.strength_tolerance);
  EXPECT_NEAR(r.achieved.tensile_strength / t.tensile_strength, 1, opt.strength_tolerance);
  // nu is fitted on the elastic law (stage 1) and only reported here: the report's tolerance
  EXPECT_NEAR(r.achieved.poisson_ratio, t.poisson_ratio, 0.03);

  auto independent = [&](const char* file, const std::vector<std::string>& sets) {
    Scenario s = load_scenario(scenarios / file, sets);
    s.params = r.params;
    RunOptions o;
    o.sample_cache_dir = sample::sample_cache_dir_from_environment();
    o.out_dir = satdem::testing::fresh_dir(std::string("calib_") + file);
    o.quiet = true;
    return run_scenario(s, o);
  };
  const nlohmann::json uc = independent("uniaxial_compression.toml", small_uc);
  EXPECT_NEAR(1e9 * uc["young_modulus_GPa"].get<double>() / r.achieved.young_modulus, 1, 1e-6);
  EXPECT_NEAR(uc["poisson_ratio"].get<double>() / r.achieved.poisson_ratio, 1, 1e-6);
  EXPECT_NEAR(1e6 * uc["compressive_strength_MPa"].get<double>() / r.achieved.compressive_strength,
              1, 1e-6);
  const nlohmann::json ut = independent("uniaxial_tension.toml", small_ut);
  EXPECT_NEAR(1e6 * ut["tensile_strength_MPa"].get<double>() / r.achieved.tensile_strength, 1,
              1e-6);
}

// The hydrostatic stage of the recommended model (pore-pressure water): it fits
// material.water_closure to the dry/saturated difference at 600 MPa, writes it into the parameter
// file's [material] table, and a scenario reading that file gives, in two independent runs of the
// shipped hydrostatic scenario (history.csv, 9 digits), the difference the stage reports. On this
// 249-sphere sample the shipped closure gives 0.11 and the difference levels off near 0.19 (the
// many spheres at its faces have few neighbours), so the target is 0.16, not the paper's 0.25,
// and the shipped closure cannot pass by being left alone; the stage's tolerance is 0.01 on the
// difference (calibrate.cpp). Same computation up to 600 MPa (same sample, parameters, rate and
// row spacing, the closure written to the bit), so the runs agree to the CSV's 9 digits.
TEST(LabTests, HydrostaticStageFitsThePoreWaterClosure) {
  const std::vector<std::string> small = {"sample.size_m=[0.03,0.03,0.06]", "sample.compacity=0.55",
                                          "sample.seed=3", "output.history_every=20",
                                          "test.max_mean_stress_MPa=610"};
  const fs::path scenarios = fs::path(SATDEM_SOURCE_DIR) / "scenarios";
  const Scenario hydro = load_scenario(scenarios / "hydrostatic.toml", small);
  ASSERT_EQ(hydro.water_model, model::WaterModel::PorePressure);
  const sample::Sample smp = build_sample(hydro, sample::sample_cache_dir_from_environment());
  CalibrationTargets t;
  t.hydro_600_relative_difference = 0.16;
  CalibrationResult r;
  r.params = hydro.params;
  r.water_closure = hydro.pore.closure;
  calibrate_hydrostatic(hydro, smp, t, CalibrationOptions{}, r);
  ASSERT_TRUE(r.water_closure.has_value());
  EXPECT_NE(*r.water_closure, hydro.pore.closure);
  EXPECT_NEAR(r.achieved.hydro_600_relative_difference, 0.16, 0.01);
  EXPECT_EQ(r.params.eps_pl, hydro.params.eps_pl);  // the skeleton's law is not what it fits

  const fs::path dir = satdem::testing::fresh_dir("calib_hydro");
  fs::create_directories(dir);
  std::ofstream(dir / "fitted.toml") << calibration_toml(r, t, smp);
  auto ev600 = [&](double saturation) {
    std::vector<std::string> sets = small;
    sets.push_back("material.params_file=\"" + (dir / "fitted.toml").string() + "\"");
    sets.push_back("material.saturation=" + std::to_string(saturation));
    const Scenario s = load_scenario(scenarios / "hydrostatic.toml", sets);
    EXPECT_EQ(s.pore.closure, *r.water_closure);
    RunOptions o;
    o.sample_cache_dir = sample::sample_cache_dir_from_environment();
    o.out_dir = dir / ("sr" + std::to_string(int(saturation)));
    o.quiet = true;
    (void)run_scenario(s, o);
    return volumetric_strain_at_mean_stress(o.out_dir / "history.csv", 600);
  };
  const double dry = ev600(0), sat = ev600(1);
  EXPECT_NEAR(dry / r.achieved.hydro_600_ev_dry, 1, 1e-6);
  EXPECT_NEAR(sat / r.achieved.hydro_600_ev_saturated, 1, 1e-6);
  EXPECT_NEAR((dry - sat) / dry, r.achieved.hydro_600_relative_difference, 1e-5);
}

// material.water_lambda_gate (docs/CALIBRATION.md, row 39): at S_r = 1 a sphere's water carries
// pressure exactly where its compaction is past the closure, so the two gates give the same run
// to the bit (the calibration, made at S_r 0 and 1, does not depend on the gate); at S_r = 0.44
// the water waits for its air to close, and the gate on the compaction alone gives the shear cap
// lambda(0.44) < lambda_0 where the free porosity has closed: a lower peak. Triaxial 100 MPa on
// the small sample to 3 % of deviatoric strain (the peak is near 2-4 % at 100 MPa).
TEST(LabTests, LambdaGateOnTheCompactionChangesOnlyPartlySaturatedRuns) {
  auto run = [](const std::string& dir, double sr, const char* gate) {
    return satdem::testing::run_small(
        "triaxial.toml", dir,
        {"test.confining_pressure_MPa=100", "test.max_axial_strain=0.03",
         "material.saturation=" + std::to_string(sr),
         std::string("material.water_lambda_gate=\"") + gate + "\""});
  };
  const auto [sat_p, hist_sat_p] = run("gate_sat_pressure", 1.0, "pressure");
  const auto [sat_c, hist_sat_c] = run("gate_sat_compaction", 1.0, "compaction");
  for (const char* col : {"deviatoric_stress_MPa", "volumetric_strain", "broken_links"})
    EXPECT_EQ(hist_sat_p.numbers(col), hist_sat_c.numbers(col)) << col;
  const auto [part_p, hist_part_p] = run("gate_part_pressure", 0.44, "pressure");
  const auto [part_c, hist_part_c] = run("gate_part_compaction", 0.44, "compaction");
  const double qp = part_p["peak_deviatoric_stress_MPa"].get<double>(),
               qc = part_c["peak_deviatoric_stress_MPa"].get<double>();
  EXPECT_LT(qc, qp) << "the gate on the compaction must lower the partly saturated peak";
}

// The calibration's root finder: a monotone function's root to the tolerance, in either
// direction; a function that is not monotone (the saturated 600 MPa peak against the
// shear-enhanced compaction has a minimum) ends within its evaluations with the best point seen,
// instead of expanding back and forth between points it has already simulated.
TEST(SolveMonotone, RootOfEitherDirectionAndEndsOnAMinimum) {
  int evals = 0;
  const double up =
      satdem::solve_monotone([](double x) { return x * x; }, 1.0, 2.0, 9.0, 1e-9, 40, &evals);
  EXPECT_NEAR(up, 3.0, 1e-6);
  const double down =
      satdem::solve_monotone([](double x) { return 1.0 / x; }, 1.0, 2.0, 0.125, 1e-9, 40, &evals);
  EXPECT_NEAR(down, 8.0, 1e-6);
  // (x - 0.6)^2 + 260 never reaches 250: its values at 0.5, 1 and 0.25 send a bracketing search
  // back to 0.5 and 1 again
  int calls = 0;
  const double best = satdem::solve_monotone(
      [&](double x) {
        ++calls;
        return 1000 * (x - 0.6) * (x - 0.6) + 260;
      },
      0.5, 1.0, 250.0, 5.0, 6, &evals);
  EXPECT_LE(calls, 6);
  EXPECT_EQ(best, 0.5);  // the best of the points it met (0.25, 0.5, 1)
}
