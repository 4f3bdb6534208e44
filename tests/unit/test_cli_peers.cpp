// The peers from the command line (issue 14): `smlc run --save-state / --load-state` for an rc*
// or afc* controller, `smlc compare` (its files, its refusals with exit 2 and nothing written).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "cli_run.hpp"
#include "smlc/io/files.hpp"

namespace fs = std::filesystem;

namespace {

using Result = smlc_test::CliResult;

Result run(const std::string& args, const fs::path& dir) { return smlc_test::run_cli(args, dir); }

std::string slurp(const fs::path& p) { return smlc::io::read_text_file(p); }

class CliPeers : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("smlc_cli_peers_" + std::to_string(::getpid()) + "_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    scenario_ = std::string(SMLC_SOURCE_DIR) + "/scenarios/compare/vcm_1khz.toml";
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::string scenario_;
};

TEST_F(CliPeers, LearnedStateOfAPeerIsSavedAndLoaded) {
  const std::string base =
      "run '" + scenario_ + "' --no-plots --no-analysis --set duration_periods=6";
  Result r = run(base + " --out a --state-controller rc --save-state rc.state", dir_);
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string text = slurp(dir_ / "rc.state");
  EXPECT_EQ(text.rfind("smlc-peer-state 1\nkind rc\n", 0), 0u) << text.substr(0, 80);
  r = run(base + " --out b --state-controller rc --load-state rc.state", dir_);
  EXPECT_EQ(r.code, 0) << r.out;
  // The RC's file given to the AFC: exit 2, the kind named, nothing written.
  r = run(base + " --out c --state-controller afc --load-state rc.state", dir_);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("kind: file rc, controller afc"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "c"));
  r = run(base + " --out d --state-controller afc --save-state afc.state", dir_);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(slurp(dir_ / "afc.state").rfind("smlc-peer-state 1\nkind afc\n", 0), 0u);
}

TEST_F(CliPeers, CompareWritesItsFilesAndRefusesUnknownControllers) {
  Result r = run("compare '" + scenario_ + "' --out x --controllers nope", dir_);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("\"nope\": no such controller"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "x"));
  r = run("compare '" + scenario_ +
              "' --out y --controllers rc,afc --no-plot --set duration_periods=12",
          dir_);
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string csv = slurp(dir_ / "y" / "compare.csv");
  EXPECT_EQ(csv.rfind("controller,kind,status,", 0), 0u) << csv;
  EXPECT_NE(csv.find("\nbase,baseline,ok,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\nrc,rc,ok,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\nafc,afc,ok,"), std::string::npos) << csv;
  EXPECT_EQ(csv.find("smlc,smlc"), std::string::npos) << csv;  // not asked for
  EXPECT_NE(slurp(dir_ / "y" / "compare.json").find("timing_machine_dependent"), std::string::npos);
  EXPECT_NE(r.out.find("ns/step"), std::string::npos) << r.out;
}

TEST_F(CliPeers, CompareOverIeejCasesHasACaseColumnAndATableOverTheCases) {
  // --cases is --all-cases on a subset (the same code path); two cases of 8 revolutions, no
  // timing loop, the SMLC's K_L tuning started at its result on these cases (12800: three
  // analyses instead of ten): a few seconds.
  const std::string ieej = std::string(SMLC_SOURCE_DIR) + "/scenarios/compare/ieej_compare.toml";
  Result r = run("compare '" + ieej +
                     "' --cases 1,2 --set duration_periods=8 --set controllers.smlc.KL=12800 "
                     "--no-timing --out z",
                 dir_);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("case 1: smlc compare ieej_compare"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("case 2: smlc compare ieej_compare"), std::string::npos) << r.out;
  const std::string over = slurp(dir_ / "z" / "compare_cases.txt");
  EXPECT_EQ(over.rfind("smlc compare ieej_compare: 2 cases (plant.case 1,2)", 0), 0u) << over;
  EXPECT_NE(r.out.find(over), std::string::npos) << "printed as written";
  const std::string csv = slurp(dir_ / "z" / "compare.csv");
  EXPECT_EQ(csv.rfind("case,controller,kind,status,", 0), 0u) << csv;
  // The baseline's residual in each case (column 7 of the CSV), and the table's min and max
  // of it (%.4g) over the two.
  std::vector<double> resid;
  for (const char* c : {"\n1,pid,baseline,ok,", "\n2,pid,baseline,ok,"}) {
    const std::size_t at = csv.find(c);
    ASSERT_NE(at, std::string::npos) << csv;
    std::stringstream line(csv.substr(at + 1, csv.find('\n', at + 1) - at - 1));
    std::string cell;
    for (int k = 0; k < 7; ++k) std::getline(line, cell, ',');
    resid.push_back(std::stod(cell));
  }
  EXPECT_NE(csv.find("\n2,rc,rc,ok,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n2,afc,afc,ok,"), std::string::npos) << csv;
  const auto g4 = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", v);
    return std::string(b);
  };
  std::stringstream rows(over);
  std::string line, min_line, max_line;
  while (std::getline(rows, line)) {
    if (line.rfind("pid ", 0) == 0) {
      std::getline(rows, min_line);
      std::getline(rows, max_line);
    }
  }
  std::stringstream mn(min_line), mx(max_line);
  std::string stat, lo, hi;
  mn >> stat >> lo;
  mx >> stat >> hi;
  EXPECT_EQ(lo, g4(std::min(resid[0], resid[1]))) << over;
  EXPECT_EQ(hi, g4(std::max(resid[0], resid[1]))) << over;
  EXPECT_EQ(slurp(dir_ / "z" / "compare.json").rfind("[\n", 0), 0u);
  // Refused, exit 2, nothing written: both flags; cases on a plant without cases.
  r = run("compare '" + ieej + "' --all-cases --cases 1 --out a", dir_);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "a"));
  r = run("compare '" + scenario_ + "' --cases 1 --out b", dir_);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "b"));
  r = run("compare '" + ieej + "' --cases 0-2 --out c", dir_);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("outside 1..30"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "c"));
}

}  // namespace
