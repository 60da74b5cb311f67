// Each `satdem` subcommand registers itself on the CLI11 app from its own file.
// The callback of a subcommand sets `exit_code`; errors derived from satdem::InputError are
// caught in main() and reported as "satdem: error: <message>" with exit status 2.
#pragma once

#include <CLI/CLI.hpp>

namespace satdem::cli {

struct Context {
  int exit_code = 0;
};

void register_run_command(CLI::App& app, Context& ctx);        // satdem run SCENARIO --out DIR
void register_link_command(CLI::App& app, Context& ctx);       // satdem link (single-link driver)
void register_sample_command(CLI::App& app, Context& ctx);     // satdem sample (generate / stats)
void register_calibrate_command(CLI::App& app, Context& ctx);  // satdem calibrate
void register_reproduce_command(CLI::App& app, Context& ctx);  // satdem reproduce (the campaign)
void register_resume_command(CLI::App& app, Context& ctx);  // satdem resume DIR (from a checkpoint)
void register_impact_study_command(CLI::App& app, Context& ctx);  // satdem impact-study

/// `satdem run` and `satdem resume` on several ranks: rank 0 warns when the threads of its
/// machine's ranks outnumber the cores while OpenMP spins (run/thread_placement.hpp). Every rank
/// calls it (it counts the ranks of each machine together).
void warn_if_ranks_oversubscribe_cores();

}  // namespace satdem::cli
