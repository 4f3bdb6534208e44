// Saving and restoring the learned state: exact round trip, corruption and incompatibility
// refused with the differences named and the controller untouched, a changed period carried over.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "smlc/io/learned_state.hpp"

namespace {

namespace fs = std::filesystem;
using smlc::SlidingModeLearningController;
using smlc::SmlcConfig;
using smlc::io::LearnedStateError;

constexpr double kDt = 1e-5;
const std::string kPlant = "vcm k=1.3e8 pade3 Td=88e-6";

SmlcConfig cfg() {
  SmlcConfig c;
  c.K = 2.3e-5;
  c.Lambda = 2500;
  c.Gamma = 1e4;
  c.KL = 0.08;
  c.N = 25;
  c.period_s = 1.0 / 60.0;
  c.sp_s = 1.5 * c.period_s / c.N;
  return c;
}

double error_at(int k) {
  return 0.3 * std::sin(2 * M_PI * 60 * k * kDt) + 0.01 * std::cos(0.7 * k);
}

class LearnedStateTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("smlc_learned_state_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name) const { return dir_ / name; }

  static std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  static void write(const fs::path& p, const std::string& text) {
    std::ofstream out(p, std::ios::binary);
    out << text;
  }
  // A controller that has learned for a while (and seen a NaN, so the restart flag is set).
  template <typename Scalar = double>
  static SlidingModeLearningController<Scalar> learned(const SmlcConfig& c, int steps = 7777) {
    SlidingModeLearningController<Scalar> ctl;
    EXPECT_EQ(ctl.init(c, kDt), smlc::InitStatus::kOk);
    for (int k = 0; k < steps; ++k) (void)ctl.step(static_cast<Scalar>(error_at(k)));
    (void)ctl.step(std::nan(""));
    return ctl;
  }
  template <typename C>
  static std::vector<unsigned char> bytes_of(const C& c) {
    std::vector<unsigned char> b(c.coefficients().size_bytes());
    std::memcpy(b.data(), c.coefficients().data(), b.size());
    const auto& s = c.surface();
    const auto* sp = reinterpret_cast<const unsigned char*>(&s.e_prev);
    b.insert(b.end(), sp, sp + sizeof s.e_prev);
    sp = reinterpret_cast<const unsigned char*>(&s.integral);
    b.insert(b.end(), sp, sp + sizeof s.integral);
    const auto raw = c.clock().raw();
    for (auto v : {raw.p, raw.q, raw.residue, raw.acc, raw.inc}) {
      sp = reinterpret_cast<const unsigned char*>(&v);
      b.insert(b.end(), sp, sp + sizeof v);
    }
    return b;
  }

  fs::path dir_;
};

TEST_F(LearnedStateTest, RoundTripIsExactAndContinuesBitForBit) {
  auto original = learned(cfg());
  smlc::io::save_learned_state(file("a.state"), original, kPlant);
  SlidingModeLearningController<double> restored;
  ASSERT_EQ(restored.init(cfg(), kDt), smlc::InitStatus::kOk);
  EXPECT_EQ(smlc::io::restore_learned_state(file("a.state"), restored, kPlant), "");
  EXPECT_EQ(bytes_of(original), bytes_of(restored));
  EXPECT_TRUE(restored.surface().restart_derivative);
  bool any = false;
  for (double c : restored.coefficients()) any |= c != 0;
  EXPECT_TRUE(any);
  for (int k = 0; k < 3000; ++k) {
    const auto a = original.step(error_at(k));
    const auto b = restored.step(error_at(k));
    ASSERT_EQ(std::memcmp(&a.u, &b.u, sizeof a.u), 0) << k;
  }
}

TEST_F(LearnedStateTest, FloatRoundTripIsExact) {
  auto original = learned<float>(cfg());
  smlc::io::save_learned_state(file("f.state"), original, kPlant);
  SlidingModeLearningController<float> restored;
  ASSERT_EQ(restored.init(cfg(), kDt), smlc::InitStatus::kOk);
  (void)smlc::io::restore_learned_state(file("f.state"), restored, kPlant);
  EXPECT_EQ(bytes_of(original), bytes_of(restored));
}

TEST_F(LearnedStateTest, CorruptedFileIsRefusedAndControllerUntouched) {
  auto original = learned(cfg());
  smlc::io::save_learned_state(file("a.state"), original, kPlant);
  std::string text = read(file("a.state"));
  const std::size_t at = text.find("\nc 7 ") + 6;
  text[at] = text[at] == '1' ? '2' : '1';  // one digit of one coefficient
  write(file("bad.state"), text);
  auto target = learned(cfg(), 123);
  const auto before = bytes_of(target);
  try {
    (void)smlc::io::restore_learned_state(file("bad.state"), target, kPlant);
    FAIL() << "a corrupted file was restored";
  } catch (const LearnedStateError& e) {
    EXPECT_NE(std::string(e.what()).find("checksum mismatch"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("the file is corrupted"), std::string::npos);
  }
  EXPECT_EQ(before, bytes_of(target));

  write(file("cut.state"), text.substr(0, text.size() / 2));
  try {
    (void)smlc::io::restore_learned_state(file("cut.state"), target, kPlant);
    FAIL() << "a truncated file was restored";
  } catch (const LearnedStateError& e) {
    EXPECT_NE(std::string(e.what()).find("no checksum line at the end"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(before, bytes_of(target));
  EXPECT_THROW((void)smlc::io::restore_learned_state(file("missing.state"), target, kPlant),
               LearnedStateError);
}

TEST_F(LearnedStateTest, OtherVersionIsRefusedEvenWithAValidChecksum) {
  auto original = learned(cfg());
  smlc::io::LearnedState s = smlc::io::capture_learned_state(original, kPlant);
  std::string text = smlc::io::serialize_learned_state(s);
  text.replace(text.find("smlc-learned-state 1"), 20, "smlc-learned-state 2");
  text = text.substr(0, text.rfind("checksum"));
  char sum[40];
  std::snprintf(sum, sizeof sum, "checksum fnv1a64 %016llx\n",
                static_cast<unsigned long long>(smlc::io::fnv1a64(text)));
  write(file("v2.state"), text + sum);
  try {
    (void)smlc::io::restore_learned_state(file("v2.state"), original, kPlant);
    FAIL();
  } catch (const LearnedStateError& e) {
    EXPECT_NE(std::string(e.what()).find(":1: format version 2 is not supported"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(LearnedStateTest, IncompatibleControllerIsRefusedNamingEveryDifference) {
  auto original = learned(cfg());
  smlc::io::save_learned_state(file("a.state"), original, kPlant);
  const std::string path = file("a.state").string();

  SmlcConfig other = cfg();
  other.N = 30;
  other.sp_s = 1.5 * other.period_s / other.N;
  other.K = 3e-5;
  auto target = learned(other, 50);
  const auto before = bytes_of(target);
  try {
    (void)smlc::io::restore_learned_state(file("a.state"), target, "vcm with other resonances");
    FAIL();
  } catch (const LearnedStateError& e) {
    EXPECT_EQ(
        std::string(e.what()),
        "learned state " + path +
            " does not fit this controller; nothing restored. Differences:\n"
            "  N: file 25, controller 30\n"
            "  plant: file fnv1a64 " +
            [] {
              char b[20];
              std::snprintf(b, sizeof b, "%016llx",
                            static_cast<unsigned long long>(smlc::io::fnv1a64(kPlant)));
              return std::string(b);
            }() +
            ", controller " +
            [] {
              char b[20];
              std::snprintf(
                  b, sizeof b, "%016llx",
                  static_cast<unsigned long long>(smlc::io::fnv1a64("vcm with other resonances")));
              return std::string(b);
            }() +
            " (learned on another plant description)\n"
            "  K: file 2.3e-05, controller 3.0000000000000001e-05");
  }
  EXPECT_EQ(before, bytes_of(target));

  SmlcConfig gains = cfg();
  gains.KL = 0.1;
  gains.kernel_normalization = smlc::KernelNormalization::kPeakOne;
  SlidingModeLearningController<double> g;
  ASSERT_EQ(g.init(gains, kDt), smlc::InitStatus::kOk);
  try {
    (void)smlc::io::restore_learned_state(file("a.state"), g, kPlant);
    FAIL();
  } catch (const LearnedStateError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("  KL: file 0.080000000000000002, controller 0.10000000000000001"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("  kernel_normalization: file unit_area, controller peak_one"),
              std::string::npos)
        << m;
  }

  SlidingModeLearningController<double, 2> two;
  ASSERT_EQ(two.init(cfg(), kDt), smlc::InitStatus::kOk);
  try {
    (void)smlc::io::restore_learned_state(file("a.state"), two, kPlant);
    FAIL();
  } catch (const LearnedStateError& e) {
    EXPECT_NE(std::string(e.what()).find("  Dof: file 1, controller 2"), std::string::npos)
        << e.what();
  }

  SlidingModeLearningController<double> rate;
  ASSERT_EQ(rate.init(cfg(), 2e-5), smlc::InitStatus::kOk);
  try {
    (void)smlc::io::restore_learned_state(file("a.state"), rate, kPlant);
    FAIL();
  } catch (const LearnedStateError& e) {
    EXPECT_NE(
        std::string(e.what()).find(
            "  sample_time_s: file 1.0000000000000001e-05, controller 2.0000000000000002e-05"),
        std::string::npos)
        << e.what();
  }
}

// The learned feedforward sum_i c_i z_i at a phase fraction.
template <typename C>
double feedforward_at(const C& c, double f) {
  int idx[16];
  double z[16];
  const int n = c.regressor(f, idx, z);
  double w = 0;
  for (int a = 0; a < n; ++a) w += c.coefficients()[idx[a]] * z[a];
  return w;
}

TEST_F(LearnedStateTest, ChangedPeriodCarriesTheCoefficientsOverAndSaysSo) {
  for (auto norm : {smlc::KernelNormalization::kUnitArea, smlc::KernelNormalization::kPeakOne}) {
    SmlcConfig c = cfg();
    c.kernel_normalization = norm;
    auto original = learned(c);
    smlc::io::save_learned_state(file("a.state"), original, kPlant);
    SmlcConfig slower = c;
    slower.period_s = 1.0 / 50.0;
    slower.sp_s = 1.5 * slower.period_s / slower.N;  // same kernel relative to h
    SlidingModeLearningController<double> target;
    ASSERT_EQ(target.init(slower, kDt), smlc::InitStatus::kOk);
    const std::string note = smlc::io::restore_learned_state(file("a.state"), target, kPlant);
    EXPECT_EQ(note.rfind("period changed from T = 0.016666666666666666 s to T = 0.02 s: the "
                         "coefficients were carried over on the normalised periodic axis",
                         0),
              0u)
        << note;
    const bool peak = norm == smlc::KernelNormalization::kPeakOne;
    EXPECT_EQ(note.find("rescaled by 0.83333333333333337") != std::string::npos, peak) << note;
    // The same feedforward as a function of the phase fraction.
    for (double f : {0.0, 0.1, 0.37, 0.5, 0.93}) {
      const double w0 = feedforward_at(original, f);
      EXPECT_NEAR(feedforward_at(target, f), w0, 1e-12 * std::abs(w0) + 1e-18) << f;
    }
    EXPECT_NEAR(target.phase_fraction(), original.phase_fraction(), 0.5 / 1000.0);  // 1000 phases
  }
}

TEST(LearnedStateFormat, FingerprintIgnoresThePeriodButNotTheGains) {
  smlc::io::LearnedState a;
  a.K = 1;
  a.sp_over_h = 1.5;
  a.plant_hash = smlc::io::fnv1a64("p");
  smlc::io::LearnedState b = a;
  b.period_s = 3;
  b.sp_over_h = 1.5000000000000002;
  EXPECT_EQ(smlc::io::learned_state_fingerprint(a), smlc::io::learned_state_fingerprint(b));
  b.Lambda = 1e-300;
  EXPECT_NE(smlc::io::learned_state_fingerprint(a), smlc::io::learned_state_fingerprint(b));
  EXPECT_EQ(smlc::io::fnv1a64(""), 0xcbf29ce484222325ULL);   // the FNV-1a offset basis
  EXPECT_EQ(smlc::io::fnv1a64("a"), 0xaf63dc4c8601ec8cULL);  // published FNV-1a 64 test vector
}

}  // namespace
