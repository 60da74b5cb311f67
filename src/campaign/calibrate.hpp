// Calibration of the link parameters to macroscopic targets (MODEL.md 3, paper 4.2.1): the link
// moduli E and G from simulated elastic uniaxial compressions (targets E and nu), then
// optionally eps_0 from uniaxial tension (target f_t) and C_0 from uniaxial compression
// (target f_c), each by a bracketing root-finder on the default (or given) sample.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "model/link_params.hpp"
#include "sample/sample.hpp"
#include "scenario/scenario.hpp"

namespace satdem {

struct CalibrationTargets {
  double young_modulus = 30e9;  ///< [Pa]
  double poisson_ratio = 0.20;
  double tensile_strength = 3.2e6;      ///< [Pa]
  double compressive_strength = 34e6;   ///< [Pa]
  double peak_q_600_dry = 800e6;        ///< [triaxial_600MPa] peak deviatoric stress, dry [Pa]
  double peak_q_600_saturated = 250e6;  ///< same, saturated [Pa]
  double hydro_600_relative_difference = 0.25;  ///< [hydrostatic_600MPa] (ev_dry - ev_sat) / ev_dry
};

/// Reads the [uniaxial] and [triaxial_600MPa] tables of a targets file (validation/targets.toml
/// layout).
CalibrationTargets read_calibration_targets(const std::filesystem::path& file);

struct MacroResponse {
  double young_modulus = 0, poisson_ratio = 0, tensile_strength = 0, compressive_strength = 0;
  double peak_q_600_dry = 0, peak_q_600_saturated = 0;
  double hydro_600_relative_difference = 0, hydro_600_ev_dry = 0, hydro_600_ev_saturated = 0;
};

struct CalibrationResult {
  model::LinkParams params;
  /// material.water_closure of a model with the pore-pressure water (the hydrostatic stage fits
  /// it; the other stages run with it); empty for the printed water
  std::optional<double> water_closure;
  MacroResponse achieved;
  int evaluations = 0;
  std::vector<std::string> log;
};

struct CalibrationOptions {
  bool strength = true;  ///< also fit eps_0 (f_t) and C_0 (f_c)
  double poisson_tolerance = 0.005;
  double modulus_tolerance = 0.01;   ///< relative
  double strength_tolerance = 0.02;  ///< relative
  int max_passes = 4;  ///< passes of the E / f_t / f_c loop (calibrate.cpp, stages 2-4)
  std::function<void(const std::string&)> progress;  ///< one line per evaluation
};

/// `compression` and `tension` (the campaign's uniaxial scenarios) give each test's loading rate,
/// ramp and damping, and `compression` the starting parameters; the calibration sets its own ends
/// of the tests (strain, stop fraction) and law.
CalibrationResult calibrate(const Scenario& compression, const Scenario& tension,
                            const sample::Sample& smp, const CalibrationTargets& targets,
                            const CalibrationOptions& opt);

/// The confined stage (MODEL.md 11, paper Table 2): lambda_0 from the dry and lambda_100 from
/// the saturated triaxial test at 600 MPa (the two fits run side by side on two threads).
/// `triaxial` gives the test (rate, servo); its parameters are the starting point.
void calibrate_confined(const Scenario& triaxial, const sample::Sample& smp,
                        const CalibrationTargets& targets, const CalibrationOptions& opt,
                        CalibrationResult& result);

/// The recommended model's confined stage (docs/MODEL.md, "The recommended model"; where the
/// paper fits lambda_100): the shear-enhanced compaction beta (link.shear_compaction) from the
/// saturated triaxial test at 600 MPa (its peak falls as beta grows from 0: the skeleton
/// compacting under shear hands the mean stress to the water), and the dry peak with it, reported
/// (lambda_0 is left as the uniaxial fit needs it, docs/CALIBRATION.md row 36). `triaxial` gives
/// the test and the starting parameters (beta > 0).
void calibrate_compaction(const Scenario& triaxial, const sample::Sample& smp,
                          const CalibrationTargets& targets, const CalibrationOptions& opt,
                          CalibrationResult& result);

/// The hydrostatic stage (MODEL.md 11, paper Table 2), from the relative difference of the
/// volumetric strains of the dry and saturated samples at 600 MPa. With the printed water it fits
/// eps_pl, the dry consolidation strain (the saturated one consolidates at eps_el whatever eps_pl,
/// eq. 25, so the difference moves with eps_pl only). With the pore-pressure water (the
/// recommended model) both skeletons are the dry law's and the saturated one differs by its
/// water alone, so the stage fits material.water_closure, the compaction at which the water
/// starts to carry pressure, into result.water_closure. `hydrostatic` gives the test (rate, water
/// model); its parameters (and result.water_closure when set) are the starting point.
void calibrate_hydrostatic(const Scenario& hydrostatic, const sample::Sample& smp,
                           const CalibrationTargets& targets, const CalibrationOptions& opt,
                           CalibrationResult& result);

/// Measures the 600 MPa hydrostatic difference with result's parameters and closure (two runs,
/// dry and saturated) into result.achieved, fitting nothing.
void measure_hydrostatic(const Scenario& hydrostatic, const sample::Sample& smp,
                         CalibrationResult& result);
/// Volumetric strain where the mean stress of a history.csv first reaches `stress_mpa`
/// (linear interpolation); NaN if it never does.
double volumetric_strain_at_mean_stress(const std::filesystem::path& history_csv,
                                        double stress_mpa);
/// The same from the columns mean_stress_MPa and volumetric_strain of a history.
double volumetric_strain_at_mean_stress(const std::vector<double>& mean_stress_mpa,
                                        const std::vector<double>& volumetric_strain,
                                        double stress_mpa);

/// A parameter file ([link] and a [calibration] record) that scenarios read via
/// material.params_file.
std::string calibration_toml(const CalibrationResult& r, const CalibrationTargets& t,
                             const sample::Sample& smp);

/// Finds x with f(x) = target for a monotone f, starting from the bracket guess [x0, x1]
/// (expanded geometrically until it brackets), then Illinois false position in log(x).
/// Stops when |f - target| <= tol (absolute) or after max_evals evaluations.
double solve_monotone(const std::function<double(double)>& f, double x0, double x1, double target,
                      double tol, int max_evals, int* evals = nullptr);

}  // namespace satdem
