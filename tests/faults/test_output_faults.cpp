// Issue 17, the outputs: one test per group of rows of docs/robustness.md's "outputs" case
// (src/faults/output_cases.cpp): names that are paths, a full device under the .mat, two runs
// into one folder and a failed write over an old run, SIGINT/SIGTERM with plot children, a FIFO
// as the scenario, learned-state files with out-of-range values. The CLI is SMLC_CLI.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "smlc/faults/faults.hpp"

namespace {

using smlc::faults::FaultRow;

// Runs the group in its own scratch folder (the process id in its name) and checks that each
// of its rows passes with at least `min_cases` cases.
void expect_group(const std::string& group, const std::vector<std::string>& ids, int min_cases) {
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("smlc-test-outputs-" + group + "-" + std::to_string(::getpid())))
                              .string();
  smlc::faults::FaultOptions o;
  o.cli_path = SMLC_CLI;
  o.source_dir = SMLC_SOURCE_DIR;
  const std::vector<FaultRow> rows = smlc::faults::output_rows(o, dir, group);
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  ASSERT_EQ(rows.size(), ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const FaultRow& r = rows[i];
    EXPECT_EQ(r.id, ids[i]);
    EXPECT_TRUE(r.pass) << r.id << "\n  injected: " << r.injected << "\n  result: " << r.smlc
                        << "\n  measured: " << r.measured;
    EXPECT_GE(r.values.at("cases"), min_cases) << r.measured;
    EXPECT_EQ(r.values.at("passed"), r.values.at("cases")) << r.measured;
  }
}

TEST(OutputFaults, NamesAreNotPaths) {
  expect_group("names",
               {"outputs_names_scenario", "outputs_names_controllers", "outputs_names_runs"}, 4);
}
TEST(OutputFaults, FullDeviceUnderTheMat) {
  // As root the tmpfs mounts run (8 sizes); elsewhere the row says it skipped.
  expect_group("mat", {"outputs_mat_full_device"}, ::geteuid() == 0 ? 8 : 1);
}
TEST(OutputFaults, RunOutputsAreOneUnit) { expect_group("unit", {"outputs_one_unit"}, 5); }
TEST(OutputFaults, SignalsCleanUp) { expect_group("signals", {"outputs_signals"}, 5); }
TEST(OutputFaults, FifoIsReadOnce) { expect_group("fifo", {"outputs_fifo"}, 4); }
TEST(OutputFaults, LearnedStateValues) {
  expect_group("learned", {"outputs_learned_state_values"}, 11);
}

}  // namespace
