#include <fmt/format.h>

#include <toml++/toml.h>
#include <filesystem>

#include "campaign/calibrate.hpp"
#include "cli/commands.hpp"
#include "cli/data_dir.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "model/pore_pressure.hpp"
#include "run/run_scenario.hpp"
#include "sample/sample_cache.hpp"

namespace satdem::cli {

namespace fs = std::filesystem;

void register_calibrate_command(CLI::App& app, Context& ctx) {
  struct Args {
    std::string targets = default_targets_path();
    std::string scenario = (data_dir() / "scenarios" / "uniaxial_compression.toml").string();
    std::string tension = (data_dir() / "scenarios" / "uniaxial_tension.toml").string();
    std::string out;  ///< empty: the parameter file of the scenario the stage starts from
    std::vector<std::string> set;
    bool elastic_only = false;
    bool confined = false;
    bool confined_only = false;
    bool hydrostatic_only = false;
    bool compaction = false;
    bool compaction_only = false;
    bool all = false;
    std::string hydrostatic = (data_dir() / "scenarios" / "hydrostatic.toml").string();
    std::string triaxial = (data_dir() / "scenarios" / "triaxial.toml").string();
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "calibrate",
      "fit the link moduli (E, G) to the macroscopic E and nu, then eps_0 and C_0 to "
      "the tensile and compressive strengths, on the scenario's sample");
  cmd->add_option("--targets", a->targets, "targets file with a [uniaxial] table")
      ->capture_default_str();
  cmd->add_option("--scenario", a->scenario,
                  "uniaxial compression scenario giving the sample, its rate, damping and the "
                  "starting parameters")
      ->capture_default_str();
  cmd->add_option("--tension", a->tension,
                  "uniaxial tension scenario giving the tension test's rate and ramp")
      ->capture_default_str();
  cmd->add_option("--set", a->set,
                  "override a key of that scenario: dotted.key=value (repeatable)");
  cmd->add_option("--out,-o", a->out,
                  "parameter file to write (default: the material.params_file of the scenario "
                  "the calibration starts from, e.g. params/r30a7_compaction.toml for the "
                  "shipped scenarios)");
  cmd->add_flag("--elastic-only", a->elastic_only, "fit E and G only");
  cmd->add_flag("--confined", a->confined,
                "then fit lambda_0 and lambda_100 to the 600 MPa triaxial peaks (dry, saturated)");
  cmd->add_flag(
      "--confined-only", a->confined_only,
      "fit only lambda_0 and lambda_100, starting from the parameters of --triaxial's scenario");
  cmd->add_flag("--hydrostatic-only", a->hydrostatic_only,
                "fit only eps_pl to the 600 MPa hydrostatic dry/saturated difference, starting "
                "from the parameters "
                "of --hydrostatic's scenario");
  cmd->add_flag("--compaction", a->compaction,
                "then fit the recommended model's shear_compaction to the saturated 600 MPa "
                "triaxial peak (the dry one is reported)");
  cmd->add_flag("--compaction-only", a->compaction_only,
                "fit only shear_compaction (as --compaction), starting from the parameters of "
                "--triaxial's scenario");
  cmd->add_flag("--all", a->all,
                "every stage the paper calibrates, for the scenarios' model: the uniaxial fit, "
                "then the 600 MPa hydrostatic difference (eps_pl with the printed water, "
                "material.water_closure with the pore-pressure water) and the 600 MPa triaxial "
                "peaks (lambda_0 and lambda_100, or shear_compaction), those two repeated until "
                "both hold (at most 3 passes)");
  cmd->add_option("--hydrostatic", a->hydrostatic, "hydrostatic scenario for that stage")
      ->capture_default_str();
  cmd->add_option("--triaxial", a->triaxial, "triaxial scenario for the confined stage")
      ->capture_default_str();
  cmd->callback([a, &ctx] {
    if (int(a->confined_only) + int(a->hydrostatic_only) + int(a->compaction_only) + int(a->all) >
            1 ||
        (a->confined && a->compaction) || (a->all && (a->confined || a->compaction)))
      throw InputError(
          "calibrate: choose one of --all, --confined-only, --hydrostatic-only and "
          "--compaction-only, and not both --confined and --compaction (--all chooses the "
          "triaxial stage from the scenario's water model)");
    if (a->all && a->elastic_only)
      throw InputError("calibrate: --all fits the strengths too; it cannot be --elastic-only");
    if (!fs::exists(a->targets))
      throw InputError(fmt::format("--targets: file '{}' does not exist", a->targets));
    const CalibrationTargets targets = read_calibration_targets(a->targets);
    Scenario base = load_scenario(a->scenario, a->set);
    const sample::Sample smp = build_sample(base, sample::sample_cache_dir_from_environment());
    fmt::print(
        "calibrate: {} spheres, targets E = {:g} GPa, nu = {:g}, f_t = {:g} MPa, f_c = {:g} MPa\n",
        smp.centers.size(), 1e-9 * targets.young_modulus, targets.poisson_ratio,
        1e-6 * targets.tensile_strength, 1e-6 * targets.compressive_strength);
    CalibrationOptions opt;
    opt.strength = !a->elastic_only;
    opt.progress = [](const std::string& line) {
      fmt::print("  {}\n", line);
      std::fflush(stdout);
    };
    const bool one_stage = a->confined_only || a->hydrostatic_only || a->compaction_only;
    const std::string stage_file = a->hydrostatic_only ? a->hydrostatic : a->triaxial;
    if (a->out.empty()) {  // the file the starting scenario reads (and the runs will read)
      const std::string from = one_stage ? stage_file : a->scenario;
      const Scenario s0 = load_scenario(from, a->set);
      if (s0.params_file.empty())
        throw InputError(
            fmt::format("calibrate: {} names no material.params_file; give --out", from));
      a->out = (fs::path(from).parent_path() / s0.params_file).lexically_normal().string();
    }
    CalibrationResult r;
    if (one_stage) {
      const Scenario tx = load_scenario(stage_file, a->set);
      r.params = tx.params;
      if (tx.water_model == model::WaterModel::PorePressure) r.water_closure = tx.pore.closure;
      // keep the record of the earlier stages from the parameter file being refined
      if (!tx.params_file.empty()) {
        const fs::path pf = fs::path(stage_file).parent_path() / tx.params_file;
        try {
          const toml::table old = toml::parse_file(pf.string());
          auto prev = [&](const char* key, double scale) {
            return old["calibration"][key].value<double>().value_or(0.0) * scale;
          };
          r.achieved.young_modulus = prev("achieved_young_modulus_GPa", 1e9);
          r.achieved.poisson_ratio = prev("achieved_poisson_ratio", 1);
          r.achieved.tensile_strength = prev("achieved_tensile_strength_MPa", 1e6);
          r.achieved.compressive_strength = prev("achieved_compressive_strength_MPa", 1e6);
          r.evaluations =
              static_cast<int>(old["calibration"]["evaluations"].value<std::int64_t>().value_or(0));
          // and of the stage not run now (the hydrostatic one's, or the triaxial one's)
          r.achieved.hydro_600_relative_difference =
              prev("achieved_hydrostatic_600MPa_relative_difference", 1);
          r.achieved.hydro_600_ev_dry = prev("hydrostatic_600MPa_ev_dry", 1);
          r.achieved.hydro_600_ev_saturated = prev("hydrostatic_600MPa_ev_saturated", 1);
          r.achieved.peak_q_600_dry = prev("achieved_peak_q_600MPa_dry_MPa", 1e6);
          r.achieved.peak_q_600_saturated = prev("achieved_peak_q_600MPa_saturated_MPa", 1e6);
        } catch (const toml::parse_error&) {
        }
      }
      opt.strength = false;
      if (a->confined_only)
        calibrate_confined(tx, smp, targets, opt, r);
      else if (a->compaction_only)
        calibrate_compaction(tx, smp, targets, opt, r);
      else
        calibrate_hydrostatic(tx, smp, targets, opt, r);
    } else {
      Scenario tension = load_scenario(a->tension, a->set);
      tension.params = base.params;  // the starting parameters are the compression scenario's
      r = calibrate(base, tension, smp, targets, opt);
      if (base.water_model == model::WaterModel::PorePressure) r.water_closure = base.pore.closure;
      if (a->confined || a->compaction || a->all) {
        Scenario tx = load_scenario(a->triaxial, a->set);
        // the uniaxial fit's parameters, with the triaxial scenario's compaction keys (the
        // uniaxial tests do not reach E eps_el, where the compaction starts)
        const double beta = tx.params.shear_compaction, beta_max = tx.params.shear_compaction_max;
        tx.params = r.params;
        const bool compaction =
            a->compaction || (a->all && tx.water_model == model::WaterModel::PorePressure);
        if (compaction) {
          tx.params.shear_compaction = beta;
          tx.params.shear_compaction_max = beta_max;
          r.params = tx.params;
        }
        auto triaxial_stage = [&] {
          tx.params = r.params;
          if (compaction)
            calibrate_compaction(tx, smp, targets, opt, r);
          else
            calibrate_confined(tx, smp, targets, opt, r);
        };
        if (!a->all) {
          triaxial_stage();
        } else {
          // the hydrostatic and the triaxial stages see each other's parameter a little (the
          // shear-enhanced compaction acts in the hydrostatic test too; eps_pl in the triaxial
          // one): repeat both until the hydrostatic difference holds after the triaxial fit
          Scenario hydro = load_scenario(a->hydrostatic, a->set);
          for (int pass = 1;; ++pass) {
            hydro.params = r.params;
            calibrate_hydrostatic(hydro, smp, targets, opt, r);
            triaxial_stage();
            hydro.params = r.params;
            measure_hydrostatic(hydro, smp, r);
            const double off = std::abs(r.achieved.hydro_600_relative_difference -
                                        targets.hydro_600_relative_difference);
            fmt::print("  pass {}: hydrostatic difference {:.3f} after the triaxial stage\n", pass,
                       r.achieved.hydro_600_relative_difference);
            if (off <= 0.01 || pass == 3) break;
          }
        }
      }
    }
    io::write_file_atomic(a->out, calibration_toml(r, targets, smp));
    fmt::print("calibrate: E = {:.3f} GPa, nu = {:.4f}", 1e-9 * r.achieved.young_modulus,
               r.achieved.poisson_ratio);
    if (opt.strength)
      fmt::print(", f_t = {:.3f} MPa, f_c = {:.3f} MPa", 1e-6 * r.achieved.tensile_strength,
                 1e-6 * r.achieved.compressive_strength);
    if (r.achieved.peak_q_600_dry > 0)
      fmt::print(
          ", lambda_0 = {:.4g} (peak q dry {:.1f} MPa), lambda_100 = {:.4g}, shear_compaction = "
          "{:.4g} (saturated {:.1f} MPa)",
          r.params.lambda_0, 1e-6 * r.achieved.peak_q_600_dry, r.params.lambda_100,
          r.params.shear_compaction, 1e-6 * r.achieved.peak_q_600_saturated);
    if (r.achieved.hydro_600_relative_difference > 0)
      fmt::print(", hydrostatic difference {:.3f} ({} = {:.4g})",
                 r.achieved.hydro_600_relative_difference,
                 r.water_closure ? "water_closure" : "eps_pl",
                 r.water_closure ? *r.water_closure : r.params.eps_pl);
    fmt::print(" ({} runs) -> {}\n", r.evaluations, a->out);
    ctx.exit_code = 0;
  });
}

}  // namespace satdem::cli
