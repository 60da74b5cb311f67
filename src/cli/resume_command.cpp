// `satdem resume DIR`: continues a run from DIR/checkpoint.satdem-ckpt (docs/CHECKPOINTS.md).
// The outputs are those the uninterrupted run would have written, byte for byte.
#include <fmt/format.h>
#include <fmt/ranges.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "cli/commands.hpp"
#include "cli/stop_signals.hpp"
#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "run/run_scenario.hpp"
#include "run/state_slices.hpp"

namespace satdem::cli {

void register_resume_command(CLI::App& app, Context& ctx) {
  struct Args {
    std::string dir;
    std::string checkpoint_every;
    bool quiet = false;
    bool check = false;
    int threads = 0;
    std::vector<std::string> set;
  };
  auto args = std::make_shared<Args>();
  auto* resume =
      app.add_subcommand("resume", "continue an interrupted run from DIR/checkpoint.satdem-ckpt");
  resume->add_option("dir", args->dir, "output directory of the run")->required();
  resume->add_option(
      "--checkpoint-every", args->checkpoint_every,
      "checkpoint every N steps, or every N seconds with Ns (default: as the run had)");
  resume->add_option(
      "--set", args->set,
      "change where the run stops or what it writes: key=value (repeatable), for one of " +
          fmt::format("{}", fmt::join(resumable_keys(), ", ")) +
          "; e.g. --set test.max_axial_strain=0.2 continues a finished triaxial test");
  resume->add_flag("--check", args->check, "only read and check the checkpoint");
  resume->add_flag("--quiet,-q", args->quiet, "no progress line");
  resume->add_option("--threads,-j", args->threads, "OpenMP threads (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  resume->callback([args, &ctx] {
#ifdef _OPENMP
    if (args->threads > 0) omp_set_num_threads(args->threads);
#endif
    const std::filesystem::path dir = args->dir;
    if (args->check) {
      const std::filesystem::path file = dir / std::string(kCheckpointFileName);
      // a checkpoint written by slices: the manifest and every slice, one at a time
      const std::int64_t step = validate_checkpoint_file(file);
      fmt::print("{}: valid checkpoint at step {}\n", file.string(), step);
      ctx.exit_code = 0;
      return;
    }
    warn_if_ranks_oversubscribe_cores();
    RunOptions opt;
    opt.quiet = args->quiet;
    if (!args->checkpoint_every.empty())
      opt.checkpoint_every = parse_checkpoint_every(args->checkpoint_every);
    const StopSignals signals;
    opt.stop_signal = StopSignals::flag();
    const nlohmann::json summary = resume_run(dir, opt, args->set);
    if (!args->quiet) {
      fmt::print("satdem resume: {} ({}) {} -> {}/summary.json\n", summary.value("name", "?"),
                 summary.value("test", "?"), summary.value("status", "?"), args->dir);
    }
    ctx.exit_code = summary.value("status", "") == "completed" ? 0 : 4;
  });
}

}  // namespace satdem::cli
