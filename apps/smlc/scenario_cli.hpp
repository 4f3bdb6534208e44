#pragma once
// Shared by the scenario subcommands (run, validate, sweep, margins): load a scenario file with
// its --set overrides, print every problem, and end with exit code 2 when there is an error.
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "smlc/scenario/scenario.hpp"

namespace smlc::cli {

/// Loads FILE with the overrides; prints warnings to stderr; on errors prints every problem and
/// throws CliExit(2).
inline scenario::Scenario load_or_exit(const std::string& command, const std::string& file,
                                       const std::vector<std::string>& overrides,
                                       bool check_closed_loop = true) {
  scenario::LoadOptions opt;
  opt.overrides = overrides;
  opt.check_closed_loop = check_closed_loop;
  const scenario::LoadResult r = scenario::load_scenario(file, opt);
  std::size_t errors = 0;
  for (const auto& p : r.problems) errors += p.is_error();
  if (!r.ok()) {
    std::string msg = "smlc " + command + ": " + std::to_string(errors) +
                      (errors == 1 ? " problem" : " problems") + " in " + file +
                      ", nothing written:\n" + r.problems_text();
    if (!msg.empty() && msg.back() == '\n') msg.pop_back();
    throw CliExit(2, msg);
  }
  for (const auto& p : r.problems) std::cerr << p.to_string() << "\n";
  return *r.scenario;
}

}  // namespace smlc::cli
