// Sensor-side runout (harmonics of the rotation, a table of one value per sector from the file
// or a CSV / TOML / .mat file), shaped noise, plant-rate input noise, and the IEEJ repeatable /
// non-repeatable split of the PES (keys runout.*, flutter.*, metrics.*; docs/scenario.md,
// docs/simulator.md, docs/results.md).
#include <gtest/gtest.h>
#include <matio.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>

#include "cli_run.hpp"
#include "smlc/analysis/metrics.hpp"
#include "smlc/disturbance/disturbance.hpp"
#include "smlc/io/results.hpp"
#include "smlc/scenario/run.hpp"
#include "smlc/scenario/scenario.hpp"

namespace fs = std::filesystem;
namespace sa = smlc::analysis;
namespace sc = smlc::scenario;

namespace {

class SensorSide : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("smlc_sensor_side_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// The paper's VCM and PD at 100 kHz with a 500 Hz rotation: 200 sectors per revolution.
std::string base_scenario(const std::string& extra) {
  return R"(name = "t"
seed = 7
sample_rate_hz = 100000.0
duration_periods = 12
[disturbance]
f0_hz = 500.0
[controllers.pd]
K = 3.2031e-5
Lambda = 1466.08
)" + extra;
}

sc::LoadResult load(const std::string& text, const fs::path& dir) {
  return sc::load_scenario_text(text, "t.toml", dir);
}

std::vector<double> table200() {
  std::vector<double> t(200);
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  for (double& v : t) v = u(g);
  return t;
}

std::string shortest(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

TEST(RepeatableSplit, StreamedInBlocksEqualsOneCallAndMatchesTheDefinition) {
  // PES = a repeatable pattern + a different offset per revolution + a ramp inside revolution 2.
  const std::int64_t sectors = 7, discard = 3;
  std::vector<double> pes;
  for (int k = 0; k < 3 + 7 * 5 + 4; ++k) {
    const int j = (k - 3) % 7, rev = (k - 3) / 7;
    pes.push_back(k < 3 ? 100.0 : std::sin(0.9 * j) + 0.01 * rev * rev + (rev == 2 ? 0.1 * j : 0));
  }
  const auto one = sa::repeatable_metrics(pes, sectors, discard);
  ASSERT_TRUE(one.has_value());
  sa::RepeatableAccumulator acc(sectors, discard);
  for (std::size_t i = 0; i < pes.size(); i += 4) {
    acc.add(std::span<const double>(pes).subspan(i, std::min<std::size_t>(4, pes.size() - i)));
  }
  const auto streamed = acc.finish();
  ASSERT_TRUE(streamed.has_value());
  EXPECT_EQ(streamed->rpe, one->rpe);
  EXPECT_EQ(streamed->nrpe_3sigma, one->nrpe_3sigma);
  EXPECT_EQ(one->revolutions, 5);  // the 4 trailing samples are not a whole revolution
  // The definition, two-pass.
  std::vector<double> mean(7, 0.0);
  for (int r = 0; r < 5; ++r) {
    for (int j = 0; j < 7; ++j) mean[j] += pes[3 + 7 * r + j] / 5;
  }
  double var_sum = 0, all_mean = 0;
  for (int j = 0; j < 7; ++j) {
    double v = 0;
    for (int r = 0; r < 5; ++r) v += std::pow(pes[3 + 7 * r + j] - mean[j], 2);
    var_sum += v / 4;
    all_mean += mean[j] / 7;
  }
  double all_var = 0;
  for (int k = 3; k < 3 + 35; ++k) all_var += std::pow(pes[k] - all_mean, 2);
  for (int j = 0; j < 7; ++j) EXPECT_NEAR(one->rpe[j], mean[j], 1e-15);
  // Tolerances: a few ulp of O(1) sums (Welford's update against two passes).
  EXPECT_NEAR(one->nrpe_3sigma, 3 * std::sqrt(var_sum / 7), 1e-14);
  EXPECT_NEAR(one->pes_3sigma, 3 * std::sqrt(all_var / 34), 1e-14);
  const auto [lo, hi] = std::minmax_element(mean.begin(), mean.end());
  EXPECT_NEAR(one->rpe_pp, *hi - *lo, 1e-15);
  // A purely repeatable PES has no NRPE.
  std::vector<double> rep;
  for (int k = 0; k < 70; ++k) rep.push_back(static_cast<double>(k % 7 == 2));
  EXPECT_EQ(sa::repeatable_metrics(rep, 7, 0)->nrpe_3sigma, 0.0);
  EXPECT_EQ(sa::repeatable_metrics(rep, 7, 0)->rpe_pp, 1.0);
  EXPECT_FALSE(sa::repeatable_metrics(rep, 7, 60).has_value());  // one revolution left
}

TEST(SectorTable, PlaysOneValuePerSampleRepeatedEveryRevolution) {
  smlc::SignalSpec spec;
  spec.sector_tables.push_back({{1.5, -2.0, 0.25}});
  smlc::SignalGenerator g(spec, 1000.0, 1);
  std::vector<double> out(10);
  g.fill(std::span<double>(out).first(4));
  g.fill(std::span<double>(out).subspan(4));
  for (int k = 0; k < 10; ++k) EXPECT_EQ(out[k], spec.sector_tables[0].values[k % 3]) << k;
}

TEST_F(SensorSide, RunoutTableFromCsvTomlAndMatGivesTheSameBytes) {
  const std::vector<double> t = table200();
  {
    std::ofstream csv(dir_ / "rro.csv");
    csv << "# one value per sector\n";
    for (double v : t) csv << shortest(v) << ",\n";
    std::ofstream toml(dir_ / "rro.toml");
    toml << "RROSequence = [";
    for (std::size_t i = 0; i < t.size(); ++i) toml << (i ? ", " : "") << shortest(t[i]);
    toml << "]\n";
  }
  {
    mat_t* m = Mat_CreateVer((dir_ / "rro.mat").c_str(), nullptr, MAT_FT_MAT5);
    ASSERT_NE(m, nullptr);
    std::size_t dims[2] = {1, t.size()};
    matvar_t* v = Mat_VarCreate("RROSequence", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                                const_cast<double*>(t.data()), 0);
    ASSERT_EQ(Mat_VarWrite(m, v, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(v);
    Mat_Close(m);
  }
  std::vector<std::vector<double>> tables, errors;
  for (const char* f : {"rro.csv", "rro.toml", "rro.mat"}) {
    const auto r = load(
        base_scenario(std::string("[runout]\ntable_file = \"") + f + "\"\ntable_scale = 0.5\n"),
        dir_);
    ASSERT_TRUE(r.ok()) << f << "\n" << r.problems_text();
    tables.push_back(r.scenario->runout.table_um);
    const auto run = sc::run_scenario(*r.scenario);
    errors.push_back(run.sim.controllers[0].trace.e_um);
  }
  ASSERT_EQ(tables[0].size(), 200u);
  for (std::size_t i = 0; i < 200; ++i) ASSERT_EQ(tables[0][i], 0.5 * t[i]);
  for (int i = 1; i < 3; ++i) {
    ASSERT_EQ(tables[i].size(), tables[0].size());
    EXPECT_EQ(std::memcmp(tables[i].data(), tables[0].data(), 200 * sizeof(double)), 0) << i;
    ASSERT_EQ(errors[i].size(), errors[0].size());
    EXPECT_EQ(std::memcmp(errors[i].data(), errors[0].data(), errors[0].size() * sizeof(double)), 0)
        << i;
  }
  // The table reaches the loop: the error differs from the run without it.
  const auto none = load(base_scenario(""), dir_);
  ASSERT_TRUE(none.ok());
  EXPECT_NE(sc::run_scenario(*none.scenario).sim.controllers[0].trace.e_um, errors[0]);
}

TEST_F(SensorSide, BadTablesAndMissingMatVariablesExit2NamingKeyAndRuleAndWriteNothing) {
  {
    std::ofstream csv(dir_ / "short.csv");
    for (int i = 0; i < 150; ++i) csv << i * 1e-3 << "\n";
    mat_t* m = Mat_CreateVer((dir_ / "other.mat").c_str(), nullptr, MAT_FT_MAT5);
    ASSERT_NE(m, nullptr);
    std::size_t dims[2] = {1, 2};
    double x[2] = {1, 2};
    matvar_t* v = Mat_VarCreate("Other", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, x, 0);
    ASSERT_EQ(Mat_VarWrite(m, v, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(v);
    Mat_Close(m);
  }
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"[runout]\ntable_file = \"short.csv\"\n",
       "runout.table_file = \"short.csv\": holds 150 values: must hold one per sector, "
       "sample_rate_hz / disturbance.f0_hz = 200"},
      {"[runout]\ntable_um = [0.5, 0.25, 0.125]\n",
       "runout.table_um = [0.5, 0.25, 0.125]: holds 3 values: must hold one per sector"},
      {"[runout]\ntable_file = \"other.mat\"\n",
       "has no variable \"RROSequence\" (runout.table_variable; it holds Other)"},
      {"[runout]\nharmonic_orders = [1, 2]\nharmonic_amplitudes_um = [0.5]\n",
       "runout.harmonic_amplitudes_um = [0.5]: must have one amplitude (um) per entry of "
       "runout.harmonic_orders (2)"},
      {"[flutter]\nfrequencies_hz = [60000.0]\ndamping = [0.01]\ngains = [0.1]\n",
       "flutter.frequencies_hz = 60000: must be below the Nyquist frequency"},
      {"[plant]\nsubsteps = 2.5\n", "plant.substeps = 2.5: must be an integer"},
      {"[metrics]\nposition_unit = \"track\"\n",
       "metrics.track_pitch_um = (missing): must be > 0 um with metrics.position_unit"}};
  for (const auto& [extra, want] : cases) {
    std::ofstream(dir_ / "bad.toml") << base_scenario(extra);
    const auto [code, out] = smlc_test::run_cli("run bad.toml --out out", dir_);
    EXPECT_EQ(code, 2) << extra << out;
    EXPECT_NE(out.find(want), std::string::npos) << "want: " << want << "\ngot: " << out;
    EXPECT_NE(out.find("nothing written"), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dir_ / "out")) << extra;
  }
}

TEST_F(SensorSide, RandomPhasesComeFromTheSeedAndTheRunoutIsInThePesNotInTheTrueError) {
  const std::string runout =
      "[runout]\nharmonic_orders = [1, 2, 3]\nharmonic_amplitudes_um = [0.2, 0.05, 0.01]\n"
      "random_phases = true\n";
  const auto a = load(base_scenario(runout), dir_);
  const auto b = load(base_scenario(runout), dir_);
  ASSERT_TRUE(a.ok()) << a.problems_text();
  ASSERT_EQ(a.scenario->runout.harmonic_phases_rad.size(), 3u);
  EXPECT_EQ(a.scenario->runout.harmonic_phases_rad, b.scenario->runout.harmonic_phases_rad);
  sc::LoadOptions other;
  other.overrides = {"seed=8"};
  const auto d = sc::load_scenario_text(base_scenario(runout), "t.toml", dir_, other);
  ASSERT_TRUE(d.ok());
  EXPECT_NE(d.scenario->runout.harmonic_phases_rad, a.scenario->runout.harmonic_phases_rad);
  for (double ph : a.scenario->runout.harmonic_phases_rad) {
    EXPECT_GE(ph, 0.0);
    EXPECT_LT(ph, 2 * std::numbers::pi);
  }
  // The resolved configuration holds the phases drawn and reloads to the same scenario.
  const std::string toml = sc::to_toml(*a.scenario);
  const auto again = sc::load_scenario_text(toml, "again.toml", dir_);
  ASSERT_TRUE(again.ok()) << again.problems_text() << toml;
  EXPECT_EQ(sc::to_json(*again.scenario), sc::to_json(*a.scenario));
  // The PES holds the runout; the RPE of the PES shows it (the loop rejects it only partly).
  const auto run = sc::run_scenario(*a.scenario);
  const auto& m = run.controllers[0].metrics;
  ASSERT_TRUE(m.repeatable.has_value());
  EXPECT_EQ(m.repeatable->sectors, 200);
  const auto none = load(base_scenario(""), dir_);
  const auto run0 = sc::run_scenario(*none.scenario);
  ASSERT_TRUE(run0.controllers[0].metrics.repeatable.has_value());
  EXPECT_GT(m.repeatable->rpe_pp, run0.controllers[0].metrics.repeatable->rpe_pp + 0.05);
}

TEST_F(SensorSide, SummaryJsonHasTheSplitInTheScenariosUnitAndInPercentOfTheTrackPitch) {
  const auto r = load(base_scenario("[runout]\nharmonic_orders = [1]\nharmonic_amplitudes_um = "
                                    "[0.1]\n[metrics]\ndiscard_s = 0.004\nposition_unit = "
                                    "\"track\"\ntrack_pitch_um = 0.254\n"),
                      dir_);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const auto run = sc::run_scenario(*r.scenario);
  const auto j = nlohmann::json::parse(smlc::io::summary_json(run));
  const auto& rep = j["controllers"]["pd"]["metrics"]["repeatable"];
  ASSERT_TRUE(rep.is_object()) << rep;
  EXPECT_EQ(rep["discard_s"].get<double>(), 0.004);
  EXPECT_EQ(rep["samples_per_revolution"].get<int>(), 200);
  // 12 periods of 200 samples = 2400 samples, 400 discarded: 10 revolutions.
  EXPECT_EQ(rep["revolutions"].get<int>(), 10);
  const auto& m = *run.controllers[0].metrics.repeatable;
  EXPECT_EQ(rep["rpe_pp_track"].get<double>(), m.rpe_pp / 0.254);
  EXPECT_EQ(rep["nrpe_3sigma_pct_tp"].get<double>(), 100 * m.nrpe_3sigma / 0.254);
  EXPECT_EQ(rep["pes_3sigma_track"].get<double>(), m.pes_3sigma / 0.254);
  EXPECT_FALSE(rep.contains("rpe_pp_um"));
}

TEST_F(SensorSide, PlantRateInputNoiseAndShapedNoiseAreDeterministicAndReachTheLoop) {
  const std::string text = R"(name = "t"
seed = 3
sample_rate_hz = 50000.0
duration_periods = 6
[plant]
substeps = 2
[disturbance]
f0_hz = 250.0
input_noise_std_a = 1e-4
input_noise_at_plant_rate = true
[flutter]
location = "input"
frequencies_hz = [3000.0, 9000.0]
damping = [0.01, 0.02]
gains = [2e-4, 1e-4]
[controllers.pd]
K = 3.2031e-5
Lambda = 1466.08
)";
  const auto a = load(text, dir_);
  ASSERT_TRUE(a.ok()) << a.problems_text();
  const auto spec = sc::simulation_spec(*a.scenario);
  ASSERT_EQ(spec.fast_input.noises.size(), 1u);
  ASSERT_EQ(spec.fast_input.shaped.size(), 1u);
  EXPECT_TRUE(spec.input_disturbance.noises.empty());
  const auto r1 = sc::run_scenario(*a.scenario);
  const auto r2 = sc::run_scenario(*a.scenario);
  EXPECT_EQ(r1.sim.controllers[0].trace.e_um, r2.sim.controllers[0].trace.e_um);
  sc::LoadOptions off;
  off.overrides = {"disturbance.input_noise_std_a=0", "flutter.gains=[0.0, 0.0]"};
  const auto quiet = sc::load_scenario_text(text, "t.toml", dir_, off);
  ASSERT_TRUE(quiet.ok()) << quiet.problems_text();
  EXPECT_NE(sc::run_scenario(*quiet.scenario).sim.controllers[0].trace.e_um,
            r1.sim.controllers[0].trace.e_um);
}

// bode / margins / analyze use the plant at the controller rate. For a loop whose command is
// held over Ts (every controller today: nothing runs at the fast rate but the plant and the
// fast-rate disturbances), M plant steps of Ts/M with the input held are exactly the plant's
// ZOH at Ts, the exact delay included (the delayed input switches once per Ts either way), so
// the single-rate equivalent neglects nothing. Checked here against a time-domain sine
// response of the multirate (M = 4) loop.
TEST_F(SensorSide, MultirateLoopsSingleRateResponseMatchesItsSimulatedSineResponse) {
  const std::string text = R"(name = "t"
sample_rate_hz = 20000.0
duration_periods = 40
[plant]
substeps = 4
delay_model = "exact"
delay_s = 3e-5
[disturbance]
f0_hz = 400.0
bias_a = 0.0
harmonic_orders = [1]
harmonic_amplitudes_a = [0.01]
[controllers.pd]
K = 3.2031e-5
Lambda = 1466.08
)";
  const auto r = load(text, dir_);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const smlc::StateSpace g = sc::scenario_response(*r.scenario, "pd", sa::Response::kDisturbance);
  smlc::Vector f(1);
  f << 400.0;
  const double predicted = 0.01 * std::abs(smlc::frequency_response(g, f)(0));
  const auto run = sc::run_scenario(*r.scenario);
  const double simulated = run.controllers[0].metrics.harmonics_um.at(400.0);
  // The steady window starts 37 periods in: the closed-loop transient (slowest pole ~ e^-1500 t)
  // has decayed below 1e-20 of its start; what is left is rounding.
  EXPECT_NEAR(simulated, predicted, 1e-9 * predicted) << simulated << " vs " << predicted;
  // The same scenario at M = 1 gives the same error to rounding (the single-rate loop).
  sc::LoadOptions one;
  one.overrides = {"plant.substeps=1"};
  const auto r1 = sc::load_scenario_text(text, "t.toml", dir_, one);
  ASSERT_TRUE(r1.ok());
  const auto run1 = sc::run_scenario(*r1.scenario);
  const auto& e4 = run.sim.controllers[0].trace.e_um;
  const auto& e1 = run1.sim.controllers[0].trace.e_um;
  ASSERT_EQ(e4.size(), e1.size());
  double peak = 0, diff = 0;
  for (std::size_t k = 0; k < e4.size(); ++k) {
    peak = std::max(peak, std::abs(e1[k]));
    diff = std::max(diff, std::abs(e4[k] - e1[k]));
  }
  EXPECT_LT(diff, 1e-9 * peak);  // ZOH at Ts/4 four times = ZOH at Ts, to rounding
}
