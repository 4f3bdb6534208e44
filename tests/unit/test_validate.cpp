// Library-side validation of the controller configurations: every rule, with its message.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "smlc/control/validate.hpp"

namespace {

using smlc::Problem;
using smlc::SmlcConfig;

SmlcConfig good() {
  SmlcConfig c;
  c.K = 2.3e-5;
  c.Lambda = 2500;
  c.KL = 0.08;
  c.N = 25;
  c.period_s = 1.0 / 60.0;
  c.sp_s = 1e-3;
  return c;
}
constexpr double kDt = 1e-5;
const std::string kP = "controllers.smlc";

std::vector<std::string> lines(const std::vector<Problem>& ps) {
  std::vector<std::string> out;
  for (const Problem& p : ps) out.push_back(p.to_string());
  return out;
}

// Exactly one problem, and it reads `expected`.
void expect_one(const SmlcConfig& c, const std::string& expected, double dt = kDt) {
  const auto ps = smlc::find_problems(c, dt, kP);
  ASSERT_EQ(ps.size(), 1u) << smlc::join_problems(ps);
  EXPECT_EQ(ps[0].to_string(), expected);
}

TEST(ValidateSmlc, GoodConfigurationHasNoProblem) {
  EXPECT_TRUE(smlc::find_problems(good(), kDt, kP).empty());
}

TEST(ValidateSmlc, Gains) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  SmlcConfig c = good();
  c.K = -2.5e-5;
  expect_one(c,
             "controllers.smlc.K = -2.5000000000000001e-05: must be a finite number >= 0 "
             "A/(um/s) (K of Eq. (10), the feedback gain on s)");
  c = good();
  c.Lambda = nan;
  expect_one(c,
             "controllers.smlc.Lambda = nan: must be a finite number >= 0 1/s (Lambda of "
             "Eq. (8))");
  c = good();
  c.Gamma = -inf;
  expect_one(c,
             "controllers.smlc.Gamma = -inf: must be a finite number >= 0 1/s^2 (Gamma of "
             "Eq. (8))");
  c = good();
  c.Q = inf;
  expect_one(c,
             "controllers.smlc.Q = inf: must be a finite number >= 0 A (Q of Eq. (10), the "
             "switching gain)");
  c = good();
  c.KL = -0.1;
  expect_one(c,
             "controllers.smlc.KL = -0.10000000000000001: must be a finite number >= 0 A/um "
             "(K_L of Eq. (13), the learning gain)");
}

TEST(ValidateSmlc, PeriodAndBasis) {
  SmlcConfig c = good();
  c.period_s = 0;
  c.sp_s = 0;
  expect_one(c,
             "controllers.smlc.period_s = 0: must be a finite number > 0 s (T, the learning "
             "period of Eq. (14))");
  c.period_s = -0.1;
  EXPECT_EQ(smlc::find_problems(c, kDt, kP).at(0).value, "-0.10000000000000001");
  c = good();
  c.N = 1;
  expect_one(c,
             "controllers.smlc.N = 1: must be >= 2: the number of independent shape "
             "functions on the periodic axis (Eq. 14)");
  c = good();
  c.N = 4000;
  expect_one(c,
             "controllers.smlc.N = 4000: must be <= T/dt = 1666.6666666666665 so that the "
             "support d = 2T/N = 8.3333333333333337e-06 s of each shape function spans at "
             "least two samples of dt = 1.0000000000000001e-05 s (Eq. 14; the paper's "
             "Section 4) (set allow_undersampled_basis = true to run it anyway)");
}

TEST(ValidateSmlc, UndersampledBasisIsAWarningWhenAllowed) {
  SmlcConfig c = good();
  c.N = 4000;
  c.sp_s = 0;
  c.allow_undersampled_basis = true;
  const auto ps = smlc::find_problems(c, kDt, kP);
  ASSERT_EQ(ps.size(), 1u);
  EXPECT_EQ(ps[0].severity, Problem::Severity::kWarning);
  EXPECT_EQ(ps[0].to_string(),
            "warning: controllers.smlc.N = 4000: must be <= T/dt = 1666.6666666666665 so that "
            "the support d = 2T/N = 8.3333333333333337e-06 s of each shape function spans at "
            "least two samples of dt = 1.0000000000000001e-05 s (Eq. 14; the paper's Section 4); "
            "allowed by allow_undersampled_basis = true, for demonstration only");
  std::vector<Problem> warnings;
  const auto ctl = smlc::make_smlc(c, kDt, kP, &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].key, "controllers.smlc.N");
  EXPECT_EQ(ctl.config().N, 4000);
}

