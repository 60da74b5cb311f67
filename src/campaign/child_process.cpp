#include "campaign/child_process.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <stdexcept>

extern char** environ;

namespace satdem {

pid_t spawn_child(const std::vector<std::string>& args, const std::filesystem::path& log, bool self,
                  const std::vector<std::string>& env) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::vector<std::string> added = env;
  added.emplace_back("OMP_NUM_THREADS=1");
  auto replaced = [&](const std::string& e) {
    for (const auto& a : added)
      if (e.compare(0, a.find('=') + 1, a, 0, a.find('=') + 1) == 0) return true;
    return false;
  };
  std::vector<std::string> env_store;
  for (char** e = environ; *e; ++e)
    if (!replaced(*e)) env_store.emplace_back(*e);
  env_store.insert(env_store.end(), added.begin(), added.end());
  std::vector<char*> envp;
  for (auto& e : env_store) envp.push_back(e.data());
  envp.push_back(nullptr);
  pid_t pid = -1;
  const int rc = self ? posix_spawn(&pid, "/proc/self/exe", &fa, nullptr, argv.data(), envp.data())
                      : posix_spawnp(&pid, args[0].c_str(), &fa, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0)
    throw std::runtime_error(
        fmt::format("cannot start {}: {}", self ? "a run" : args[0], std::strerror(rc)));
  return pid;
}

int child_exit_status(int st) { return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st); }

}  // namespace satdem
