// The built command line (SMLC_CLI): exit codes, messages, nothing written on invalid input,
// divergence as a result (exit 0), sweep tables independent of --jobs, --help examples, and
// every example command of docs/scenario.md and docs/results.md.
#include <gtest/gtest.h>
#include <matio.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <tuple>

#include "cli_run.hpp"
#include "scenario_files.hpp"
#include "smlc/batch/batch.hpp"
#include "smlc/io/files.hpp"

namespace fs = std::filesystem;
namespace {

using Result = smlc_test::CliResult;

// Runs a shell command in `dir`, with `smlc` on PATH being the built CLI.
Result sh(const std::string& cmd, const fs::path& dir) {
  return smlc_test::run_with_cli_on_path(cmd, dir);
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("smlc_cli_" + std::to_string(::getpid()) + "_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    fs::create_directory_symlink(fs::path(SMLC_SOURCE_DIR) / "scenarios", dir_ / "scenarios");
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  const std::string example_ = "scenarios/examples/vcm_60hz_pd_vs_smlc.toml";
};

TEST_F(Cli, ValidatePrintsOkAndTheResolvedConfiguration) {
  const Result r = sh("smlc validate " + example_, dir_);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out.substr(0, 3), "ok\n");
  EXPECT_NE(r.out.find("[controllers.smlc]"), std::string::npos);
}

TEST_F(Cli, InvalidInputExits2WithEveryProblemAndWritesNothing) {
  const Result r =
      sh("smlc run " + example_ +
             " --out out/bad --set controllers.smlc.N=4000 --set sensor.noise_std_um=-1",
         dir_);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("smlc run: 2 problems in " + example_ + ", nothing written:"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("--set: controllers.smlc.N = 4000: must be <= T/dt"), std::string::npos);
  EXPECT_NE(r.out.find("--set: sensor.noise_std_um = -1: must be >= 0 um"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  const Result missing = sh("smlc validate nothing.toml", dir_);
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.out.find("nothing.toml: no such file"), std::string::npos) << missing.out;
}

TEST_F(Cli, ADivergingRunEndsWithTheClearMessageAndExit0) {
  const Result r = sh("smlc run " + example_ +
                          " --out out/div --no-plots --set controllers.smlc.N=100 --set "
                          "controllers.smlc.KL=2.0 --set controllers.smlc.sp_over_h=0.0 --set "
                          "duration_periods=40",
                      dir_);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("smlc run: warning: controllers.smlc: predicted to diverge"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("smlc run: controllers.smlc diverged at t = "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("its trace stops there, the other controllers went on"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir_ / "out/div/summary.json"));
}

TEST_F(Cli, RunTwiceGivesTheSameBytes) {
  const std::string args = " --no-plots --set duration_periods=4 --set sensor.noise_std_um=0.05";
  ASSERT_EQ(sh("smlc run " + example_ + " --out a" + args, dir_).code, 0);
  ASSERT_EQ(sh("smlc run " + example_ + " --out b" + args, dir_).code, 0);
  for (const char* f : {"summary.json", "timeseries.csv", "psd.csv", "vcm_60hz_pd_vs_smlc.mat"}) {
    EXPECT_EQ(smlc::io::read_text_file(dir_ / "a" / f), smlc::io::read_text_file(dir_ / "b" / f))
        << f;
  }
  // The resolved configuration reruns to the same bytes.
  ASSERT_EQ(sh("smlc run a/summary.json --out c --no-plots", dir_).code, 0);
  for (const char* f : {"summary.json", "timeseries.csv", "vcm_60hz_pd_vs_smlc.mat"}) {
    EXPECT_EQ(smlc::io::read_text_file(dir_ / "a" / f), smlc::io::read_text_file(dir_ / "c" / f))
        << f;
  }
}

// smlc sweep on the batched engine (issue 15).
TEST_F(Cli, BytesDoNotDependOnJobsOrBatchingAndTheEngineIsStated) {
  const std::string args = " " + example_ +
                           " --vary seed=1:9 --set duration_periods=3 --set "
                           "sensor.noise_std_um=0.05 --no-plot";
  const Result one = sh("smlc sweep" + args + " --jobs 1 --out j1", dir_);
  const Result two = sh("smlc sweep" + args + " --jobs 2 --out j2", dir_);
  const Result single = sh("smlc sweep" + args + " --jobs 2 --no-batch --out s", dir_);
  ASSERT_EQ(one.code, 0) << one.out;
  ASSERT_EQ(two.code, 0) << two.out;
  ASSERT_EQ(single.code, 0) << single.out;
  const std::string t = smlc::io::read_text_file(dir_ / "j1/sweep.csv");
  EXPECT_EQ(t, smlc::io::read_text_file(dir_ / "j2/sweep.csv"));
  EXPECT_EQ(t, smlc::io::read_text_file(dir_ / "s/sweep.csv"));
  // The seed axis is the table's seed column (one column, not the seed and then the axis).
  const std::string header = t.substr(0, t.find('\n'));
  EXPECT_EQ(header.find(",seed,"), header.rfind(",seed,")) << header;
  EXPECT_EQ(t.find("\n0,1,"), header.size()) << t;
  // 9 PD baselines, then 9 SMLC runs, each in groups of the loop version's lane count.
  const int w = smlc::batch::batch_lanes();
  EXPECT_NE(
      two.out.find("9 runs on the batched engine (" + std::to_string(2 * ((9 + w - 1) / w)) +
                   " lane groups of " + std::to_string(w) + ", " + smlc::batch::batch_isa() + ")"),
      std::string::npos)
      << two.out;
  EXPECT_NE(single.out.find("9 runs on the single simulator: the single simulator was asked for"),
            std::string::npos)
      << single.out;
  // Another version of the batched loop (the baseline, which every x86-64 machine runs): the
  // same bytes, and the command names it; a name that is none is an error before any run.
  const Result base = sh("SMLC_BATCH_ISA=x86-64 smlc sweep" + args + " --jobs 2 --out b", dir_);
  ASSERT_EQ(base.code, 0) << base.out;
  EXPECT_EQ(t, smlc::io::read_text_file(dir_ / "b/sweep.csv"));
  EXPECT_NE(base.out.find("(10 lane groups of 2, x86-64)"), std::string::npos) << base.out;
  const Result bad = sh("SMLC_BATCH_ISA=avx9 smlc sweep" + args + " --out bad", dir_);
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.out.find("smlc sweep: SMLC_BATCH_ISA = 'avx9': not a version of the batched loop "
                         "this machine runs"),
            std::string::npos)
      << bad.out;
  EXPECT_FALSE(fs::exists(dir_ / "bad"));
}

TEST_F(Cli, RunsTheBatchedEngineCannotTakeFallBackStated) {
  const std::string plugin =
      std::string(SMLC_SOURCE_DIR) + "/scenarios/examples/vcm_pid_notch_plugin.toml";
  const Result r =
      sh("smlc sweep '" + plugin + "' --vary seed=1:2 --set duration_periods=2 --no-plot --out p",
         dir_);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("2 runs on the single simulator: controllers.pid is an lti chain"),
            std::string::npos)
      << r.out;
}

TEST_F(Cli, SweepTableDoesNotDependOnJobs) {
  const std::string grid =
      " --vary controllers.smlc.N=10:25:2 --vary controllers.smlc.KL=0.02:0.1:2:log --no-plot "
      "--set duration_periods=6";
  const Result one = sh("smlc sweep " + example_ + grid + " --jobs 1 --out s1", dir_);
  const Result two = sh("smlc sweep " + example_ + grid + " --jobs 2 --out s2", dir_);
  ASSERT_EQ(one.code, 0) << one.out;
  ASSERT_EQ(two.code, 0) << two.out;
  const std::string t1 = smlc::io::read_text_file(dir_ / "s1/sweep.csv");
  EXPECT_EQ(t1, smlc::io::read_text_file(dir_ / "s2/sweep.csv"));
  EXPECT_EQ(std::count(t1.begin(), t1.end(), '\n'), 5);  // header + 4 runs
  const Result bad = sh("smlc sweep " + example_ + " --vary controllers.smlc.NN=1:2:2", dir_);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("--vary \"controllers.smlc.NN=1:2:2\": unknown key (did you mean "
                         "controllers.smlc.N?)"),
            std::string::npos)
      << bad.out;
}

