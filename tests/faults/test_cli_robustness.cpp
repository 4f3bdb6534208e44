// Issue 7, bad input on the command line: every subcommand given missing, unreadable (as
// uid 65534: the tests run as root, which ignores file modes), folder, empty, junk and device
// inputs, read-only (uid 65534 and a read-only bind mount) and full (a tiny tmpfs, stdout to
// /dev/full) outputs, and bad arguments: a clear message naming the path or option and exit
// code 2 (bad input) or 1 (I/O failure), never a signal or a sanitizer report, never a
// temporary or incomplete file left. The cases live in src/faults/bad_input.cpp (shared with
// docs/robustness.md); the CLI is the compile definition SMLC_CLI.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "smlc/faults/bad_input.hpp"

namespace {

using smlc::faults::CliCase;

// Each test runs only the cases of its own groups (ctest runs every test in its own process:
// running the whole table in a suite set-up ran it once per test, 11 times, 290 s of CPU under
// AddressSanitizer), in a scratch folder of its own.
class CliRobustness : public ::testing::Test {
 protected:
  void TearDown() override {
    if (dir_.empty()) return;
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  // Runs the cases whose id contains one of the parts; for each part, every case matching it
  // passes and at least its count ran.
  void expect_groups(const std::vector<std::pair<std::string, int>>& groups) {
    std::random_device rd;
    dir_ = (std::filesystem::temp_directory_path() / ("smlc-test-cli-" + std::to_string(rd())))
               .string();
    std::vector<std::string> parts;
    for (const auto& g : groups) parts.push_back(g.first);
    const std::vector<CliCase> cases =
        smlc::faults::run_cli_cases(SMLC_CLI, SMLC_SOURCE_DIR, dir_, parts);
    for (const auto& [part, min_count] : groups) {
      int n = 0;
      for (const CliCase& c : cases) {
        if (c.id.find(part) == std::string::npos) continue;
        ++n;
        EXPECT_TRUE(c.pass) << c.id << ": " << c.why << "\n  command: " << c.command
                            << "\n  exit code: " << c.exit_code << ", signal " << c.signal
                            << "\n  stderr: " << c.stderr_text;
      }
      EXPECT_GE(n, min_count) << "cases matching '" << part << "'";
    }
  }
  void expect_group(const std::string& part, int min_count) { expect_groups({{part, min_count}}); }
  std::string dir_;
};

TEST_F(CliRobustness, MissingInputFile) { expect_group(".input.missing", 2); }
TEST_F(CliRobustness, UnreadableInputFile) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to switch to uid 65534 with setpriv";
  expect_group(".input.unreadable", 2);
}
TEST_F(CliRobustness, FolderWhereAFileIsExpected) {
  expect_groups({{".input.folder", 2}, {"bode.output.folder", 1}});
}
TEST_F(CliRobustness, EmptyInputFile) { expect_group(".input.empty", 2); }
TEST_F(CliRobustness, BinaryJunkInput) { expect_group(".input.junk", 2); }
TEST_F(CliRobustness, EndlessDeviceAsInput) { expect_group(".input.device", 2); }
TEST_F(CliRobustness, ReadOnlyOutputFolder) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to switch to uid 65534 with setpriv";
  expect_group("readonly", 5);
}
TEST_F(CliRobustness, FullOutputDevice) { expect_groups({{"full_device", 3}, {"stdout.full", 4}}); }
TEST_F(CliRobustness, DeviceAsOutputPath) { expect_group("dev_full", 2); }
TEST_F(CliRobustness, FileWhereAFolderIsExpected) { expect_group("is_a_file", 2); }
TEST_F(CliRobustness, BadArguments) {
  expect_groups({{"bad_", 4}, {"usage.", 2}, {"missing_", 2}});
}

}  // namespace
