// Learned-state files of the peers (io/peer_state.hpp, issue 14): the repetitive controller's
// memory and the AFC's coefficients and clock saved, restored and continued give the bits of an
// uninterrupted run; a corrupted file, another configuration or plant are refused, named.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "smlc/io/peer_state.hpp"

namespace {

double error_at(std::int64_t k) {
  const double t = static_cast<double>(k) * 1e-3;
  return std::sin(2 * M_PI * 10 * t) + 0.3 * std::cos(2 * M_PI * 30 * t + 0.4) + 0.01;
}

smlc::RepetitiveConfig rc_config() {
  smlc::RepetitiveConfig c;
  c.period_s = 0.1;  // N = 100 at 1 kHz
  c.kr = 0.3;
  c.lead_samples = 2;
  c.q_half_order = 4;
  c.q_cutoff_hz = 200;
  return c;
}

smlc::AfcConfig afc_config() {
  smlc::AfcConfig c;
  c.period_s = 0.1;
  c.count = 3;
  c.harmonics[0] = {0, 0.01, 0.0};
  c.harmonics[1] = {1, 0.02, 0.5};
  c.harmonics[2] = {3, 0.015, -1.0};
  return c;
}

template <class Ctl, class Config>
void expect_same_bits_after_restore(const Config& cfg) {
  const double dt = 1e-3;
  const std::int64_t cut = 357, end = 1000;  // a cut inside a period
  Ctl whole;
  ASSERT_EQ(whole.init(cfg, dt), smlc::InitStatus::kOk);
  Ctl first;
  ASSERT_EQ(first.init(cfg, dt), smlc::InitStatus::kOk);
  for (std::int64_t k = 0; k < cut; ++k) {
    (void)whole.step(error_at(k));
    (void)first.step(error_at(k));
  }
  const std::string plant = "test plant";
  const std::string text =
      smlc::io::serialize_peer_state(smlc::io::capture_peer_state(first, plant));
  Ctl second;
  ASSERT_EQ(second.init(cfg, dt), smlc::InitStatus::kOk);
  smlc::io::apply_peer_state(smlc::io::parse_peer_state(text, "mem"), second, plant, "mem");
  for (std::int64_t k = cut; k < end; ++k) {
    const double a = whole.step(error_at(k)).w;
    const double b = second.step(error_at(k)).w;
    ASSERT_EQ(a, b) << "tick " << k;  // bits: the same operations on the same state
  }
  // A corrupted byte, another plant, another gain: refused, the field named.
  std::string bad = text;
  bad[text.size() / 2] = bad[text.size() / 2] == '1' ? '2' : '1';
  EXPECT_THROW(
      {
        try {
          (void)smlc::io::parse_peer_state(bad, "bad");
        } catch (const smlc::io::LearnedStateError& e) {
          EXPECT_NE(std::string(e.what()).find("checksum mismatch"), std::string::npos);
          throw;
        }
      },
      smlc::io::LearnedStateError);
  EXPECT_THROW(
      {
        try {
          smlc::io::apply_peer_state(smlc::io::parse_peer_state(text, "f"), second, "other", "f");
        } catch (const smlc::io::LearnedStateError& e) {
          EXPECT_NE(std::string(e.what()).find("another plant"), std::string::npos) << e.what();
          throw;
        }
      },
      smlc::io::LearnedStateError);
  EXPECT_THROW((void)smlc::io::parse_peer_state(text.substr(0, text.size() - 20), "cut"),
               smlc::io::LearnedStateError);
}

TEST(PeerState, RepetitiveSavedRestoredContinuedGivesTheSameBits) {
  expect_same_bits_after_restore<smlc::RepetitiveController<double>>(rc_config());
  // Another gain: named with both values.
  smlc::RepetitiveController<double> a, b;
  ASSERT_EQ(a.init(rc_config(), 1e-3), smlc::InitStatus::kOk);
  smlc::RepetitiveConfig other = rc_config();
  other.kr = 0.4;
  ASSERT_EQ(b.init(other, 1e-3), smlc::InitStatus::kOk);
  const auto saved = smlc::io::capture_peer_state(a, "p");
  try {
    smlc::io::apply_peer_state(saved, b, "p", "f");
    ADD_FAILURE() << "not refused";
  } catch (const smlc::io::LearnedStateError& e) {
    EXPECT_NE(
        std::string(e.what()).find("kr: file 0.29999999999999999, controller 0.40000000000000002"),
        std::string::npos)
        << e.what();
  }
}

TEST(PeerState, AfcSavedRestoredContinuedGivesTheSameBits) {
  expect_same_bits_after_restore<smlc::AdaptiveFeedforwardController<double>>(afc_config());
}

}  // namespace