TEST_F(Cli, EveryCommandHasHelpWithAnExample) {
  for (const char* c : {"run", "validate", "sweep", "margins"}) {
    const Result r = sh(std::string("smlc ") + c + " --help", dir_);
    EXPECT_EQ(r.code, 0) << c;
    EXPECT_NE(r.out.find("Example: smlc " + std::string(c)), std::string::npos) << r.out;
  }
}

TEST_F(Cli, UnknownCommandIsNamed) {
  const Result r = sh("smlc frobnicate --out x", dir_);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("smlc: unknown subcommand \"frobnicate\" (the subcommands are bode, run, "),
            std::string::npos)
      << r.out;
}

// A plot script that fails: one line naming the plot, the script's last line and the log that
// keeps its whole output; no traceback on the terminal.
TEST_F(Cli, PlotFailureIsOneLineAndALog) {
  fs::create_directories(dir_ / "data/scripts");
  std::ofstream(dir_ / "data/scripts/plot_bode.py")
      << "def f():\n    raise RuntimeError('no display for you')\nf()\n";
  const Result r = sh("SMLC_DATA_DIR=data smlc bode --plant vcm --out b.csv --plot b.png", dir_);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("smlc: failure: plot b.png failed (plot_bode.py): RuntimeError: no "
                       "display for you; the script's output is in b.png.log"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("Traceback"), std::string::npos) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  const std::string log = smlc::io::read_text_file(dir_ / "b.png.log");
  EXPECT_NE(log.find("Traceback"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(dir_ / "b.png"));
}

// A scenario with [[runs]]: validate says how many, run writes one folder per run (the results
// contract of one run each) and a summary.json listing them.
TEST_F(Cli, RunsOfAScenarioEachGetAFolder) {
  const Result v = sh("smlc validate scenarios/fig8.toml", dir_);
  EXPECT_EQ(v.code, 0) << v.out;
  EXPECT_NE(v.out.find("ok: 5 runs (f0_1hz, f0_5hz, f0_10hz, f0_20hz, f0_50hz), each valid"),
            std::string::npos)
      << v.out;
  const Result r =
      sh("smlc run scenarios/fig8.toml --out out/fig8 --no-plots --no-analysis "
         "--set duration_periods=4",
         dir_);
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* run : {"f0_1hz", "f0_5hz", "f0_10hz", "f0_20hz", "f0_50hz"}) {
    for (const char* f : {"summary.json", "timeseries.csv", "psd.csv", "fig8.mat"}) {
      EXPECT_TRUE(fs::exists(dir_ / "out/fig8" / run / f)) << run << "/" << f;
    }
  }
  const std::string top = smlc::io::read_text_file(dir_ / "out/fig8/summary.json");
  EXPECT_NE(top.find("\"runs\": ["), std::string::npos);
  EXPECT_NE(top.find("\"overrides\": ["), std::string::npos);
  EXPECT_NE(top.find("\"disturbance.f0_hz=50\""), std::string::npos);
  // A run's summary.json reruns that run to the same bytes.
  ASSERT_EQ(
      sh("smlc run out/fig8/f0_5hz/summary.json --out again --no-plots --no-analysis", dir_).code,
      0);
  EXPECT_EQ(smlc::io::read_text_file(dir_ / "again/timeseries.csv"),
            smlc::io::read_text_file(dir_ / "out/fig8/f0_5hz/timeseries.csv"));
  // A bad value set by one run: exit 2, the run named, nothing written.
  const Result bad =
      sh("smlc run scenarios/fig8.toml --out out/bad --set record.decimation=0", dir_);
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.out.find("--set: record.decimation = 0: must be >= 1"), std::string::npos)
      << bad.out;
  EXPECT_FALSE(fs::exists(dir_ / "out/bad"));
  // One run for the analysis commands: --run NAME.
  const Result m = sh("smlc margins --scenario scenarios/fig8.toml --run f0_50hz --json", dir_);
  EXPECT_EQ(m.code, 0) << m.out;
  const Result m2 = sh("smlc margins --scenario scenarios/fig8.toml --run f0_51hz", dir_);
  EXPECT_EQ(m2.code, 2);
  EXPECT_NE(m2.out.find("--run = \"f0_51hz\": no [[runs]] entry of that name (the file has "
                        "f0_1hz, f0_5hz, f0_10hz, f0_20hz, f0_50hz)"),
            std::string::npos)
      << m2.out;
}

