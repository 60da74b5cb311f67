#include "cli/commands.hpp"

namespace satdem::cli {

void register_run_command(CLI::App& app, Context& ctx) {
  auto* sub = app.add_subcommand("run", "(not yet implemented)");
  sub->callback([&ctx] { ctx.exit_code = 1; });
}

}  // namespace satdem::cli
