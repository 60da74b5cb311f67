// The child processes of the campaign and the impact study: each run is a `satdem run` of its
// own, one per core, with its own log.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <string>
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

}  // namespace satdem
