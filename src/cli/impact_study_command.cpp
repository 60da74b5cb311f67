#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "campaign/impact_study.hpp"
#include "cli/commands.hpp"
#include "cli/data_dir.hpp"
#include "core/error.hpp"
#include "sample/sample_cache.hpp"

namespace satdem::cli {

namespace {
/// "200,400,600" as given to --velocities (CLI11 splits at the commas): each a number, or an
/// InputError naming the option.
std::vector<double> speeds(const std::vector<std::string>& items, const char* option) {
  std::vector<double> v;
  for (const auto& s : items) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != s.size())
      throw InputError(
          fmt::format("{}: '{}' is not a number; give striking speeds in m/s in (0, inf), e.g. {} "
                      "200,400,600",
                      option, s, option));
    v.push_back(x);
  }
  return v;
}
}  // namespace

void register_impact_study_command(CLI::App& app, Context& ctx) {
  struct Args {
    ImpactStudyOptions opt;
    std::vector<std::string> velocities, thick_velocities;
    bool no_thick = false;
  };
  auto args = std::make_shared<Args>();
  ImpactStudyOptions& opt = args->opt;
  opt.scenario = data_dir() / "scenarios" / "impact_slab.toml";
  opt.targets = default_targets_path();
  opt.data_dir = data_dir();
  opt.python = python_interpreter();
  opt.jobs = std::max(1, static_cast<int>(::sysconf(_SC_NPROCESSORS_ONLN)));
  auto* sub = app.add_subcommand(
      "impact-study",
      "sweep the striking velocity of the impact scenario for S_r = 0, 0.5, 1 and a dry skin on "
      "a wet core: residual velocities and the Recht-Ipson ballistic limit against a slab, "
      "penetration into a thick target beside Forrestal's equation; report.md, summary.json, "
      "figures");
  sub->add_option("--out,-o", opt.out_dir, "output directory")->required();
  sub->add_option("--velocities", args->velocities,
                  "striking speeds of the slab sweep [m/s], e.g. 200,400,600 (default 200, 300, "
                  "..., 1000; --quick: 300,600,900)")
      ->delimiter(',');
  sub->add_option("--thick-velocities", args->thick_velocities,
                  "striking speeds of the thick-target sweep [m/s] (default: those of the slab "
                  "sweep; --quick: 200,300)")
      ->delimiter(',');
  sub->add_option("--cases", opt.cases,
                  "saturation cases, e.g. sr0,sr100 (default all: sr0, sr50, sr100, skin = a dry "
                  "20 mm skin on a saturated core)")
      ->delimiter(',');
  sub->add_option("--thick-m", opt.thick_thickness,
                  "the thick target's thickness [m] (default: twice Forrestal's depth at the "
                  "fastest speed)");
  sub->add_flag("--no-thick", args->no_thick, "no thick-target sweep");
  sub->add_flag("--quick", opt.quick,
                "a first look: a 0.2 x 0.2 x 0.06 m slab at 300, 600 and 900 m/s, a 0.15 x 0.15 m "
                "thick target at 200 and 300 m/s");
  sub->add_flag("--force", opt.force, "overwrite a directory that already holds a study");
  sub->add_option("--jobs,-j", opt.jobs, "runs at a time (default: the number of cores)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--scenario", opt.scenario, "the impact scenario")->capture_default_str();
  sub->add_option("--targets", opt.targets, "targets file (f_c for Forrestal's equation)")
      ->capture_default_str();
  sub->add_option("--set", opt.overrides,
                  "dotted.key=value applied to every run after the study's keys, e.g. "
                  "sample.seed=2 or 'sample.size_m=[0.3,0.3,0.1]' (relative files: to the working "
                  "directory); repeatable");
  sub->callback([args, &ctx] {
    args->opt.velocities = speeds(args->velocities, "--velocities");
    args->opt.thick_velocities = speeds(args->thick_velocities, "--thick-velocities");
    args->opt.thick = !args->no_thick;
    // SATDEM_SAMPLE_CACHE: the targets' packings, generated once for all runs
    args->opt.sample_cache_dir = sample::sample_cache_dir_from_environment();
    ctx.exit_code = impact_study(args->opt);
  });
}

}  // namespace satdem::cli
