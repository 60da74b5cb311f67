#include "cli/commands.hpp"

namespace satdem::cli {

void register_reproduce_command(CLI::App& app, Context& ctx) {
  auto* sub = app.add_subcommand("reproduce", "run the paper's campaign (not yet available)");
  sub->callback([&ctx] { ctx.exit_code = 1; });
}

}  // namespace satdem::cli
