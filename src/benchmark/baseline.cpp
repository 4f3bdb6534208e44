// The IEEJ benchmark's baseline loop in the frequency domain (PID at Ts, notches and plant at
// Tu, exact delay), its margins, and IEEJ.md's cancellation bound.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

#include "smlc/benchmark/ieej.hpp"
#include "smlc/disturbance/random.hpp"

namespace smlc::ieej {

namespace {
constexpr int kHalf = kSectors / 2;
constexpr double kRevolutionHz = kRpm / 60.0;

StateSpace notch(double a00, double a01, double b0, double c0, double c1, double d) {
  Matrix a(2, 2), b(2, 1), c(1, 2), dd(1, 1);
  a << a00, a01, 1, 0;
  b << b0, 0;
  c << c0, c1;
  dd << d;
  return StateSpace(a, b, c, dd, kFastSampleTimeS);
}
}  // namespace

StateSpace baseline_pid() {
  Vector num(3), den(3);
  num << 72.0 / 1665.0, -141.95 / 1665.0, 70.0 / 1665.0;
  den << 1.0, -1.0, 0.0;
  return ss(tf(num, den, kSampleTimeS));
}

StateSpace baseline_notches() {
  StateSpace n = notch(1.606, -0.8177, 0.935, -0.1059, 0.1206, 0.935);
  n = series(n, notch(1.533, -0.8506, 0.9308, -0.1097, 0.1333, 0.9308));
  n = series(n, notch(0.8627, -0.4936, 0.7434, -0.2204, 0.4382, 0.7434));
  return series(n, notch(0.2247, -0.4117, 0.6945, 0.01887, 0.5033, 0.6945));
}

StateSpace held_ts_equivalent(const StateSpace& fast) {
  const Matrix i = Matrix::Identity(fast.nstates(), fast.nstates());
  const Matrix a2 = fast.A() * fast.A();
  const Matrix b2 = (fast.A() + i) * fast.B();
  return StateSpace(a2, b2, fast.C(), fast.D(), 2.0 * fast.dt());
}

StateSpace baseline_path(const IeejModel& m) {
  return held_ts_equivalent(series(baseline_notches(), ieej_discrete(m, kFastSampleTimeS)));
}

StateSpace baseline_loop(const IeejModel& m) { return series(baseline_pid(), baseline_path(m)); }

namespace {

// The loop's response from its eigendecomposition, L(z) = C V (z I - Lambda)^-1 V^-1 B + D:
// O(n) per frequency (the margins need a dense grid: the 5 kHz mode's zeta 0.001 gives a
// 10 Hz half-power width). Checked against frequency_response in tests/benchmark.
class ModalResponse {
 public:
  explicit ModalResponse(const StateSpace& sys) : dt_(sys.dt()), d_(sys.D()(0, 0)) {
    const Eigen::ComplexEigenSolver<ComplexMatrix> es(sys.A().cast<std::complex<double>>());
    lambda_ = es.eigenvalues();
    const ComplexMatrix& v = es.eigenvectors();
    const ComplexVector vb = v.partialPivLu().solve(sys.B().cast<std::complex<double>>().col(0));
    const Eigen::RowVectorXcd cv = sys.C().cast<std::complex<double>>().row(0) * v;
    residue_ = cv.transpose().cwiseProduct(vb);
  }
  [[nodiscard]] std::complex<double> operator()(double f_hz) const {
    const std::complex<double> z = std::polar(1.0, 2.0 * M_PI * f_hz * dt_);
    std::complex<double> h = d_;
    for (Eigen::Index i = 0; i < lambda_.size(); ++i) h += residue_(i) / (z - lambda_(i));
    return h;
  }

