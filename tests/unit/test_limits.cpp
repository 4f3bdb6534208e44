// The pre-scan of scenario text (scenario/limits.hpp): no scenario of the repository, nor any
// TOML construct a scenario uses (quoted keys with dots, strings with brackets, multi-line
// arrays with comments, inline tables, arrays of tables), is refused; nesting, key length and
// counts beyond the limits are, with the line and column of where they start.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "scenario_files.hpp"
#include "smlc/scenario/limits.hpp"
#include "smlc/scenario/scenario.hpp"

namespace {

using smlc::scenario::check_text_limits;
using smlc::scenario::kMaxKeyPathBytes;
using smlc::scenario::kMaxNesting;

std::string read(const std::string& rel) {
  std::ifstream in(std::filesystem::path(SMLC_SOURCE_DIR) / rel);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string dotted(int n) {
  std::string k = "a";
  for (int i = 1; i < n; ++i) k += ".a";
  return k;
}

TEST(TextLimits, EveryScenarioOfTheRepositoryPasses) {
  const auto files = smlc_test::scenario_files();
  ASSERT_FALSE(files.empty());
  for (const std::string& f : files) {
    const auto p = check_text_limits(read(f), false);
    EXPECT_FALSE(p.has_value()) << f << ":" << (p ? p->line : 0) << ": " << (p ? p->message : "");
  }
}

TEST(TextLimits, TomlConstructsOfScenariosPass) {
  const std::string text =
      "name = \"a.b.c [x] {y}\"  # a comment with . [ {\n"
      "\"quoted.key.with.dots\" = 1\n"
      "'literal.key' = 'lit [ { .'\n"
      "s = \"\"\"multi\nline . [ { \\\"\"\" still\"\"\"\n"
      "t = '''multi\nline ''' \n"
      "[plant]\nA = [\n  [1.5, 2.5], # row . [\n  [3.0, 4.0],\n]\n"
      "inline = { a = 1, b.c = 2, d = {}, e = [1, 2, {f = 3}] }\n"
      "[[runs]]\nname = \"r1\"\nset = [\"disturbance.f0_hz=5\", \"controllers.smlc.N=10\"]\n"
      "[controllers.smlc]\nK = 1e-5\n";
  const auto p = check_text_limits(text, false);
  EXPECT_FALSE(p.has_value()) << (p ? p->message : "");
}

TEST(TextLimits, DeepDottedHeaderRefusedWithItsLine) {
  // A header of 31 parts and its key: 32 levels.
  const std::string ok = "x = 1\n[" + dotted(kMaxNesting - 1) + "]\ny = 1\n";
  EXPECT_FALSE(check_text_limits(ok, false).has_value());
  const std::string deep = "x = 1\n[" + dotted(kMaxNesting + 1) + "]\ny = 1\n";
  const auto p = check_text_limits(deep, false);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->line, 2);
  EXPECT_EQ(p->column, 1);
  EXPECT_NE(p->message.find("limit is " + std::to_string(kMaxNesting)), std::string::npos)
      << p->message;
}

TEST(TextLimits, DepthCountsHeaderKeyAndBrackets) {
  // [a.b] (2) + key c.d (2) + 29 arrays = 33 > 32; 28 arrays = 32 passes.
  const auto text = [](int arrays) {
    std::string t = "[a.b]\nc.d = ";
    t.append(static_cast<std::size_t>(arrays), '[').append(static_cast<std::size_t>(arrays), ']');
    return t + "\n";
  };
  EXPECT_FALSE(check_text_limits(text(kMaxNesting - 4), false).has_value());
  EXPECT_TRUE(check_text_limits(text(kMaxNesting - 3), false).has_value());
  // An array of tables counts one level for the array.
  EXPECT_FALSE(check_text_limits("[[" + dotted(kMaxNesting - 1) + "]]\n", false).has_value());
  EXPECT_TRUE(check_text_limits("[[" + dotted(kMaxNesting) + "]]\n", false).has_value());
  // Inline tables nest their keys.
  std::string inl = "x = ";
  for (int i = 0; i < kMaxNesting; ++i) inl += "{ a = ";
  inl += "1" + std::string(kMaxNesting, '}') + "\n";
  EXPECT_TRUE(check_text_limits(inl, false).has_value());
}

TEST(TextLimits, LongKeyPathRefused) {
  const std::string k(kMaxKeyPathBytes + 1, 'k');
  EXPECT_TRUE(check_text_limits(k + " = 1\n", false).has_value());
  EXPECT_TRUE(check_text_limits("[" + k + "]\n", false).has_value());
  EXPECT_FALSE(check_text_limits(std::string(kMaxKeyPathBytes, 'k') + " = 1\n", false).has_value());
}

TEST(TextLimits, JsonNestingRefused) {
  const int n = kMaxNesting + 1;
  EXPECT_TRUE(check_text_limits(std::string(n, '[') + std::string(n, ']'), true).has_value());
  EXPECT_FALSE(check_text_limits("{\"a\": {\"b\": [1, 2, \"]]]]\"]}}", true).has_value());
}

TEST(TextLimits, TooManyKeysAndTooLargeText) {
  std::string many;
  for (std::int64_t i = 0; i <= smlc::scenario::kMaxKeys; ++i)
    many += "k" + std::to_string(i) + "=1\n";
  EXPECT_TRUE(check_text_limits(many, false).has_value());
  const std::string big(smlc::scenario::kMaxTextBytes + 1, ' ');
  const auto p = check_text_limits(big, false);
  ASSERT_TRUE(p.has_value());
  EXPECT_NE(p->message.find(std::to_string(smlc::scenario::kMaxTextBytes)), std::string::npos);
}

TEST(TextLimits, LoaderRefusesBeforeParsing) {
  std::string text = "[";
  text.append(dotted(24000)).append("]\n");
  const auto r = smlc::scenario::load_scenario_text(text, "deep.toml", ".", {}, false);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.problems_text().find("deep.toml:1:1: not read: nested more than"), std::string::npos)
      << r.problems_text();
}

}  // namespace
