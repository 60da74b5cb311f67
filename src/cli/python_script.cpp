#include "cli/python_script.hpp"

#include "campaign/child_process.hpp"
#include "cli/data_dir.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdlib>

extern char** environ;

namespace satdem::cli {

int run_python_script(const std::string& name, const std::vector<std::string>& args) {
  const std::string script = (data_dir() / "scripts" / name).string();
  const std::string python = python_interpreter();
  std::vector<std::string> all{python, script};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ) != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return child_exit_status(status);
}

}  // namespace satdem::cli
