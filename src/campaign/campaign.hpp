// The paper's laboratory campaign (`satdem reproduce`): the list of runs, running them on every
// core as separate processes, and the report against the targets of validation/targets.toml.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace satdem {

struct CampaignRun {
  std::string name;                    ///< folder under DIR/runs
  std::string scenario;                ///< file under scenarios/
  std::vector<std::string> overrides;  ///< --set items
};

struct CampaignOptions {
  std::filesystem::path out_dir = "out/reproduce";
  std::filesystem::path targets;   ///< targets.toml
  std::filesystem::path data_dir;  ///< holds scenarios/ and scripts/ (the CLI's data directory)
  std::string python =
      "python3";  ///< interpreter of scripts/plot_campaign.py (the CLI passes $SATDEM_PYTHON)
  bool quick = false;
  bool force = false;
  int jobs = 2;
  double rate_scale = 1.0;  ///< multiplies every run's strain rate
  /// "dotted.key=value" applied to the sample run and to every run, after the run's own keys
  /// (e.g. another parameter file or another number of links per sphere); checked against every
  /// scenario of the campaign before anything runs. A relative material.params_file is taken
  /// relative to the working directory.
  std::vector<std::string> overrides;
  /// "both" (the recommended model in out_dir, the printed law in out_dir/printed_law, and the
  /// two side by side in report.md), "recommended" or "printed" (that campaign alone in out_dir).
  std::string law = "both";
};

/// The runs of the campaign (the paper's Figs. 9 to 15), in the order they are started.
std::vector<CampaignRun> campaign_runs(bool quick);

/// Runs everything, writes report.md, summary.json and the figures. Returns the exit status:
/// 0 when every run completed (whatever the verdicts: a missed target is a result, not a crash).
/// The recommended model is the shipped scenarios as they are; the printed law is every run with
/// scenarios/variants/printed_law.toml's keys (docs/MODEL.md, "The recommended model").
int reproduce(const CampaignOptions& opt);

/// One row of the report.
struct TargetCheck {
  std::string name;  ///< "section.key" of targets.toml
  std::string kind;  ///< calibration | prediction | sample | bound | information
  double value = 0;  ///< simulated
  double target = 0;
  std::string tolerance;  ///< as written ("rel 10 %", "abs 0.03", "[3000, 4500]", "<= 0.14")
  bool has_value = false;
  bool pass = false;
  bool judged = true;  ///< false for information rows
  std::string source;  ///< which runs gave the value
};

/// Compares the campaign's results with the targets file. `results` maps names such as
/// "uniaxial.compressive_strength_MPa" to simulated values (missing: not simulated).
std::vector<TargetCheck> check_targets(const std::filesystem::path& targets_file,
                                       const nlohmann::json& results);

}  // namespace satdem
