#include "smlc/analysis/convergence.hpp"

// GCC 12 reports a false -Wuse-after-free inside Spectra's UpperHessenbergEigen (Eigen's
// aligned_free after a resize); the warning is confined to this translation unit's
// instantiation of the Spectra templates.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 12
#pragma GCC diagnostic ignored "-Wuse-after-free"
#endif
#include <Spectra/GenEigsSolver.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "smlc/control/validate.hpp"
#include "smlc/kernel/phase_clock.hpp"
#include "smlc/sim/closed_loop.hpp"

namespace smlc::analysis {
namespace {

std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
std::string fixed(double v, int digits) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
}

using Smlc = SlidingModeLearningController<double, 1>;
using Loop = sim::ClosedLoop<sim::LtiPlant<16>, Smlc>;

void throw_if_problems(const ConvergenceInputs& in) {
  const auto p = find_convergence_problems(in);
  if (p.empty()) return;
  std::string msg = "invalid convergence analysis input:";
  for (const auto& s : p) msg += "\n  " + s;
  throw std::invalid_argument(msg);
}

// The window: P samples, m periods, and the period analysed.
struct Window {
  std::int64_t p = 0, m = 0;
  double period_s = 0;
  bool approximate = false;
};

Window choose_window(const ConvergenceInputs& in) {
  const double fs = in.sample_rate_hz;
  const double ratio = fs * in.smlc.period_s;
  const Rational r = find_small_rational(ratio, in.max_denominator);
  if (r.den != 0 && r.num <= in.max_window_samples) {
    return {r.num, r.den, in.smlc.period_s, false};
  }
  // Nearest p/q with q <= max_denominator and p <= max_window_samples.
  Window best;
  double best_err = std::numeric_limits<double>::infinity();
  for (std::int64_t q = 1; q <= in.max_denominator; ++q) {
    const double p = std::round(ratio * static_cast<double>(q));
    if (p < 2 || p > static_cast<double>(in.max_window_samples)) break;
    const double err = std::abs(p / static_cast<double>(q) - ratio);
    if (err < best_err) {
      best_err = err;
      best = {static_cast<std::int64_t>(p), q, p / (static_cast<double>(q) * fs), true};
    }
  }
  if (best.p == 0) {
    throw std::runtime_error(
        "convergence analysis: fs T = " + num(ratio) +
        " samples exceeds max_window_samples = " + std::to_string(in.max_window_samples));
  }
  // Reduce p/q (the kernel's clock finds the smallest denominator itself).
  const std::int64_t g = std::gcd(best.p, best.m);
  best.p /= g;
  best.m /= g;
  return best;
}

// The closed loop of the analysis and M's action on it.
class WindowMap {
 public:
  WindowMap(const ConvergenceInputs& in, const Window& w, bool learning) : p_(w.p) {
    const double kl = learning ? in.smlc.KL : 0.0;
    const double dt = 1.0 / in.sample_rate_hz;
    SmlcConfig c = in.smlc;
    c.sp_s = in.smlc.sp_s * (w.period_s / in.smlc.period_s);  // keep sp/h
    c.period_s = w.period_s;
    c.Q = 0;
    c.boundary_layer = 0;
    c.u_limit_a = 0;
    c.KL = kl;
    if (!learning) c.leakage_per_s = 0;
    c.max_table_entries = std::max<std::int64_t>(c.max_table_entries, w.p * 64);
    const StateSpace& sys = in.plant;
    if (!loop_.plant.init(sys.A(), sys.B(), sys.C(), sys.D())) {
      throw std::invalid_argument("plant: " + std::to_string(sys.nstates()) +
                                  " states: at most 16 are supported");
    }
    const InitStatus st = loop_.controller.init(c, dt);
    if (st != InitStatus::kOk) {
      throw std::invalid_argument(std::string("smlc: the kernel refuses the configuration: ") +
                                  to_string(st));
    }
    if (!loop_.controller.clock().is_rational() ||
        static_cast<std::int64_t>(loop_.controller.clock().phases_per_window()) != w.p) {
      throw std::runtime_error(
          "convergence analysis: the kernel's phase clock does not repeat "
          "after P = " +
          std::to_string(w.p) + " samples");
    }
    loop_.configure(sim::SensorConfig{}, sim::ActuatorConfig{}, 1, dt);
    n_ = sys.nstates();
    integral_ = in.smlc.Gamma != 0;
    coeff_off_ = n_ + 1 + (integral_ ? 1 : 0);
    coeffs_ = learning && (kl != 0 || in.smlc.leakage_per_s != 0) ? in.smlc.N : 0;
  }