TEST(ValidateSmlc, ExactlyOneSamplePerKnotIsAllowed) {
  SmlcConfig c = good();
  c.period_s = 0.02;
  c.N = 2000;  // h = dt exactly: d = 2 dt, the paper's limit
  c.sp_s = 0;
  EXPECT_TRUE(smlc::find_problems(c, kDt, kP).empty());
}

TEST(ValidateSmlc, Span) {
  SmlcConfig c = good();
  c.sp_s = -1e-4;
  expect_one(c,
             "controllers.smlc.sp_s = -0.0001: must be a finite number >= 0 s (the kernel "
             "span sp of Fig. 4; 0 = Dirac kernel)");
  c.sp_s = std::nan("");
  expect_one(c,
             "controllers.smlc.sp_s = nan: must be a finite number >= 0 s (the kernel span sp "
             "of Fig. 4; 0 = Dirac kernel)");
  c.sp_s = 0.02;
  expect_one(c,
             "controllers.smlc.sp_s = 0.02: must be <= T = 0.016666666666666666 s (the kernel "
             "window of Fig. 4 spans at most one period)");
  c.sp_s = c.period_s;  // sp = T is allowed
  EXPECT_TRUE(smlc::find_problems(c, kDt, kP).empty());
  c.sp_s = 0;
  c.kernel_normalization = smlc::KernelNormalization::kPeakOne;
  expect_one(c,
             "controllers.smlc.kernel_normalization = peak_one: needs sp_s > 0 s: a peak-one "
             "kernel of span 0 has zero area, so every z_i would vanish and nothing would be "
             "learned; use unit_area with the Dirac kernel");
}

TEST(ValidateSmlc, Options) {
  SmlcConfig c = good();
  c.lead_samples = -3;
  expect_one(c,
             "controllers.smlc.lead_samples = -3: must be >= 0 samples (the phase lead of the "
             "update; 0 = the paper's law)");
  c = good();
  c.boundary_layer = -1;
  expect_one(c,
             "controllers.smlc.boundary_layer = -1: must be a finite number >= 0 um/s (phi of "
             "sat(s/phi); 0 = sgn(s), the paper's law)");
  c = good();
  c.leakage_per_s = -0.5;
  expect_one(c,
             "controllers.smlc.leakage_per_s = -0.5: must be a finite number >= 0 1/s (the "
             "mean decay rate sigma of the coefficients; 0 = no leakage)");
  c.leakage_per_s = 4000;
  expect_one(c,
             "controllers.smlc.leakage_per_s = 4000: must be < 1/(N dt) = 4000 "
             "1/s so that a coefficient's per-sample decay factor 1 - sigma N dt z_i/scale "
             "stays in (0, 1)");
  c = good();
  c.u_limit_a = std::numeric_limits<double>::infinity();
  expect_one(c,
             "controllers.smlc.u_limit_a = inf: must be a finite number >= 0 A (the actuator "
             "limit |u| <= u_limit_a; 0 = none)");
  c = good();
  c.max_table_entries = -1;
  expect_one(c,
             "controllers.smlc.max_table_entries = -1: must be >= 0 entries (the cap of the z "
             "table; 0 = always closed form)");
}

TEST(ValidateSmlc, SampleTime) {
  expect_one(good(),
             "sample_time_s = 0: must be a finite number > 0 s (the controller's sample "
             "time dt = 1/fs)",
             0.0);
  expect_one(good(),
             "sample_time_s = nan: must be a finite number > 0 s (the controller's "
             "sample time dt = 1/fs)",
             std::nan(""));
}

