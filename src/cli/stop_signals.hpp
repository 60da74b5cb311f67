// SIGINT / SIGTERM for the commands that run (satdem run, resume): the handler only records the
// signal; the Run, which reads it through RunOptions::stop_signal after each step, saves a
// checkpoint and stops (docs/CHECKPOINTS.md). Only the CLI installs handlers.
#pragma once

#include <csignal>

namespace satdem::cli {

inline volatile std::sig_atomic_t g_stop_signal = 0;

inline void record_stop_signal(int signal) { g_stop_signal = signal; }

/// Installs the handlers for its lifetime and restores the previous ones after.
class StopSignals {
 public:
  StopSignals() {
    g_stop_signal = 0;
    struct sigaction action {};
    action.sa_handler = record_stop_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = 0;
    ::sigaction(SIGINT, &action, &old_int_);
    ::sigaction(SIGTERM, &action, &old_term_);
  }
  ~StopSignals() {
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  /// What a Run reads.
  static const volatile std::sig_atomic_t* flag() { return &g_stop_signal; }

 private:
  struct sigaction old_int_ {
  }, old_term_{};
};

}  // namespace satdem::cli