  [[nodiscard]] int dim() const noexcept { return coeff_off_ + coeffs_; }

  // y = M x: set the state, run P samples with zero disturbance, read the state back.
  void apply(const double* x, double* y) {
    loop_.plant.set_state(std::span<const double>(x, static_cast<std::size_t>(n_)));
    auto& sf = loop_.controller.surface();
    sf.e_prev = x[n_];
    sf.integral = integral_ ? x[n_ + 1] : 0.0;
    sf.restart_derivative = false;
    auto c = loop_.controller.coefficients();
    std::fill(c.begin(), c.end(), 0.0);
    for (int i = 0; i < coeffs_; ++i) c[static_cast<std::size_t>(i)] = x[coeff_off_ + i];
    loop_.controller.clock().reset();
    loop_.controller.feedback_hold()[0] = 0.0;
    for (std::int64_t k = 0; k < p_; ++k) (void)loop_.tick(0.0, 0.0, 0.0);
    loop_.plant.get_state(std::span<double>(y, static_cast<std::size_t>(n_)));
    y[n_] = sf.e_prev;
    if (integral_) y[n_ + 1] = sf.integral;
    for (int i = 0; i < coeffs_; ++i) y[coeff_off_ + i] = c[static_cast<std::size_t>(i)];
  }

  [[nodiscard]] Matrix dense() {
    const int d = dim();
    Matrix m(d, d);
    Vector x = Vector::Zero(d), y(d);
    for (int j = 0; j < d; ++j) {
      x.setZero();
      x(j) = 1.0;
      apply(x.data(), y.data());
      m.col(j) = y;
    }
    return m;
  }

 private:
  Loop loop_{};
  std::int64_t p_ = 0;
  int n_ = 0, coeff_off_ = 0, coeffs_ = 0;
  bool integral_ = false;
};

// Spectra's operator interface over M's action.
struct SpectraOp {
  using Scalar = double;
  WindowMap* map;
  [[nodiscard]] Eigen::Index rows() const { return map->dim(); }
  [[nodiscard]] Eigen::Index cols() const { return map->dim(); }
  void perform_op(const double* x_in, double* y_out) const { map->apply(x_in, y_out); }
};

std::complex<double> dominant(const Eigen::VectorXcd& ev) {
  std::complex<double> best{0, 0};
  for (Eigen::Index i = 0; i < ev.size(); ++i) {
    if (std::abs(ev(i)) > std::abs(best)) best = ev(i);
  }
  return best;
}

double natural_gain(const SmlcConfig& c) {
  const double h = c.period_s / c.N;
  const double scale =
      c.kernel_normalization == KernelNormalization::kPeakOne ? 0.25 * c.sp_s * c.sp_s : 1.0;
  return c.K > 0 ? c.KL * scale * h / c.K : std::numeric_limits<double>::infinity();
}

// Lowest grid frequency where Re(T0 e^{j w lead dt}) <= 0 (index), or -1.
int first_non_positive(const Vector& f, const ComplexVector& t0, double dt, int lead) {
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    const double w = 2.0 * std::numbers::pi * f(i) * dt * lead;
    if (!((t0(i) * std::polar(1.0, w)).real() > 0)) return static_cast<int>(i);
  }
  return -1;
}

Vector phase_grid(const ConvergenceInputs& in) {
  const double nyq = 0.5 * in.sample_rate_hz;
  const int n = in.frequency_grid_points;
  Vector f(n);
  const double f_lo = std::min(0.01 / in.smlc.period_s, 1.0);
  for (int i = 0; i < n; ++i) {
    f(i) = f_lo + (nyq * (1.0 - 1e-6) - f_lo) * static_cast<double>(i) / (n - 1);
  }
  return f;
}

}  // namespace

const char* to_string(Verdict v) noexcept {
  switch (v) {
    case Verdict::kConverges:
      return "converges";
    case Verdict::kDiverges:
      return "diverges";
    case Verdict::kMarginal:
      return "marginal";
    case Verdict::kFeedbackUnstable:
      return "feedback_unstable";
  }
  return "unknown";
}