// margins of lti controllers come from their chain C(z), not from a PD with zero gains: a
// single-rate chain gets finite margins (the PID + notch example run at one rate), a multirate
// chain those of its loop lifted exactly to Ts (docs/lti.md "Multirate loops"; the loop itself
// is checked against a simulated sine response in test_multirate_response.cpp); bode refuses
// the multirate controller alone (it has no transfer function at Ts), exit 2 naming the block.
TEST_F(Cli, MarginsOfLtiControllersUseTheirChain) {
  const std::string f = "scenarios/examples/vcm_pid_notch_plugin.toml";
  const Result one = sh("smlc margins --scenario " + f +
                            " --set plant.substeps=1 --set blocks.notch1.rate_hz=50000"
                            " --set blocks.notch2.rate_hz=50000 --json",
                        dir_);
  ASSERT_EQ(one.code, 0) << one.out;
  const auto j = nlohmann::json::parse(one.out.substr(one.out.find('{')));
  for (const char* c : {"pid", "smlc_pid"}) {
    EXPECT_TRUE(j[c]["closed_loop_stable"].get<bool>()) << c;
    ASSERT_TRUE(j[c]["phase_margin_deg"].is_number()) << one.out;
    EXPECT_GT(j[c]["phase_margin_deg"].get<double>(), 20.0) << c;  // a tuned loop, not 0 or inf
    EXPECT_TRUE(j[c]["crossover_hz"].is_number()) << c;
  }
  const Result multi = sh("smlc margins --scenario " + f + " --json", dir_);
  ASSERT_EQ(multi.code, 0) << multi.out;
  const auto jm = nlohmann::json::parse(multi.out.substr(multi.out.find('{')));
  for (const char* c : {"pid", "smlc_pid"}) {
    EXPECT_TRUE(jm[c]["closed_loop_stable"].get<bool>()) << c;
    ASSERT_TRUE(jm[c]["phase_margin_deg"].is_number()) << multi.out;
    EXPECT_GT(jm[c]["phase_margin_deg"].get<double>(), 20.0) << c;
    // Another loop than the single-rate one (notches and hold at Ts/2, not at Ts).
    EXPECT_NE(jm[c]["phase_margin_deg"].get<double>(), j[c]["phase_margin_deg"].get<double>());
  }
  const Result ctl =
      sh("smlc bode --scenario " + f + " --controller pid --response controller", dir_);
  EXPECT_EQ(ctl.code, 2) << ctl.out;
  EXPECT_NE(ctl.out.find("blocks.notch2 runs at Ts/2: a multirate controller has no transfer "
                         "function at Ts"),
            std::string::npos)
      << ctl.out;
  const Result loop =
      sh("smlc bode --scenario " + f + " --controller pid --freq-hz 100,1000", dir_);
  EXPECT_EQ(loop.code, 0) << loop.out;
}

