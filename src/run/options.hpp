// What a front end (the CLI, the Python module, calibration) tells a Run: where it writes, how
// often it checkpoints, where the sample cache is, and how a stop is asked for. The Run reads no
// environment variable and installs no signal handler: the front ends own both.
#pragma once

#include <csignal>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace satdem {

class Simulation;
namespace sample {
struct Sample;
}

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
  bool force = false;       ///< overwrite a directory that already holds a run
  bool quiet = false;       ///< no progress line even on a terminal
  bool write_files = true;  ///< false: keep everything in memory (calibration, Python)
  const sample::Sample* sample = nullptr;  ///< use this sample instead of building one
  /// A folder of generated samples (docs/SAMPLE_FORMAT.md, "Sample cache"); empty: none. The
  /// front ends fill it from SATDEM_SAMPLE_CACHE.
  std::filesystem::path sample_cache_dir;
  /// Periodic checkpoints into out_dir/checkpoint.satdem-ckpt (off by default; a resumed run:
  /// off keeps the interval the run had).
  CheckpointEvery checkpoint_every;
  /// Set by a front end's signal handler to SIGINT or SIGTERM: the run saves a checkpoint and
  /// throws RunInterrupted after the step in progress. Null: nothing asks for a stop.
  const volatile std::sig_atomic_t* stop_signal = nullptr;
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
  RunInterrupted(int signal, const std::string& message)
      : std::runtime_error(message), signal_(signal) {}
  int signal() const { return signal_; }
  int exit_status() const { return 128 + signal_; }

 private:
  int signal_;
};

}  // namespace satdem
