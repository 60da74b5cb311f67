#include <fmt/format.h>

#include <filesystem>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "scenario/calibrate.hpp"
#include "scenario/run.hpp"

namespace satdem::cli {

namespace fs = std::filesystem;

std::string default_targets_path() {
  return (fs::path(SATDEM_SOURCE_DIR) / ".." / "shared" / "validation" / "targets.toml").lexically_normal().string();
}

void register_calibrate_command(CLI::App& app, Context& ctx) {
  struct Args {
    std::string targets = default_targets_path();
    std::string scenario = (fs::path(SATDEM_SOURCE_DIR) / "scenarios" / "uniaxial_compression.toml").string();
    std::string out = (fs::path(SATDEM_SOURCE_DIR) / "params" / "r30a7.toml").string();
    std::vector<std::string> set;
    bool elastic_only = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("calibrate",
                                 "fit the link moduli (E, G) to the macroscopic E and nu, then eps_0 and C_0 to "
                                 "the tensile and compressive strengths, on the scenario's sample");
  cmd->add_option("--targets", a->targets, "targets file with a [uniaxial] table")->capture_default_str();
  cmd->add_option("--scenario", a->scenario, "scenario giving the sample, rates, damping and starting parameters")
      ->capture_default_str();
  cmd->add_option("--set", a->set, "override a key of that scenario: dotted.key=value (repeatable)");
  cmd->add_option("--out,-o", a->out, "parameter file to write")->capture_default_str();
  cmd->add_flag("--elastic-only", a->elastic_only, "fit E and G only");
  cmd->callback([a, &ctx] {
    if (!fs::exists(a->targets)) throw InputError(fmt::format("--targets: file '{}' does not exist", a->targets));
    const CalibrationTargets targets = read_calibration_targets(a->targets);
    Scenario base = load_scenario(a->scenario, a->set);
    const sample::Sample smp = build_sample(base);
    fmt::print("calibrate: {} spheres, targets E = {:g} GPa, nu = {:g}, f_t = {:g} MPa, f_c = {:g} MPa\n",
               smp.centers.size(), 1e-9 * targets.young_modulus, targets.poisson_ratio,
               1e-6 * targets.tensile_strength, 1e-6 * targets.compressive_strength);
    CalibrationOptions opt;
    opt.strength = !a->elastic_only;
    opt.progress = [](const std::string& line) {
      fmt::print("  {}\n", line);
      std::fflush(stdout);
    };
    const CalibrationResult r = calibrate(base, smp, targets, opt);
    io::write_file_atomic(a->out, calibration_toml(r, targets, smp));
    fmt::print("calibrate: E = {:.3f} GPa, nu = {:.4f}", 1e-9 * r.achieved.young_modulus, r.achieved.poisson_ratio);
    if (opt.strength)
      fmt::print(", f_t = {:.3f} MPa, f_c = {:.3f} MPa", 1e-6 * r.achieved.tensile_strength,
                 1e-6 * r.achieved.compressive_strength);
    fmt::print(" ({} runs) -> {}\n", r.evaluations, a->out);
    ctx.exit_code = 0;
  });
}

}  // namespace satdem::cli
