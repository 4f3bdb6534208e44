// smlc sweep on the batched engine (issue 15): the table's bytes are those of the single
// simulator whatever the threads and the batching, for seed sweeps (Monte Carlo), plant and
// gain axes, and runs stopped by their own baseline's divergence bound. (The command line's
// side, --jobs and --no-batch and the stated fallback: tests/unit/test_cli.cpp.)
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "smlc/scenario/sweep.hpp"

namespace {

const std::string kExample =
    std::string(SMLC_SOURCE_DIR) + "/scenarios/examples/vcm_60hz_pd_vs_smlc.toml";

smlc::scenario::SweepResult sweep(const std::vector<std::string>& sets,
                                  const std::vector<std::string>& vary, int jobs, bool batched) {
  std::vector<smlc::scenario::SweepAxis> axes;
  for (const std::string& v : vary) axes.push_back(smlc::scenario::parse_axis(v));
  return smlc::scenario::run_sweep(kExample, sets, axes, jobs, nullptr, {}, nullptr, batched);
}

// The column `name` of every row.
std::vector<std::string> column(const std::string& csv, const std::string& name) {
  std::vector<std::vector<std::string>> rows;
  std::size_t at = 0;
  while (at < csv.size()) {
    const std::size_t end = csv.find('\n', at);
    const std::string line = csv.substr(at, end - at);
    at = end + 1;
    std::vector<std::string> cells;
    std::size_t c = 0;
    while (true) {
      const std::size_t comma = line.find(',', c);
      cells.push_back(line.substr(c, comma == std::string::npos ? comma : comma - c));
      if (comma == std::string::npos) break;
      c = comma + 1;
    }
    rows.push_back(cells);
  }
  std::vector<std::string> out;
  const auto& header = rows.at(0);
  const auto col =
      static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  for (std::size_t r = 1; r < rows.size(); ++r) out.push_back(rows[r].at(col));
  return out;
}

TEST(SweepBatched, SeedSweepIsTheSingleSimulatorsTableBitForBit) {
  const std::vector<std::string> sets = {"duration_periods=4", "sensor.noise_std_um=0.05"};
  const auto batched = sweep(sets, {"seed=1:10"}, 2, true);
  const auto single = sweep(sets, {"seed=1:10"}, 1, false);
  EXPECT_EQ(batched.batched, 10);
  EXPECT_EQ(single.single, 10);
  const std::string csv = smlc::scenario::sweep_csv(batched);
  EXPECT_EQ(csv, smlc::scenario::sweep_csv(single));
  // A seed axis gives run i the seed value itself (smlc run --set seed=v reruns it), in the
  // table's one seed column (the axis is that column, not a second one).
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_EQ(header.find(",seed,"), header.rfind(",seed,")) << header;
  EXPECT_EQ(header.rfind("index,seed,pd.", 0), 0u) << header;
  const std::vector<std::string> seeds = column(csv, "seed");
  ASSERT_EQ(seeds.size(), 10u);
  EXPECT_EQ(seeds.front(), "1");
  EXPECT_EQ(seeds.back(), "10");
  // The noise differs between seeds, so the rows differ (the test compares real runs).
  const std::vector<std::string> rms = column(csv, "smlc.steady_rms_um");
  EXPECT_NE(rms[0], rms[1]);
}

// A plant axis (every lane its own plant), a gain axis (two lane groups of different N) and a
// divergence factor of 0.5 (below the baseline's own steady peak: each SMLC run stops at its own
// baseline's bound, as simulate() stops it) against 1000 (no run stops).
TEST(SweepBatched, PlantGainAndDivergenceAxesGiveTheSameBytes) {
  const std::vector<std::string> sets = {"duration_periods=3", "sensor.noise_std_um=0.02"};
  const std::vector<std::string> vary = {"plant.zeta1=0.01:0.03:3", "controllers.smlc.N=20:25:2",
                                         "divergence_bound_factor=0.5:1000:2:log"};
  const auto batched = sweep(sets, vary, 2, true);
  const auto single = sweep(sets, vary, 2, false);
  EXPECT_EQ(batched.batched, 12);
  const std::string csv = smlc::scenario::sweep_csv(batched);
  EXPECT_EQ(csv, smlc::scenario::sweep_csv(single));
  const std::vector<std::string> status = column(csv, "smlc.status");
  EXPECT_NE(std::find(status.begin(), status.end(), "diverged"), status.end())
      << "factor 0.5 must stop runs for the bound to be compared\n"
      << csv;
  EXPECT_NE(std::find(status.begin(), status.end(), "ok"), status.end()) << csv;
}

TEST(SweepBatched, WholeValueAxesTakeIntegerKeysOnly) {
  const auto a = smlc::scenario::parse_axis("seed=3:6");
  EXPECT_EQ(a.count, 4);
  EXPECT_EQ(a.values(), (std::vector<double>{3, 4, 5, 6}));
  EXPECT_THROW((void)smlc::scenario::parse_axis("controllers.smlc.KL=1:2"), std::invalid_argument);
  EXPECT_THROW((void)smlc::scenario::parse_axis("seed=1.5:4"), std::invalid_argument);
}

}  // namespace
