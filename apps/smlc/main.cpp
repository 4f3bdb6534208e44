// smlc: the command-line workbench. Thin main: parse with CLI11, call the library, write files.
// Exit codes: 0 ok, 1 runtime failure, 2 usage or configuration error.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "commands.hpp"
#include "smlc/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"smlc: sliding-mode based learning control for repetitive disturbances"};
  app.set_version_flag("--version", "smlc " + smlc::version());
  app.require_subcommand(1);
  smlc::cli::add_bode_command(app);
  smlc::cli::add_run_command(app);
  smlc::cli::add_validate_command(app);
  smlc::cli::add_sweep_command(app);
  smlc::cli::add_margins_command(app);
  smlc::cli::add_analyze_command(app);
  smlc::cli::add_reproduce_command(app);
  smlc::cli::add_faults_command(app);
  try {
    app.parse(argc, argv);
    // Data on stdout that could not be written (a full device, a closed pipe) is a failure.
    std::cout.flush();
    if (!std::cout.good()) {
      std::cerr << "smlc: failure: cannot write the standard output (device full or closed?)\n";
      return 1;
    }
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  } catch (const smlc::cli::CliExit& e) {
    if (e.what()[0] != '\0') std::cerr << e.what() << "\n";
    return e.code;
  } catch (const std::invalid_argument& e) {
    std::cerr << "smlc: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "smlc: failure: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
