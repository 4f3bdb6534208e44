// The batched engine (smlc/batch/batch.hpp) against the one-at-a-time simulator: every run of
// a batch gives the same bits as sim::simulate() of that run alone, sample for sample.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "smlc/batch/batch.hpp"
#include "smlc/lti/modal.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/sim/simulation.hpp"

namespace {

using smlc::batch::BatchSpec;
using smlc::batch::RunSpec;
using smlc::sim::ControllerKind;
using smlc::sim::ControllerSpec;

constexpr double kFs = 100e3;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Index of the first sample whose bits differ, or -1 (sizes must match).
long first_difference(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!same_bits(a[i], b[i])) return static_cast<long>(i);
  }
  return -1;
}

ControllerSpec smlc_controller(double k_scale, double kl, double leakage = 0.0) {
  ControllerSpec c;
  c.name = "smlc";
  c.kind = ControllerKind::kSmlc;
  c.smlc.K = 2.3e-5 * k_scale;
  c.smlc.Lambda = 2500.0;
  c.smlc.KL = kl;
  c.smlc.N = 25;
  c.smlc.period_s = 1.0 / 60.0;
  c.smlc.sp_s = 1.5 * c.smlc.period_s / c.smlc.N;
  c.smlc.leakage_per_s = leakage;
  return c;
}

ControllerSpec pd_controller(double k_scale, double limit_a) {
  ControllerSpec c;
  c.name = "pd";
  c.kind = ControllerKind::kPid;
  c.pid.K = 2.3e-5 * k_scale;
  c.pid.Lambda = 2500.0;
  c.pid.u_limit_a = limit_a;
  return c;
}

// The paper's VCM with its gain and first resonance scaled (plant variations, issue 7's style).
smlc::StateSpace vcm(double gain_scale, double f1_scale) {
  smlc::VcmParameters p;
  p.gain *= gain_scale;
  p.f1_hz *= f1_scale;
  return smlc::vcm_discrete(kFs, p);
}

BatchSpec base_spec(std::int64_t ticks) {
  BatchSpec b;
  b.sample_rate_hz = kFs;
  b.ticks = ticks;
  b.input_disturbance.sinusoids.push_back(smlc::eq23_disturbance(60.0, 0.01));
  b.record_e = true;
  b.record_u = true;
  return b;
}

// Every run of the batch against simulate(); returns how many runs ended ok.
int expect_same_as_simulate(const BatchSpec& b) {
  const smlc::batch::BatchResult got = smlc::batch::run_batch(b);
  EXPECT_EQ(got.runs.size(), b.runs.size());
  int ok = 0;
  for (std::size_t i = 0; i < b.runs.size(); ++i) {
    const smlc::sim::SimulationResult want = smlc::sim::simulate(smlc::batch::as_simulation(b, i));
    const smlc::sim::ControllerResult& w = want.controllers.at(0);
    const smlc::batch::RunResult& g = got.runs[i];
    EXPECT_EQ(first_difference(g.e_um, w.trace.e_um), -1)
        << "run " << i << ": e differs (sizes " << g.e_um.size() << ", " << w.trace.e_um.size()
        << ")";
    EXPECT_EQ(first_difference(g.u_a, w.trace.u_a), -1) << "run " << i << ": u differs";
    EXPECT_EQ(g.status, w.status) << "run " << i;
    EXPECT_EQ(g.diverged_at_s, w.diverged_at_s) << "run " << i;
    EXPECT_EQ(g.diverged_cause, w.diverged_cause) << "run " << i;
    EXPECT_EQ(g.ticks_completed, w.ticks_completed) << "run " << i;
    EXPECT_TRUE(same_bits(g.u_rms_a, w.u_rms_a)) << "run " << i;
    EXPECT_TRUE(same_bits(g.u_peak_a, w.u_peak_a)) << "run " << i;
    EXPECT_EQ(g.nonfinite_measurements, w.nonfinite_measurements) << "run " << i;
    EXPECT_EQ(g.saturated_ticks, w.saturated_ticks) << "run " << i;
    ok += g.status == smlc::sim::RunStatus::kOk;
  }
  return ok;
}

