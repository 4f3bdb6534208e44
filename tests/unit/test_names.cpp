// Issue 17, items 2 and 11: the one naming rule (io::name_rule_problem) of the scenario `name`,
// controller names and [[runs]] names, checked at load time with the key, the value (escaped)
// and the rule; controller names whose .mat variables collide are refused; io::path_in is the
// last guard that an output name stays inside its folder.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "smlc/io/files.hpp"
#include "smlc/scenario/scenario.hpp"

namespace fs = std::filesystem;
namespace sc = smlc::scenario;
namespace io = smlc::io;

namespace {

const char* kControllers =
    "[controllers.pd]\nK = 3.383e-5\nLambda = 1466\n"
    "[controllers.smlc]\nK = 3.383e-5\nLambda = 1466\nKL = 0.1\nN = 25\nsp_over_h = 1.5\n";

std::string problems(const std::string& text, bool is_json = false) {
  sc::LoadOptions o;
  o.check_closed_loop = false;
  const sc::LoadResult r =
      sc::load_scenario_text(text, is_json ? "n.json" : "n.toml", "/nonexistent", o, is_json);
  EXPECT_FALSE(r.ok()) << text;
  return r.problems_text();
}

void expect_has(const std::string& all, const std::string& part) {
  EXPECT_NE(all.find(part), std::string::npos) << "expected: " << part << "\nin:\n" << all;
}

}  // namespace

TEST(NameRule, AcceptsPlainNamesOnly) {
  for (const char* ok : {"fig5", "vcm_60hz_pd_vs_smlc", "f0_1hz", "a", "9", "pd-a", "Smlc_2"}) {
    EXPECT_EQ(io::name_rule_problem(ok), "") << ok;
  }
  const std::string nul("a\0b", 3);
  for (const std::string& bad :
       {std::string(""), std::string("../../evil"), std::string("/tmp/x"), std::string("a/b"),
        std::string("a\\b"), std::string("."), std::string(".."), std::string(".hidden"),
        std::string("a.b"), std::string("a b"), std::string("-x"), std::string("_x"),
        std::string("a,b"), std::string("a\"b"), std::string("a\nb"), nul,
        std::string("caf\xc3\xa9"), std::string(49, 'a')}) {
    EXPECT_NE(io::name_rule_problem(bad), "") << bad;
  }
  EXPECT_EQ(io::name_rule_problem(std::string(48, 'a')), "");
}

TEST(NameRule, PathInRefusesWhatWouldLeaveTheFolder) {
  EXPECT_EQ(io::path_in("out", "fig5", ".mat"), fs::path("out") / "fig5.mat");
  for (const char* bad : {"../evil", "/etc/passwd", "a/b", "", ".."}) {
    EXPECT_THROW((void)io::path_in("out", bad, ".mat"), std::invalid_argument) << bad;
  }
  try {
    (void)io::path_in("out", std::string("a\nb"), ".mat");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    // The control character is shown escaped, never raw.
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("a\\x0ab"), std::string::npos) << e.what();
  }
}

TEST(NameRule, DefaultsFromFileNamesFollowTheRule) {
  EXPECT_EQ(io::to_rule_name("fig5"), "fig5");
  EXPECT_EQ(io::to_rule_name("my scenario.v2"), "my_scenario_v2");
  EXPECT_EQ(io::to_rule_name(""), "scenario");
  EXPECT_EQ(io::to_rule_name(".x"), "s_x");
  for (const char* stem : {"my scenario.v2", "", ".x", "-rf", "\xc3\xa9t\xc3\xa9"}) {
    EXPECT_EQ(io::name_rule_problem(io::to_rule_name(stem)), "") << stem;
  }
  EXPECT_EQ(io::to_rule_name(std::string(60, 'b')).size(), io::kMaxNameLength);
  // A scenario without `name` in a file with a space in its name loads, named by the rule.
  const fs::path dir =
      fs::temp_directory_path() / ("smlc_names_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "two words.toml";
  std::ofstream(file) << "duration_periods = 3\n" << kControllers;
  sc::LoadOptions o;
  o.check_closed_loop = false;
  const sc::LoadResult r = sc::load_scenario(file, o);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  EXPECT_EQ(r.scenario->name, "two_words");
  fs::remove_all(dir);
}

TEST(NameRule, ScenarioNameIsCheckedAtLoadTime) {
  for (const char* name : {"../../evil", "/tmp/smlc_evil", "a/b", "", ".hidden", "a b"}) {
    const std::string all =
        problems(std::string("name = \"") + name + "\"\nduration_periods = 3\n" + kControllers);
    expect_has(all, std::string("n.toml:1:1: name = \"") + name + "\": must be 1 to 48");
  }
  // A NUL (JSON can carry one) and a newline: shown escaped.
  std::string all = problems(
      R"({"name": "a\u0000b", "duration_periods": 3, "controllers": {"pd": {"K": 3.383e-5, "Lambda": 1466}}})",
      true);
  expect_has(all, "name = \"a\\u0000b\": must be 1 to 48");
  all = problems("name = \"a\\nb\"\nduration_periods = 3\n" + std::string(kControllers));
  expect_has(all, "name = \"a\\nb\": must be 1 to 48");
}

TEST(NameRule, ControllerNamesAreCheckedAtLoadTime) {
  for (const char* name : {"pd,a", "pd\\\"x", "pd\\nx", "pd x", "pd.x", "smlc/../x"}) {
    const std::string all = problems(std::string("duration_periods = 3\n[controllers.\"") + name +
                                     "\"]\nK = 3.383e-5\nLambda = 1466\n");
    expect_has(all, ": controller names must be 1 to 48 characters");
  }
  const std::string all =
      problems("duration_periods = 3\n[controllers.\"pd\\nx\"]\nK = 3.383e-5\nLambda = 1466\n");
  expect_has(all, "controllers.pd\\nx = \"pd\\nx\": controller names must be");
  EXPECT_EQ(all.find("pd\nx"), std::string::npos) << all;  // never raw
}

TEST(NameRule, ControllerNamesWhoseMatVariablesCollideAreRefused) {
  const std::string all = problems(
      "duration_periods = 3\n[controllers.pd-a]\nK = 3.383e-5\nLambda = 1466\n"
      "[controllers.pd_a]\nK = 3.383e-5\nLambda = 1466\n");
  expect_has(all, "collides with controllers.pd-a: both become the .mat variables *_pd_a_*");
  // pd-a alone is fine: - is allowed where it cannot collide.
  sc::LoadOptions o;
  o.check_closed_loop = false;
  const sc::LoadResult r = sc::load_scenario_text(
      "duration_periods = 3\n[controllers.pd-a]\nK = 3.383e-5\nLambda = 1466\n", "n.toml",
      "/nonexistent", o, false);
  EXPECT_TRUE(r.ok()) << r.problems_text();
}

TEST(NameRule, RunNamesAreCheckedAtLoadTime) {
  const std::string base = std::string("duration_periods = 3\n") + kControllers;
  for (const char* name : {"../x", "/abs", "", ".", "..", "a b", "a\\tb"}) {
    const std::string all = problems(base + "[[runs]]\nname = \"" + name + "\"\n");
    expect_has(all, "runs[1].name = \"");
    expect_has(all, "must be 1 to 48 characters");
  }
  // Two names one folder on a case-insensitive file system.
  const std::string all = problems(base + "[[runs]]\nname = \"A\"\n[[runs]]\nname = \"a\"\n");
  expect_has(all, "runs[2].name = \"a\": duplicate run name, letter case aside");
}
