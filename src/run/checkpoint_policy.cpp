#include "run/checkpoint_policy.hpp"

#include "io/atomic_file.hpp"
#include "run/state_slices.hpp"

namespace satdem {

namespace {
constexpr std::int64_t kSnapshotEvery = 1000;  ///< in-memory last good state without checkpoints
}

void CheckpointPolicy::start(const CheckpointEvery& every, std::int64_t steps, bool resumed) {
  if (!can_save_) return;
  if (!every.enabled()) {
    if (!snapshots_) return;
    last_good_ = encode_(std::move(last_good_));
    last_good_step_ = steps;
  } else if (resumed) {
    last_good_step_ = steps;
    last_good_on_disk_ = true;
  } else {
    save(steps);
  }
}

void CheckpointPolicy::save(std::int64_t steps) {
  if (!can_save_) return;
  if (save_) {
    save_(file_);
  } else {
    buffer_ = encode_(std::move(buffer_));
    io::write_file_atomic(file_, buffer_);
    remove_slices(file_);  // of a checkpoint written by slices there before
  }
  ++written_;
  last_good_step_ = steps;
  last_good_on_disk_ = true;
  last_save_ = RunClock::now();
}

void CheckpointPolicy::after_step(const CheckpointEvery& every, std::int64_t steps,
                                  RunClock::time_point now) {
  if (!can_save_) return;
  if (every.enabled()) {
    const bool by_steps = every.steps > 0 && steps % every.steps == 0;
    bool by_clock = every.seconds > 0 &&
                    std::chrono::duration<double>(now - last_save_).count() >= every.seconds;
    if (every.seconds > 0 && agree_) by_clock = agree_(by_clock);
    if (by_steps || by_clock) save(steps);
  } else if (snapshots_ && steps % kSnapshotEvery == 0) {
    last_good_ = encode_(std::move(last_good_));
    last_good_step_ = steps;
  }
}

bool CheckpointPolicy::keep_last_good() {
  if (!can_save_) return false;
  if (!last_good_on_disk_ && !last_good_.empty()) {
    io::write_file_atomic(file_, last_good_);
    remove_slices(file_);
    last_good_on_disk_ = true;
  }
  return last_good_on_disk_;
}

}  // namespace satdem