// Monte Carlo over seeds with plant and gain variations: 11 runs = one full lane group and a
// partial one (spare lanes padded); measurement and input noise drawn per run. Runs 2j and
// 2j + 1 share a seed, so at every lane count some lanes of a group draw from one generator.
TEST(Batch, SmlcRunsMatchSimulateBitForBit) {
  BatchSpec b = base_spec(6000);  // 3.6 periods of 60 Hz: learning is visibly at work
  b.measurement.noises.push_back({0.01, smlc::sim::kMeasurementNoiseStream});
  b.input_disturbance.noises.push_back({1e-4, smlc::sim::kInputNoiseStream});
  for (int i = 0; i < 11; ++i) {
    RunSpec r;
    r.plant = vcm(1.0 + 0.02 * (i % 5 - 2), 1.0 + 0.03 * (i % 3 - 1));
    r.controller = smlc_controller(1.0 + 0.05 * (i % 4), i == 4 ? 0.0 : 0.08 * (1 + 0.1 * i),
                                   i == 6 ? 2.0 : 0.0);  // one without learning, one leaky
    r.seed = 1000 + static_cast<std::uint64_t>(i / 2);
    b.runs.push_back(r);
  }
  const int ok = expect_same_as_simulate(b);
  EXPECT_EQ(ok, 11) << "the loops of this test are stable: a divergence means a broken setup";
}

// Noise kept between two batches (BatchSpec::tapes, a sweep's two passes): the first batch's
// runs record their seed's noisy signals, the second's read them; both give simulate()'s bits.
// A tape that is read is what the run sees (one changed value changes that run alone); a tape
// of another seed, or one left incomplete by a group that stopped early, is not read.
TEST(Batch, NoiseTapesAreRecordedOnceAndReadBack) {
  BatchSpec a = base_spec(3000);
  a.measurement.noises.push_back({0.02, smlc::sim::kMeasurementNoiseStream});
  a.input_disturbance.noises.push_back({1e-4, smlc::sim::kInputNoiseStream});
  std::vector<smlc::batch::NoiseTape> tapes(3);
  for (int i = 0; i < 5; ++i) {  // seeds 40, 40, 41, 41, 42: the second of a seed draws
    RunSpec r;
    r.plant = vcm(1.0 + 0.02 * i, 1.0);
    r.controller = pd_controller(1.0 + 0.03 * i, 0.0);
    r.seed = 40 + static_cast<std::uint64_t>(i / 2);
    tapes[static_cast<std::size_t>(i / 2)].seed = r.seed;
    a.runs.push_back(r);
    a.tapes.push_back(&tapes[static_cast<std::size_t>(i / 2)]);
  }
  EXPECT_EQ(expect_same_as_simulate(a), 5);
  for (const auto& t : tapes) {
    EXPECT_EQ(t.signal[0].size(), 3000u) << "the input disturbance draws noise: recorded";
    EXPECT_EQ(t.signal[1].size(), 3000u) << "the measurement draws noise: recorded";
    EXPECT_TRUE(t.signal[2].empty()) << "the reference draws none: not kept";
  }
  BatchSpec b = a;  // the second batch: SMLC runs of the same seeds read the tapes
  b.runs.clear();
  b.tapes.clear();
  for (int i = 0; i < 7; ++i) {
    RunSpec r;
    r.plant = vcm(1.0, 1.0 + 0.03 * (i % 3 - 1));
    r.controller = smlc_controller(1.0 + 0.05 * i, 0.08);
    r.seed = 40 + static_cast<std::uint64_t>(i % 3);
    b.runs.push_back(r);
    b.tapes.push_back(&tapes[static_cast<std::size_t>(i % 3)]);
  }
  EXPECT_EQ(expect_same_as_simulate(b), 7);
  // The runs read the tape: a changed measurement value at tick 1000 of seed 41's tape changes
  // the runs of seed 41 (1 and 4) from that tick on, and no other run.
  const smlc::batch::BatchResult before = smlc::batch::run_batch(b);
  const double kept = tapes[1].signal[1][1000];
  tapes[1].signal[1][1000] = kept + 0.5;
  const smlc::batch::BatchResult after = smlc::batch::run_batch(b);
  for (std::size_t i = 0; i < b.runs.size(); ++i) {
    const long at = first_difference(after.runs[i].e_um, before.runs[i].e_um);
    EXPECT_EQ(at, i % 3 == 1 ? 1001 : -1) << "run " << i;  // e[k] is q[k]: the change shows next
  }
  tapes[1].signal[1][1000] = kept;
  // A tape of another seed is not read, and an incomplete one is neither read nor extended.
  tapes[0].seed = 99;
  tapes[2].signal[1].resize(1500);
  EXPECT_EQ(expect_same_as_simulate(b), 7);
  EXPECT_EQ(tapes[2].signal[1].size(), 1500u);
  // One tape per run or none.
  b.tapes.pop_back();
  EXPECT_THROW((void)smlc::batch::run_batch(b), std::invalid_argument);
}

