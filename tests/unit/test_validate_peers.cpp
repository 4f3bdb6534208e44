// find_problems for the peers' blocks (control/validate_peers.hpp): every problem named with its
// key, and a configuration it accepts is one the kernel's init() accepts (and the reverse on
// the cases below).
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "smlc/control/validate_peers.hpp"

namespace smlc {
namespace {

std::vector<std::string> keys(const std::vector<Problem>& problems) {
  std::vector<std::string> k;
  for (const Problem& p : problems) k.push_back(p.key);
  std::sort(k.begin(), k.end());
  return k;
}

TEST(ValidatePeers, RepetitiveEveryProblemNamed) {
  RepetitiveConfig c;
  c.period_s = 0.01;
  c.kr = -1;
  c.q_half_order = 3;
  c.q_cutoff_hz = 9000;  // above the 5 kHz Nyquist frequency at dt = 1e-4
  c.lead_samples = -2;
  const auto p = find_problems(c, 1e-4, "controllers.rc");
  EXPECT_EQ(keys(p), (std::vector<std::string>{"controllers.rc.kr", "controllers.rc.lead_samples",
                                               "controllers.rc.q_cutoff_hz"}));
  EXPECT_NE(check_config(c, 1e-4), InitStatus::kOk);
}

TEST(ValidatePeers, RepetitivePeriodTooShortForTheReach) {
  RepetitiveConfig c;
  c.period_s = 4e-4;  // N = 4 < m + k + 1 = 6
  c.kr = 0.5;
  c.lead_samples = 3;
  c.q_half_order = 2;
  c.q_cutoff_hz = 100;
  const auto p = find_problems(c, 1e-4);
  ASSERT_EQ(keys(p), std::vector<std::string>{"period_s"});
  EXPECT_NE(p[0].message.find("m + k + 1 = 6"), std::string::npos) << p[0].to_string();
  EXPECT_EQ(check_config(c, 1e-4), InitStatus::kBadPeriod);
  c.period_s = 6e-4;  // N = 6: accepted by both
  EXPECT_TRUE(find_problems(c, 1e-4).empty());
  EXPECT_EQ(check_config(c, 1e-4), InitStatus::kOk);
}

TEST(ValidatePeers, AfcEveryProblemNamed) {
  AfcConfig c;
  c.period_s = 0.01;
  c.count = 3;
  c.harmonics[0] = {1, -1.0, 0.0};
  c.harmonics[1] = {1, 0.1, 0.0};                                        // repeats order 1
  c.harmonics[2] = {60, 0.1, std::numeric_limits<double>::quiet_NaN()};  // 6 kHz > 500 Hz
  const auto p = find_problems(c, 1e-3);
  EXPECT_EQ(keys(p), (std::vector<std::string>{"harmonics[0].mu", "harmonics[1].order",
                                               "harmonics[2].order", "harmonics[2].phase_rad"}));
  EXPECT_NE(check_config(c, 1e-3), InitStatus::kOk);
  c.harmonics[0].mu = 0.1;
  c.harmonics[1].order = 2;
  c.harmonics[2] = {4, 0.1, 1.0};
  EXPECT_TRUE(find_problems(c, 1e-3).empty());
  EXPECT_EQ(check_config(c, 1e-3), InitStatus::kOk);
  c.count = 0;
  EXPECT_EQ(keys(find_problems(c, 1e-3)), std::vector<std::string>{"harmonics"});
  EXPECT_EQ(keys(find_problems(c, 0.0)), (std::vector<std::string>{"harmonics", "sample_time_s"}));
}

}  // namespace
}  // namespace smlc
