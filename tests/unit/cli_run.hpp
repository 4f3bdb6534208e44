// Running the built command line (SMLC_CLI) from a test: a shell command's exit code and its
// stdout and stderr together.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace smlc_test {

struct CliResult {
  int code;         ///< the exit code; -1 when the command did not exit normally
  std::string out;  ///< stdout and stderr, interleaved as written
};

/// Runs `command` in /bin/sh with stderr joined to stdout.
inline CliResult run_shell(const std::string& command) {
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return {-1, "popen failed"};
  std::string out;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int st = ::pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

/// Runs `smlc ARGS` (the built CLI) in `dir`.
inline CliResult run_cli(const std::string& args, const std::filesystem::path& dir) {
  return run_shell("cd '" + dir.string() + "' && '" + std::string(SMLC_CLI) + "' " + args);
}

/// Runs a shell command in `dir` with the built CLI first on PATH (as a user types `smlc ...`).
inline CliResult run_with_cli_on_path(const std::string& command,
                                      const std::filesystem::path& dir) {
  const std::filesystem::path cli = SMLC_CLI;
  return run_shell("cd '" + dir.string() + "' && PATH='" + cli.parent_path().string() +
                   "':\"$PATH\" " + command);
}

}  // namespace smlc_test