// PD runs with an actuator limit that binds, a quantiser and a sensor delay; plus SMLC runs
// of two structures (N differs) in the same batch: they form separate lane groups.
TEST(Batch, PdAndMixedStructuresMatchSimulate) {
  BatchSpec b = base_spec(3000);
  b.sensor.resolution_um = 0.01;
  b.sensor.delay_samples = 2;
  b.actuator.limit_a = 0.012;  // below Eq. (23)'s peak of 0.0175 A: saturation happens
  b.decimation = 3;
  for (int i = 0; i < 5; ++i) {
    RunSpec r;
    r.plant = vcm(1.0, 1.0);
    r.controller = pd_controller(1.0 + 0.1 * i, 0.012);  // the kernel's own limit too
    r.seed = static_cast<std::uint64_t>(i);
    b.runs.push_back(r);
  }
  for (int i = 0; i < 3; ++i) {
    RunSpec r;
    r.plant = vcm(1.0, 1.0);
    r.controller = smlc_controller(1.0, 0.05);
    r.controller.smlc.N = i == 0 ? 20 : 25;
    r.controller.smlc.sp_s = 0.0;  // Dirac kernel
    b.runs.push_back(r);
  }
  expect_same_as_simulate(b);
  const smlc::batch::BatchResult got = smlc::batch::run_batch(b);
  // PD (5 runs), SMLC N=20 (1) and SMLC N=25 (2) cannot share lanes: each class in groups of
  // the version's lane count (8, 4 or 2: 3, 4 or 5 groups).
  const int w = got.lanes;
  EXPECT_EQ(got.groups, (5 + w - 1) / w + 1 + (2 + w - 1) / w) << w << " lanes";
  std::int64_t saturated = 0;
  for (const auto& r : got.runs) saturated += r.saturated_ticks;
  EXPECT_GT(saturated, 0) << "the limit must bind for the saturated path to be compared";
}

// Divergence: a bound that some runs exceed stops them at the same tick, with the same cause,
// as simulate(). The bound is the median of the runs' peak errors without a bound, so that
// some runs stay below it and some do not, whatever the gains make of the peaks.
TEST(Batch, DivergenceStopsRunsAsSimulateDoes) {
  BatchSpec b = base_spec(2000);
  for (int i = 0; i < 9; ++i) {
    RunSpec r;
    r.plant = vcm(1.0, 1.0);
    r.controller = pd_controller(0.5 + 0.2 * i, 0.0);
    b.runs.push_back(r);
  }
  std::vector<double> peaks;
  for (const auto& r : smlc::batch::run_batch(b).runs) {
    double peak = 0;
    for (double e : r.e_um) peak = std::max(peak, std::abs(e));
    peaks.push_back(peak);
  }
  std::sort(peaks.begin(), peaks.end());
  ASSERT_LT(peaks.front(), peaks.back()) << "the gains must give different peaks";
  b.bound_um = peaks[4];
  const int ok = expect_same_as_simulate(b);
  EXPECT_GT(ok, 0);
  EXPECT_LT(ok, 9) << "the bound must stop some runs for this test to test anything";
}

