// Issue 17, item 12: `smlc run --save-state FILE` and `--load-state FILE`. The file a run saves
// holds the whole learned state: loaded into a controller that is then fed the inputs of the
// uninterrupted run's second half, it ends with that run's state bit for bit (save -> load ->
// continue = uninterrupted). A loaded converged state starts the run converged; a corrupt,
// incompatible or ambiguous request is refused with exit 2 and nothing written.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.hpp"
#include "smlc/io/files.hpp"
#include "smlc/io/learned_state.hpp"
#include "smlc/scenario/run.hpp"
#include "smlc/scenario/scenario.hpp"

namespace fs = std::filesystem;
namespace io = smlc::io;

namespace {

using Result = smlc_test::CliResult;

Result run(const std::string& args, const fs::path& dir) { return smlc_test::run_cli(args, dir); }

// The measurement column of the SMLC (what its step() was given: y - q_d, q_d = 0).
std::vector<double> column(const std::string& csv, const std::string& name) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  {
    std::istringstream h(line);
    for (std::string c; std::getline(h, c, ',');) head.push_back(c);
  }
  const auto at =
      static_cast<std::size_t>(std::find(head.begin(), head.end(), name) - head.begin());
  EXPECT_LT(at, head.size()) << name;
  std::vector<double> v;
  while (std::getline(in, line)) {
    std::istringstream r(line);
    std::string c;
    for (std::size_t i = 0; i <= at && std::getline(r, c, ','); ++i) {
    }
    v.push_back(std::stod(c));
  }
  return v;
}

class CliState : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("smlc_cli_state_" + std::to_string(::getpid()) + "_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // 3 periods of 60 Hz at 100 kHz are 5000 samples exactly; the measurement recorded.
    std::ofstream(dir_ / "s.toml")
        << "name = \"state\"\nsample_rate_hz = 100000\nduration_periods = 6\n"
           "[record]\nsignals = [\"e\", \"u\", \"y\"]\n"
           "[controllers.pd]\nK = 3.383e-5\nLambda = 1466\n"
           "[controllers.smlc]\nK = 3.383e-5\nLambda = 1466\nKL = 0.1\nN = 25\nsp_over_h = 1.5\n";
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

}  // namespace

TEST_F(CliState, SaveLoadContinueGivesTheBitsOfAnUninterruptedRun) {
  const std::string flags = " --no-plots --no-analysis";
  const Result full = run("run s.toml --out full --save-state full.txt" + flags, dir_);
  ASSERT_EQ(full.code, 0) << full.out;
  EXPECT_NE(full.out.find("wrote the learned state of controllers.smlc to full.txt"),
            std::string::npos)
      << full.out;
  const Result half =
      run("run s.toml --out half --save-state half.txt --set duration_periods=3" + flags, dir_);
  ASSERT_EQ(half.code, 0) << half.out;
  // Continue from half.txt with the inputs of the full run's samples 5000..9999.
  const smlc::scenario::LoadResult lr = smlc::scenario::load_scenario(dir_ / "s.toml");
  ASSERT_TRUE(lr.ok()) << lr.problems_text();
  const smlc::SmlcConfig cfg = lr.scenario->controllers[1].smlc;
  smlc::scenario::LearningController c;
  ASSERT_EQ(c.init(cfg, 1e-5), smlc::InitStatus::kOk);
  const io::LearnedState saved_half = io::read_learned_state_file(dir_ / "half.txt");
  (void)io::apply_learned_state(saved_half, c);
  const std::vector<double> y =
      column(io::read_text_file(dir_ / "full/timeseries.csv"), "y_smlc_um");
  ASSERT_EQ(y.size(), 10000u);
  for (std::size_t k = 5000; k < y.size(); ++k) (void)c.step(y[k]);
  io::LearnedState continued = io::capture_learned_state(c, "");
  const io::LearnedState saved_full = io::read_learned_state_file(dir_ / "full.txt");
  continued.plant_hash = saved_full.plant_hash;  // the description is the CLI's
  continued.fingerprint = saved_full.fingerprint;
  EXPECT_EQ(io::serialize_learned_state(continued), io::read_text_file(dir_ / "full.txt"));
  // And the state did change over the second half (the comparison is not of two zeros).
  EXPECT_NE(saved_half.coefficients, saved_full.coefficients);
}

TEST_F(CliState, ALoadedConvergedStateStartsConverged) {
  const std::string flags = " --no-plots --no-analysis";
  ASSERT_EQ(
      run("run s.toml --out a --save-state learned.txt --set duration_periods=30" + flags, dir_)
          .code,
      0);
  const Result fresh = run("run s.toml --out fresh" + flags, dir_);
  const Result loaded = run("run s.toml --out loaded --load-state learned.txt" + flags, dir_);
  ASSERT_EQ(fresh.code, 0) << fresh.out;
  ASSERT_EQ(loaded.code, 0) << loaded.out;
  const auto first_rms = [&](const char* folder) {
    const auto j = nlohmann::json::parse(io::read_text_file(dir_ / folder / "summary.json"));
    return j["controllers"]["smlc"]["metrics"]["period_rms_um"][0].get<double>();
  };
  // Converged after 30 periods: its first period is far below a fresh controller's (which
  // starts from zero coefficients, the PD's error).
  EXPECT_LT(first_rms("loaded"), 0.1 * first_rms("fresh"));
}

TEST_F(CliState, BadStateFilesAreRefusedWithNothingWritten) {
  const std::string flags = " --no-plots --no-analysis";
  ASSERT_EQ(
      run("run s.toml --out a --save-state st.txt --set duration_periods=3" + flags, dir_).code, 0);
  // Corrupted: one byte changed.
  std::string text = io::read_text_file(dir_ / "st.txt");
  text[text.find("KL") + 3] = '7';
  std::ofstream(dir_ / "bad.txt") << text;
  Result r = run("run s.toml --out o1 --load-state bad.txt" + flags, dir_);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("checksum mismatch"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "o1"));
  // Learned with another N.
  r = run("run s.toml --out o2 --load-state st.txt --set controllers.smlc.N=20" + flags, dir_);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("N: file 25, controller 20"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "o2"));
  // Missing file.
  r = run("run s.toml --out o3 --load-state nope.txt" + flags, dir_);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("nope.txt"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "o3"));
  // Two learning controllers: which one must be said.
  std::ofstream(dir_ / "two.toml")
      << "sample_rate_hz = 100000\nduration_periods = 3\n"
         "[controllers.smlc]\nK = 3.383e-5\nLambda = 1466\nKL = 0.1\nN = 25\nsp_over_h = 1.5\n"
         "[controllers.smlc_b]\nK = 3.383e-5\nLambda = 1466\nKL = 0.05\nN = 25\nsp_over_h = 1.5\n";
  r = run("run two.toml --out o4 --save-state two.txt" + flags, dir_);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("name one with --state-controller"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "o4"));
  r = run("run two.toml --out o5 --save-state two.txt --state-controller smlc_b" + flags, dir_);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NO_THROW((void)io::read_learned_state_file(dir_ / "two.txt"));
}
