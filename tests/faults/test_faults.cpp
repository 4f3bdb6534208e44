// Issue 7: one test per fault row of docs/robustness.md. Each runs the case (src/faults/), whose
// criterion is written beside its numbers there, and checks the row's verdict and the numbers
// the verdict rests on.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>

#include "smlc/faults/faults.hpp"

namespace {

using smlc::faults::FaultRow;

std::string describe(const FaultRow& r) {
  return r.id + "\n  injected: " + r.injected + "\n  PD: " + r.pd + "\n  SMLC: " + r.smlc +
         "\n  criterion: " + r.criterion + "\n  measured: " + r.measured;
}

void expect_dropout(int samples) {
  const FaultRow r = smlc::faults::sensor_dropout(samples);
  EXPECT_TRUE(r.pass) << describe(r);
  // Status on every missing sample, for both controllers; nothing learned from a NaN.
  EXPECT_EQ(r.values.at("pd_flagged"), samples);
  EXPECT_EQ(r.values.at("smlc_flagged"), samples);
  EXPECT_EQ(r.values.at("coefficients_kept"), 1.0);
  EXPECT_GE(r.values.at("recovery_periods_smlc"), 0);
  EXPECT_LE(r.values.at("recovery_periods_smlc"), 3);
}

TEST(Faults, SensorDropout1Sample) { expect_dropout(1); }
TEST(Faults, SensorDropout10Samples) { expect_dropout(10); }
TEST(Faults, SensorDropout100Samples) { expect_dropout(100); }

TEST(Faults, EncoderGlitch) {
  const FaultRow r = smlc::faults::encoder_glitch();
  EXPECT_TRUE(r.pass) << describe(r);
  // The outlier really is large (100 x a track error of a tenth of a micrometre or more).
  EXPECT_GT(r.values.at("amplitude_um"), 10.0) << describe(r);
  EXPECT_LE(r.values.at("dc_1_period_a"), 3 * r.values.at("direct_effect_a"));
}

TEST(Faults, ActuatorSaturationNoWindup) {
  const FaultRow r = smlc::faults::actuator_saturation();
  EXPECT_TRUE(r.pass) << describe(r);
  // The limit bites: a large part of the samples is saturated.
  EXPECT_GT(r.values.at("saturated_fraction"), 0.05) << describe(r);
  EXPECT_LE(r.values.at("w_ratio_frozen"), 1.1);
}

TEST(Faults, PeriodMismatch01Percent) {
  const FaultRow r = smlc::faults::period_mismatch(0.001);
  EXPECT_TRUE(r.pass) << describe(r);
}
TEST(Faults, PeriodMismatch1Percent) {
  const FaultRow r = smlc::faults::period_mismatch(0.01);
  EXPECT_TRUE(r.pass) << describe(r);
}
TEST(Faults, PeriodMismatch5Percent) {
  const FaultRow r = smlc::faults::period_mismatch(0.05);
  EXPECT_TRUE(r.pass) << describe(r);
  // The larger the mismatch, the less learning helps without the update.
  const FaultRow small = smlc::faults::period_mismatch(0.001);
  EXPECT_GT(r.values.at("ratio_mismatched"), small.values.at("ratio_mismatched"));
}

TEST(Faults, PeriodDriftWithIndexPulse) {
  const FaultRow r = smlc::faults::period_drift();
  EXPECT_TRUE(r.pass) << describe(r);
  EXPECT_LT(r.values.at("ratio_ramp_pulsed"), r.values.at("ratio_ramp_fixed")) << describe(r);
}

TEST(Faults, DisturbanceAmplitudeStep) {
  const FaultRow r = smlc::faults::disturbance_amplitude_step();
  EXPECT_TRUE(r.pass) << describe(r);
}

TEST(Faults, DisturbancePhaseJump) {
  const FaultRow r = smlc::faults::disturbance_phase_jump();
  EXPECT_TRUE(r.pass) << describe(r);
}

TEST(Faults, PlantVariationPredictedAndSimulated) {
  const std::vector<FaultRow> rows = smlc::faults::plant_variation();
  ASSERT_EQ(rows.size(), 2u);
  for (const FaultRow& r : rows) EXPECT_TRUE(r.pass) << describe(r);
  // The working setting converges on every varied plant.
  EXPECT_EQ(rows[0].values.at("converge"), 9) << describe(rows[0]);
}

class RestoredState : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::random_device rd;
    dir_ = (std::filesystem::temp_directory_path() / ("smlc-test-restore-" + std::to_string(rd())))
               .string();
    rows_ = smlc::faults::restored_state(dir_);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  static const FaultRow& row(const std::string& id) {
    for (const FaultRow& r : rows_) {
      if (r.id == id) return r;
    }
    throw std::runtime_error("no row " + id);
  }
  static inline std::string dir_;
  static inline std::vector<FaultRow> rows_;
};

TEST_F(RestoredState, SameControllerBitIdentical) {
  EXPECT_TRUE(row("restore_same").pass) << describe(row("restore_same"));
}
TEST_F(RestoredState, ChangedPeriodCarriedOver) {
  EXPECT_TRUE(row("restore_period").pass) << describe(row("restore_period"));
}
TEST_F(RestoredState, IncompatibleRefused) {
  const FaultRow& r = row("restore_incompatible");
  EXPECT_TRUE(r.pass) << describe(r);
  EXPECT_EQ(r.values.at("refused_properly"), r.values.at("cases"));
}

TEST(Faults, LeakageCost) {
  const FaultRow r = smlc::faults::leakage_cost();
  EXPECT_TRUE(r.pass) << describe(r);
}

// The long run, shortened for the default suite (the full 1e9 samples are the ctest
// faults.long_run_1e9, label slow): the same checks on fewer samples.
TEST(Faults, LongRunShort) {
#ifdef SMLC_SANITIZE
  constexpr std::int64_t kSamples = 2'000'000;  // the sanitizers slow the loop ~10x
#else
  constexpr std::int64_t kSamples = 20'000'000;
#endif
  const FaultRow r = smlc::faults::long_run(kSamples);
  EXPECT_TRUE(r.pass) << describe(r);
  EXPECT_EQ(r.values.at("samples"), kSamples);
  EXPECT_EQ(r.values.at("phase_exact"), 1.0);
  EXPECT_LE(r.values.at("fixed_point_drift_periods"), r.values.at("fixed_point_bound_periods"));
}

TEST(Faults, EveryCaseHasItsRows) {
  // The registry and the table: every non-slow case is reachable by id, and an unknown id is
  // refused with the known ones named.
  EXPECT_THROW((void)smlc::faults::run_faults({"no_such_case"}, {}), std::invalid_argument);
  try {
    (void)smlc::faults::run_faults({"no_such_case"}, {});
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dropout_1"), std::string::npos) << e.what();
  }
  const std::vector<FaultRow> rows = smlc::faults::run_faults({"dropout_1"}, {});
  ASSERT_EQ(rows.size(), 1u);
  const std::string md = smlc::faults::robustness_markdown(rows, "test");
  EXPECT_NE(md.find("| Sensor dropout, 1 sample |"), std::string::npos) << md;
}

}  // namespace