// Every scenario file of the repository validates and runs (each of its [[runs]]); without
// plots each takes under a second (Release), all together a few seconds.
TEST_F(Cli, EveryScenarioFileValidatesAndRuns) {
  const std::vector<std::string> files = smlc_test::scenario_files();
  for (const std::string& f : files) {
    const Result v = sh("smlc validate " + f, dir_);
    EXPECT_EQ(v.code, 0) << f << "\n" << v.out;
    const fs::path out = dir_ / "out" / fs::path(f).stem();
    const Result r = sh("smlc run " + f + " --no-plots --out '" + out.string() + "'", dir_);
    EXPECT_EQ(r.code, 0) << f << "\n" << r.out;
    EXPECT_TRUE(fs::exists(out / "summary.json")) << f;
  }
  EXPECT_GE(files.size(), 10u);
}

TEST_F(Cli, ExamplesInDocsRun) {
  const std::string doc = smlc::io::read_text_file(fs::path(SMLC_SOURCE_DIR) / "docs/scenario.md") +
                          smlc::io::read_text_file(fs::path(SMLC_SOURCE_DIR) / "docs/results.md");
  std::istringstream in(doc);
  std::string line;
  bool inside = false;
  int ran = 0;
  while (std::getline(in, line)) {
    if (line == "```sh") {
      inside = true;
      continue;
    }
    if (line == "```") {
      inside = false;
      continue;
    }
    if (!inside || line.empty()) continue;
    int expected = 0;
    if (const auto pos = line.find("# exit "); pos != std::string::npos) {
      expected = std::stoi(line.substr(pos + 7));
      line = line.substr(0, pos);
    }
    const Result r = sh(line, dir_);
    EXPECT_EQ(r.code, expected) << line << "\n" << r.out;
    ++ran;
  }
  EXPECT_GE(ran, 11);
}

