// The IEEJ benchmark's time-domain loop: the baseline's fixed structure (PID at Ts, four notches
// and the plant at Tu = Ts/2 with the exact 10 us delay), its disturbances from seeded streams,
// the SMLC plug-in, and the protocol's metrics. Setup allocates; the sample loop does not.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>

#include "smlc/benchmark/ieej.hpp"
#include "smlc/disturbance/random.hpp"
#include "smlc/kernel/smlc.hpp"

namespace smlc::ieej {

namespace {

constexpr int kHalf = kSectors / 2;
constexpr double kSensorSigma = 0.015;    // track per Ts sample
constexpr double kForceSigma = 1.414e-4;  // A per Tu sample
constexpr double kDiscardS = 0.010;       // the protocol discards t < 10 ms
constexpr double kDivergedTrack = 1e3;    // |PES| beyond this: the loop diverged
constexpr std::array<double, 9> kFlutterHz = {750, 780, 900, 1020, 1080, 1230, 1800, 3000, 5000};
constexpr std::array<double, 9> kFlutterZeta = {.01, .01, .01, .01, .005, .01, .005, .002, .002};
constexpr std::array<double, 9> kFlutterAmp = {.09, .17, .20, .17, .06, .09, .06, .06, .12};

// A second-order block x+ = Phi x + g0 u + g1 u_prev, y = c0 x0 + c1 x1.
struct Mode {
  double p00, p01, p10, p11, g00, g01, g10, g11, c0, c1;
};

Mode plant_mode(const IeejModel& m, int i) {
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

Mode flutter_mode(int f) {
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

struct Notch {
  double a00, a01, b0, c0, c1, d;
};
constexpr std::array<Notch, 4> kNotches = {{{1.606, -0.8177, 0.935, -0.1059, 0.1206, 0.935},
                                            {1.533, -0.8506, 0.9308, -0.1097, 0.1333, 0.9308},
                                            {0.8627, -0.4936, 0.7434, -0.2204, 0.4382, 0.7434},
                                            {0.2247, -0.4117, 0.6945, 0.01887, 0.5033, 0.6945}}};
constexpr double kPidB0 = 72.0 / 1665.0, kPidB1 = -141.95 / 1665.0, kPidB2 = 70.0 / 1665.0;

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
  const Eigen::EigenSolver<Matrix> es(mono, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

CaseMetrics simulate_case(const IeejModel& m, const std::vector<double>& table,
                          const PlugInConfig* plugin, const RunOptions& o) {
  if (table.size() != static_cast<std::size_t>(kSectors)) {
    throw std::invalid_argument("rro table: must have 220 values");
  }
  if (o.revolutions < 2) throw std::invalid_argument("revolutions: must be >= 2");
  // --- setup (allocates)
  std::array<Mode, kModes> modes{};
  for (int i = 0; i < kModes; ++i) modes[static_cast<std::size_t>(i)] = plant_mode(m, i);
  std::array<Mode, 9> flutter{};
  for (int f = 0; f < 9; ++f) flutter[static_cast<std::size_t>(f)] = flutter_mode(f);
  const std::vector<double> rro =
      o.harmonics ? repeatable_runout(table, o.seed, m.case_number) : table;
  const std::uint64_t base = derive_seed(o.seed, static_cast<std::uint64_t>(m.case_number));
  PortableNormal sensor(derive_seed(base, 0)), force(derive_seed(base, 1));
  std::array<PortableNormal, 9> flutter_rng;
  for (int f = 0; f < 9; ++f)
    flutter_rng[static_cast<std::size_t>(f)].seed(derive_seed(base, 2 + f));
  Regressor reg;
  std::vector<double> coeff;
  double kl_dt = 0, leak_dt = 0;
  int lead = 0;
  if (plugin) {
    reg = make_regressor(*plugin);
    coeff.assign(static_cast<std::size_t>(plugin->N), 0.0);
    kl_dt = plugin->KL * kSampleTimeS;
    leak_dt = plugin->leakage_per_s * kSampleTimeS * plugin->N;
    lead = plugin->lead_samples;
  }
  const long total = static_cast<long>(o.revolutions) * kSectors;
  std::vector<double> pes(static_cast<std::size_t>(total), 0.0);
  std::array<double, 2 * kModes> x{};
  std::array<double, 18> xf{};
  std::array<double, 8> xn{};
  double u_prev = 0, s1 = 0, s2 = 0;
  CaseMetrics r;
  r.case_number = m.case_number;
  r.controller = plugin ? "smlc" : "baseline";
  // --- the sample loop (no allocation)
  long k = 0;
  for (; k < total; ++k) {
    const int sector = static_cast<int>(k % kSectors);
    double y = 0;
    for (int i = 0; i < kModes; ++i) y += x[static_cast<std::size_t>(2 * i)];
    double fl = 0, sn = 0;
    if (o.noise) {
      for (std::size_t f = 0; f < 9; ++f) {
        const Mode& q = flutter[f];
        double& a = xf[2 * f];
        double& b = xf[2 * f + 1];
        fl += q.c0 * a + q.c1 * b;
        const double u = kFlutterAmp[f] * flutter_rng[f]();
        const double a2 = q.p00 * a + q.p01 * b + q.g00 * u;
        b = q.p10 * a + q.p11 * b + q.g01 * u;
        a = a2;
      }
      sn = kSensorSigma * sensor();
    }
    const double p = y + fl + sn + rro[static_cast<std::size_t>(sector)];
    pes[static_cast<std::size_t>(k)] = p;
    if (!std::isfinite(p) || std::abs(p) > kDivergedTrack) {
      r.stable = false;
      break;
    }
    const double e = -p;
    // PID, transposed direct form II of (b0 + b1 z^-1 + b2 z^-2) / (1 - z^-1).
    const double u_pid = kPidB0 * e + s1;
    s1 = kPidB1 * e + u_pid + s2;
    s2 = kPidB2 * e;
    double w = 0;
    if (plugin) {
      const std::size_t now = static_cast<std::size_t>(sector * reg.active);
      for (int a = 0; a < reg.active; ++a) {
        w += coeff[static_cast<std::size_t>(reg.first[now + a])] * reg.z[now + a];
      }
      // c_i <- c_i - K_L dt z_i(t - lead dt) s, with s = -u_pid (the map w -> u_pid is -T).
      const std::size_t lag =
          static_cast<std::size_t>((sector - lead + kSectors) % kSectors * reg.active);
      for (int a = 0; a < reg.active; ++a) {
        double& c = coeff[static_cast<std::size_t>(reg.first[lag + a])];
        const double z = reg.z[lag + a];
        c += kl_dt * z * u_pid - leak_dt * z * c;
      }
    }
    const double v = u_pid + w;
    for (int sub = 0; sub < 2; ++sub) {
      double in = v;
      for (std::size_t j = 0; j < 4; ++j) {
        const Notch& q = kNotches[j];
        const double out = q.c0 * xn[2 * j] + q.c1 * xn[2 * j + 1] + q.d * in;
        const double x0 = q.a00 * xn[2 * j] + q.a01 * xn[2 * j + 1] + q.b0 * in;
        xn[2 * j + 1] = xn[2 * j];
        xn[2 * j] = x0;
        in = out;
      }
      const double u = in + (o.noise ? kForceSigma * force() : 0.0);
      for (std::size_t i = 0; i < static_cast<std::size_t>(kModes); ++i) {
        const Mode& q = modes[i];
        const double a = x[2 * i], b = x[2 * i + 1];
        x[2 * i] = q.p00 * a + q.p01 * b + q.g00 * u + q.g10 * u_prev;
        x[2 * i + 1] = q.p10 * a + q.p11 * b + q.g01 * u + q.g11 * u_prev;
      }
      u_prev = u;
    }
  }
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

}  // namespace smlc::ieej
