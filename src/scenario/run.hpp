// Runs one scenario from start to end and writes its outputs (docs/OUTPUTS.md); checkpoints,
// resumes, numerical guards and interruption (docs/CHECKPOINTS.md, docs/ERRORS.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>

#include "engine/simulation.hpp"
#include "sample/sample.hpp"
#include "scenario/scenario.hpp"

namespace satdem {

/// How often a run writes its checkpoint: every `steps` steps, or every `seconds` of wall time.
struct CheckpointEvery {
  std::int64_t steps = 0;
  double seconds = 0;
  bool enabled() const { return steps > 0 || seconds > 0; }
};

/// "10000" (steps) or "300s" (wall seconds); "0" turns checkpoints off. InputError otherwise.
CheckpointEvery parse_checkpoint_every(const std::string& text);

struct RunOptions {
  std::filesystem::path out_dir;
  bool force = false;  ///< overwrite a directory that already holds a run
  bool quiet = false;  ///< no progress line even on a terminal
  bool write_files = true;                ///< false: only return the summary (calibration)
  const sample::Sample* sample = nullptr; ///< use this sample instead of building one
  /// Periodic checkpoints into out_dir/checkpoint.satdem-ckpt (off by default; resume_run: off
  /// keeps the interval the run had).
  CheckpointEvery checkpoint_every;
  /// Test hook, called after every step with the number of steps done: tests inject faults
  /// (a NaN, a sphere past a wall) to check the guards. Empty in normal runs.
  std::function<void(Simulation&, std::int64_t)> after_step;
};

/// The file a run's checkpoint lives in, inside its output directory.
inline constexpr std::string_view kCheckpointFileName = "checkpoint.satdem-ckpt";

/// SIGINT or SIGTERM stopped a run after it saved a checkpoint. what(): "interrupted at step N;
/// resume with: satdem resume DIR". The CLI exits with 128 + signal (130, 143).
class RunInterrupted : public std::runtime_error {
 public:
  RunInterrupted(int signal, const std::string& message) : std::runtime_error(message), signal_(signal) {}
  int signal() const { return signal_; }
  int exit_status() const { return 128 + signal_; }

 private:
  int signal_;
};

/// Builds the sample (generated or loaded) with its links, as the scenario says.
sample::Sample build_sample(const Scenario& s);

/// Sets up a Simulation from a sample: particles, saturation field, masses, links, time step.
void setup_simulation(Simulation& sim, const Scenario& s, const sample::Sample& smp);

/// Runs the scenario; writes history.csv, summary.json, VTK files. Returns summary.json's content.
/// A numerical guard that fails throws NumericalError after writing summary.json (status
/// "failed") and the last good state; SIGINT/SIGTERM throw RunInterrupted after a checkpoint.
nlohmann::json run_scenario(const Scenario& s, const RunOptions& opt);

/// Continues the run whose checkpoint is dir/checkpoint.satdem-ckpt, writing into dir (opt.out_dir
/// and opt.force are ignored). The outputs are byte-identical to those of an uninterrupted run.
/// `changes` ("key=value", as --set) may change only the keys of resumable_keys(): where the
/// run stops and what it writes, never its physics; any other key is an InputError.
nlohmann::json resume_run(const std::filesystem::path& dir, const RunOptions& opt,
                          const std::vector<std::string>& changes = {});

/// The scenario keys `satdem resume --set` may change.
const std::vector<std::string>& resumable_keys();

/// Reads a checkpoint's bytes down to the last field and checks their consistency (sizes,
/// indices, flags), without running. Throws InputError naming `name` and what is wrong.
/// Returns the step the checkpoint was written at.
std::int64_t validate_checkpoint(std::string_view bytes, const std::string& name);

}  // namespace satdem
