// smlc: the command-line workbench. Thin main: parse with CLI11, call the library, write files.
// Exit codes: 0 ok, 1 runtime failure, 2 usage or configuration error.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <string>

#include "commands.hpp"
#include "mpi_world.hpp"
#include "signals.hpp"
#include "smlc/control/problem.hpp"
#include "smlc/version.hpp"

int main(int argc, char** argv) {
  // Under mpirun / srun (built with SMLC_WITH_MPI): MPI starts here and ends when main returns.
  const smlc::cli::MpiWorld mpi(&argc, &argv);
  smlc::cli::install_signal_cleanup();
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
  smlc::cli::add_benchmark_command(app);
  smlc::cli::add_compare_command(app);
  try {
    app.parse(argc, argv);
    // Data on stdout that could not be written (a full device, a closed pipe) is a failure.
    std::cout.flush();
    if (!std::cout.good()) {
      std::cerr << "smlc: failure: cannot write the standard output (device full or closed?)\n";
      return 1;
    }
  } catch (const CLI::ParseError& e) {
    // An unknown command word: name it and list the commands (CLI11 would only say "A
    // subcommand is required").
    const auto known = [&](const char* word) {
      try {
        (void)app.get_subcommand(word);
        return true;
      } catch (const CLI::OptionNotFound&) {
        return false;
      }
    };
    if (argc > 1 && argv[1][0] != '-' && e.get_exit_code() != 0 && !known(argv[1])) {
      std::string names;
      const CLI::App& all = app;
      for (const CLI::App* sub : all.get_subcommands([](const CLI::App*) { return true; })) {
        names += (names.empty() ? "" : ", ") + sub->get_name();
      }
      std::cerr << "smlc: unknown subcommand \"" << smlc::escape_control(argv[1])
                << "\" (the subcommands are " << names << "); run smlc --help\n";
      return 2;
    }
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // CLI11's own failure message, with what the user typed escaped.
    std::cerr << smlc::escape_control(e.what(), true)
              << "\nRun with --help for more information.\n";
    return 2;
  } catch (const smlc::cli::CliExit& e) {
    // Messages quote what the user typed: control characters are escaped (problem.hpp).
    if (e.what()[0] != '\0') std::cerr << smlc::escape_control(e.what(), true) << "\n";
    return e.code;
  } catch (const std::invalid_argument& e) {
    std::cerr << "smlc: error: " << smlc::escape_control(e.what(), true) << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "smlc: failure: " << smlc::escape_control(e.what(), true) << "\n";
    return 1;
  }
  return 0;
}
