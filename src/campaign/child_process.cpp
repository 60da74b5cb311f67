#include "campaign/child_process.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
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
  // a child started by a rank of an MPI job is a process of its own, not one more rank: the
  // launcher's rank counts that satdem reads (parallel::launched_rank_count) are not passed on
  auto launcher = [](const char* e) {
    for (const char* name : {"OMPI_COMM_WORLD_SIZE=", "PMI_SIZE=", "SLURM_STEP_NUM_TASKS="})
      if (std::strncmp(e, name, std::strlen(name)) == 0) return true;
    return false;
  };
  std::vector<std::string> env_store;
  for (char** e = environ; *e; ++e)
    if (!replaced(*e) && !launcher(*e)) env_store.emplace_back(*e);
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

ChildRuns run_children(const std::vector<ChildJob>& jobs, int max_jobs, std::FILE* progress,
                       std::string_view prefix) {
  using Clock = std::chrono::steady_clock;
  const auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  struct Running {
    std::size_t index;
    pid_t pid;
    Clock::time_point start;
  };
  ChildRuns out;
  out.results.resize(jobs.size());
  std::vector<Running> running;
  double total_weight = 0, done_weight = 0;
  for (const ChildJob& j : jobs) total_weight += j.weight;
  const auto t0 = Clock::now();
  std::size_t next = 0;
  while (next < jobs.size() || !running.empty()) {
    while (next < jobs.size() && static_cast<int>(running.size()) < std::max(1, max_jobs)) {
      const ChildJob& j = jobs[next];
      running.push_back({next, spawn_child(j.args, j.log, true, j.env), Clock::now()});
      ++next;
    }
    int st = 0;
    const pid_t pid = ::wait(&st);
    if (pid < 0) break;  // no child left to wait for (not expected while some run)
    const auto it = std::find_if(running.begin(), running.end(),
                                 [pid](const Running& r) { return r.pid == pid; });
    if (it == running.end()) continue;  // a child this call did not start
    const std::size_t i = it->index;
    ChildResult& r = out.results[i];
    r.seconds = seconds_since(it->start);
    r.status = child_exit_status(st);
    running.erase(it);
    out.ended.push_back(i);
    done_weight += jobs[i].weight;
    const double elapsed = seconds_since(t0);
    const double eta = done_weight > 0 ? elapsed * (total_weight - done_weight) / done_weight : 0;
    fmt::print(progress, "{}: [{:2}/{}] {:<28} {} in {:.0f} s  (elapsed {:.0f} s, ETA {:.0f} s)\n",
               prefix, out.ended.size(), jobs.size(), jobs[i].name,
               r.status == 0 ? "done" : fmt::format("FAILED (status {})", r.status), r.seconds,
               elapsed, eta);
    std::fflush(progress);
  }
  return out;
}

ChildRuns run_children_on_ranks(const std::vector<ChildJob>& jobs, int max_jobs,
                                std::FILE* progress, std::string_view prefix,
                                const parallel::Comm& comm) {
  const int ranks = comm.size(), rank = comm.rank();
  if (ranks == 1) return run_children(jobs, max_jobs, progress, prefix);
  std::vector<std::size_t> mine;
  std::vector<ChildJob> share;
  for (std::size_t i = 0; i < jobs.size(); ++i)
    if (static_cast<int>(i % static_cast<std::size_t>(ranks)) == rank) {
      mine.push_back(i);
      share.push_back(jobs[i]);
    }
  const ChildRuns ran =
      run_children(share, max_jobs, progress, fmt::format("{} (rank {})", prefix, rank));
  std::vector<double> triples;  // job index, status, seconds
  for (std::size_t k = 0; k < share.size(); ++k)
    for (double v : {double(mine[k]), double(ran.results[k].status), ran.results[k].seconds})
      triples.push_back(v);
  const std::vector<double> all = comm.all_gather(triples);
  ChildRuns out;
  out.results.resize(jobs.size());
  for (std::size_t r = 0; r + 2 < all.size(); r += 3) {
    const auto i = static_cast<std::size_t>(all[r]);
    if (i >= jobs.size()) continue;
    out.results[i].status = static_cast<int>(all[r + 1]);
    out.results[i].seconds = all[r + 2];
  }
  for (std::size_t i = 0; i < jobs.size(); ++i) out.ended.push_back(i);
  return out;
}

}  // namespace satdem