// A sweep's runs each carry the bound their own baseline gave (RunSpec::bound_um), shaped noise
// draws from each run's seed, and on_block streams every completed tick of every run: the same
// values as the recorded traces.
TEST(Batch, PerRunBoundsShapedNoiseAndStreamedBlocks) {
  BatchSpec b = base_spec(2500);
  smlc::ShapedNoise sh;
  sh.filters.push_back({.frequency_hz = 4000.0, .damping = 0.05, .gain = 0.02, .stream_id = 9});
  b.measurement.shaped.push_back(sh);
  for (int i = 0; i < 10; ++i) {
    RunSpec r;
    r.plant = vcm(1.0, 1.0);
    r.controller = i % 2 ? smlc_controller(1.0, 0.08) : pd_controller(1.0, 0.0);
    r.seed = 50 + static_cast<std::uint64_t>(i);
    // A bound of 1e-3 um is below the first periods' error of every run here: it stops them.
    if (i % 3 == 0) r.bound_um = 1e-3;
    b.runs.push_back(r);
  }
  b.threads = 2;
  const int ok = expect_same_as_simulate(b);
  EXPECT_EQ(ok, 6) << "the runs with the 1e-3 um bound stop, the others stay stable";
  std::vector<std::vector<double>> streamed_e(b.runs.size()), streamed_u(b.runs.size());
  b.on_block = [&](const smlc::batch::LaneBlock& v) {
    auto& e = streamed_e.at(v.run);
    EXPECT_EQ(static_cast<std::int64_t>(e.size()), v.first_tick) << "blocks in tick order";
    e.insert(e.end(), v.e_um.begin(), v.e_um.end());
    streamed_u[v.run].insert(streamed_u[v.run].end(), v.u_a.begin(), v.u_a.end());
  };
  const smlc::batch::BatchResult got = smlc::batch::run_batch(b);
  for (std::size_t i = 0; i < b.runs.size(); ++i) {
    EXPECT_EQ(first_difference(streamed_e[i], got.runs[i].e_um), -1) << "run " << i;
    EXPECT_EQ(first_difference(streamed_u[i], got.runs[i].u_a), -1) << "run " << i;
  }
  // Shaped noise differs between seeds.
  EXPECT_NE(first_difference(got.runs[1].e_um, got.runs[5].e_um), -1);
}

TEST(Batch, ResultsDoNotDependOnThreads) {
  BatchSpec b = base_spec(2000);
  b.measurement.noises.push_back({0.02, smlc::sim::kMeasurementNoiseStream});
  for (int i = 0; i < 20; ++i) {
    RunSpec r;
    r.plant = vcm(1.0, 1.0);
    r.controller = smlc_controller(1.0, 0.08);
    r.seed = static_cast<std::uint64_t>(7 * i);
    b.runs.push_back(r);
  }
  b.threads = 1;
  const auto one = smlc::batch::run_batch(b);
  b.threads = 2;
  const auto two = smlc::batch::run_batch(b);
  for (std::size_t i = 0; i < b.runs.size(); ++i) {
    EXPECT_EQ(first_difference(one.runs[i].e_um, two.runs[i].e_um), -1) << "run " << i;
  }
  // Different seeds give different noise, so the runs differ from each other.
  EXPECT_NE(first_difference(one.runs[0].e_um, one.runs[1].e_um), -1);
}

