#include <fmt/format.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "cli/commands.hpp"
#include "cli/python_script.hpp"
#include "cli/stop_signals.hpp"
#include "engine/law_table.hpp"
#include "parallel/comm.hpp"
#include "run/run_scenario.hpp"
#include "run/thread_placement.hpp"
#include "sample/sample_cache.hpp"
#include "scenario/scenario.hpp"

namespace satdem::cli {

namespace {
void set_threads(int threads) {
#ifdef _OPENMP
  if (threads > 0) omp_set_num_threads(threads);
#else
  (void)threads;
#endif
}
/// The variant files' keys in order, then the --set items.
std::vector<std::string> with_variants(const std::vector<std::string>& variants,
                                       const std::vector<std::string>& sets) {
  std::vector<std::string> all;
  for (const auto& v : variants) {
    const auto keys = variant_overrides(v);
    all.insert(all.end(), keys.begin(), keys.end());
  }
  all.insert(all.end(), sets.begin(), sets.end());
  return all;
}
}  // namespace

void warn_if_ranks_oversubscribe_cores() {
  const parallel::Comm world = parallel::Comm::world();
  if (world.size() < 2) return;
  ThreadPlacement p;
  p.ranks_on_node = world.ranks_on_this_node();
#ifdef _OPENMP
  p.threads = omp_get_max_threads();
#endif
  std::vector<std::uint64_t> mask = affinity_mask_words();
  world.or_on_this_node(mask);  // the cores of every rank of this machine
  p.cores = cores_in(mask);
  p.wait_policy_set = wait_policy_given();
  if (world.rank() != 0) return;
  if (auto why = oversubscription_warning(p)) fmt::print(stderr, "satdem: warning: {}\n", *why);
}

void register_run_command(CLI::App& app, Context& ctx) {
  struct Args {
    std::string scenario;
    std::string out;
    std::vector<std::string> set;
    std::vector<std::string> variants;
    bool force = false;
    bool quiet = false;
    bool no_plots = false;
    int threads = 0;
    std::string checkpoint_every;
  };
  auto args = std::make_shared<Args>();
  auto* run = app.add_subcommand("run", "run a scenario file and write its outputs into --out");
  run->add_option("scenario", args->scenario, "scenario file (TOML)")->required();
  run->add_option("--out,-o", args->out, "output directory")->required();
  run->add_option("--set", args->set, "override a scenario key: dotted.key=value (repeatable)");
  run->add_option("--variant", args->variants,
                  "apply the keys of a variant file (TOML, e.g. "
                  "scenarios/variants/printed_law.toml: the law as the paper prints it) before "
                  "the --set items (repeatable)");
  run->add_flag("--force", args->force, "overwrite an output directory that already holds a run");
  run->add_flag("--quiet,-q", args->quiet, "no progress line");
  run->add_flag("--no-plots", args->no_plots,
                "draw no figures at the end (an impact run's scripts/plot_impact.py)");
  run->add_option("--threads,-j", args->threads, "OpenMP threads (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  run->add_option("--checkpoint-every", args->checkpoint_every,
                  "write DIR/checkpoint.satdem-ckpt every N steps, or every N wall seconds with Ns "
                  "(e.g. 300s)");
  run->callback([args, &ctx] {
    set_threads(args->threads);
    warn_if_ranks_oversubscribe_cores();
    const Scenario s = load_scenario(args->scenario, with_variants(args->variants, args->set));
    RunOptions opt;
    opt.out_dir = args->out;
    opt.force = args->force;
    opt.quiet = args->quiet;
    if (!args->checkpoint_every.empty())
      opt.checkpoint_every = parse_checkpoint_every(args->checkpoint_every);
    // SATDEM_SAMPLE_CACHE: a folder of generated samples (docs/SAMPLE_FORMAT.md, "Sample cache")
    opt.sample_cache_dir = sample::sample_cache_dir_from_environment();
    const StopSignals signals;
    opt.stop_signal = StopSignals::flag();
    const nlohmann::json summary = run_scenario(s, opt);
    // an impact run's figures (scripts/plot_impact.py): the projectile's speed against time and
    // the mid-plane damage cut; a missing Python or matplotlib leaves the run's data as they are
    if (s.test.type == TestType::Impact && !args->no_plots &&
        summary.value("status", "") != "failed" &&
        run_python_script("plot_impact.py", {args->out}) != 0)
      fmt::print(stderr,
                 "satdem run: the impact figures were not drawn (scripts/plot_impact.py needs "
                 "Debian's python3 with matplotlib, or $SATDEM_PYTHON); the run's files are "
                 "complete\n");
    if (!args->quiet) {
      fmt::print("satdem run: {} ({}) {} in {:.1f} s -> {}/summary.json\n", s.name,
                 summary.value("test", "?"), summary.value("status", "?"),
                 summary["timing"].value("wall_time_s", 0.0), args->out);
    }
    ctx.exit_code = summary.value("status", "") == "completed" ? 0 : 4;
  });

  auto check_args = std::make_shared<Args>();
  auto* check = app.add_subcommand("check", "validate a scenario file without running it");
  check->add_option("scenario", check_args->scenario, "scenario file (TOML)")->required();
  check->add_option("--set", check_args->set,
                    "override a scenario key: dotted.key=value (repeatable)");
  check->add_option("--variant", check_args->variants,
                    "apply the keys of a variant file before the --set items (repeatable)");
  check->callback([check_args, &ctx] {
    const Scenario s =
        load_scenario(check_args->scenario, with_variants(check_args->variants, check_args->set));
    fmt::print("{}: valid ({} test, {} law)\n", check_args->scenario, to_string(s.test.type),
               s.law);
    ctx.exit_code = 0;
  });

  auto* keys = app.add_subcommand(
      "keys", "print every scenario key with its unit, default and range (Markdown)");
  keys->callback([&ctx] {
    fmt::print("{}", scenario_keys_markdown());
    ctx.exit_code = 0;
  });
}

}  // namespace satdem::cli