TEST(ValidateSmlc, EveryProblemAtOnceAndNothingConstructed) {
  SmlcConfig c = good();
  c.K = -1;
  c.N = 1;
  c.sp_s = -1;
  c.lead_samples = -1;
  const auto ps = smlc::find_problems(c, -1.0, kP);
  ASSERT_EQ(ps.size(), 5u) << smlc::join_problems(ps);
  EXPECT_EQ(ps[0].key, "controllers.smlc.K");
  EXPECT_EQ(ps[1].key, "controllers.smlc.N");
  EXPECT_EQ(ps[2].key, "controllers.smlc.sp_s");
  EXPECT_EQ(ps[3].key, "controllers.smlc.lead_samples");
  EXPECT_EQ(ps[4].key, "sample_time_s");
  try {
    (void)smlc::make_smlc(c, -1.0, kP);
    FAIL() << "make_smlc accepted an invalid configuration";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "invalid SMLC configuration (5 problems):\n" + smlc::join_problems(ps));
  }
}

TEST(ValidateSmlc, NoPrefixGivesBareKeys) {
  SmlcConfig c = good();
  c.Q = -1;
  const auto ps = smlc::find_problems(c, kDt);
  ASSERT_EQ(ps.size(), 1u);
  EXPECT_EQ(ps[0].key, "Q");
  EXPECT_EQ(ps[0].value, "-1");
}

TEST(ValidateSmlc, MakeSmlcBuildsAWorkingController) {
  auto c = smlc::make_smlc<double, 2>(good(), kDt, kP);
  std::array<double, 2> u{};
  EXPECT_EQ(c.step({0.1, -0.1}, u), smlc::StepStatus::kOk);
  EXPECT_LT(u[0], 0);
  EXPECT_GT(u[1], 0);
}

TEST(ValidatePid, Rules) {
  smlc::PidConfig c{1e-5, 2000, 0, 0};
  EXPECT_TRUE(smlc::find_problems(c, kDt, "controllers.pd").empty());
  c.K = std::nan("");
  c.Lambda = -1;
  c.Gamma = -2;
  c.u_limit_a = -3;
  const auto ps = smlc::find_problems(c, 0.0, "controllers.pd");
  EXPECT_EQ(lines(ps),
            (std::vector<std::string>{
                "controllers.pd.K = nan: must be a finite number >= 0 A/(um/s) (K = K_D of the "
                "equivalent PD, Section 3)",
                "controllers.pd.Lambda = -1: must be a finite number >= 0 1/s (Lambda = K_P/K_D)",
                "controllers.pd.Gamma = -2: must be a finite number >= 0 1/s^2 (Gamma = "
                "K_I/K_D; 0 = the PD)",
                "controllers.pd.u_limit_a = -3: must be a finite number >= 0 A (the actuator "
                "limit |u| <= u_limit_a; 0 = none)",
                "sample_time_s = 0: must be a finite number > 0 s (the controller's sample time "
                "dt = 1/fs)"}));
  try {
    (void)smlc::make_pid(c, 0.0, "controllers.pd");
    FAIL() << "make_pid accepted an invalid configuration";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "invalid PID configuration (5 problems):\n" + smlc::join_problems(ps));
  }
  auto pid = smlc::make_pid(smlc::PidConfig{1e-5, 2000, 0, 0}, kDt);
  EXPECT_LT(pid.step(1.0).u, 0);
}

TEST(Problem, Helpers) {
  EXPECT_EQ(smlc::format_value(0.1), "0.10000000000000001");
  EXPECT_EQ(smlc::format_value(-std::numeric_limits<double>::infinity()), "-inf");
  std::vector<Problem> ps = {{"a", "1", "m", Problem::Severity::kWarning},
                             {"b", "2", "n", Problem::Severity::kError}};
  EXPECT_TRUE(smlc::has_errors(ps));
  EXPECT_EQ(smlc::errors_of(ps).size(), 1u);
  EXPECT_EQ(smlc::warnings_of(ps).at(0).key, "a");
  EXPECT_EQ(smlc::join_problems(ps), "warning: a = 1: m\nb = 2: n");
  EXPECT_FALSE(smlc::has_errors(smlc::warnings_of(ps)));
}

}  // namespace
