// The IEEJ benchmark's baseline loop (PID + four notches, multirate, exact delay) against the
// numbers of shared/docs/IEEJ.md, the RRO table generator and loaders, and the CLI's refusal of
// bad tables.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "oracle/oracle_common.hpp"
#include "smlc/benchmark/ieej.hpp"

namespace {

using namespace smlc;
using namespace smlc::ieej;
namespace fs = std::filesystem;

fs::path temp_dir(const std::string& tag) {
  const fs::path d =
      fs::temp_directory_path() / ("smlc_ieej_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// IEEJ.md: nominal loop crossover ~990 Hz, PM ~56 deg, max |S| ~7.8 dB near 3 kHz, GM ~6.2 dB
// at the phase crossover near 2.5 kHz. The 3 kHz minor mode (zeta 0.005) makes the phase cross
// -180 deg twice more near 3 kHz, where |L| is higher: the minimum over all crossings is 5.2 dB
// (SciPy prototype of the same loop: 5.196 dB at 3001 Hz). "~" in IEEJ.md is its last digit:
// tolerances of half a unit of it (5 Hz, 0.5 deg, 0.1 dB) plus our rounding.
TEST(IeejBaseline, NominalMarginsAsIeejMd) {
  const LoopSummary s = baseline_summary(ieej_case(1));
  EXPECT_TRUE(s.stable);
  EXPECT_NEAR(s.crossover_hz, 990.0, 5.0);
  EXPECT_NEAR(s.phase_margin_deg, 56.0, 0.5);
  EXPECT_NEAR(s.max_sensitivity_db, 7.8, 0.1);
  EXPECT_NEAR(s.max_sensitivity_hz, 3000.0, 50.0);
  EXPECT_NEAR(s.gain_margin_db, 5.2, 0.1);
  EXPECT_NEAR(s.gm_freq_hz, 3000.0, 20.0);
  // The first -180 deg crossing, near 2.5 kHz: IEEJ.md's 6.2 dB.
  const StateSpace loop = baseline_loop(ieej_case(1));
  Vector f = Vector::LinSpaced(3001, 2300.0, 2700.0);
  const Vector ph = unwrapped_phase_deg(loop, f);
  const ComplexVector l = frequency_response(loop, f);
  int cross = -1;
  for (Eigen::Index i = 1; i < f.size(); ++i) {
    if (std::fmod(ph(i - 1) + 3600.0, 360.0) > 180.0 && std::fmod(ph(i) + 3600.0, 360.0) <= 180.0) {
      cross = static_cast<int>(i);
    }
  }
  ASSERT_GE(cross, 0) << "no -180 deg crossing between 2.3 and 2.7 kHz";
  EXPECT_NEAR(-20.0 * std::log10(std::abs(l(cross))), 6.2, 0.1);
  EXPECT_NEAR(f(cross), 2490.0, 20.0);
}

// IEEJ.md: case 15 (+10 % gain, the 8.2 kHz mode at 6.97 kHz, outside its notch) keeps 0.35 dB
// of gain margin and stays stable; the -15 % cases reach max |S| ~26 dB (28.1 dB here at +10 %).
TEST(IeejBaseline, DetunedCaseMarginsAsIeejMd) {
  const LoopSummary s = baseline_summary(ieej_case(15));
  EXPECT_TRUE(s.stable);
  EXPECT_NEAR(s.gain_margin_db, 0.35, 0.05);
  EXPECT_NEAR(s.gm_freq_hz, 6986.0, 10.0);
  EXPECT_GT(s.max_sensitivity_db, 24.0);
  EXPECT_LT(s.max_sensitivity_db, 30.0);
  // Every case with the 8.2 kHz mode at -15 % (models 5..8) at dK = 0: 0.3 to 1.5 dB.
  for (int c : {5, 6, 7, 8}) {
    const LoopSummary t = baseline_summary(ieej_case(c));
    EXPECT_TRUE(t.stable) << c;
    EXPECT_GE(t.gain_margin_db, 0.3) << c;
    EXPECT_LE(t.gain_margin_db, 1.5) << c;
  }
}

TEST(IeejBaseline, StableOnAllThirtyCases) {
  for (int c = 1; c <= kCases; ++c)
    EXPECT_TRUE(is_stable(feedback(baseline_loop(ieej_case(c)), 1.0))) << c;
}

// The multirate equivalent: the Ts-rate model of the held Tu chain against a direct simulation
// of the Tu chain with the input held over two Tu steps (same arithmetic, different order).
TEST(IeejBaseline, HeldEquivalentMatchesTuSimulation) {
  const StateSpace fast = series(baseline_notches(), ieej_discrete(ieej_case(1)));
  const StateSpace slow = held_ts_equivalent(fast);
  const int n = 200;
  Matrix u(1, 2 * n);
  Matrix us(1, n);
  for (int k = 0; k < n; ++k) {
    const double v = std::sin(0.37 * k) + (k == 3 ? 1.0 : 0.0);
    us(0, k) = v;
    u(0, 2 * k) = u(0, 2 * k + 1) = v;
  }
  const TimeResponse rf = forced_response(fast, u);
  const TimeResponse rs = forced_response(slow, us);
  double peak = 0, worst = 0;
  for (int k = 0; k < n; ++k) {
    peak = std::max(peak, std::abs(rf.outputs(0, 2 * k)));
    worst = std::max(worst, std::abs(rf.outputs(0, 2 * k) - rs.outputs(0, k)));
  }
  EXPECT_LE(worst, 1e-10 * peak);  // rounding of two orders of the same products
}

TEST(IeejRroTable, GeneratorHasThePublicStatistics) {
  const std::vector<double> t = generate_rro_table(7);
  ASSERT_EQ(t.size(), 220u);
  double mean = 0, var = 0;
  for (double v : t) mean += v / 220;
  for (double v : t) var += (v - mean) * (v - mean) / 220;
  EXPECT_NEAR(mean, 0.0, 1e-15);
  EXPECT_NEAR(std::sqrt(var), kRroTableSigma, 1e-15);
  const std::vector<double> edges(kRroBandEdgesHz.begin(), kRroBandEdgesHz.end());
  const std::vector<double> frac = variance_fraction_below(t, edges);
  for (std::size_t i = 0; i < edges.size(); ++i) {
    EXPECT_NEAR(frac[i], kRroCumulativeFraction[i], 1e-12) << edges[i];
  }
  EXPECT_NE(generate_rro_table(8), t);  // another seed, other phases
  EXPECT_EQ(generate_rro_table(7), t);  // reproducible
}

// IEEJ.md's last section on the nominal model: perfect cancellation below 1.5, 2, 2.5, 3 kHz
// leaves about 0.8, 0.7, 0.6, 0.55 of the baseline's RPEpp (public table). Ours are other
// tables with the same band statistics: the mean of 8 seeds (measured 0.71, 0.61, 0.59, 0.56)
// within 0.1, the spread of one table's factor over seeds (e.g. 0.56..0.70 at 2 kHz): the
// public table is one such draw.
TEST(IeejBaseline, CancellationBoundNearIeejMd) {
  const IeejModel m = ieej_case(1);
  double f15 = 0, f2 = 0, f25 = 0, f3 = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const CancellationBound b =
        cancellation_bound(m, repeatable_runout(generate_rro_table(seed), seed, 1));
    EXPECT_NEAR(b.factor_at(1e9), 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(b.factor_at(100.0), 1.0);
    f15 += b.factor_at(1500) / 8;
    f2 += b.factor_at(2000) / 8;
    f25 += b.factor_at(2500) / 8;
    f3 += b.factor_at(3000) / 8;
  }
  EXPECT_NEAR(f15, 0.8, 0.1);
  EXPECT_NEAR(f2, 0.7, 0.1);
  EXPECT_NEAR(f25, 0.6, 0.1);
  EXPECT_NEAR(f3, 0.55, 0.1);
}

std::string write_mat_with_scipy(const fs::path& path, const std::vector<double>& v,
                                 const std::string& var) {
  std::string list;
  for (double x : v) list += (list.empty() ? "" : ",") + oracle::json(x).dump();
  const std::string cmd = "/usr/bin/python3 -c \"import scipy.io, numpy; scipy.io.savemat('" +
                          path.string() + "', {'" + var + "': numpy.array([" + list + "])})\"";
  const auto [rc, log] = oracle::run(cmd);
  return rc == 0 ? "" : log;
}

TEST(IeejRroTable, MatCsvTomlLoadToTheSameValues) {
  const fs::path d = temp_dir("tables");
  const std::vector<double> t = generate_rro_table(3);
  ASSERT_EQ(write_mat_with_scipy(d / "RROSequence.mat", t, "RROSequence"), "");
  {
    std::ofstream csv(d / "rro.csv");
    csv << "# the table, tracks\n";
    for (double x : t) csv << oracle::json(x).dump() << "\n";
    std::ofstream toml(d / "rro.toml");
    toml << "RROSequence = [";
    for (std::size_t i = 0; i < t.size(); ++i) toml << (i ? ", " : "") << oracle::json(t[i]).dump();
    toml << "]\n";
  }
  EXPECT_EQ(load_rro_table(d / "RROSequence.mat"), t);
  EXPECT_EQ(load_rro_table(d / "rro.csv"), t);
  EXPECT_EQ(load_rro_table(d / "rro.toml"), t);
  fs::remove_all(d);
}

int run_cli(const std::string& args, std::string* out = nullptr) {
  const auto [rc, log] = oracle::run(std::string(SMLC_CLI) + " " + args);
  if (out) *out = log;
  return rc;
}

TEST(IeejRroTable, BadTablesExitTwoAndWriteNothing) {
  const fs::path d = temp_dir("bad");
  std::vector<double> short_t(219, 0.001);
  ASSERT_EQ(write_mat_with_scipy(d / "short.mat", short_t, "RROSequence"), "");
  ASSERT_EQ(write_mat_with_scipy(d / "wrongvar.mat", generate_rro_table(1), "rro"), "");
  std::ofstream(d / "short.csv") << "0.01, 0.02\n0.03\n";
  std::ofstream(d / "text.csv") << "0.01, abc\n";
  std::ofstream(d / "novar.toml") << "values = [0.0, 1.0]\n";
  std::ofstream(d / "table.xlsx") << "x";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"short.mat", "has 219 values: must have exactly 220"},
      {"wrongvar.mat", "has no variable RROSequence (variables found: rro)"},
      {"short.csv", "has 3 values: must have exactly 220"},
      {"text.csv", "\"abc\" is not a number"},
      {"novar.toml", "has no array RROSequence"},
      {"table.xlsx", "must be .mat"},
      {"missing.csv", "does not exist"}};
  for (const auto& [file, message] : cases) {
    std::string log;
    const fs::path out = d / ("out_" + file);
    EXPECT_EQ(run_cli("benchmark ieej --cases 1 --revolutions 5 --rro-table " +
                          (d / file).string() + " --out " + out.string(),
                      &log),
              2)
        << file << ": " << log;
    EXPECT_NE(log.find(message), std::string::npos) << file << ": " << log;
    EXPECT_FALSE(fs::exists(out)) << file;
  }
  std::string log;
  EXPECT_EQ(run_cli("benchmark ieej --cases 0-3 --revolutions 1 --controllers pd", &log), 2) << log;
  EXPECT_NE(log.find("outside 1..30"), std::string::npos) << log;
  EXPECT_EQ(run_cli("benchmark ieej --cases 1 --revolutions 1 --controllers pd", &log), 2) << log;
  EXPECT_NE(log.find("--revolutions 1: must be 2..100000"), std::string::npos) << log;
  EXPECT_NE(log.find("--controllers \"pd\": unknown controller"), std::string::npos) << log;
  // The version of the lanes' loop the environment asks for, checked with the options.
  const fs::path isa_out = d / "out_isa";
  const auto [rc, isa_log] =
      oracle::run("SMLC_BATCH_ISA=avx9 " + std::string(SMLC_CLI) +
                  " benchmark ieej --cases 1 --revolutions 5 --out " + isa_out.string());
  EXPECT_EQ(rc, 2) << isa_log;
  EXPECT_NE(isa_log.find("SMLC_BATCH_ISA (environment) = 'avx9': one of avx512f, avx2, x86-64"),
            std::string::npos)
      << isa_log;
  EXPECT_FALSE(fs::exists(isa_out));
  fs::remove_all(d);
}

}  // namespace