std::vector<std::string> find_convergence_problems(const ConvergenceInputs& in) {
  std::vector<std::string> out;
  const double fs = in.sample_rate_hz;
  const bool fs_ok = std::isfinite(fs) && fs > 0;
  if (!fs_ok) out.push_back("sample_rate_hz = " + num(fs) + ": must be positive and finite (Hz)");
  const StateSpace& s = in.plant;
  if (!s.is_discrete()) {
    out.push_back("plant.dt = " + num(s.dt()) + ": the plant must be discrete at 1/sample_rate_hz");
  } else if (fs_ok && !(std::abs(s.dt() * fs - 1.0) <= 1e-9)) {
    out.push_back("plant.dt = " + num(s.dt()) +
                  " s: must equal 1/sample_rate_hz = " + num(1.0 / fs) + " s");
  }
  if (s.ninputs() != 1 || s.noutputs() != 1) out.push_back("plant: must be SISO");
  if (s.nstates() > 16) {
    out.push_back("plant: " + std::to_string(s.nstates()) + " states: at most 16 are supported");
  }
  if (s.D().size() > 0 && s.D().cwiseAbs().maxCoeff() != 0.0) {
    out.push_back("plant.D = " + num(s.D()(0, 0)) + ": must be 0 (strictly proper)");
  }
  if (fs_ok) {
    for (const Problem& pr : errors_of(find_problems(in.smlc, 1.0 / fs, "smlc"))) {
      out.push_back(pr.to_string());
    }
  }
  if (in.dense_max_dim < 1) {
    out.push_back("dense_max_dim = " + std::to_string(in.dense_max_dim) + ": must be >= 1");
  }
  if (in.max_denominator < 1) {
    out.push_back("max_denominator = " + std::to_string(in.max_denominator) + ": must be >= 1");
  }
  if (in.frequency_grid_points < 16) {
    out.push_back("frequency_grid_points = " + std::to_string(in.frequency_grid_points) +
                  ": must be >= 16");
  }
  return out;
}

ComplexVector learning_loop_response(const ConvergenceInputs& in, const Vector& freq_hz) {
  const double fs = in.sample_rate_hz;
  const double dt = 1.0 / fs;
  const ComplexVector p = frequency_response(in.plant, freq_hz);
  ComplexVector t(freq_hz.size());
  const SmlcConfig& c = in.smlc;
  for (Eigen::Index i = 0; i < freq_hz.size(); ++i) {
    const double w = 2.0 * std::numbers::pi * freq_hz(i) * dt;
    const std::complex<double> zinv = std::polar(1.0, -w);
    const std::complex<double> one_minus = 1.0 - zinv;
    std::complex<double> f = fs * one_minus + c.Lambda;
    if (c.Gamma != 0) f += c.Gamma * dt / one_minus;
    const std::complex<double> l = c.K * f * p(i);
    t(i) = l / (1.0 + l) * std::polar(1.0, w * c.lead_samples);
  }
  return t;
}

FrequencyCheck frequency_check(const ConvergenceInputs& in) {
  throw_if_problems(in);
  const double fs = in.sample_rate_hz;
  const double nyq = 0.5 * fs;
  const Vector f = phase_grid(in);
  const ComplexVector t = learning_loop_response(in, f);
  FrequencyCheck out;
  out.phase_limit_hz = std::numeric_limits<double>::infinity();
  auto re_at = [&](double x) {
    Vector one(1);
    one(0) = x;
    return learning_loop_response(in, one)(0).real();
  };
  const int i = first_non_positive(f, t, 1.0 / fs, 0);
  if (i == 0) {
    out.phase_limit_hz = f(0);
  } else if (i > 0) {
    double lo = f(i - 1), hi = f(i);
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (re_at(mid) > 0 ? lo : hi) = mid;
    }
    out.phase_limit_hz = 0.5 * (lo + hi);
  }
  const double period = in.smlc.period_s;
  out.basis_content_hz = in.smlc.N / (2.0 * period);
  out.basis_beyond_limit = out.basis_content_hz > out.phase_limit_hz;
  for (int h = 1; h <= in.smlc.N / 2; ++h) {
    const double fh = h / period;
    if (!(fh < nyq)) break;
    if (fh < out.phase_limit_hz) {
      ++out.harmonics_within;
    } else {
      out.harmonics_beyond_hz.push_back(fh);
    }
  }
  return out;
}

