#include "cli/commands.hpp"

namespace satdem::cli {

void register_sample_command(CLI::App& app, Context& ctx) {
  auto* sub = app.add_subcommand("sample", "(not yet implemented)");
  sub->callback([&ctx] { ctx.exit_code = 1; });
}

}  // namespace satdem::cli
