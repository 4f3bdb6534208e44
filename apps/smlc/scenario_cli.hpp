#pragma once
// Shared by the scenario subcommands (run, validate, sweep, margins, bode): load a scenario file
// with its --set overrides, print every problem, and end with exit code 2 when there is an
// error.
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "smlc/scenario/scenario.hpp"

namespace smlc::cli {

/// On errors, throws CliExit(2) with every problem; else prints the warnings to stderr.
inline void report_problems(const std::string& command, const std::string& file, bool ok,
                            const std::vector<scenario::ScenarioProblem>& problems) {
  std::size_t errors = 0;
  for (const auto& p : problems) errors += p.is_error();
  if (!ok) {
    // Built with append (GCC 12's -Wrestrict misfires on "literal" + std::string).
    std::string msg = "smlc ";
    msg.append(command).append(": ").append(std::to_string(errors));
    msg.append(errors == 1 ? " problem" : " problems").append(" in ").append(file);
    msg.append(", nothing written:");
    for (const auto& p : problems) msg.append("\n").append(p.to_string());
    throw CliExit(2, msg);
  }
  for (const auto& p : problems) std::cerr << p.to_string() << "\n";
}

/// Loads FILE (or its [[runs]] entry `run`) with the overrides; prints warnings to stderr; on
/// errors prints every problem and throws CliExit(2).
inline scenario::Scenario load_or_exit(const std::string& command, const std::string& file,
                                       const std::vector<std::string>& overrides,
                                       bool check_closed_loop = true, const std::string& run = "") {
  scenario::LoadOptions opt;
  opt.overrides = overrides;
  opt.check_closed_loop = check_closed_loop;
  opt.run = run;  // a [[runs]] entry of the file ("" = the file itself)
  const scenario::LoadResult r = scenario::load_scenario(file, opt);
  report_problems(command, file, r.ok(), r.problems);
  return *r.scenario;
}

/// The same for every run of the file ([[runs]]; the file itself when it has none).
inline scenario::RunsLoadResult load_runs_or_exit(const std::string& command,
                                                  const std::string& file,
                                                  const std::vector<std::string>& overrides) {
  scenario::LoadOptions opt;
  opt.overrides = overrides;
  scenario::RunsLoadResult r = scenario::load_scenario_runs(file, opt);
  report_problems(command, file, r.ok(), r.problems);
  return r;
}

}  // namespace smlc::cli
