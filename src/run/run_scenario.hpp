// Runs one scenario from start to end and writes its outputs (docs/OUTPUTS.md); checkpoints,
// resumes, numerical guards and interruption (docs/CHECKPOINTS.md, docs/ERRORS.md). Thin
// wrappers over satdem::Run (src/run/run.hpp), for `satdem run` and `satdem resume`.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run/options.hpp"
#include "run/run.hpp"
#include "run/state_codec.hpp"
#include "scenario/scenario.hpp"

namespace satdem {

/// Runs the scenario; writes history.csv, summary.json, VTK files. Returns summary.json's content
/// with "timing" added. A numerical guard that fails throws NumericalError after writing
/// summary.json (status "failed") and the last good state; a stop signal (opt.stop_signal)
/// throws RunInterrupted after a checkpoint.
nlohmann::json run_scenario(const Scenario& s, const RunOptions& opt);

/// Continues the run whose checkpoint is dir/checkpoint.satdem-ckpt, writing into dir (opt.out_dir
/// and opt.force are ignored). The outputs are byte-identical to those of an uninterrupted run.
/// `changes` ("key=value", as --set) may change only the keys of resumable_keys(): where the
/// run stops and what it writes, never its physics; any other key is an InputError.
nlohmann::json resume_run(const std::filesystem::path& dir, const RunOptions& opt,
                          const std::vector<std::string>& changes = {});

}  // namespace satdem
