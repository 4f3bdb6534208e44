// The IEEJ benchmark plant (smlc/plant/ieej.hpp) against an independent SciPy evaluation of
// IEEJ.md's formula (tests/benchmark/ieej_oracle.py), all 30 cases, and the exact-delay ZOH at
// Tu = Ts/2 against SciPy's expm-based one. Fails (does not skip) without python3-scipy.
#include <gtest/gtest.h>

#include <cmath>

#include "oracle/oracle_common.hpp"
#include "smlc/plant/builtin.hpp"
#include "smlc/plant/ieej.hpp"

namespace {

using oracle::json;
using namespace smlc;

const std::vector<double> kFreqs = {10,   90,   500,  1000,  2500,  3000, 4100,
                                    5000, 6970, 8200, 12300, 16400, 25000};
const std::vector<double> kFreqsD = {10, 120, 1000, 3000, 4100, 5000, 8000, 12000, 26000};
constexpr int kPulse = 400;

const json& answer() {
  static const json a = [] {
    json req;
    req["sample_time_s"] = ieej::kFastSampleTimeS;
    req["freqs_hz"] = kFreqs;
    req["freqs_d_hz"] = kFreqsD;
    req["pulse_samples"] = kPulse;
    for (int c = 1; c <= ieej::kCases; ++c) req["cases"].push_back(c);
    const auto dir = oracle::exchange_dir("ieej");
    std::ofstream(dir / "request.json") << req.dump();
    const std::string script = std::string(SMLC_SOURCE_DIR) + "/tests/benchmark/ieej_oracle.py";
    const auto [rc, log] =
        oracle::run("/usr/bin/python3 " + script + " " + (dir / "request.json").string() + " " +
                    (dir / "answer.json").string());
    json out;
    if (rc == 0) out = oracle::read_json(dir / "answer.json");
    std::filesystem::remove_all(dir);
    if (rc != 0) ADD_FAILURE() << "ieej_oracle.py failed (install python3-scipy): " << log;
    return out;
  }();
  return a;
}

TEST(IeejPlant, CaseNumbering) {
  const ieej::IeejModel m1 = ieej::ieej_case(1);
  EXPECT_EQ(m1.model, 1);
  EXPECT_DOUBLE_EQ(m1.loop_gain, 1.0);
  EXPECT_DOUBLE_EQ(m1.fn_hz[2], 8200.0);
  // Case 15 = model 5 (F3, G1) at +10 %: the 8.2 kHz mode at -15 % (6970 Hz).
  const ieej::IeejModel m15 = ieej::ieej_case(15);
  EXPECT_EQ(m15.model, 5);
  EXPECT_DOUBLE_EQ(m15.loop_gain, 1.1);
  EXPECT_NEAR(m15.fn_hz[2], 6970.0, 1e-9);
  // Case 30 = model 10 (F5, G2) at -10 %: the 3 and 5 kHz modes change sign.
  const ieej::IeejModel m30 = ieej::ieej_case(30);
  EXPECT_EQ(m30.model, 10);
  EXPECT_DOUBLE_EQ(m30.loop_gain, 0.9);
  EXPECT_DOUBLE_EQ(m30.g[5], -0.01);
  EXPECT_DOUBLE_EQ(m30.g[6], -0.03);
  EXPECT_NEAR(ieej::kForceGain, 3.745e9, 0.001e9);
  EXPECT_THROW((void)ieej::ieej_case(0), std::invalid_argument);
  EXPECT_THROW((void)ieej::ieej_case(31), std::invalid_argument);
}

// The formula and the 14-state model against SciPy's evaluation: the same sum of the same
// terms in another language, so only rounding separates them; near the lightly damped
// resonances (zeta 0.001) terms of 1e3 relative magnitude cancel: 1e-12 relative.
TEST(IeejPlant, FrequencyResponseMatchesScipyAllCases) {
  const json& a = answer();
  ASSERT_EQ(a["cases"].size(), 30u);
  Vector f(static_cast<Eigen::Index>(kFreqs.size()));
  for (std::size_t i = 0; i < kFreqs.size(); ++i) f(static_cast<Eigen::Index>(i)) = kFreqs[i];
  for (const json& c : a["cases"]) {
    const int n = c["case"].get<int>();
    const ieej::IeejModel m = ieej::ieej_case(n);
    const ComplexVector ss = frequency_response(ieej::ieej_delay_free(m), f);
    for (std::size_t i = 0; i < kFreqs.size(); ++i) {
      const std::complex<double> ref(c["re"][i].get<double>(), c["im"][i].get<double>());
      const std::complex<double> formula = ieej::ieej_response(m, kFreqs[i]);
      const std::complex<double> delay =
          std::exp(std::complex<double>(0, -2 * M_PI * kFreqs[i] * m.delay_s));
      const std::complex<double> model = ss(static_cast<Eigen::Index>(i)) * delay;
      EXPECT_LE(std::abs(formula - ref), 1e-12 * std::abs(ref)) << "case " << n << " " << kFreqs[i];
      EXPECT_LE(std::abs(model - ref), 1e-10 * std::abs(ref)) << "case " << n << " " << kFreqs[i];
    }
  }
}

// The discretisation at Tu with the exact 10 us delay against SciPy's expm ZOH: unit-pulse
// response (400 samples, 7.6 ms) and frequency response. Both are matrix exponentials of the
// same 15x15 augmented matrix by scaling and squaring (Pade 13): they agree to ~1e-13 of the
// response's peak; 1e-9 of the peak leaves margin for the lightly damped modes' accumulation.
TEST(IeejPlant, ExactDelayDiscretisationMatchesScipyExpm) {
  const json& a = answer();
  ASSERT_EQ(a["cases"].size(), 30u);
  Vector fd(static_cast<Eigen::Index>(kFreqsD.size()));
  for (std::size_t i = 0; i < kFreqsD.size(); ++i) fd(static_cast<Eigen::Index>(i)) = kFreqsD[i];
  for (const json& c : a["cases"]) {
    const int n = c["case"].get<int>();
    const StateSpace d = ieej::ieej_discrete(ieej::ieej_case(n));
    ASSERT_EQ(d.nstates(), 15);  // 14 modal states + u[k-1] (Td < Tu)
    const TimeResponse r = impulse_response(d, kPulse);
    double peak = 0;
    for (int k = 0; k < kPulse; ++k) peak = std::max(peak, std::abs(c["pulse"][k].get<double>()));
    double worst = 0;
    for (int k = 0; k < kPulse; ++k) {
      worst = std::max(worst, std::abs(r.outputs(0, k) - c["pulse"][k].get<double>()));
    }
    EXPECT_LE(worst, 1e-9 * peak) << "case " << n;
    const ComplexVector h = frequency_response(d, fd);
    for (std::size_t i = 0; i < kFreqsD.size(); ++i) {
      const std::complex<double> ref(c["fd_re"][i].get<double>(), c["fd_im"][i].get<double>());
      EXPECT_LE(std::abs(h(static_cast<Eigen::Index>(i)) - ref), 1e-9 * std::abs(ref))
          << "case " << n << " " << kFreqsD[i];
    }
  }
}

TEST(IeejPlant, BuiltinRegistry) {
  EXPECT_TRUE(is_builtin_plant("ieej_v1"));
  PlantOptions o;
  o.ieej_case = 15;
  o.delay = DelayModel::kExact;
  const StateSpace d = builtin_plant_discrete("ieej_v1", 1.0 / ieej::kFastSampleTimeS, o);
  EXPECT_EQ(d.nstates(), 15);
  o.delay = DelayModel::kPade;
  EXPECT_EQ(builtin_plant_continuous("ieej_v1", o).nstates(), 17);
  o.delay = DelayModel::kExact;
  EXPECT_THROW((void)builtin_plant_continuous("ieej_v1", o), std::invalid_argument);
  o.ieej_case = 31;
  EXPECT_THROW((void)builtin_plant_discrete("ieej_v1", 1e4, o), std::invalid_argument);
  const std::string text = builtin_plant_description("ieej_v1", PlantOptions{}, 0);
  EXPECT_NE(text.find("case 1"), std::string::npos);
}

}  // namespace
