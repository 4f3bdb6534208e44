#include "commands.hpp"

namespace smlc::cli {
void add_bode_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("bode", "Frequency response of a plant (placeholder)");
  cmd->callback([] { throw CliExit(1, "smlc bode: not implemented yet"); });
}
}  // namespace smlc::cli
