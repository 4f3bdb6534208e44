// The peers from the command line (issue 14): `smlc run --save-state / --load-state` for an rc*
// or afc* controller, `smlc compare` (its files, its refusals with exit 2 and nothing written).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

struct Result {
  int code;
  std::string out;
};

Result run(const std::string& args, const fs::path& dir) {
  const std::string full =
      "cd '" + dir.string() + "' && '" + std::string(SMLC_CLI) + "' " + args + " 2>&1";
  FILE* p = ::popen(full.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int st = ::pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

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

}  // namespace
