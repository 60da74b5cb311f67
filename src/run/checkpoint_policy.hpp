// When a Run saves its state (docs/CHECKPOINTS.md): at the start and then every N steps or N
// wall seconds into DIR/checkpoint.satdem-ckpt when checkpoints are on; otherwise a copy in
// memory every kSnapshotEvery steps, written to disk only when a guard fails (the last good
// state). A run whose scenario was built in code (no text) cannot be saved.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "run/options.hpp"
#include "run/recorders.hpp"

namespace satdem {

class CheckpointPolicy {
 public:
  /// `encode` gives the state's bytes (reusing the buffer it is passed).
  using Encoder = std::function<std::string(std::string&&)>;
  CheckpointPolicy(bool can_save, std::filesystem::path file, Encoder encode)
      : can_save_(can_save), file_(std::move(file)), encode_(std::move(encode)) {}

  /// A run over several MPI ranks (docs/PARALLEL.md): every rank calls the policy at the same
  /// steps, `save` writes the checkpoint at the file it is given (collective: each rank its
  /// slice, state_slices.hpp), `agree` makes a decision every rank's (a wall-clock period is due
  /// when it is due on any rank), and no copy is kept in memory: the last good state of a
  /// failure is the last checkpoint on disk.
  using Saver = std::function<void(const std::filesystem::path&)>;
  using Agreement = std::function<bool(bool)>;
  void set_ranks(Saver save, Agreement agree) {
    save_ = std::move(save);
    agree_ = std::move(agree);
    snapshots_ = false;
  }

  bool can_save() const { return can_save_; }
  const std::filesystem::path& file() const { return file_; }
  /// At the start of a segment: a fresh run saves (or snapshots) its initial state; a resumed
  /// one has its checkpoint on disk already.
  void start(const CheckpointEvery& every, std::int64_t steps, bool resumed);
  /// After each step.
  void after_step(const CheckpointEvery& every, std::int64_t steps, RunClock::time_point now);
  /// Writes the state now (an interruption).
  void save(std::int64_t steps);
  /// A guard failed: puts the last good state on disk if only memory holds it. Returns whether
  /// a last good state is on disk.
  bool keep_last_good();
  std::int64_t last_good_step() const { return last_good_step_; }
  std::int64_t written() const { return written_; }

 private:
  bool can_save_;
  std::filesystem::path file_;
  Encoder encode_;
  Saver save_;
  bool snapshots_ = true;
  Agreement agree_;
  std::string last_good_;  ///< the in-memory snapshot when checkpoints are off
  std::int64_t last_good_step_ = -1;
  bool last_good_on_disk_ = false;
  std::int64_t written_ = 0;
  std::string buffer_;  ///< reused by every save: a checkpoint does not allocate the state again
  RunClock::time_point last_save_ = RunClock::now();
};

}  // namespace satdem
