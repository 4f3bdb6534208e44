#include "rig.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "smlc/sim/simulation.hpp"

namespace smlc::faults::detail {

StateSpace vcm_plant(double resonance_factor, double gain_factor) {
  VcmParameters p;
  p.f1_hz *= resonance_factor;
  p.f2_hz *= resonance_factor;
  p.gain *= gain_factor;
  return vcm_discrete(kFs, p, DelayModel::kPade, 3);
}

std::string plant_description(double resonance_factor, double gain_factor) {
  VcmParameters p;
  char buf[160];
  std::snprintf(buf, sizeof buf, "vcm k=%.17g f1=%.17g f2=%.17g Td=%.17g pade3 fs=%.17g",
                p.gain * gain_factor, p.f1_hz * resonance_factor, p.f2_hz * resonance_factor,
                p.delay_s, kFs);
  return buf;
}

PidConfig pd_config(double limit_a) {
  PidConfig c;
  c.K = kK;
  c.Lambda = kLambda;
  c.u_limit_a = limit_a;
  return c;
}

SmlcConfig smlc_config(int n, double period_s, double limit_a) {
  SmlcConfig c;
  c.K = kK;
  c.Lambda = kLambda;
  c.KL = kKL;
  c.N = n;
  c.period_s = period_s;
  c.sp_s = kSpOverH * period_s / n;
  c.u_limit_a = limit_a;
  return c;
}

SignalSpec d1(double f0_hz) {
  SignalSpec s;
  s.sinusoids.push_back(eq23_disturbance(f0_hz, kScale));
  return s;
}

double d1_peak_a() {
  const CompositeSinusoid c = eq23_disturbance(kF0, kScale);
  double peak = 0;
  constexpr int kGrid = 100000;  // 1e-5 period: the peak to ~1e-9 relative (flat at the top)
  for (int i = 0; i < kGrid; ++i) {
    const double th = 2 * 3.14159265358979323846 * i / kGrid;
    double v = c.bias;
    for (const Harmonic& h : c.harmonics) v += h.amplitude * std::sin(h.order * th + h.phase_rad);
    peak = std::max(peak, std::abs(v));
  }
  return peak;
}

Bench::Bench(const StateSpace& plant, const SignalSpec& dist, const PidConfig& pdc,
             const SmlcConfig& smc, const SignalSpec& meas, std::uint64_t seed)
    : disturbance(dist, kFs, seed, "input_disturbance"),
      measurement(meas, kFs, seed, "measurement") {
  // The simulator's plant set-up (modal when it verifies), so that a scenario with the same
  // events gives these loops' bits.
  if (!sim::init_lti_plant(pd.plant, plant) || !sim::init_lti_plant(smlc.plant, plant)) {
    throw std::invalid_argument("fault rig: the plant does not fit the 16-state stepper");
  }
  if (pd.controller.init(pdc, kDt) != InitStatus::kOk ||
      smlc.controller.init(smc, kDt) != InitStatus::kOk) {
    throw std::invalid_argument("fault rig: a controller configuration was refused");
  }
  sim::SensorConfig sensor;
  sim::ActuatorConfig pd_act, smlc_act;
  pd_act.limit_a = pdc.u_limit_a;
  smlc_act.limit_a = smc.u_limit_a;
  pd.configure(sensor, pd_act, 1, kDt);
  smlc.configure(sensor, smlc_act, 1, kDt);
  next_boundary_ = period_start(1);
}

std::int64_t Bench::period_start(std::int64_t j) const {
  return sim::period_start_tick(kFs, kT, j);
}

std::int64_t Bench::period_of(std::int64_t tick) const {
  std::int64_t j = static_cast<std::int64_t>(static_cast<double>(tick) * kDt / kT);
  while (period_start(j + 1) <= tick) ++j;
  while (j > 0 && period_start(j) > tick) --j;
  return j;
}

void Bench::run(std::int64_t n) {
  for (std::int64_t i = 0; i < n; ++i, ++k) {
    const double d = disturbance.next();
    double m = measurement.next() + glitch_um;
    glitch_um = 0.0;
    if (k < nan_until) m = std::numeric_limits<double>::quiet_NaN();
    const sim::TickValues a = pd.tick(d, m, 0.0);
    const sim::TickValues b = smlc.tick(d, m, 0.0);
    pd_nonfinite += a.status == StepStatus::kNonFiniteInput;
    smlc_nonfinite += b.status == StepStatus::kNonFiniteInput;
    pd_saturated += a.status == StepStatus::kSaturated;
    smlc_saturated += b.status == StepStatus::kSaturated;
    pd_stats.add(a.e_um, a.w_a);
    smlc_stats.add(b.e_um, b.w_a);
    if (k + 1 == next_boundary_) {  // the last tick of period j: j is complete
      pd_stats.close();
      smlc_stats.close();
      ++period_j_;
      next_boundary_ = period_start(period_j_ + 1);
    }
    if (observe) observe(k, a, b);
  }
}

void Bench::run_to_period(std::int64_t j) {
  const std::int64_t target = period_start(j);
  if (target > k) run(target - k);
}

double mean(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0;
  to = std::min(to, v.size());
  for (std::size_t i = from; i < to; ++i) s += v[i];
  return to > from ? s / static_cast<double>(to - from) : 0.0;
}

double max_of(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double m = 0;
  to = std::min(to, v.size());
  for (std::size_t i = from; i < to; ++i) m = std::max(m, v[i]);
  return m;
}

std::int64_t settles_from(const std::vector<double>& v, std::size_t from, double level,
                          std::size_t to) {
  std::int64_t first = -1;
  for (std::size_t i = from; i < std::min(to, v.size()); ++i) {
    if (v[i] <= level) {
      if (first < 0) first = static_cast<std::int64_t>(i);
    } else {
      first = -1;
    }
  }
  return first;
}

std::string fmt(double v, int digits) {
  if (!std::isfinite(v)) return v > 0 ? "inf" : (v < 0 ? "-inf" : "nan");
  char buf[64];
  if (v == std::round(v) && std::abs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  }
  return buf;
}

void transfer_state(const Smlc& from, Smlc& to) {
  auto src = from.coefficients();
  auto dst = to.coefficients();
  std::copy(src.begin(), src.end(), dst.begin());
  to.surface() = from.surface();
  to.clock() = from.clock();
  to.feedback_hold() = from.feedback_hold();
  to.sliding_hold() = from.sliding_hold();
}

}  // namespace smlc::faults::detail
