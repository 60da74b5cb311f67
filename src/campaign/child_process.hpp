// The child processes of the campaign and the impact study: each run is a `satdem run` of its
// own, one per core, with its own log.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace satdem {

/// Starts args[0] with args (the satdem binary itself when `self`, else a program looked up on
/// PATH) with stdout and stderr into `log` and stdin from /dev/null, on one OpenMP thread (the
/// parallelism is one run per core), with `env` ("NAME=value") added to the environment in place
/// of any variable of the same name. Returns its pid; throws std::runtime_error if it cannot
/// start.
pid_t spawn_child(const std::vector<std::string>& args, const std::filesystem::path& log,
                  bool self = true, const std::vector<std::string>& env = {});

/// The exit status of a child that ended with the wait status `st`: its own, or 128 + the signal
/// that ended it.
int child_exit_status(int st);

/// One child of run_children(): spawn_child()'s arguments and a cost estimate for the ETA.
struct ChildJob {
  std::vector<std::string> args;
  std::filesystem::path log;
  std::vector<std::string> env;  ///< "NAME=value" added to its environment
  double weight = 1;             ///< its expected cost, in any unit (the ETA's)
};

/// How a child of run_children() ended.
struct ChildResult {
  int status = -1;     ///< child_exit_status(); -1: never started or never reaped
  double seconds = 0;  ///< its wall time
};

/// What run_children() reports as each child ends: its index in the list, its result, how many
/// have ended, the seconds since the first started, and the estimate of the seconds left (the
/// weight still to run at the rate so far).
using ChildDone = std::function<void(std::size_t index, const ChildResult& result, std::size_t done,
                                     double elapsed_s, double eta_s)>;

/// Runs the satdem binary itself for every job, at most `max_jobs` at a time, starting them in
/// the order of the list; calls `on_done` as each ends, in the order they end. Returns the
/// results by index. Throws std::runtime_error if one cannot start (those already started run
/// on; the caller's exit leaves them to finish).
std::vector<ChildResult> run_children(const std::vector<ChildJob>& jobs, int max_jobs,
                                      const ChildDone& on_done);

/// The progress line of a child that ended, "<prefix>: [ 3/28] <name> done in 12 s (elapsed
/// 40 s, ETA 300 s)" (or "FAILED (status N)"), written to `out` and flushed.
void print_child_done(std::FILE* out, std::string_view prefix, std::size_t done, std::size_t total,
                      std::string_view name, const ChildResult& r, double elapsed_s, double eta_s);

}  // namespace satdem
