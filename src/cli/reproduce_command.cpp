#include <unistd.h>

#include <filesystem>

#include "campaign/campaign.hpp"
#include "cli/commands.hpp"
#include "cli/data_dir.hpp"

namespace satdem::cli {

void register_reproduce_command(CLI::App& app, Context& ctx) {
  auto opt = std::make_shared<CampaignOptions>();
  opt->targets = default_targets_path();
  opt->data_dir = data_dir();
  opt->python = python_interpreter();
  opt->jobs = std::max(1, static_cast<int>(::sysconf(_SC_NPROCESSORS_ONLN)));
  auto* sub = app.add_subcommand(
      "reproduce",
      "run the paper's campaign (uniaxial, hydrostatic, triaxial, oedometric for S_r = 0 "
      "to 100 %) with the recommended model and the printed law, and write figures, report.md "
      "and summary.json");
  sub->add_option("--out,-o", opt->out_dir, "output directory")->capture_default_str();
  sub->add_flag("--quick", opt->quick,
                "a reduced campaign (a few minutes) that still checks some targets");
  sub->add_flag("--force", opt->force, "overwrite a directory that already holds a campaign");
  sub->add_option("--jobs,-j", opt->jobs, "runs at a time (default: the number of cores)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--law", opt->law,
                  "both: the recommended model (the shipped scenarios) in --out and the law as "
                  "the paper prints it (scenarios/variants/printed_law.toml) in --out/printed_law, "
                  "side by side in report.md; recommended or printed: that campaign alone")
      ->check(CLI::IsMember({"both", "recommended", "printed"}))
      ->capture_default_str();
  sub->add_option("--targets", opt->targets, "targets file")->capture_default_str();
  sub->add_option("--rate-scale", opt->rate_scale,
                  "multiply every run's loading rate (quasi-static checks)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--set", opt->overrides,
                  "dotted.key=value applied to every run after its own keys, e.g. "
                  "sample.links_per_sphere=10 or material.params_file=FILE (relative to the "
                  "working directory); "
                  "repeatable");
  sub->callback([opt, &ctx] { ctx.exit_code = reproduce(*opt); });
}

}  // namespace satdem::cli
