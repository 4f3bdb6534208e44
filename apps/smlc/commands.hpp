#pragma once
// One function per subcommand, each in its own file (cmd_<name>.cpp). Each adds its subcommand
// to the app and sets its callback; the callback returns through CliExit.
#include <CLI/CLI.hpp>
#include <stdexcept>
#include <string>

namespace smlc::cli {

/// Thrown by a subcommand to end with an exit code and a message on stderr.
struct CliExit : std::runtime_error {
  int code;
  CliExit(int c, const std::string& msg) : std::runtime_error(msg), code(c) {}
};

void add_bode_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_validate_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_margins_command(CLI::App& app);
void add_analyze_command(CLI::App& app);
void add_reproduce_command(CLI::App& app);
void add_faults_command(CLI::App& app);
void add_benchmark_command(CLI::App& app);
void add_compare_command(CLI::App& app);

}  // namespace smlc::cli
