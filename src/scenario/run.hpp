// Runs one scenario from start to end and writes its outputs (docs/OUTPUTS.md).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>

#include "engine/simulation.hpp"
#include "sample/sample.hpp"
#include "scenario/scenario.hpp"

namespace satdem {

struct RunOptions {
  std::filesystem::path out_dir;
  bool force = false;  ///< overwrite a directory that already holds a run
  bool quiet = false;  ///< no progress line even on a terminal
  bool write_files = true;                ///< false: only return the summary (calibration)
  const sample::Sample* sample = nullptr; ///< use this sample instead of building one
};

/// Builds the sample (generated or loaded) with its links, as the scenario says.
sample::Sample build_sample(const Scenario& s);

/// Sets up a Simulation from a sample: particles, saturation field, masses, links, time step.
void setup_simulation(Simulation& sim, const Scenario& s, const sample::Sample& smp);

/// Runs the scenario; writes history.csv, summary.json, VTK files. Returns summary.json's content.
nlohmann::json run_scenario(const Scenario& s, const RunOptions& opt);

}  // namespace satdem
