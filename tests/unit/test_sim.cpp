// The closed-loop simulator: timing convention, sensor, actuator, multi-rate, divergence
// detection, recording, events, reproducibility, and the PD steady state against the discrete
// loop's transfer function.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstring>
#include <numbers>
#include <thread>
#include <vector>

#include "smlc/lti/lti.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/sim/simulation.hpp"

namespace {

using namespace smlc;
using namespace smlc::sim;

constexpr double kFs = 100e3;
constexpr double kLambda = 2.0 * std::numbers::pi * 700.0 / 3.0;
const double kK = 2.0 * std::numbers::pi * 700.0 / (1.3e8 * std::sqrt(1.0 + 1.0 / 9.0));

ControllerSpec pd_spec(const std::string& name = "pd", double k = kK) {
  ControllerSpec c;
  c.name = name;
  c.pid.K = k;
  c.pid.Lambda = kLambda;
  return c;
}

ControllerSpec smlc_spec(int n, double natural_gain) {
  ControllerSpec c;
  c.name = "smlc";
  c.kind = ControllerKind::kSmlc;
  c.smlc.K = kK;
  c.smlc.Lambda = kLambda;
  c.smlc.N = n;
  c.smlc.period_s = 1.0 / 60.0;
  c.smlc.KL = natural_gain * kK / (c.smlc.period_s / n);
  return c;
}

SimulationSpec vcm_spec(std::int64_t ticks) {
  SimulationSpec s;
  s.plant.discrete = vcm_discrete(kFs);
  s.sample_rate_hz = kFs;
  s.ticks = ticks;
  s.input_disturbance.sinusoids.push_back(eq23_disturbance(60.0));
  s.controllers = {pd_spec()};
  return s;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(Sim, SameSeedSameBits) {
  SimulationSpec s = vcm_spec(20000);
  s.controllers.push_back(smlc_spec(25, 1.0));
  s.input_disturbance.noises.push_back({0.005, kInputNoiseStream});
  s.measurement.noises.push_back({0.01, kMeasurementNoiseStream});
  s.record.w = s.record.s = s.record.measurement = true;
  s.seed = 1234;
  const SimulationResult a = simulate(s);
  const SimulationResult b = simulate(s);
  for (std::size_t i = 0; i < a.controllers.size(); ++i) {
    const Trace& x = a.controllers[i].trace;
    const Trace& y = b.controllers[i].trace;
    EXPECT_TRUE(same_bits(x.e_um, y.e_um) && same_bits(x.u_a, y.u_a) && same_bits(x.w_a, y.w_a) &&
                same_bits(x.s, y.s) && same_bits(x.y_um, y.y_um));
    EXPECT_TRUE(same_bits(a.controllers[i].period_rms_um, b.controllers[i].period_rms_um));
  }
  s.seed = 1235;
  const SimulationResult c = simulate(s);
  EXPECT_FALSE(same_bits(a.controllers[0].trace.e_um, c.controllers[0].trace.e_um));
}

// The simulator keeps, per thread, the last SMLC z table, plant modal form and signal
// generators it built, for the next run of the same configuration. A run after runs of other
// configurations on this thread must give the bits of the same run on a fresh thread (nothing
// kept): each variation below changes what one of the kept things depends on.
TEST(Sim, RunsAfterOtherConfigurationsGiveTheBitsOfAFreshThread) {
  SimulationSpec base = vcm_spec(8000);
  base.controllers.push_back(smlc_spec(25, 1.0));
  base.input_disturbance.noises.push_back({0.005, kInputNoiseStream});
  base.measurement.noises.push_back({0.01, kMeasurementNoiseStream});
  base.seed = 77;
  std::vector<SimulationSpec> specs(6, base);
  specs[1].controllers[1] = smlc_spec(30, 1.0);  // another z table (N)
  specs[2].controllers[1].smlc.sp_s = 1.5 * specs[2].controllers[1].smlc.period_s / 25;  // sp
  VcmParameters p;
  p.gain *= 1.01;
  specs[3].plant.discrete = vcm_discrete(kFs, p);                    // another modal form
  specs[4].input_disturbance.sinusoids[0] = eq23_disturbance(55.0);  // another waveform table
  specs[5].seed = 78;  // other noise streams, the same tables
  const auto run = [](const SimulationSpec& s) {
    std::vector<double> e;
    for (const ControllerResult& c : simulate(s).controllers) {
      e.insert(e.end(), c.trace.e_um.begin(), c.trace.e_um.end());
    }
    return e;
  };
  for (std::size_t i = 0; i < specs.size(); ++i) {
    std::vector<double> fresh;
    std::thread([&] { fresh = run(specs[i]); }).join();
    // This thread last ran every other configuration, then this one's predecessor.
    for (std::size_t j = 0; j < specs.size(); ++j) {
      if (j != i) (void)run(specs[j]);
    }
    EXPECT_TRUE(same_bits(run(specs[i]), fresh)) << "configuration " << i;
    EXPECT_TRUE(same_bits(run(specs[i]), fresh)) << "configuration " << i << ", twice";
  }
}

TEST(Sim, DivergenceByBoundStopsOnlyThatController) {
  SimulationSpec s = vcm_spec(static_cast<std::int64_t>(40 * kFs / 60));
  s.controllers.push_back(smlc_spec(100, 1.0));  // diverges (DESIGN.md section 3)
  const SimulationResult r = simulate(s);
  const ControllerResult& pd = r.controllers[0];
  const ControllerResult& sm = r.controllers[1];
  EXPECT_EQ(pd.status, RunStatus::kOk);
  EXPECT_EQ(pd.ticks_completed, s.ticks);
  EXPECT_EQ(sm.status, RunStatus::kDiverged);
  EXPECT_EQ(sm.diverged_cause, DivergenceCause::kBound);
  ASSERT_TRUE(sm.diverged_at_s.has_value());
  // Default bound: 1000 x the PD's steady peak |e|.
  const auto& pk = pd.period_peak_abs_um;
  const double peak = *std::max_element(pk.end() - 3, pk.end());
  EXPECT_DOUBLE_EQ(r.divergence_bound_um, 1000.0 * peak);
  // The trace ends at the last valid tick, every recorded value below the bound.
  EXPECT_EQ(static_cast<std::int64_t>(sm.trace.e_um.size()), sm.ticks_completed);
  EXPECT_DOUBLE_EQ(*sm.diverged_at_s, static_cast<double>(sm.ticks_completed) / kFs);
  for (double e : sm.trace.e_um) EXPECT_LE(std::abs(e), r.divergence_bound_um);
}

TEST(Sim, DivergenceNonFiniteWithoutBaseline) {
  SimulationSpec s = vcm_spec(200000);
  s.controllers = {pd_spec("unstable", 100.0 * kK)};  // no "pd" name: no bound, NaN/inf only
  const SimulationResult r = simulate(s);
  EXPECT_TRUE(std::isinf(r.divergence_bound_um));
  EXPECT_EQ(r.controllers[0].status, RunStatus::kDiverged);
  EXPECT_EQ(r.controllers[0].diverged_cause, DivergenceCause::kNonFinite);
  for (double e : r.controllers[0].trace.e_um) EXPECT_TRUE(std::isfinite(e));
}

TEST(Sim, DecimatedRecordingAndStreaming) {
  SimulationSpec s = vcm_spec(10007);
  const SimulationResult full = simulate(s);
  s.record.decimation = 7;
  std::vector<double> streamed;
  s.on_block = [&](const BlockView& v) {
    EXPECT_EQ(v.first_tick, static_cast<std::int64_t>(streamed.size()));
    streamed.insert(streamed.end(), v.e_um.begin(), v.e_um.end());
  };
  const SimulationResult dec = simulate(s);
  const auto& e = dec.controllers[0].trace.e_um;
  ASSERT_EQ(e.size(), 1430u);  // ceil(10007 / 7)
  ASSERT_EQ(dec.time_s.size(), e.size());
  for (std::size_t i = 0; i < e.size(); ++i) {
    EXPECT_EQ(e[i], full.controllers[0].trace.e_um[7 * i]);
    EXPECT_EQ(dec.time_s[i], static_cast<double>(7 * i) / kFs);
  }
  EXPECT_TRUE(same_bits(streamed, full.controllers[0].trace.e_um));
  EXPECT_TRUE(same_bits(dec.controllers[0].period_rms_um, full.controllers[0].period_rms_um));
}

TEST(Sim, PeriodStatisticsFollowThePinnedBoundaries) {
  SimulationSpec s = vcm_spec(5000);  // exactly 3 periods of 1666.67 samples
  const SimulationResult r = simulate(s);
  const auto& e = r.controllers[0].trace.e_um;
  ASSERT_EQ(r.controllers[0].period_rms_um.size(), 3u);
  for (int j = 0; j < 3; ++j) {
    const std::int64_t b = period_start_tick(kFs, 1.0 / 60, j);
    const std::int64_t end = period_start_tick(kFs, 1.0 / 60, j + 1);
    double acc = 0;
    for (std::int64_t k = b; k < end; ++k) acc += e[k] * e[k];
    EXPECT_DOUBLE_EQ(r.controllers[0].period_rms_um[j], std::sqrt(acc / (end - b)));
  }
  EXPECT_EQ(period_start_tick(kFs, 1.0 / 60, 1), 1667);  // ceil(5000/3)
  EXPECT_EQ(period_start_tick(kFs, 1.0 / 60, 2), 3334);  // ceil(10000/3)
}

TEST(Sim, MultiRatePlantMatchesSingleRateForExactZoh) {
  // The ZOH of k/s^2 at dt/4, stepped 4 times with the input held, is the ZOH at dt: the two
  // runs agree to rounding (1e-9 relative of the peak error over 2000 recursion steps).
  SimulationSpec one = vcm_spec(20000);
  one.plant.discrete = c2d(vcm_rigid_body(), 1.0 / kFs);
  SimulationSpec four = one;
  four.plant.discrete = c2d(vcm_rigid_body(), 0.25 / kFs);
  four.plant.substeps = 4;
  const auto a = simulate(one).controllers[0].trace.e_um;
  const auto b = simulate(four).controllers[0].trace.e_um;
  ASSERT_EQ(a.size(), b.size());
  double peak = 0, diff = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    peak = std::max(peak, std::abs(a[k]));
    diff = std::max(diff, std::abs(a[k] - b[k]));
  }
  EXPECT_LT(diff, 1e-9 * peak);
  SimulationSpec bad = four;
  bad.plant.substeps = 3;
  EXPECT_THROW((void)simulate(bad), std::invalid_argument);
}

TEST(Sim, QuantiserAndSensorDelay) {
  SimulationSpec s = vcm_spec(5000);
  s.record.measurement = true;
  s.sensor.resolution_um = 0.01;
  const auto q = simulate(s).controllers[0];
  int distinct_from_true = 0;
  for (std::size_t k = 0; k < q.trace.y_um.size(); ++k) {
    const double steps = q.trace.y_um[k] / 0.01;
    EXPECT_NEAR(steps, std::round(steps), 1e-9) << k;
    // mid-tread rounding: within half a step of the true value
    EXPECT_LE(std::abs(q.trace.y_um[k] - q.trace.e_um[k]), 0.005 * (1 + 1e-12));
    distinct_from_true += q.trace.y_um[k] != q.trace.e_um[k];
  }
  EXPECT_GT(distinct_from_true, 4000);

  s.sensor.resolution_um = 0;
  s.sensor.delay_samples = 5;
  const auto d = simulate(s).controllers[0];
  for (int k = 0; k < 5; ++k) EXPECT_EQ(d.trace.y_um[k], 0.0);
  for (std::size_t k = 5; k < d.trace.y_um.size(); ++k) {
    EXPECT_EQ(d.trace.y_um[k], d.trace.e_um[k - 5]) << k;
  }
}

TEST(Sim, ActuatorLimitAndEvents) {
  SimulationSpec s = vcm_spec(6000);
  s.actuator.limit_a = 0.005;
  s.events.push_back({3000, EventAction::kSetActuatorLimit, -1, 0.0, 1});
  s.events.push_back({4000, EventAction::kMeasurementDropout, -1, 0.0, 10});
  s.events.push_back({2000, EventAction::kScaleDisturbance, -1, 0.0, 1});
  const auto r = simulate(s).controllers[0];
  for (int k = 0; k < 3000; ++k) EXPECT_LE(std::abs(r.trace.u_a[k]), 0.005);
  EXPECT_EQ(r.nonfinite_measurements, 10);
  // PD holds its output through the dropout.
  for (int k = 4000; k < 4010; ++k) EXPECT_EQ(r.trace.u_a[k], r.trace.u_a[3999]);
  EXPECT_EQ(r.status, RunStatus::kOk);
}

// A rigid body k/s^2 integrated exactly (the same ZOH solution as c2d) behind the
// NonlinearPlant interface: the loop must give what the LTI path gives.
class RigidBody final : public NonlinearPlant {
 public:
  double output() const override { return x_; }
  void step(double u, double dt) override {
    const double a = 1.3e8 * u;
    x_ = x_ + v_ * dt + 0.5 * a * dt * dt;
    v_ = v_ + a * dt;
  }
  void reset() override { x_ = v_ = 0; }
  std::unique_ptr<NonlinearPlant> clone() const override {
    return std::make_unique<RigidBody>(*this);
  }

