#pragma once
/// Bad input (issue 7): the checks the fuzz targets run on one input, the replay of the
/// committed fuzz corpus, and the command-line robustness cases (missing, unreadable, folder,
/// empty and junk input files; read-only, full and device outputs), run against the smlc
/// executable as a child process. Real-time: no.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "smlc/faults/faults.hpp"

namespace smlc::faults {

/// Thrown by the input checks when an invariant does not hold (a bug in smlc, not bad input).
struct InvariantViolation : std::logic_error {
  using std::logic_error::logic_error;
};

/// The scenario loader on one input (as TOML and as JSON): it must return (every problem in the
/// result) and never throw; an accepted scenario must reload from its resolved TOML and JSON to
/// the same resolved configuration. Throws InvariantViolation or lets an unexpected exception
/// through (both are findings).
void check_scenario_input(const std::uint8_t* data, std::size_t size);

/// The learned-state parser on one input: it either throws LearnedStateError or returns a state
/// that serialises and re-parses to the same text, whose compatibility check against a fixed
/// controller either refuses (LearnedStateError) or accepts, and when it accepts, applies
/// without touching memory outside the controller's coefficients.
void check_learned_state_input(const std::uint8_t* data, std::size_t size);

/// Replays fuzz/corpus/<target>/ of the source tree through the checks: one row per target.
[[nodiscard]] std::vector<FaultRow> fuzz_replay_rows(const std::string& source_dir);

/// One command-line case.
struct CliCase {
  std::string id;             ///< e.g. "run.input.missing"
  std::string command;        ///< the command line, as a shell would show it
  bool unprivileged = false;  ///< run as uid/gid 65534 (setpriv)
  int exit_code = -1;         ///< observed; -1: did not exit normally
  int signal = 0;             ///< terminating signal, 0 if none
  bool timed_out = false;
  std::string stderr_text;
  std::vector<int> allowed_codes;  ///< acceptable exit codes (1 or 2)
  std::string must_mention;        ///< a substring the message must contain
  bool left_partial = false;       ///< a half-written or temporary file was left behind
  bool pass = false;
  std::string why;  ///< what failed, when it failed
};

/// Runs the command-line cases against `cli` (the smlc executable), in `scratch_dir`: every
/// case, or with `only` non-empty the cases whose id contains one of its parts (a test runs
/// its own group, not the whole table once per test).
[[nodiscard]] std::vector<CliCase> run_cli_cases(const std::string& cli,
                                                 const std::string& source_dir,
                                                 const std::string& scratch_dir,
                                                 const std::vector<std::string>& only = {});

/// What a child process did.
struct ChildResult {
  int exit_code = -1;  ///< -1: did not exit normally
  int signal = 0;      ///< terminating signal, 0 if none
  bool timed_out = false;
  std::string stderr_text;
};

/// Runs argv (argv[0] an absolute path) with stdout to `stdout_path` and stderr captured in
/// `stderr_path`, in its own process group, killed after timeout_s.
[[nodiscard]] ChildResult run_child(const std::vector<std::string>& argv,
                                    const std::string& stdout_path, const std::string& stderr_path,
                                    double timeout_s);

/// The cases grouped into rows by input class.
[[nodiscard]] std::vector<FaultRow> cli_rows(const std::string& cli, const std::string& source_dir,
                                             const std::string& scratch_dir);

}  // namespace smlc::faults
