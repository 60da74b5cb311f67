// The impact study (`satdem impact-study`, docs/TUTORIAL_IMPACT.md, "The study"): velocity sweeps
// of the impact scenario for several saturation cases, against a slab (residual velocity, the
// Recht-Ipson fit and the ballistic limit) and against a thick target (penetration depth beside
// Forrestal's equation); each run a `satdem run` of its own, one per core, as in the campaign.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace satdem {

/// A saturation case of the study: its name (for --cases and the run folders), a label for the
/// report and the figures, and the scenario keys that make it.
struct ImpactStudyCase {
  std::string name;
  std::string label;
  std::vector<std::string> sets;
};

/// sr0, sr50, sr100 (uniform S_r = 0, 0.5, 1) and skin (a dry 20 mm skin on a saturated core).
const std::vector<ImpactStudyCase>& impact_study_cases();

/// The default striking speeds [m/s]: the slab sweep (200, 300, ..., 1000; quick: 300, 600, 900)
/// and the thick-target sweep (the same; quick: 200, 300).
std::vector<double> impact_study_velocities(bool quick);
std::vector<double> impact_study_thick_velocities(bool quick);

struct ImpactStudyOptions {
  std::filesystem::path out_dir;
  std::filesystem::path scenario;  ///< the impact scenario (the CLI: scenarios/impact_slab.toml)
  std::filesystem::path targets;   ///< validation/targets.toml: f_c for Forrestal's equation
  std::filesystem::path data_dir;  ///< holds scripts/ (the CLI's data directory)
  std::string python = "python3";  ///< interpreter of scripts/plot_impact_study.py
  /// Where the targets' packings are generated once for all runs (the CLI passes
  /// $SATDEM_SAMPLE_CACHE); empty: DIR/sample-cache.
  std::filesystem::path sample_cache_dir;
  bool quick = false;
  bool force = false;
  bool thick = true;  ///< run the thick-target sweep
  int jobs = 2;
  std::vector<double> velocities;        ///< empty: impact_study_velocities(quick)
  std::vector<double> thick_velocities;  ///< empty: impact_study_thick_velocities(quick)
  std::vector<std::string> cases;        ///< names of impact_study_cases(); empty: all
  /// The thick target's thickness [m]; 0: twice Forrestal's depth at the fastest speed of the
  /// thick sweep, rounded up to 10 mm, and at least the slab's thickness.
  double thick_thickness = 0;
  /// "dotted.key=value" applied to every run after the study's own keys (a relative file path is
  /// taken relative to the working directory); the keys the study sweeps are refused.
  std::vector<std::string> overrides;
};

/// Runs the study and writes DIR/summary.json, DIR/report.md, DIR/timing.json and the figures.
/// Returns 0 when every run completed, 4 when some did not (their rows say so). Throws InputError
/// for a bad option before anything runs.
int impact_study(const ImpactStudyOptions& opt);

}  // namespace satdem