// --- lti controllers from a .mat (docs/scenario.md "Feedback blocks")

// The paper's PD (fig5's gains) at 100 kHz, and the same PD as an lti controller:
// C(z) = K (fs + Lambda) - K fs z^-1.
const std::string kPdHead = R"(name = "t"
sample_rate_hz = 100000.0
duration_periods = 4
[controllers.pd]
K = 3.383e-5
Lambda = 1466.0
)";

// A .mat holding the PD's C(z) as variables a, b (num, den for the block) and dt_s.
void write_pd_mat(const fs::path& path, const char* a, const char* b) {
  mat_t* m = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(m, nullptr);
  double num[2] = {3.43259478, -3.383};
  double den[2] = {1.0, 0.0};
  double dt = 1e-5;
  std::size_t dims[2] = {1, 2};
  std::size_t one[2] = {1, 1};
  for (auto [name, data, d] :
       {std::tuple{a, num, dims}, std::tuple{b, den, dims}, std::tuple{"dt_s", &dt, one}}) {
    matvar_t* v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d, data, 0);
    ASSERT_NE(v, nullptr);
    ASSERT_EQ(Mat_VarWrite(m, v, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(v);
  }
  Mat_Close(m);
}

TEST_F(Cli, LtiControllerFromAMatGivesTheInlineBytes) {
  write_pd_mat(dir_ / "pd.mat", "num", "den");
  std::ofstream(dir_ / "inline.toml")
      << kPdHead
      << "[controllers.lti_pd]\ntype = \"lti\"\ndesign = \"tf\"\nnum = [3.43259478, -3.383]\n"
         "den = [1.0, 0.0]\ndt_s = 1e-5\n";
  std::ofstream(dir_ / "mat.toml")
      << kPdHead << "[controllers.lti_pd]\ntype = \"lti\"\ndesign = \"file\"\nfile = \"pd.mat\"\n";
  ASSERT_EQ(sh("smlc run inline.toml --no-plots --no-analysis --out a", dir_).code, 0);
  const Result r = sh("smlc run mat.toml --no-plots --no-analysis --out b", dir_);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(smlc::io::read_text_file(dir_ / "a" / "timeseries.csv"),
            smlc::io::read_text_file(dir_ / "b" / "timeseries.csv"));
}

TEST_F(Cli, BadFeedbackBlocksExit2NameKeyAndRuleAndWriteNothing) {
  write_pd_mat(dir_ / "other.mat", "x", "y");
  std::ofstream(dir_ / "mat.toml") << kPdHead
                                   << "[controllers.lti_pd]\ntype = \"lti\"\ndesign = \"file\"\n"
                                      "file = \"other.mat\"\n";
  Result r = sh("smlc run mat.toml --no-plots --out out", dir_);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("controllers.lti_pd.file = \""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("the .mat holds neither A, B, C (and D) nor num, den (its variables: x, "
                       "y, dt_s)"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  std::ofstream(dir_ / "nyq.toml") << kPdHead
                                   << "[controllers.c]\ntype = \"lti\"\ndesign = \"notch\"\n"
                                      "frequency_hz = 51000.0\nzeta_num = 0.1\nzeta_den = 0.5\n";
  r = sh("smlc run nyq.toml --no-plots --out out", dir_);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("controllers.c.frequency_hz = 51000: must be below the block's Nyquist"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

}  // namespace
