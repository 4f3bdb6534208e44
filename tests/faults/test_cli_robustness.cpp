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

#include "smlc/faults/bad_input.hpp"

namespace {

using smlc::faults::CliCase;

class CliRobustness : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::random_device rd;
    dir_ = (std::filesystem::temp_directory_path() / ("smlc-test-cli-" + std::to_string(rd())))
               .string();
    cases_ = smlc::faults::run_cli_cases(SMLC_CLI, SMLC_SOURCE_DIR, dir_);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  // Every case whose id contains `part` passes; at least `min_count` of them ran.
  static void expect_group(const std::string& part, int min_count) {
    int n = 0;
    for (const CliCase& c : cases_) {
      if (c.id.find(part) == std::string::npos) continue;
      ++n;
      EXPECT_TRUE(c.pass) << c.id << ": " << c.why << "\n  command: " << c.command
                          << "\n  exit code: " << c.exit_code << ", signal " << c.signal
                          << "\n  stderr: " << c.stderr_text;
    }
    EXPECT_GE(n, min_count) << "cases matching '" << part << "'";
  }
  static inline std::string dir_;
  static inline std::vector<CliCase> cases_;
};

TEST_F(CliRobustness, MissingInputFile) { expect_group(".input.missing", 2); }
TEST_F(CliRobustness, UnreadableInputFile) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to switch to uid 65534 with setpriv";
  expect_group(".input.unreadable", 2);
}
TEST_F(CliRobustness, FolderWhereAFileIsExpected) {
  expect_group(".input.folder", 2);
  expect_group("bode.output.folder", 1);
}
TEST_F(CliRobustness, EmptyInputFile) { expect_group(".input.empty", 2); }
TEST_F(CliRobustness, BinaryJunkInput) { expect_group(".input.junk", 2); }
TEST_F(CliRobustness, EndlessDeviceAsInput) { expect_group(".input.device", 2); }
TEST_F(CliRobustness, ReadOnlyOutputFolder) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to switch to uid 65534 with setpriv";
  expect_group("readonly", 5);
}
TEST_F(CliRobustness, FullOutputDevice) {
  expect_group("full_device", 3);
  expect_group("stdout.full", 4);
}
TEST_F(CliRobustness, DeviceAsOutputPath) { expect_group("dev_full", 2); }
TEST_F(CliRobustness, FileWhereAFolderIsExpected) { expect_group("is_a_file", 2); }
TEST_F(CliRobustness, BadArguments) {
  expect_group("bad_", 4);
  expect_group("usage.", 2);
  expect_group("missing_", 2);
}

}  // namespace
