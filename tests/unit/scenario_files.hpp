// The scenario files of the repository, for the tests that load or run every one of them.
#pragma once

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

namespace smlc_test {

/// Every .toml under scenarios/, scenarios/examples/ and (when present) scenarios/faults/, as
/// paths relative to the source folder, sorted (a stable order across file systems).
inline std::vector<std::string> scenario_files() {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  for (const char* sub : {"scenarios", "scenarios/examples", "scenarios/faults"}) {
    const fs::path dir = fs::path(SMLC_SOURCE_DIR) / sub;
    if (!fs::exists(dir)) continue;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().extension() == ".toml")
        files.push_back(std::string(sub) + "/" + e.path().filename().string());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace smlc_test