 private:
  double x_ = 0, v_ = 0;
};

TEST(Sim, NonlinearPlantInterface) {
  SimulationSpec lti = vcm_spec(20000);
  lti.plant.discrete = c2d(vcm_rigid_body(), 1.0 / kFs);
  SimulationSpec nl = lti;
  nl.plant.nonlinear = std::make_shared<RigidBody>();
  nl.plant.substeps = 2;
  const auto a = simulate(lti).controllers[0].trace.e_um;
  const auto b = simulate(nl).controllers[0].trace.e_um;
  double peak = 0, diff = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    peak = std::max(peak, std::abs(a[k]));
    diff = std::max(diff, std::abs(a[k] - b[k]));
  }
  EXPECT_LT(diff, 1e-9 * peak);  // rounding of two different exact solutions
}

// DESIGN.md / issue 4: the PD steady-state error equals, harmonic by harmonic, the discrete
// loop's Pd(z) / (1 + C(z) Pd(z)) applied to the sampled-and-held disturbance, with
// C(z) = K (fs (1 - z^-1) + Lambda) the kernel's discrete Eq. (8)-(10). Projection over the
// last 3 whole repeat windows (15000 samples: every harmonic of 60 Hz completes whole cycles),
// after 27 periods (the PD transient is then below 1e-150 of its start: feedback factor ~2e-7
// per period). Tolerance 1e-6 relative, as the issue sets; rounding is ~1e-12.
TEST(Sim, PdSteadyStateMatchesDiscreteLoopTransferFunction) {
  const std::int64_t window = 5000;
  SimulationSpec s = vcm_spec(12 * window);
  const auto r = simulate(s).controllers[0];
  const auto& e = r.trace.e_um;
  const StateSpace pd = vcm_discrete(kFs);
  const CompositeSinusoid d1 = eq23_disturbance(60.0);
  const std::int64_t begin = 9 * window, end = 12 * window;
  auto project = [&](double f) {
    std::complex<double> acc = 0;
    for (std::int64_t k = begin; k < end; ++k) {
      const double ph = 2.0 * std::numbers::pi * f * static_cast<double>(k) / kFs;
      acc += e[static_cast<std::size_t>(k)] * std::polar(1.0, -ph);
    }
    return acc * (f == 0 ? 1.0 : 2.0) / static_cast<double>(end - begin);
  };
  // DC: Pd has a double pole at z = 1, so G(1) = 1 / C(1) = 1 / (K Lambda).
  EXPECT_NEAR(project(0).real() / (d1.bias / (kK * kLambda)), 1.0, 1e-6);
  for (const auto& h : d1.harmonics) {
    const double f = 60.0 * h.order;
    Vector fv(1);
    fv(0) = f;
    const std::complex<double> p = frequency_response(pd, fv)(0);
    const std::complex<double> zinv = std::polar(1.0, -2.0 * std::numbers::pi * f / kFs);
    const std::complex<double> c = kK * (kFs * (1.0 - zinv) + kLambda);
    const std::complex<double> g = p / (1.0 + c * p);
    // a sin(w t + phi) = Re(a e^{j(w t + phi - pi/2)}): complex amplitude a e^{j(phi - pi/2)}.
    const std::complex<double> want =
        g * h.amplitude * std::polar(1.0, h.phase_rad - 0.5 * std::numbers::pi);
    const std::complex<double> got = project(f);
    EXPECT_LT(std::abs(got - want) / std::abs(want), 1e-6) << f << " Hz: " << got << " vs " << want;
  }
}

TEST(Sim, ValidationListsEveryProblem) {
  SimulationSpec s = vcm_spec(0);
  s.plant.substeps = 0;
  s.sensor.delay_samples = 99;
  s.record.decimation = 0;
  s.controllers.push_back(pd_spec());
  try {
    (void)simulate(s);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    for (const char* want :
         {"ticks = 0: must be >= 1", "plant.substeps = 0: must be an integer >= 1",
          "sensor.delay_samples = 99: must be in 0..63", "record.decimation = 0",
          "'pd' is used twice"}) {
      EXPECT_NE(m.find(want), std::string::npos) << want << "\n" << m;
    }
  }
}

}  // namespace