ExactCheck exact_check(const ConvergenceInputs& in) {
  throw_if_problems(in);
  const Window w = choose_window(in);
  ExactCheck out;
  out.window_samples = w.p;
  out.window_periods = w.m;
  out.period_used_s = w.period_s;
  out.rational_approximation = w.approximate;
  const double inv_m = 1.0 / static_cast<double>(w.m);
  {
    WindowMap fb(in, w, false);  // feedback alone: no coefficient states
    if (fb.dim() > 0) {
      const Matrix m = fb.dense();
      Eigen::EigenSolver<Matrix> es(m, false);
      out.feedback_factor_per_period = std::pow(std::abs(dominant(es.eigenvalues())), inv_m);
    }
  }
  WindowMap map(in, w, true);
  out.dimension = map.dim();
  const bool dense = in.method == EigenMethod::kDense ||
                     (in.method == EigenMethod::kAuto && map.dim() <= in.dense_max_dim);
  if (dense) {
    const Matrix m = map.dense();
    Eigen::EigenSolver<Matrix> es(m, false);
    out.dominant_eigenvalue = dominant(es.eigenvalues());
    out.method = "dense";
  } else {
    SpectraOp op{&map};
    const Eigen::Index nev = 4;
    const Eigen::Index ncv = std::min<Eigen::Index>(map.dim(), 40);
    Spectra::GenEigsSolver<SpectraOp> eigs(op, nev, ncv);
    eigs.init();
    eigs.compute(Spectra::SortRule::LargestMagn, 2000, 1e-12);
    out.converged = eigs.info() == Spectra::CompInfo::Successful;
    out.dominant_eigenvalue = dominant(eigs.eigenvalues());
    out.method = "iterative (Arnoldi, Spectra)";
  }
  out.rho_window = std::abs(out.dominant_eigenvalue);
  out.factor_per_period = std::pow(out.rho_window, inv_m);
  return out;
}

ConvergenceReport analyze_convergence(const ConvergenceInputs& in) {
  ConvergenceReport r;
  r.frequency = frequency_check(in);
  r.exact = exact_check(in);
  r.natural_gain = natural_gain(in.smlc);
  const double fpp = r.exact.factor_per_period;
  if (!(r.exact.feedback_factor_per_period < 1.0)) {
    r.verdict = Verdict::kFeedbackUnstable;
  } else if (std::abs(fpp - 1.0) <= 1e-12) {
    r.verdict = Verdict::kMarginal;
  } else {
    r.verdict = fpp < 1.0 ? Verdict::kConverges : Verdict::kDiverges;
  }
  const double period = in.smlc.period_s;
  if (r.exact.rational_approximation) {
    r.notes.push_back("fs T = " + num(in.sample_rate_hz * period) +
                      " samples has no rational form with a denominator <= " +
                      std::to_string(in.max_denominator) +
                      ": analysed at T' = " + num(r.exact.period_used_s) +
                      " s = " + std::to_string(r.exact.window_samples) + "/(" +
                      std::to_string(r.exact.window_periods) + " fs) (relative change " +
                      num(r.exact.period_used_s / period - 1.0) + ")");
  }
  if (!r.exact.converged) {
    r.notes.push_back("the iterative eigensolver did not converge: rho is an estimate");
  }
  r.notes.push_back("factor of the Q = 0, unquantised, unsaturated linearisation");
  if (r.verdict == Verdict::kFeedbackUnstable) {
    r.hints.push_back("the feedback loop alone (K_L = 0) is not stable (factor " +
                      fixed(r.exact.feedback_factor_per_period, 4) +
                      " per period): fix K, Lambda, Gamma first");
    return r;
  }
  const double limit = r.frequency.phase_limit_hz;
  const bool diverging = r.verdict != Verdict::kConverges;
  if (diverging && r.frequency.basis_beyond_limit && std::isfinite(limit)) {
    const int n_max = static_cast<int>(std::floor(2.0 * period * limit));
    r.hints.push_back("reduce N: the basis carries content up to N/(2T) = " +
                      fixed(r.frequency.basis_content_hz, 1) + " Hz, beyond the phase limit " +
                      fixed(limit, 1) + " Hz; N <= " + std::to_string(std::max(n_max, 2)) +
                      " keeps it below");
  }
  if (diverging) {
    // The smallest lead that moves the phase limit above the basis content, else the lead that
    // moves it furthest (scanned on the grid; the limit moves with the lead because the update
    // then correlates s with the regressor of lead samples earlier).
    ConvergenceInputs no_lead = in;
    no_lead.smlc.lead_samples = 0;
    const Vector f = phase_grid(in);
    const ComplexVector t0 = learning_loop_response(no_lead, f);
    const double dt = 1.0 / in.sample_rate_hz;
    int best_lead = 0;
    double best_limit = -1;
    bool enough = false;
    for (int lead = 0; lead <= 64; ++lead) {
      const int i = first_non_positive(f, t0, dt, lead);
      const double lim = i < 0 ? std::numeric_limits<double>::infinity() : f(i);
      if (lim > r.frequency.basis_content_hz) {
        best_lead = lead;
        best_limit = lim;
        enough = true;
        break;
      }
      if (lim > best_limit) {
        best_limit = lim;
        best_lead = lead;
      }
    }
    if (best_lead != in.smlc.lead_samples && best_limit > limit) {
      r.hints.push_back("add phase lead: lead_samples = " + std::to_string(best_lead) +
                        " moves the phase limit to " +
                        (std::isfinite(best_limit) ? fixed(best_limit, 1) + " Hz" : "Nyquist") +
                        (enough ? " (above the basis content)" : " (the most any lead gives)") +
                        "; check it with this analysis");
    }
    if (r.natural_gain > 4.0) {
      r.hints.push_back("lower K_L: the natural gain K_L h/K = " + fixed(r.natural_gain, 3) +
                        " (fastest near 3, divergent above about 5)");
    } else {
      r.hints.push_back("lowering K_L (natural gain K_L h/K = " + fixed(r.natural_gain, 3) +
                        ") only slows this divergence");
    }
  } else if (fpp > 0.95) {
    r.hints.push_back("converges slowly (factor " + fixed(fpp, 4) +
                      " per period): raise K_L (natural gain K_L h/K = " +
                      fixed(r.natural_gain, 3) + "; fastest near 3)");
  }
  return r;
}