TEST(Batch, ProblemsAreNamed) {
  BatchSpec b = base_spec(0);
  b.sample_rate_hz = 50e3;  // the plant below is discretised at 100 kHz
  b.decimation = 0;
  RunSpec r;
  r.plant = vcm(1.0, 1.0);
  r.controller = smlc_controller(1.0, 0.08);
  r.controller.smlc.N = 1;
  b.runs.push_back(r);
  const std::vector<std::string> p = smlc::batch::find_batch_problems(b);
  auto has = [&](const std::string& s) {
    for (const auto& m : p) {
      if (m.find(s) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(has("ticks = 0: must be >= 1")) << ::testing::PrintToString(p);
  EXPECT_TRUE(
      has("runs[0]: plant.discrete.dt = 1e-05 s: must equal 1/(sample_rate_hz * "
          "substeps) = 2e-05 s"))
      << ::testing::PrintToString(p);
  EXPECT_TRUE(has("runs[0]: controllers.smlc.N")) << ::testing::PrintToString(p);
  EXPECT_TRUE(has("record.decimation = 0: must be an integer >= 1")) << ::testing::PrintToString(p);
  EXPECT_THROW((void)smlc::batch::run_batch(b), std::invalid_argument);
}

TEST(Batch, IsaIsOneOfTheVersions) {
  const std::string isa = smlc::batch::batch_isa();
  EXPECT_TRUE(isa == "avx512f" || isa == "avx2" || isa == "x86-64") << isa;
  EXPECT_TRUE(smlc::batch::batch_isa_supported(isa));
  EXPECT_TRUE(smlc::batch::batch_isa_supported("x86-64"));
  EXPECT_FALSE(smlc::batch::batch_isa_supported("sse9"));
  // Each version's lane count (one register per value), and the rule asking for one follows.
  EXPECT_EQ(smlc::batch::batch_lanes("avx512f"), 8);
  EXPECT_EQ(smlc::batch::batch_lanes("avx2"), 4);
  EXPECT_EQ(smlc::batch::batch_lanes("x86-64"), 2);
  EXPECT_EQ(smlc::batch::batch_lanes("sse9"), 0);
  EXPECT_EQ(smlc::batch::batch_lanes(), smlc::batch::batch_lanes(isa));
  EXPECT_EQ(smlc::batch::batch_isa_problem("x86-64"), "");
  EXPECT_EQ(smlc::batch::batch_isa_problem("sse9"), "isa = 'sse9': one of avx512f, avx2, x86-64");
}

// A plant without a modal form (a 3 x 3 Jordan block: the triple pole at z = 0.9 cannot be
// split into decoupled 2 x 2 and 1 x 1 blocks), which the batch runs on its dense stepper, as
// simulate() does.
smlc::StateSpace jordan_plant() {
  smlc::Matrix a(3, 3), b(3, 1), c(1, 3), d(1, 1);
  a << 0.9, 1.0, 0.0, 0.0, 0.9, 1.0, 0.0, 0.0, 0.9;
  b << 0.0, 0.0, 1.0;
  c << 1.0, 0.0, 0.0;
  d << 0.0;
  return smlc::StateSpace(a, b, c, d, 1.0 / kFs);
}

// Every version of the loop this machine can run (BatchSpec::isa) gives the same bits: SMLC and
// PD (one with a limit), each on the modal and on the dense plant stepper, measurement noise
// per seed. The sanitizer build compiles the baseline only.
TEST(Batch, EveryVersionOfTheLoopGivesTheSameBits) {
  smlc::ModalForm<8> form;
  ASSERT_FALSE(smlc::modal_form(jordan_plant(), form).ok) << "the dense path must be taken";
  ASSERT_TRUE(smlc::modal_form(vcm(1.0, 1.0), form).ok) << "and the modal one";
  BatchSpec b = base_spec(3000);
  b.measurement.noises.push_back({0.02, smlc::sim::kMeasurementNoiseStream});
  for (int i = 0; i < 16; ++i) {
    RunSpec r;
    const bool dense = i >= 10;
    r.plant = dense ? jordan_plant() : vcm(1.0 + 0.02 * (i % 3), 1.0);
    const double k = dense ? 0.01 : 1.0;  // a gentle loop around the slow double pole
    r.controller = i % 4 == 3 ? pd_controller(k, i % 8 == 3 ? 0.0 : 0.3)
                              : smlc_controller(k * (1.0 + 0.1 * i), 0.08);
    r.seed = 100 + static_cast<std::uint64_t>(i);
    b.runs.push_back(r);
  }
  b.isa = "x86-64";
  const smlc::batch::BatchResult base = smlc::batch::run_batch(b);
  EXPECT_STREQ(base.isa, "x86-64");
  // SMLC, PD and limited PD, each on the modal and on the dense stepper: classes of 8 (SMLC,
  // modal), 4 (SMLC, dense) and 1 (each PD), in groups of the version's lane count.
  const auto groups_of = [](int lanes) {
    return (8 + lanes - 1) / lanes + (4 + lanes - 1) / lanes + 4;
  };
  EXPECT_EQ(base.lanes, 2);
  EXPECT_EQ(base.groups, groups_of(2));
  for (const auto& r : base.runs) {
    EXPECT_EQ(r.ticks_completed, b.ticks) << "a run stopped early: less to compare";
  }
  int compared = 0;
  for (const char* isa : {"avx2", "avx512f"}) {
    if (!smlc::batch::batch_isa_supported(isa)) continue;
    b.isa = isa;
    const smlc::batch::BatchResult got = smlc::batch::run_batch(b);
    EXPECT_STREQ(got.isa, isa);
    EXPECT_EQ(got.lanes, std::string(isa) == "avx2" ? 4 : 8);
    EXPECT_EQ(got.groups, groups_of(got.lanes));
    for (std::size_t i = 0; i < b.runs.size(); ++i) {
      EXPECT_EQ(first_difference(got.runs[i].e_um, base.runs[i].e_um), -1) << isa << " run " << i;
      EXPECT_EQ(first_difference(got.runs[i].u_a, base.runs[i].u_a), -1) << isa << " run " << i;
      EXPECT_TRUE(same_bits(got.runs[i].u_rms_a, base.runs[i].u_rms_a)) << isa << " run " << i;
    }
    ++compared;
  }
#if defined(SMLC_SANITIZE)
  EXPECT_EQ(compared, 0) << "the sanitizer build compiles the baseline version only";
#else
  // x86-64 machines of the last decade have AVX2; a machine without it compares nothing here.
  if (compared == 0) GTEST_SKIP() << "this machine runs the baseline version only";
#endif
  // And the baseline is the simulator's bits.
  b.isa = "x86-64";
  expect_same_as_simulate(b);
}

TEST(Batch, AnUnknownIsaOrOneTheMachineLacksIsAProblem) {
  BatchSpec b = base_spec(100);
  RunSpec r;
  r.plant = vcm(1.0, 1.0);
  r.controller = smlc_controller(1.0, 0.08);
  b.runs.push_back(r);
  b.isa = "avx9";
  std::vector<std::string> p = smlc::batch::find_batch_problems(b);
  ASSERT_EQ(p.size(), 1u) << ::testing::PrintToString(p);
  EXPECT_EQ(p[0], "isa = 'avx9': one of avx512f, avx2, x86-64");
  EXPECT_THROW((void)smlc::batch::run_batch(b), std::invalid_argument);
  if (!smlc::batch::batch_isa_supported("avx512f")) {
    b.isa = "avx512f";
    p = smlc::batch::find_batch_problems(b);
    ASSERT_EQ(p.size(), 1u) << ::testing::PrintToString(p);
    EXPECT_NE(p[0].find("isa = avx512f: this machine (or build) runs at most "), std::string::npos)
        << p[0];
  }
  // The environment's choice is checked the same way, and named as such.
  b.isa.clear();
  ASSERT_EQ(setenv("SMLC_BATCH_ISA", "avx9", 1), 0);
  p = smlc::batch::find_batch_problems(b);
  const std::string fallback = smlc::batch::batch_isa();
  ASSERT_EQ(setenv("SMLC_BATCH_ISA", "x86-64", 1), 0);
  const std::string chosen = smlc::batch::batch_isa();
  const smlc::batch::BatchResult got = smlc::batch::run_batch(b);
  ASSERT_EQ(unsetenv("SMLC_BATCH_ISA"), 0);
  ASSERT_EQ(p.size(), 1u) << ::testing::PrintToString(p);
  EXPECT_EQ(p[0], "SMLC_BATCH_ISA (environment) = 'avx9': one of avx512f, avx2, x86-64");
  EXPECT_TRUE(smlc::batch::batch_isa_supported(fallback)) << fallback;
  EXPECT_EQ(chosen, "x86-64");
  EXPECT_STREQ(got.isa, "x86-64");
}

}  // namespace
