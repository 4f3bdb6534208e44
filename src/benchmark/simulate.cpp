// The IEEJ benchmark's time-domain runs: the baseline's fixed structure (PID at Ts, four notches
// and the plant at Tu = Ts/2 with the exact 10 us delay), its disturbances from seeded streams,
// the SMLC plug-in (the loop itself: case_loop.hpp), and the protocol's metrics. Setup
// allocates; the sample loop does not.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <optional>
#include <span>
#include <stdexcept>

#include "../lti/detail.hpp"
#include "case_loop.hpp"
#include "smlc/batch/batch.hpp"
#include "smlc/benchmark/ieej.hpp"
#include "smlc/disturbance/random.hpp"
#include "smlc/kernel/smlc.hpp"

namespace smlc::ieej {

using detail::CaseSetup;
using detail::Mode;
using detail::PluginSetup;

namespace {

constexpr int kHalf = kSectors / 2;
constexpr double kDiscardS = 0.010;  // the protocol discards t < 10 ms
constexpr std::array<double, 9> kFlutterHz = {750, 780, 900, 1020, 1080, 1230, 1800, 3000, 5000};
constexpr std::array<double, 9> kFlutterZeta = {.01, .01, .01, .01, .005, .01, .005, .002, .002};

Mode<double> plant_mode(const IeejModel& m, int i) {
  const double w = 2.0 * M_PI * m.fn_hz[static_cast<std::size_t>(i)];
  Matrix a(2, 2), b(2, 1), c(1, 2);
  a << 0, 1, -w * w, -2.0 * m.zeta[static_cast<std::size_t>(i)] * w;
  b << 0, m.g[static_cast<std::size_t>(i)] * kForceGain * m.loop_gain;
  c << 1, 0;
  const StateSpace d =
      c2d_with_input_delay(StateSpace(a, b, c, Matrix::Zero(1, 1)), kFastSampleTimeS, m.delay_s);
  if (d.nstates() != 3) throw std::logic_error("ieej plant mode: expected one stored input");
  return {d.A()(0, 0), d.A()(0, 1), d.A()(1, 0), d.A()(1, 1), d.B()(0, 0),
          d.B()(1, 0), d.A()(0, 2), d.A()(1, 2), 1.0,         0.0};
}

Mode<double> flutter_mode(int f) {
  const std::size_t i = static_cast<std::size_t>(f);
  const double w = 2.0 * M_PI * kFlutterHz[i];
  const double z = kFlutterZeta[i];
  Matrix a(2, 2), b(2, 1), c(1, 2);
  a << 0, 1, -w * w, -2.0 * z * w;
  b << 0, 2.0 * z * w * w;
  c << 1, 0;
  const StateSpace d = c2d(StateSpace(a, b, c, Matrix::Zero(1, 1)), kSampleTimeS);
  return {d.A()(0, 0), d.A()(0, 1), d.A()(1, 0), d.A()(1, 1), d.B()(0, 0),
          d.B()(1, 0), 0,           0,           d.C()(0, 0), d.C()(0, 1)};
}

}  // namespace

PlugInConfig tuned_plugin() {
  // Chosen with plugin_floquet_factor on all 30 cases and the protocol at R = 200
  // (docs/benchmark.md): N = 40 (knots every 5.5 sectors: harmonics to ~2.4 kHz), a
  // triangular kernel of span 2 h (smooths the learning signal and the basis' images near the
  // 6.97 kHz mode of the -15 % cases), lead 4 samples (the phase of T above 1.5 kHz), and the
  // gain at which NRPE stays within 3 % of the baseline's.
  PlugInConfig p;
  p.N = 40;
  p.sp_over_h = 2.0;
  p.lead_samples = 4;
  p.KL = 800.0;
  p.leakage_per_s = 0.0;
  return p;
}

Regressor make_regressor(const PlugInConfig& p) {
  SmlcConfig c;
  c.KL = 1.0;
  c.N = p.N;
  c.period_s = kSectors * kSampleTimeS;
  c.sp_s = p.sp_over_h * c.period_s / p.N;
  SlidingModeLearningController<double, 1> ctrl;
  if (ctrl.init(c, kSampleTimeS) != InitStatus::kOk) {
    throw std::invalid_argument("SMLC plug-in: N = " + std::to_string(p.N) +
                                ", sp/h = " + std::to_string(p.sp_over_h) +
                                ": invalid basis (N 2..220, sp/h 0..N)");
  }
  Regressor r;
  r.N = p.N;
  r.active = ctrl.active_count();
  r.first.resize(static_cast<std::size_t>(kSectors * r.active));
  r.z.resize(static_cast<std::size_t>(kSectors * r.active));
  for (int k = 0; k < kSectors; ++k) {
    const auto off = static_cast<std::size_t>(k * r.active);
    ctrl.regressor(static_cast<double>(k) / kSectors,
                   std::span<int>(r.first.data() + off, static_cast<std::size_t>(r.active)),
                   std::span<double>(r.z.data() + off, static_cast<std::size_t>(r.active)));
  }
  return r;
}

double plugin_floquet_factor(const IeejModel& m, const PlugInConfig& p) {
  const Regressor reg = make_regressor(p);
  const StateSpace g = baseline_path(m);
  const StateSpace pid = baseline_pid();
  const int ng = g.nstates(), np = pid.nstates(), nx = ng + np, n = nx + p.N;
  // Closed loop with input w (before the notches) and output u_pid (e = -y, D_g = 0).
  Matrix acl = Matrix::Zero(nx, nx);
  Matrix bcl = Matrix::Zero(nx, 1);
  Matrix cu = Matrix::Zero(1, nx);
  cu.leftCols(ng) = -pid.D()(0, 0) * g.C();
  cu.rightCols(np) = pid.C();
  acl.topLeftCorner(ng, ng) = g.A() + g.B() * cu.leftCols(ng);
  acl.topRightCorner(ng, np) = g.B() * cu.rightCols(np);
  acl.bottomLeftCorner(np, ng) = -pid.B() * g.C();
  acl.bottomRightCorner(np, np) = pid.A();
  bcl.topRows(ng) = g.B();
  const double kl_dt = p.KL * kSampleTimeS;
  const double leak_dt = p.leakage_per_s * kSampleTimeS * p.N;
  Matrix mono = Matrix::Identity(n, n);
  Matrix px(nx, n);
  Eigen::RowVectorXd zc(n), up(n);
  for (int k = 0; k < kSectors; ++k) {
    const auto now = static_cast<std::size_t>(k * reg.active);
    const auto lag = static_cast<std::size_t>(((k - p.lead_samples) % kSectors + kSectors) %
                                              kSectors * reg.active);
    zc.setZero();
    for (int a = 0; a < reg.active; ++a) {
      zc += reg.z[now + a] * mono.row(nx + reg.first[now + a]);
    }
    up.noalias() = cu * mono.topRows(nx);
    px.noalias() = acl * mono.topRows(nx);
    px.noalias() += bcl * zc;
    mono.topRows(nx) = px;
    for (int a = 0; a < reg.active; ++a) {
      const int i = nx + reg.first[lag + a];
      const double z = reg.z[lag + a];
      mono.row(i) += kl_dt * z * up - leak_dt * z * mono.row(i);
    }
  }
  // Far beyond the divergence limit the monodromy matrix leaves the double range (or the
  // eigenvalues do not converge): no factor then.
  const std::optional<ComplexVector> ev = smlc::detail::try_eigenvalues(mono);
  return ev ? ev->cwiseAbs().maxCoeff() : -1.0;
}

namespace {

void check_run(const std::vector<double>& table, const RunOptions& o) {
  if (table.size() != static_cast<std::size_t>(kSectors)) {
    throw std::invalid_argument("rro table: must have 220 values");
  }
  if (o.revolutions < 2) throw std::invalid_argument("revolutions: must be >= 2");
}

// Case m's part of the loop (allocates): its modes, its runout, its streams seeded from
// (seed, case) only, so that both controllers see the same noise.
void setup_case(const IeejModel& m, const std::vector<double>& table, const RunOptions& o,
                CaseSetup& c) {
  for (int i = 0; i < kModes; ++i) c.modes[static_cast<std::size_t>(i)] = plant_mode(m, i);
  c.rro = o.harmonics ? repeatable_runout(table, o.seed, m.case_number) : table;
  const std::uint64_t base = derive_seed(o.seed, static_cast<std::uint64_t>(m.case_number));
  c.sensor.seed(derive_seed(base, 0));
  c.force.seed(derive_seed(base, 1));
  for (int f = 0; f < 9; ++f) c.flutter[static_cast<std::size_t>(f)].seed(derive_seed(base, 2 + f));
}

std::array<Mode<double>, 9> flutter_modes() {
  std::array<Mode<double>, 9> flutter{};
  for (int f = 0; f < 9; ++f) flutter[static_cast<std::size_t>(f)] = flutter_mode(f);
  return flutter;
}

std::optional<PluginSetup> setup_plugin(const PlugInConfig* plugin) {
  if (!plugin) return std::nullopt;
  PluginSetup p;
  p.reg = make_regressor(*plugin);
  p.kl_dt = plugin->KL * kSampleTimeS;
  p.leak_dt = plugin->leakage_per_s * kSampleTimeS * plugin->N;
  p.lead = plugin->lead_samples;
  return p;
}

// The protocol's metrics of one case from its PES (`stopped` >= 0: it diverged there).
CaseMetrics case_metrics(const IeejModel& m, bool learn, const RunOptions& o,
                         const std::vector<double>& pes, long stopped);

}  // namespace

CaseMetrics simulate_case(const IeejModel& m, const std::vector<double>& table,
                          const PlugInConfig* plugin, const RunOptions& o) {
  check_run(table, o);
  // --- setup (allocates)
  CaseSetup c;
  setup_case(m, table, o, c);
  const std::optional<PluginSetup> p = setup_plugin(plugin);
  const long total = static_cast<long>(o.revolutions) * kSectors;
  std::vector<double> pes(static_cast<std::size_t>(total), 0.0);
  // --- the sample loop (no allocation)
  std::array<long, 1> stopped{};
  detail::run_loop<double>({&c}, p ? &*p : nullptr, flutter_modes(), o.noise, total, {pes.data()},
                           stopped);
  return case_metrics(m, plugin != nullptr, o, pes, stopped[0]);
}

namespace {

template <int W>
void simulate_group(std::span<const IeejModel> models, const std::vector<double>& table,
                    const PluginSetup* plugin, const RunOptions& o,
                    const std::array<Mode<double>, 9>& flutter, std::vector<CaseMetrics>& out) {
  const long total = static_cast<long>(o.revolutions) * kSectors;
  std::array<CaseSetup, W> cs;
  std::array<CaseSetup*, W> lanes{};
  std::vector<std::vector<double>> pes(W);
  std::array<double*, W> rows{};
  const int real = static_cast<int>(models.size());
  for (int l = 0; l < W; ++l) {
    const auto ul = static_cast<std::size_t>(l);
    // Spare lanes run the group's last case again (results discarded).
    setup_case(models[static_cast<std::size_t>(std::min(l, real - 1))], table, o, cs[ul]);
    lanes[ul] = &cs[ul];
    pes[ul].assign(static_cast<std::size_t>(total), 0.0);
    rows[ul] = pes[ul].data();
  }
  std::array<long, W> stopped{};
  detail::run_loop_lanes(lanes, plugin, flutter, o.noise, total, rows, stopped);
  for (int l = 0; l < real; ++l) {
    const auto ul = static_cast<std::size_t>(l);
    out.push_back(case_metrics(models[ul], plugin != nullptr, o, pes[ul], stopped[ul]));
  }
}

}  // namespace

int simulate_lanes(std::string_view isa) {
  if (!isa.empty()) {
    const std::string problem = batch::batch_isa_problem(isa);
    if (!problem.empty()) throw std::invalid_argument(problem);
  }
  return batch::batch_lanes(isa);
}

std::vector<CaseMetrics> simulate_cases(std::span<const IeejModel> models,
                                        const std::vector<double>& table,
                                        const PlugInConfig* plugin, const RunOptions& o,
                                        std::string_view isa) {
  check_run(table, o);
  const auto w = static_cast<std::size_t>(simulate_lanes(isa));
  const std::optional<PluginSetup> p = setup_plugin(plugin);
  const std::array<Mode<double>, 9> flutter = flutter_modes();
  std::vector<CaseMetrics> out;
  out.reserve(models.size());
  for (std::size_t first = 0; first < models.size(); first += w) {
    const std::span<const IeejModel> g = models.subspan(first, std::min(w, models.size() - first));
    const PluginSetup* ps = p ? &*p : nullptr;
#if defined(SMLC_SANITIZE)
    simulate_group<2>(g, table, ps, o, flutter, out);
#else
    if (w == 8) {
      simulate_group<8>(g, table, ps, o, flutter, out);
    } else if (w == 4) {
      simulate_group<4>(g, table, ps, o, flutter, out);
    } else {
      simulate_group<2>(g, table, ps, o, flutter, out);
    }
#endif
  }
  return out;
}

namespace {

CaseMetrics case_metrics(const IeejModel& m, bool learn, const RunOptions& o,
                         const std::vector<double>& pes, long stopped) {
  const long total = static_cast<long>(o.revolutions) * kSectors;
  CaseMetrics r;
  r.case_number = m.case_number;
  r.controller = learn ? "smlc" : "baseline";
  r.stable = stopped < 0;
  if (!r.stable) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    r.nrpe_3sigma_pct = r.rpe_pp_pct = r.pes_3sigma_pct = nan;
    r.harmonic_amp_pct.fill(nan);
    return r;
  }
  // --- the protocol's metrics
  const long k0 = static_cast<long>(std::ceil(kDiscardS / kSampleTimeS - 1e-9));
  const long revs = (total - k0) / kSectors;
  r.revolutions_used = static_cast<int>(revs);
  std::vector<double> rpe(kSectors, 0.0), var(kSectors, 0.0);
  double sum = 0;
  for (long i = 0; i < revs * kSectors; ++i) {
    const double v = 100.0 * pes[static_cast<std::size_t>(k0 + i)];
    rpe[static_cast<std::size_t>(i % kSectors)] += v / static_cast<double>(revs);
    sum += v;
  }
  const double mean = sum / static_cast<double>(revs * kSectors);
  double sq = 0;
  for (long i = 0; i < revs * kSectors; ++i) {
    const double v = 100.0 * pes[static_cast<std::size_t>(k0 + i)];
    const double d = v - rpe[static_cast<std::size_t>(i % kSectors)];
    var[static_cast<std::size_t>(i % kSectors)] += d * d;
    sq += (v - mean) * (v - mean);
  }
  double mean_var = 0;
  for (double& v : var) mean_var += v / static_cast<double>(revs - 1) / kSectors;
  r.nrpe_3sigma_pct = 3.0 * std::sqrt(mean_var);
  r.pes_3sigma_pct = 3.0 * std::sqrt(sq / static_cast<double>(revs * kSectors - 1));
  r.rpe_pp_pct =
      *std::max_element(rpe.begin(), rpe.end()) - *std::min_element(rpe.begin(), rpe.end());
  for (int h = 1; h <= 3; ++h) {
    std::complex<double> s = 0;
    for (int j = 0; j < kSectors; ++j)
      s += rpe[j] * std::polar(1.0, -2.0 * M_PI * h * j / kSectors);
    r.harmonic_amp_pct[static_cast<std::size_t>(h - 1)] = 2.0 * std::abs(s) / kSectors;
  }
  if (o.keep_rpe) {
    r.rpe_pct = rpe;
    // The NRPE spectrum over the last min(revs, 100) revolutions: mean |DFT|^2 / 220 per bin.
    const long use = std::min<long>(revs, 100);
    std::vector<double> cs(kSectors), sn(kSectors);
    for (int j = 0; j < kSectors; ++j) {
      cs[static_cast<std::size_t>(j)] = std::cos(2.0 * M_PI * j / kSectors);
      sn[static_cast<std::size_t>(j)] = std::sin(2.0 * M_PI * j / kSectors);
    }
    r.nrpe_psd.assign(kHalf + 1, 0.0);
    for (long rv = revs - use; rv < revs; ++rv) {
      const std::size_t off = static_cast<std::size_t>(k0 + rv * kSectors);
      for (int kk = 0; kk <= kHalf; ++kk) {
        double re = 0, im = 0;
        for (int j = 0; j < kSectors; ++j) {
          const double d = 100.0 * pes[off + j] - rpe[j];
          const std::size_t ph = static_cast<std::size_t>(kk * j % kSectors);
          re += d * cs[ph];
          im -= d * sn[ph];
        }
        r.nrpe_psd[static_cast<std::size_t>(kk)] += (re * re + im * im) / kSectors / use;
      }
    }
  }
  return r;
}

}  // namespace

}  // namespace smlc::ieej