 private:
  double dt_, d_;
  ComplexVector lambda_, residue_;
};

// Bisection of g on [a, b] where g(a), g(b) differ in sign (60 halvings: below 1e-12 Hz).
template <typename G>
double bisect(G g, double a, double b) {
  double ga = g(a);
  for (int i = 0; i < 60; ++i) {
    const double m = 0.5 * (a + b);
    const double gm = g(m);
    if ((gm > 0) == (ga > 0)) {
      a = m;
      ga = gm;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

}  // namespace

LoopSummary baseline_summary(const IeejModel& m) {
  const StateSpace loop = baseline_loop(m);
  const ModalResponse l(loop);
  // A linear grid of 0.1 Hz from 1 Hz to 0.999 Nyquist, each crossing refined by bisection,
  // the peak of |S| by a parabola through the grid's three best points.
  const double f_hi = 0.999 / (2.0 * kSampleTimeS);
  const int n = static_cast<int>((f_hi - 1.0) / 0.1);
  LoopSummary r;
  r.crossover_hz = std::numeric_limits<double>::quiet_NaN();
  r.gain_margin_db = std::numeric_limits<double>::infinity();
  r.gm_freq_hz = std::numeric_limits<double>::quiet_NaN();
  double smax = 0, f_prev = 1.0;
  std::complex<double> l_prev = l(1.0);
  double s_prev2 = 0, s_prev = std::abs(1.0 / (1.0 + l_prev));
  for (int i = 1; i <= n; ++i) {
    const double f = 1.0 + (f_hi - 1.0) * i / n;
    const std::complex<double> li = l(f);
    const double si = std::abs(1.0 / (1.0 + li));
    if (std::isnan(r.crossover_hz) && (std::abs(l_prev) - 1.0) * (std::abs(li) - 1.0) <= 0) {
      r.crossover_hz = bisect([&](double x) { return std::abs(l(x)) - 1.0; }, f_prev, f);
      const double ph = std::arg(l(r.crossover_hz)) * 180.0 / M_PI;  // (-180, 180]
      r.phase_margin_deg = 180.0 + ph > 180.0 ? ph - 180.0 : 180.0 + ph;
    }
    // A -180 degree crossing: Im L changes sign with Re L < 0.
    if (l_prev.imag() * li.imag() <= 0 && li.real() < 0 && l_prev.real() < 0) {
      const double fx = bisect([&](double x) { return l(x).imag(); }, f_prev, f);
      const double gm = -20.0 * std::log10(std::abs(l(fx)));
      if (gm < r.gain_margin_db) {
        r.gain_margin_db = gm;
        r.gm_freq_hz = fx;
      }
    }
    if (s_prev > smax && s_prev >= si && s_prev >= s_prev2) {
      // Parabola through (f - 2h, f - h, f) in |S|: its vertex.
      const double h = (f_hi - 1.0) / n;
      const double den = s_prev2 - 2.0 * s_prev + si;
      const double off = den != 0 ? 0.5 * (s_prev2 - si) / den : 0.0;
      const double fpk = f_prev + off * h;
      const double spk = std::max(s_prev, std::abs(1.0 / (1.0 + l(fpk))));
      if (spk > smax) {
        smax = spk;
        r.max_sensitivity_hz = fpk;
      }
    }
    s_prev2 = s_prev;
    s_prev = si;
    l_prev = li;
    f_prev = f;
  }
  r.max_sensitivity_db = 20.0 * std::log10(smax);
  r.stable = is_stable(feedback(loop, 1.0));
  return r;
}

ComplexVector baseline_sensitivity(const IeejModel& m, const Vector& freq_hz) {
  const ComplexVector l = frequency_response(baseline_loop(m), freq_hz);
  ComplexVector s(l.size());
  for (Eigen::Index i = 0; i < l.size(); ++i) s(i) = 1.0 / (1.0 + l(i));
  return s;
}

std::vector<double> repeatable_runout(const std::vector<double>& table, std::uint64_t seed,
                                      int case_number) {
  // The phases of the 1x..3x harmonics: one stream per (seed, case), drawn uniformly.
  PortableNormal rng(derive_seed(derive_seed(seed, static_cast<std::uint64_t>(case_number)), 11));
  constexpr std::array<double, 3> kAmp = {0.15, 0.03, 0.006};
  std::array<double, 3> phase{};
  for (double& p : phase) p = 2.0 * M_PI * rng.uniform();
  std::vector<double> r(table);
  for (int n = 0; n < kSectors; ++n) {
    for (int h = 0; h < 3; ++h) {
      r[static_cast<std::size_t>(n)] +=
          kAmp[static_cast<std::size_t>(h)] *
          std::sin(2.0 * M_PI * (h + 1) * n / kSectors + phase[static_cast<std::size_t>(h)]);
    }
  }
  return r;
}

double CancellationBound::factor_at(double f_hz) const {
  // Everything strictly below f_hz cancelled: the largest bin k with k 120 Hz < f_hz.
  double best = factor.empty() ? 1.0 : factor.front();
  for (std::size_t i = 0; i < cutoff_hz.size(); ++i) {
    if (cutoff_hz[i] < f_hz) best = factor[i];
  }
  return best;
}

CancellationBound cancellation_bound(const IeejModel& m, const std::vector<double>& runout) {
  // Periodic steady state at the PES: bin k of the runout times S(e^{j 2 pi k / 220}).
  const int n = kSectors;
  Vector f(kHalf + 1);
  for (int k = 0; k <= kHalf; ++k) f(k) = k * kRevolutionHz;
  f(0) = 1e-3;  // S(1) = 0 (the PID's integrator); evaluate just off z = 1
  const ComplexVector s = baseline_sensitivity(m, f);
  std::vector<std::complex<double>> spec(static_cast<std::size_t>(kHalf + 1));
  for (int k = 0; k <= kHalf; ++k) {
    std::complex<double> acc = 0;
    for (int j = 0; j < n; ++j) acc += runout[j] * std::polar(1.0, -2.0 * M_PI * k * j / n);
    spec[static_cast<std::size_t>(k)] = acc * s(k);
  }
  // The PES of one revolution with bins 1..kmax removed (kmax = 0: nothing removed).
  const auto rpe_pp = [&](int kmax) {
    double lo = 1e300, hi = -1e300;
    for (int j = 0; j < n; ++j) {
      double x = 0;
      for (int k = std::max(kmax + 1, 1); k <= kHalf; ++k) {
        const double w = (2 * k == n) ? 1.0 : 2.0;
        x += w *
             (spec[static_cast<std::size_t>(k)] * std::polar(1.0, 2.0 * M_PI * k * j / n)).real();
      }
      x /= n;
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    return hi - lo;
  };
  CancellationBound b;
  b.baseline_rpe_pp = rpe_pp(0);
  for (int k = 0; k <= kHalf; ++k) {
    // Every repeatable component at or below k 120 Hz cancelled: bins 1..k removed.
    b.cutoff_hz.push_back(k * kRevolutionHz);
    b.factor.push_back(rpe_pp(k) / b.baseline_rpe_pp);
  }
  return b;
}

}  // namespace smlc::ieej