std::string format_report(const ConvergenceReport& r) {
  std::ostringstream os;
  const ExactCheck& e = r.exact;
  switch (r.verdict) {
    case Verdict::kConverges:
      os << "verdict: CONVERGES with factor " << fixed(e.factor_per_period, 6)
         << " per period (error x " << fixed(e.factor_per_period, 6) << " each period)\n";
      break;
    case Verdict::kDiverges:
      os << "verdict: DIVERGES with factor " << fixed(e.factor_per_period, 6)
         << " per period (error grows x " << fixed(e.factor_per_period, 6)
         << " each period; x10 in " << fixed(std::log(10.0) / std::log(e.factor_per_period), 1)
         << " periods)\n";
      break;
    case Verdict::kMarginal:
      os << "verdict: MARGINAL (factor " << num(e.factor_per_period) << " per period)\n";
      break;
    case Verdict::kFeedbackUnstable:
      os << "verdict: FEEDBACK UNSTABLE (factor " << fixed(e.feedback_factor_per_period, 6)
         << " per period without learning)\n";
      break;
  }
  os << "exact check: rho(M) = " << num(e.rho_window) << " over P = " << e.window_samples
     << " samples = " << e.window_periods << " period(s); dimension " << e.dimension << ", "
     << e.method << "\n";
  os << "feedback alone: factor " << num(e.feedback_factor_per_period) << " per period\n";
  const FrequencyCheck& f = r.frequency;
  os << "phase limit (w~ -> K s leaves +-90 deg): "
     << (std::isfinite(f.phase_limit_hz) ? fixed(f.phase_limit_hz, 1) + " Hz" : "none") << "\n";
  os << "basis content N/(2T): " << fixed(f.basis_content_hz, 1) << " Hz ("
     << (f.basis_beyond_limit ? "beyond" : "within")
     << " the limit); harmonics of 1/T: " << f.harmonics_within << " within, "
     << f.harmonics_beyond_hz.size() << " beyond";
  if (!f.harmonics_beyond_hz.empty()) {
    os << " (from " << fixed(f.harmonics_beyond_hz.front(), 1) << " Hz)";
  }
  os << "\nnatural learning gain K_L h/K: " << fixed(r.natural_gain, 4) << "\n";
  for (const auto& h : r.hints) os << "hint: " << h << "\n";
  for (const auto& n : r.notes) os << "note: " << n << "\n";
  return os.str();
}

}  // namespace smlc::analysis
