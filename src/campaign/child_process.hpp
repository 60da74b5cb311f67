// The child processes of the campaign and the impact study: each run is a `satdem run` of its
// own, one per core, with its own log.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "parallel/comm.hpp"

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

/// One child of run_children(): spawn_child()'s arguments, its name in the progress lines and a
/// cost estimate for the ETA.
struct ChildJob {
  std::string name;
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

/// What run_children() returns: each job's result by its index, and the indices in the order
/// the children ended.
struct ChildRuns {
  std::vector<ChildResult> results;
  std::vector<std::size_t> ended;
};

/// Runs the satdem binary itself for every job, at most `max_jobs` at a time, starting them in
/// the order of the list. As each ends it writes to `progress` (flushed) the line
/// "<prefix>: [ 3/28] <name> done in 12 s  (elapsed 40 s, ETA 300 s)", or "FAILED (status N)";
/// the ETA is the weight still to run at the rate so far. Throws std::runtime_error if one
/// cannot start (those already started run on; the caller's exit leaves them to finish).
ChildRuns run_children(const std::vector<ChildJob>& jobs, int max_jobs, std::FILE* progress,
                       std::string_view prefix);

/// run_children() shared out over the MPI ranks of `comm` (collective; on one rank it is
/// run_children()): rank r runs the jobs r, r + N, r + 2N, ... of the list, `max_jobs` at a time,
/// and every rank returns every job's result, `ended` in the list's order. The children do not
/// see the launcher's rank count (spawn_child()), so each is a one-rank run.
ChildRuns run_children_on_ranks(const std::vector<ChildJob>& jobs, int max_jobs,
                                std::FILE* progress, std::string_view prefix,
                                const parallel::Comm& comm);

}  // namespace satdem
