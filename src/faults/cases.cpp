// The fault cases of issue 7 on the rig of rig.hpp. Each case states its criterion next to the
// numbers it is checked on; the reasons for every threshold are in the comments.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "rig.hpp"
#include "smlc/analysis/convergence.hpp"
#include "smlc/faults/faults.hpp"

namespace smlc::faults {
namespace {

using namespace detail;

// Periods of convergence before a fault: the working SMLC is below 1 % of the PD's RMS from
// period 5 (fig5); 30 periods put it well inside its converged band.
constexpr std::int64_t kFaultPeriod = 30;
// Offset of the fault into its period (samples): mid-period, not on a boundary.
constexpr std::int64_t kFaultOffset = 700;
// The SMLC's converged band, relative to the PD's steady RMS: the fig5 criterion of
// "eliminated" (per-period RMS below 1 % of the PD's).
constexpr double kConvergedFraction = 0.01;

std::string cmd(const std::string& id) { return "smlc faults --only " + id; }

std::vector<double> coefficients(const Smlc& c) {
  return {c.coefficients().begin(), c.coefficients().end()};
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

double max_abs(const std::vector<double>& a) {
  double m = 0;
  for (double v : a) m = std::max(m, std::abs(v));
  return m;
}

// The SMLC's recovery level after a fault: back inside the converged band (1 % of the PD's
// steady RMS), or at twice its own pre-fault RMS if that is larger (a band, since the learned
// error keeps falling geometrically towards round-off and "equal to before" would measure
// that, not the recovery).
double smlc_level(double pre_smlc, double pd_steady) {
  return std::max(2.0 * pre_smlc, kConvergedFraction * pd_steady);
}
// The PD's: within 1 % of its own pre-fault RMS (its steady error is periodic: a fault
// transient decays and the RMS returns to the same value).
double pd_level(double pre_pd) { return 1.01 * pre_pd; }

// Periods after the fault period until the RMS stays within `level` (0: the fault period
// itself is already within); -1: never within the run.
std::int64_t recovery(const std::vector<double>& rms, std::int64_t fault_period, double level) {
  const std::int64_t i = settles_from(rms, static_cast<std::size_t>(fault_period), level);
  return i < 0 ? -1 : i - fault_period;
}

}  // namespace

// --- sensor dropout -----------------------------------------------------------------------

FaultRow sensor_dropout(int samples) {
  FaultRow row;
  row.id = "dropout_" + std::to_string(samples);
  row.title =
      "Sensor dropout, " + std::to_string(samples) + (samples == 1 ? " sample" : " samples");
  row.command = cmd(row.id);
  Bench b(vcm_plant(), d1(), pd_config(), smlc_config());
  const std::int64_t t0 = b.period_start(kFaultPeriod) + kFaultOffset;
  b.run(t0 - b.k);
  const std::vector<double> c_before = coefficients(b.smlc.controller);
  double u_pre_peak_pd = 0, u_pre_peak_smlc = 0;  // |u| peak over the period before the fault
  double u_drop_pd = 0, u_drop_smlc = 0;          // |u| peak during the dropout
  double e_fault_pd = 0, e_fault_smlc = 0;        // |e| peak from the dropout on
  const std::int64_t pre_from = b.period_start(kFaultPeriod - 1);
  b.observe = [&](std::int64_t k, const sim::TickValues& a, const sim::TickValues& s) {
    if (k >= t0 && k < t0 + samples) {
      u_drop_pd = std::max(u_drop_pd, std::abs(a.u_a));
      u_drop_smlc = std::max(u_drop_smlc, std::abs(s.u_a));
    }
    if (k >= t0) {
      e_fault_pd = std::max(e_fault_pd, std::abs(a.e_um));
      e_fault_smlc = std::max(e_fault_smlc, std::abs(s.e_um));
    }
  };
  b.nan_until = t0 + samples;
  b.run(samples);
  const std::vector<double> c_after = coefficients(b.smlc.controller);
  const std::int64_t pd_flagged = b.pd_nonfinite, smlc_flagged = b.smlc_nonfinite;
  b.run_to_period(kFaultPeriod + 20);
  // |u| peak of the period before the fault, recomputed from a twin run (the observer above
  // starts at the fault): the safe output must not exceed what the converged loop commanded.
  {
    Bench twin(vcm_plant(), d1(), pd_config(), smlc_config());
    twin.observe = [&](std::int64_t k, const sim::TickValues& a, const sim::TickValues& s) {
      if (k >= pre_from) {
        u_pre_peak_pd = std::max(u_pre_peak_pd, std::abs(a.u_a));
        u_pre_peak_smlc = std::max(u_pre_peak_smlc, std::abs(s.u_a));
      }
    };
    twin.run(t0 - twin.k);
  }
  const auto f = static_cast<std::size_t>(kFaultPeriod);
  const double pre_pd = mean(b.pd_stats.rms_um, f - 3, f);
  const double pre_smlc = mean(b.smlc_stats.rms_um, f - 3, f);
  const std::int64_t rec_pd = recovery(b.pd_stats.rms_um, kFaultPeriod, pd_level(pre_pd));
  const std::int64_t rec_smlc =
      recovery(b.smlc_stats.rms_um, kFaultPeriod, smlc_level(pre_smlc, pre_pd));
  const bool kept = c_before == c_after;  // bit for bit: nothing learned from a missing sample
  // Stated bounds: the SMLC back in its band within 3 periods (its learned state is intact;
  // only the feedback transient of the hold remains, which the ~755 Hz loop damps within a
  // few ms), the PD within 3 periods; the safe output no larger than the pre-fault peak
  // command (x1.05: the learned feedforward at the current phase plus the held feedback, so
  // it can exceed the last command only by the feedforward's change over the dropout).
  constexpr std::int64_t kMaxPeriods = 3;
  row.pass = kept && pd_flagged == samples && smlc_flagged == samples && rec_pd >= 0 &&
             rec_pd <= kMaxPeriods && rec_smlc >= 0 && rec_smlc <= kMaxPeriods &&
             u_drop_smlc <= 1.05 * u_pre_peak_smlc && u_drop_pd <= 1.05 * u_pre_peak_pd;
  row.injected = "measurement NaN for " + std::to_string(samples) + " consecutive samples (" +
                 fmt(samples * kDt * 1e3) + " ms) in period " + std::to_string(kFaultPeriod + 1) +
                 ", after convergence";
  row.pd = "held its last output (|u| <= " + fmt(u_drop_pd) + " A); status non_finite_input x" +
           std::to_string(pd_flagged) + "; peak |e| " + fmt(e_fault_pd) + " um; back in " +
           std::to_string(rec_pd) + " periods";
  row.smlc = "safe output w~ + held feedback (|u| <= " + fmt(u_drop_smlc) +
             " A); status non_finite_input x" + std::to_string(smlc_flagged) + "; coefficients " +
             (kept ? "unchanged bit for bit" : "CHANGED") + "; peak |e| " + fmt(e_fault_smlc) +
             " um; back in " + std::to_string(rec_smlc) + " periods";
  row.criterion =
      "status reported on every missing sample; learned state unchanged; |u| during "
      "the dropout <= 1.05 x the pre-fault peak |u|; back to the pre-fault level "
      "(PD: 1.01 x its RMS; SMLC: max(2 x its RMS, 1 % of PD's)) within 3 periods";
  row.measured = "pre-fault RMS PD " + fmt(pre_pd) + " um, SMLC " + fmt(pre_smlc) +
                 " um; recovery PD " + std::to_string(rec_pd) + ", SMLC " +
                 std::to_string(rec_smlc) + " periods; pre-fault peak |u| PD " +
                 fmt(u_pre_peak_pd) + " A, SMLC " + fmt(u_pre_peak_smlc) + " A";
  row.values = {
      {"pd_flagged", double(pd_flagged)},          {"smlc_flagged", double(smlc_flagged)},
      {"coefficients_kept", kept ? 1.0 : 0.0},     {"recovery_periods_pd", double(rec_pd)},
      {"recovery_periods_smlc", double(rec_smlc)}, {"u_dropout_peak_smlc_a", u_drop_smlc},
      {"u_pre_peak_smlc_a", u_pre_peak_smlc},      {"peak_error_pd_um", e_fault_pd},
      {"peak_error_smlc_um", e_fault_smlc}};
  return row;
}

// --- encoder glitch -----------------------------------------------------------------------

FaultRow encoder_glitch() {
  FaultRow row;
  row.id = "glitch";
  row.title = "Encoder glitch";
  row.command = cmd(row.id);
  Bench b(vcm_plant(), d1(), pd_config(), smlc_config());
  const std::int64_t t0 = b.period_start(kFaultPeriod) + kFaultOffset;
  b.run_to_period(kFaultPeriod);
  const auto f = static_cast<std::size_t>(kFaultPeriod);
  const double pd_track_peak = b.pd_stats.peak_um[f - 1];  // the track error without learning
  const double amplitude = 100.0 * pd_track_peak;
  b.run(t0 - b.k);
  const std::vector<double> c_before = coefficients(b.smlc.controller);
  const double c_scale = max_abs(c_before);
  double e_peak_pd = 0, e_peak_smlc = 0;
  b.observe = [&](std::int64_t, const sim::TickValues& a, const sim::TickValues& s) {
    e_peak_pd = std::max(e_peak_pd, std::abs(a.e_um));
    e_peak_smlc = std::max(e_peak_smlc, std::abs(s.e_um));
  };
  b.glitch_um = amplitude;
  b.run(1);
  const std::vector<double> c_glitch = coefficients(b.smlc.controller);
  b.run_to_period(kFaultPeriod + 1);
  b.observe = nullptr;  // the peaks: from the glitch to the end of its period
  const std::vector<double> c_1 = coefficients(b.smlc.controller);
  b.run_to_period(kFaultPeriod + 20);
  const std::vector<double> c_20 = coefficients(b.smlc.controller);
  // The direct effect of the outlier on the coefficients (Eq. 13 over the glitch sample and the
  // next one): K_L dt z (s_k + s_k+1); the derivative terms +-A/dt of the two samples cancel up
  // to the change of z between them, leaving about K_L dt z_max Lambda A.
  std::array<int, 8> idx{};
  std::array<double, 8> z{};
  double z_max = 0;
  for (int i = 0; i < 200; ++i) {
    const int n = b.smlc.controller.regressor(i / 200.0, idx, z);
    for (int a = 0; a < n; ++a) z_max = std::max(z_max, z[static_cast<std::size_t>(a)]);
  }
  const double direct = kKL * kDt * z_max * kLambda * amplitude;
  const double dc_1 = max_abs_diff(c_1, c_before);
  const double dc_glitch = max_abs_diff(c_glitch, c_before);
  const double dc_20 = max_abs_diff(c_20, c_before);
  const double pre_pd = mean(b.pd_stats.rms_um, f - 3, f);
  const double pre_smlc = mean(b.smlc_stats.rms_um, f - 3, f);
  const std::int64_t rec_pd = recovery(b.pd_stats.rms_um, kFaultPeriod, pd_level(pre_pd));
  const std::int64_t rec_smlc =
      recovery(b.smlc_stats.rms_um, kFaultPeriod, smlc_level(pre_smlc, pre_pd));
  // Stated bounds: the change of c over the period after the glitch at most 3 x the direct
  // effect (the loop's reaction to the kick adds to it but must not amplify it beyond that:
  // 3 is twice the margin of the measured ratio, see docs/robustness.md); 20 periods later the
  // learning has removed it to 10 % of the direct effect (the learning loop converges by a
  // factor of ~0.3 per period); the error back in its band within 8 periods for the SMLC
  // (the initial convergence takes 5: the glitch's change of c is of the order of c itself)
  // and 3 for the PD.
  row.pass = dc_1 <= 3.0 * direct && dc_20 <= 0.1 * direct && rec_smlc >= 0 && rec_smlc <= 8 &&
             rec_pd >= 0 && rec_pd <= 3;
  row.injected = "one measurement sample + " + fmt(amplitude) +
                 " um (100 x the PD's steady peak track error " + fmt(pd_track_peak) +
                 " um) in period " + std::to_string(kFaultPeriod + 1);
  row.pd = "kick of one sample; peak |e| " + fmt(e_peak_pd) + " um; back in " +
           std::to_string(rec_pd) + " periods";
  row.smlc = "max |dc| " + fmt(dc_1) + " A after one period (c itself " + fmt(c_scale) + " A), " +
             fmt(dc_20) + " A after 20; peak |e| " + fmt(e_peak_smlc) + " um; back in " +
             std::to_string(rec_smlc) + " periods";
  row.criterion =
      "max |dc| after 1 period <= 3 x the direct effect K_L dt z_max Lambda A; "
      "after 20 periods <= 0.1 x it; error back in its band (as dropout) within "
      "8 periods (SMLC), 3 (PD)";
  row.measured = "direct effect " + fmt(direct) + " A; |dc| at the glitch " + fmt(dc_glitch) +
                 " A, 1 period " + fmt(dc_1) + " A, 20 periods " + fmt(dc_20) + " A";
  row.values = {{"amplitude_um", amplitude},
                {"direct_effect_a", direct},
                {"dc_1_period_a", dc_1},
                {"dc_20_periods_a", dc_20},
                {"recovery_periods_pd", double(rec_pd)},
                {"recovery_periods_smlc", double(rec_smlc)}};
  return row;
}

// --- actuator saturation ------------------------------------------------------------------

FaultRow actuator_saturation(double limit_fraction) {
  FaultRow row;
  row.id = "saturation";
  row.title = "Actuator saturation below the disturbance peak";
  row.command = cmd(row.id);
  const double peak = d1_peak_a();
  const double limit = limit_fraction * peak;
  constexpr std::int64_t kOn = 20, kOff = 40, kEnd = 60;
  // Bench a: the SMLC knows its limit (kernel u_limit_a: learning frozen while saturated);
  // bench b: the same SMLC without it (the amplifier clamps, the kernel keeps learning).
  Bench a(vcm_plant(), d1(), pd_config(), smlc_config());
  Bench b(vcm_plant(), d1(), pd_config(), smlc_config());
  a.run_to_period(kOn);
  b.run_to_period(kOn);
  const auto on = static_cast<std::size_t>(kOn);
  const double w_pre = max_of(a.smlc_stats.w_peak_a, on - 3, on);
  const double w_pre_b = max_of(b.smlc_stats.w_peak_a, on - 3, on);
  auto relimit = [](auto& loop, const SmlcConfig& cfg, double harness_limit) {
    Smlc next;
    (void)next.init(cfg, kDt);
    transfer_state(loop.controller, next);
    loop.controller = std::move(next);
    loop.limit_a = harness_limit;
  };
  // PD: the kernel's own limit on a fresh PD with the same derivative memory (the PD has no
  // integral to wind up; it is limited by the amplifier like the SMLC).
  a.pd.limit_a = b.pd.limit_a = limit;
  relimit(a.smlc, smlc_config(kN, kT, limit), limit);
  relimit(b.smlc, smlc_config(kN, kT, 0.0), limit);
  a.run_to_period(kOff);
  b.run_to_period(kOff);
  const auto off = static_cast<std::size_t>(kOff);
  const double w_sat = max_of(a.smlc_stats.w_peak_a, on, off);
  const double w_sat_b = max_of(b.smlc_stats.w_peak_a, on, off);
  const std::int64_t sat_ticks = a.smlc_saturated;
  const double sat_fraction = static_cast<double>(sat_ticks) /
                              static_cast<double>(a.period_start(kOff) - a.period_start(kOn));
  relimit(a.smlc, smlc_config(), 0.0);
  relimit(b.smlc, smlc_config(), 0.0);
  a.pd.limit_a = b.pd.limit_a = 0.0;
  a.run_to_period(kEnd);
  b.run_to_period(kEnd);
  const double pre_pd = mean(a.pd_stats.rms_um, on - 3, on);
  const double pre_smlc = mean(a.smlc_stats.rms_um, on - 3, on);
  const double pre_smlc_b = mean(b.smlc_stats.rms_um, on - 3, on);
  const double sat_rms_pd = mean(a.pd_stats.rms_um, off - 5, off);
  const double sat_rms_smlc = mean(a.smlc_stats.rms_um, off - 5, off);
  const double sat_rms_b = mean(b.smlc_stats.rms_um, off - 5, off);
  const std::int64_t rec_pd = recovery(a.pd_stats.rms_um, kOff, pd_level(pre_pd));
  const std::int64_t rec_smlc = recovery(a.smlc_stats.rms_um, kOff, smlc_level(pre_smlc, pre_pd));
  const std::int64_t rec_b = recovery(b.smlc_stats.rms_um, kOff, smlc_level(pre_smlc_b, pre_pd));
  // No wind-up: the learned feedforward of the limit-aware SMLC stays within 1.1 x what it had
  // learned before (it learns only on unsaturated samples, where the error is what the limit
  // caused elsewhere, not more); back in its band within 8 periods of the limit being lifted
  // (the initial convergence takes 5); the PD (no integral) back within 3.
  row.pass = sat_ticks > 0 && w_sat <= 1.1 * w_pre && rec_smlc >= 0 && rec_smlc <= 8 &&
             rec_pd >= 0 && rec_pd <= 3;
  row.injected = "current limit " + fmt(limit) + " A (" + fmt(limit_fraction) +
                 " x the disturbance peak " + fmt(peak) + " A) for periods " +
                 std::to_string(kOn + 1) + "-" + std::to_string(kOff) + ", then lifted";
  row.pd = "RMS " + fmt(sat_rms_pd) + " um while limited (no integral to wind up); back in " +
           std::to_string(rec_pd) + " periods after the lift";
  row.smlc = "saturated " + fmt(100 * sat_fraction) +
             " % of the samples; learning frozen then: " + "max |w~| " + fmt(w_sat) +
             " A (before " + fmt(w_pre) + " A), RMS " + fmt(sat_rms_smlc) + " um; back in " +
             std::to_string(rec_smlc) +
             " periods. Without the freeze (limit unknown to the kernel): max |w~| " +
             fmt(w_sat_b) + " A (before " + fmt(w_pre_b) + "), RMS " + fmt(sat_rms_b) +
             " um, back in " + std::to_string(rec_b) + " periods";
  row.criterion =
      "max |w~| while limited <= 1.1 x its pre-fault peak (no learning wind-up); "
      "after the lift back in its band within 8 periods (SMLC), 3 (PD)";
  row.measured = "w~ peak ratio " + fmt(w_sat / w_pre) + " (frozen) vs " + fmt(w_sat_b / w_pre_b) +
                 " (not frozen); recovery PD " + std::to_string(rec_pd) + ", SMLC " +
                 std::to_string(rec_smlc) + ", SMLC without freeze " + std::to_string(rec_b) +
                 " periods";
  row.values = {{"limit_a", limit},
                {"w_ratio_frozen", w_sat / w_pre},
                {"w_ratio_not_frozen", w_sat_b / w_pre_b},
                {"saturated_fraction", sat_fraction},
                {"recovery_periods_pd", double(rec_pd)},
                {"recovery_periods_smlc", double(rec_smlc)},
                {"recovery_periods_not_frozen", double(rec_b)}};
  return row;
}

// --- period mismatch and drift --------------------------------------------------------------

FaultRow period_mismatch(double mismatch) {
  FaultRow row;
  const std::string pct = fmt(100 * mismatch, 3);
  row.id = "period_mismatch_" +
           (mismatch >= 0.01 ? fmt(100 * mismatch) : "0" + fmt(1000 * mismatch)) + "pct";
  row.title = "Period mismatch " + pct + " %";
  row.command = cmd(row.id);
  const double f_true = kF0 * (1 + mismatch);
  Bench b(vcm_plant(), d1(f_true), pd_config(), smlc_config());
  constexpr std::int64_t kUpdate = 40, kEnd = 70;
  b.run_to_period(kUpdate);
  const auto u = static_cast<std::size_t>(kUpdate);
  const double pd_rms = mean(b.pd_stats.rms_um, u - 10, u);
  const double before = mean(b.smlc_stats.rms_um, u - 10, u) / pd_rms;
  // The index pulse: the controller is told the true period at run time.
  const bool told = b.smlc.controller.change_period(1.0 / f_true);
  b.run_to_period(kEnd);
  const auto e = static_cast<std::size_t>(kEnd);
  const double after = mean(b.smlc_stats.rms_um, e - 10, e) / mean(b.pd_stats.rms_um, e - 10, e);
  const std::int64_t rec = recovery(b.smlc_stats.rms_um, kUpdate,
                                    kConvergedFraction * mean(b.pd_stats.rms_um, e - 10, e));
  // Without the update the SMLC must never be worse than the PD (ratio < 1) and must not
  // diverge; with it, back below 1 % of the PD (the fig5 criterion) within 10 periods.
  row.pass = told && before < 1.0 && rec >= 0 && rec <= 10 && after <= kConvergedFraction;
  row.injected = "disturbance at " + fmt(f_true, 6) + " Hz, controller T = 1/60 s; at period " +
                 std::to_string(kUpdate + 1) + " an index pulse sets T = 1/" + fmt(f_true, 6) +
                 " s";
  row.pd = "RMS " + fmt(pd_rms) + " um (unaffected)";
  row.smlc = "mismatched: RMS " + fmt(100 * before) +
             " % of PD's; after the period update: " + fmt(100 * after) +
             " % of PD's, below 1 % after " + std::to_string(rec) + " periods";
  row.criterion =
      "mismatched: SMLC RMS < PD's (learning still helps or is harmless); after the "
      "update: < 1 % of PD's within 10 periods";
  row.measured = "SMLC/PD RMS ratio " + fmt(before) + " mismatched, " + fmt(after) + " updated";
  row.values = {
      {"ratio_mismatched", before}, {"ratio_updated", after}, {"recovery_periods", double(rec)}};
  return row;
}

FaultRow period_drift() {
  FaultRow row;
  row.id = "period_drift";
  row.title = "Slow period drift (spindle speed variation)";
  row.command = cmd(row.id);
  // The speed ramps linearly by +2 % over 60 periods (~1 s), updated 10 times per period.
  constexpr double kDrift = 0.02;
  constexpr std::int64_t kStart = 20, kRamp = 60, kEnd = 100;
  Bench fixed(vcm_plant(), d1(), pd_config(), smlc_config());
  Bench pulsed(vcm_plant(), d1(), pd_config(), smlc_config());
  fixed.run_to_period(kStart);
  pulsed.run_to_period(kStart);
  const double per = kFs * kT;  // samples per nominal period
  const std::int64_t step = static_cast<std::int64_t>(per / 10);
  const std::int64_t t_start = fixed.period_start(kStart);
  const std::int64_t t_end = t_start + static_cast<std::int64_t>(kRamp * per);
  const std::int64_t t_stop = fixed.period_start(kEnd);
  double f = kF0;
  double revolution_start_s = static_cast<double>(t_start) * kDt, phase_rev = 0;
  bool ok = true;
  for (std::int64_t t = t_start; t < t_stop; t += step) {
    const double x = std::clamp(
        static_cast<double>(t - t_start) / static_cast<double>(t_end - t_start), 0.0, 1.0);
    const double f_new = kF0 * (1 + kDrift * x);
    if (f_new != f) {
      f = f_new;
      ok = ok && fixed.disturbance.set_frequency(-1, f) && pulsed.disturbance.set_frequency(-1, f);
    }
    const std::int64_t n = std::min(step, t_stop - t);
    fixed.run(n);
    pulsed.run(n);
    // The index pulse: once per revolution of the disturbance, the controller is told the
    // period of the revolution just completed (measured, not the current speed).
    phase_rev += f * static_cast<double>(n) * kDt;
    if (phase_rev >= 1.0) {
      const double now_s = static_cast<double>(t + n) * kDt;
      ok = ok && pulsed.smlc.controller.change_period((now_s - revolution_start_s) / phase_rev);
      revolution_start_s = now_s;
      phase_rev = 0;
    }
  }
  const auto e = static_cast<std::size_t>(kEnd);
  const auto r0 = static_cast<std::size_t>(kStart + 30),
             r1 = static_cast<std::size_t>(kStart + kRamp);
  const double pd_ramp = mean(fixed.pd_stats.rms_um, r0, r1);
  const double ratio_fixed = mean(fixed.smlc_stats.rms_um, r0, r1) / pd_ramp;
  const double ratio_pulsed = mean(pulsed.smlc_stats.rms_um, r0, r1) / pd_ramp;
  const double pd_end = mean(fixed.pd_stats.rms_um, e - 10, e);
  const double end_fixed = mean(fixed.smlc_stats.rms_um, e - 10, e) / pd_end;
  const double end_pulsed = mean(pulsed.smlc_stats.rms_um, e - 10, e) / pd_end;
  // During the ramp the index-pulse update must keep the SMLC below 5 % of the PD (a lagging
  // period estimate of one revolution leaves a residual that grows with the drift rate; 5 % is
  // 5x the converged band), and after it back below 1 %; the fixed-T SMLC must at least not be
  // worse than the PD.
  row.pass = ok && ratio_pulsed <= 0.05 && end_pulsed <= kConvergedFraction && ratio_fixed < 1.0;
  row.injected = "disturbance speed ramped +2 % over 60 periods (60 -> 61.2 Hz), then constant";
  row.pd = "RMS " + fmt(pd_ramp) + " um during the ramp, " + fmt(pd_end) + " um at 61.2 Hz";
  row.smlc = "T fixed: " + fmt(100 * ratio_fixed) + " % of PD's during the ramp, " +
             fmt(100 * end_fixed) +
             " % after; T from an index pulse each revolution: " + fmt(100 * ratio_pulsed) +
             " % during, " + fmt(100 * end_pulsed) + " % after";
  row.criterion =
      "with the index pulse: < 5 % of PD's during the ramp, < 1 % after; fixed T: < "
      "PD's";
  row.measured = "SMLC/PD ratio during ramp fixed " + fmt(ratio_fixed) + ", pulsed " +
                 fmt(ratio_pulsed) + "; after ramp fixed " + fmt(end_fixed) + ", pulsed " +
                 fmt(end_pulsed);
  row.values = {{"ratio_ramp_fixed", ratio_fixed},
                {"ratio_ramp_pulsed", ratio_pulsed},
                {"ratio_end_fixed", end_fixed},
                {"ratio_end_pulsed", end_pulsed}};
  return row;
}

// --- sudden disturbance change --------------------------------------------------------------

namespace {
FaultRow disturbance_change(bool amplitude) {
  FaultRow row;
  row.id = amplitude ? "disturbance_step" : "disturbance_phase_jump";
  row.title = amplitude ? "Disturbance amplitude step x2" : "Disturbance phase jump pi/2";
  row.command = cmd(row.id);
  Bench b(vcm_plant(), d1(), pd_config(), smlc_config());
  b.run_to_period(kFaultPeriod);
  const bool ok =
      amplitude ? b.disturbance.scale(-1, 2.0) : b.disturbance.phase_jump(-1, std::numbers::pi / 2);
  b.run_to_period(kFaultPeriod + 30);
  const auto f = static_cast<std::size_t>(kFaultPeriod);
  const std::size_t e = b.pd_stats.rms_um.size();
  const double pd_new = mean(b.pd_stats.rms_um, e - 10, e);
  const double pd_old = mean(b.pd_stats.rms_um, f - 3, f);
  const std::int64_t rec = recovery(b.smlc_stats.rms_um, kFaultPeriod, kConvergedFraction * pd_new);
  // Initial convergence (the same criterion from a cold start) for reference.
  const std::int64_t first =
      settles_from(b.smlc_stats.rms_um, 0, kConvergedFraction * pd_old, f) + 1;  // 1-based
  const double jump_rms = b.smlc_stats.rms_um[f];
  // Re-convergence within 8 periods: the first convergence takes ~5 from zero; a change of
  // the same size as the disturbance should take no longer (the loop is linear), 8 leaves
  // room for the periods over which the error is not yet in the 1 % band.
  row.pass = ok && rec >= 0 && rec <= 8;
  row.injected = amplitude ? "every periodic component x2 at the start of period " +
                                 std::to_string(kFaultPeriod + 1)
                           : "phase of the disturbance +pi/2 rad (harmonic h: +h pi/2) at the "
                             "start of period " +
                                 std::to_string(kFaultPeriod + 1);
  row.pd = "RMS " + fmt(pd_old) + " -> " + fmt(pd_new) + " um";
  row.smlc = "RMS " + fmt(jump_rms) + " um in the period of the change, below 1 % of PD's after " +
             std::to_string(rec) + " periods (first convergence: " + std::to_string(first) + ")";
  row.criterion = "re-converged (< 1 % of PD's RMS) within 8 periods";
  row.measured = "re-convergence " + std::to_string(rec) + " periods; first convergence " +
                 std::to_string(first) + " periods";
  row.values = {{"reconvergence_periods", double(rec)},
                {"first_convergence_periods", double(first)}};
  return row;
}
}  // namespace

FaultRow disturbance_amplitude_step() { return disturbance_change(true); }
FaultRow disturbance_phase_jump() { return disturbance_change(false); }

// --- plant variation -------------------------------------------------------------------------

std::vector<FaultRow> plant_variation() {
  std::vector<FaultRow> rows;
  const double res[] = {0.85, 1.0, 1.15};
  const double gain[] = {0.9, 1.0, 1.1};
  for (const int n : {kN, 34}) {
    FaultRow row;
    row.id = "plant_variation_N" + std::to_string(n);
    row.title = "Plant variation (N = " + std::to_string(n) + ")";
    row.command = cmd(row.id);
    int agree = 0, total = 0, converge = 0;
    std::string table;
    double pd_worst = 0;
    for (double rf : res) {
      for (double gf : gain) {
        const StateSpace plant = vcm_plant(rf, gf);
        analysis::ConvergenceInputs in;
        in.plant = plant;
        in.sample_rate_hz = kFs;
        in.smlc = smlc_config(n);
        const analysis::ExactCheck ex = analysis::exact_check(in);
        const bool predicted = ex.factor_per_period < 1.0 && ex.feedback_factor_per_period < 1.0;
        Bench b(plant, d1(), pd_config(), smlc_config(n));
        constexpr std::int64_t kPeriods = 120;
        b.run_to_period(kPeriods);
        const std::vector<double>& r = b.smlc_stats.rms_um;
        const std::size_t m = r.size();
        const double pd_rms = mean(b.pd_stats.rms_um, m - 10, m);
        const double late = mean(r, m - 10, m), earlier = mean(r, m - 50, m - 40);
        const bool finite = std::isfinite(late);
        // Simulated: converges when the last 10 periods are below 1 % of the PD and have not
        // grown by more than 1 % over the 40 periods before (a factor of 1.0003 per period; at
        // the round-off floor the RMS is stationary); a slow divergence at a factor of 1.007
        // grows it by 32 %.
        const bool sim_converges =
            finite && late <= kConvergedFraction * pd_rms && late <= 1.01 * earlier;
        // Converged to its residual (the basis cannot represent d1 exactly, nor does round-off
        // vanish): the RMS is flat, and the factor shows in the prediction only.
        const bool at_floor = sim_converges && late >= 0.99 * earlier;
        const double measured_rate =
            finite && earlier > 0 ? std::pow(late / earlier, 1.0 / 40) : INFINITY;
        agree += predicted == sim_converges;
        converge += sim_converges;
        ++total;
        pd_worst = std::max(pd_worst, ex.feedback_factor_per_period);
        table += (table.empty() ? "" : "; ") + std::string("res x") + fmt(rf) + " k x" + fmt(gf) +
                 ": predicted " + fmt(ex.factor_per_period, 4) +
                 (predicted ? " (conv)" : " (div)") + ", simulated " +
                 (at_floor ? "flat at its residual " + fmt(late) + " um" : fmt(measured_rate, 4)) +
                 (sim_converges ? " (conv)" : " (div)");
        row.values["predicted_res" + fmt(rf) + "_k" + fmt(gf)] = ex.factor_per_period;
        row.values["simulated_res" + fmt(rf) + "_k" + fmt(gf)] = measured_rate;
      }
    }
    row.pass = agree == total;
    row.injected =
        "resonances f1, f2 x {0.85, 1, 1.15} and gain k x {0.9, 1, 1.1} (9 plants); "
        "gains designed on the nominal plant, N = " +
        std::to_string(n) + ", K_L = 0.1";
    row.pd = "stable on all 9 (worst feedback factor per period " + fmt(pd_worst, 3) + ")";
    row.smlc = std::to_string(converge) + " of 9 converge in simulation; prediction agrees on " +
               std::to_string(agree) + " of 9";
    row.criterion =
        "the exact convergence factor of the analysis (< 1: converges) agrees with "
        "the simulation (120 periods: last 10 below 1 % of PD's and not growing by > 1 % over 40) "
        "on "
        "every plant";
    row.measured =
        "factor per period, predicted and simulated (RMS ratio^(1/40) over periods "
        "71-80 to 111-120): " +
        table;
    row.values["agree"] = agree;
    row.values["converge"] = converge;
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace smlc::faults
