#pragma once
/// Hostile input (issue 17): what a careless or hostile user gave the command line and how it
/// must answer. One row per class (deep nesting, memory bombs, sweeps that lie, silent drops,
/// wrong values in messages), each with the reproducer and variants of it, run against
/// the smlc executable as a child process. Memory bombs run under an address-space limit
/// (prlimit --as, skipped under AddressSanitizer, which reserves terabytes of shadow memory):
/// the limit is checked before anything is allocated, so they end with exit 2 inside it.
/// Real-time: no.
#include <string>
#include <vector>

#include "smlc/faults/faults.hpp"

namespace smlc::faults {

/// One hostile command.
struct HostileCase {
  std::string id;                             ///< e.g. "nesting.header_24000"
  std::string row;                            ///< the row (class) it belongs to
  std::string command;                        ///< as a shell would show it
  std::vector<int> allowed_codes;             ///< acceptable exit codes
  std::vector<std::string> must_mention;      ///< substrings stderr must contain
  std::vector<std::string> must_not_mention;  ///< substrings stderr must not contain
  long long address_space_bytes = 0;          ///< prlimit --as (0: none)
  int exit_code = -1;
  int signal = 0;
  bool timed_out = false;
  std::string stderr_text;
  bool pass = false;
  std::string why;  ///< what failed, when it failed
};

/// Runs the hostile cases against `cli` (the smlc executable) in `scratch_dir`: every case, or
/// with `row` non-empty that row's only.
[[nodiscard]] std::vector<HostileCase> run_hostile_cases(const std::string& cli,
                                                         const std::string& scratch_dir,
                                                         const std::string& row = {});

/// The cases grouped into one row per class.
[[nodiscard]] std::vector<FaultRow> hostile_rows(const std::string& cli,
                                                 const std::string& scratch_dir);

}  // namespace smlc::faults
