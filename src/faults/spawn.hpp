#pragma once
// Running the smlc executable as a child process for the command-line fault cases
// (bad_input.cpp, output_cases.cpp), and checking what it left in a folder.
#include <filesystem>
#include <string>
#include <vector>

namespace smlc::faults::spawn_detail {

struct Spawned {
  int exit_code = -1;
  int signal = 0;
  bool timed_out = false;
  std::string stderr_text;
};

/// The whole content of a file ("" when it cannot be read).
std::string slurp(const std::filesystem::path& p);

/// Runs argv with stdout to `stdout_path` and stderr to `stderr_path` (then read back); as
/// uid/gid 65534 when asked (setpriv); in its own process group, killed after timeout_s.
Spawned spawn(const std::vector<std::string>& argv, bool unprivileged,
              const std::string& stdout_path, const std::filesystem::path& stderr_path,
              double timeout_s);

/// Temporary or half-written files under `dir`: the atomic writers' ".<name>.tmp<hex>" names.
bool has_temp_files(const std::filesystem::path& dir);

/// Every JSON file under dir parses and every CSV ends with a newline; else `which` names one.
bool files_complete(const std::filesystem::path& dir, std::string& which);

/// The arguments joined by spaces (for the command column).
std::string join(const std::vector<std::string>& v);

}  // namespace smlc::faults::spawn_detail
