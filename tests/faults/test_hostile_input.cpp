// Issue 17, hostile input on the command line: each class (nesting and sizes, memory bombs,
// sweeps that lie, silent drops, values in messages) with the reproducer and variants,
// run against the built smlc (src/faults/hostile_input.cpp, shared with docs/robustness.md).
// The memory bombs run under a 1 GiB address-space limit (not under AddressSanitizer): they
// are refused before anything is allocated for them.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "smlc/faults/hostile_input.hpp"

namespace {

using smlc::faults::HostileCase;

// Each test runs only its own row (ctest runs every test in its own process: the whole table
// in a suite set-up ran 5 times, 129 s of CPU under AddressSanitizer), in its own folder.
class HostileInput : public ::testing::Test {
 protected:
  void TearDown() override {
    if (dir_.empty()) return;
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  // Runs the row's cases: every one passes; at least min_count of them ran.
  void expect_row(const std::string& row, int min_count) {
    std::random_device rd;
    dir_ = (std::filesystem::temp_directory_path() / ("smlc-test-hostile-" + std::to_string(rd())))
               .string();
    const std::vector<HostileCase> cases = smlc::faults::run_hostile_cases(SMLC_CLI, dir_, row);
    int n = 0;
    for (const HostileCase& c : cases) {
      EXPECT_EQ(c.row, row) << c.id;
      ++n;
      EXPECT_TRUE(c.pass) << c.id << ": " << c.why << "\n  command: " << c.command
                          << "\n  exit code: " << c.exit_code << ", signal " << c.signal
                          << "\n  stderr: " << c.stderr_text;
    }
    EXPECT_GE(n, min_count) << "cases of row '" << row << "'";
  }
  std::string dir_;
};

TEST_F(HostileInput, NestingAndSizesRefusedBeforeParsing) { expect_row("nesting", 7); }
TEST_F(HostileInput, MemoryBombsRefusedBeforeAllocation) { expect_row("memory", 9); }
TEST_F(HostileInput, SweepsThatLieRefused) { expect_row("sweep", 9); }
TEST_F(HostileInput, NothingDroppedSilently) { expect_row("drops", 8); }
TEST_F(HostileInput, MessagesQuoteValuesAsWritten) { expect_row("messages", 12); }

}  // namespace
