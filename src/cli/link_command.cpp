#include "cli/commands.hpp"

namespace satdem::cli {

void register_link_command(CLI::App& app, Context& ctx) {
  auto* sub = app.add_subcommand("link", "(not yet implemented)");
  sub->callback([&ctx] { ctx.exit_code = 1; });
}

}  // namespace satdem::cli
