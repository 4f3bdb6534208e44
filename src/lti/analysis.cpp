// Frequency response, poles, zeros, DC gain, stability margins, phase unwrapping.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "detail.hpp"
#include "smlc/lti/lti.hpp"

namespace smlc {

using detail::fail;
using detail::fmt;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void require_siso(const std::string& where, const StateSpace& sys) {
  if (sys.ninputs() != 1 || sys.noutputs() != 1) {
    fail(where + ": sys is " + std::to_string(sys.noutputs()) + "x" +
         std::to_string(sys.ninputs()) +
         " (outputs x inputs): must be SISO (use frequency_response_mimo for MIMO)");
  }
}

void require_freqs(const std::string& where, const Vector& f) {
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    if (!(std::isfinite(f(i)) && f(i) >= 0.0)) {
      fail(where + ": freq_hz(" + std::to_string(i) + ") = " + fmt(f(i)) +
           ": frequencies must be finite and >= 0 Hz");
    }
  }
}

double wrap_deg(double x) {  // to (-180, 180]
  double y = std::fmod(x, 360.0);
  if (y > 180.0) y -= 360.0;
  if (y <= -180.0) y += 360.0;
  return y;
}

double arg_deg(std::complex<double> g) { return std::arg(g) * 180.0 / M_PI; }

}  // namespace

ComplexVector frequency_response(const StateSpace& sys, const Vector& freq_hz) {
  require_siso("frequency_response", sys);
  require_freqs("frequency_response", freq_hz);
  const detail::SisoEvaluator h(sys);
  ComplexVector g(freq_hz.size());
  for (Eigen::Index i = 0; i < freq_hz.size(); ++i) {
    g(i) = h.eval(detail::eval_point(freq_hz(i), sys.dt()));
  }
  return g;
}

ComplexVector frequency_response(const TransferFunction& sys, const Vector& freq_hz) {
  require_freqs("frequency_response", freq_hz);
  ComplexVector g(freq_hz.size());
  for (Eigen::Index i = 0; i < freq_hz.size(); ++i) {
    g(i) = sys(detail::eval_point(freq_hz(i), sys.dt()));
  }
  return g;
}

std::vector<ComplexMatrix> frequency_response_mimo(const StateSpace& sys, const Vector& freq_hz) {
  require_freqs("frequency_response_mimo", freq_hz);
  std::vector<detail::SisoEvaluator> parts;
  for (int j = 0; j < sys.ninputs(); ++j) {
    for (int i = 0; i < sys.noutputs(); ++i) parts.emplace_back(sys, j, i);
  }
  std::vector<ComplexMatrix> out;
  out.reserve(static_cast<size_t>(freq_hz.size()));
  for (Eigen::Index k = 0; k < freq_hz.size(); ++k) {
    const std::complex<double> x = detail::eval_point(freq_hz(k), sys.dt());
    ComplexMatrix g(sys.noutputs(), sys.ninputs());
    size_t idx = 0;
    for (int j = 0; j < sys.ninputs(); ++j) {
      for (int i = 0; i < sys.noutputs(); ++i) g(i, j) = parts[idx++].eval(x);
    }
    out.push_back(g);
  }
  return out;
}

ComplexVector poles(const StateSpace& sys) {
  if (sys.nstates() == 0) return ComplexVector(0);
  const Vector s = detail::balance_scaling(sys.A());
  const Matrix a = s.cwiseInverse().asDiagonal() * sys.A() * s.asDiagonal();
  return detail::eigenvalues(a, "poles");
}

ComplexVector roots(const Vector& poly) {
  detail::require_finite("roots", "poly", poly);
  Eigen::Index first = 0;
  while (first < poly.size() && poly(first) == 0.0) ++first;
  Eigen::Index last = poly.size() - 1;
  while (last >= first && poly(last) == 0.0) --last;
  if (first > last) return ComplexVector(0);
  const Eigen::Index trailing = poly.size() - 1 - last;  // roots at 0
  const Eigen::Index n = last - first;
  ComplexVector r = ComplexVector::Zero(n + trailing);
  if (n > 0) {
    Matrix comp = Matrix::Zero(n, n);
    for (Eigen::Index j = 0; j < n; ++j) comp(0, j) = -poly(first + 1 + j) / poly(first);
    for (Eigen::Index i = 1; i < n; ++i) comp(i, i - 1) = 1.0;
    const Vector s = detail::balance_scaling(comp);
    const Matrix cb = s.cwiseInverse().asDiagonal() * comp * s.asDiagonal();
    r.head(n) = detail::eigenvalues(cb, "roots");
  }
  return r;
}

ComplexVector zeros(const StateSpace& sys) {
  const int m = sys.ninputs();
  const int p = sys.noutputs();
  const int n = sys.nstates();
  if (m != p) {
    fail("zeros: sys is " + std::to_string(p) + "x" + std::to_string(m) +
         " (outputs x inputs): transmission zeros are computed for square systems only");
  }
  if (n == 0) return ComplexVector(0);
  const Vector s = detail::balance_scaling(sys.A());
  const Matrix a = s.cwiseInverse().asDiagonal() * sys.A() * s.asDiagonal();
  const Matrix b = s.cwiseInverse().asDiagonal() * sys.B();
  const Matrix c = sys.C() * s.asDiagonal();
  Eigen::FullPivLU<Matrix> dlu(sys.D());
  if (dlu.isInvertible()) {
    // Zeros of a system with an invertible feedthrough: eig(A - B D^-1 C).
    return detail::eigenvalues(a - b * dlu.solve(c), "zeros");
  }
  // Rosenbrock pencil [[A B],[C D]] - lambda [[I 0],[0 0]]: its finite generalised eigenvalues.
  Matrix pa(n + m, n + m);
  pa << a, b, c, sys.D();
  Matrix pb = Matrix::Zero(n + m, n + m);
  pb.topLeftCorner(n, n).setIdentity();
  Eigen::GeneralizedEigenSolver<Matrix> ges(pa, pb, false);
  const ComplexVector alpha = ges.alphas();
  const Vector beta = ges.betas();
  int nfinite = -1;
  if (m == 1) {
    // SISO with D = 0: n - r finite zeros, r = relative degree = first k with C A^{k-1} B != 0
    // (relative to |C| |A|^{k-1} |B| on the balanced realisation).
    const double an = std::max(a.norm(), 1e-300);
    Vector v = b.col(0);
    double scale = b.norm() * c.norm();
    for (int k = 1; k <= n; ++k) {
      const double h = (c * v)(0);
      if (std::abs(h) > 1e-10 * scale) {
        nfinite = n - k;
        break;
      }
      v = a * v;
      scale *= an;
    }
    if (nfinite < 0) nfinite = 0;  // transfer function numerically zero
  }
  std::vector<std::pair<double, std::complex<double>>> cand;
  for (Eigen::Index i = 0; i < alpha.size(); ++i) {
    const double ratio = std::abs(beta(i)) / (std::abs(alpha(i)) + std::abs(beta(i)));
    if (beta(i) != 0.0) cand.emplace_back(ratio, alpha(i) / beta(i));
  }
  std::sort(cand.begin(), cand.end(),
            [](const auto& x, const auto& y) { return x.first > y.first; });
  if (nfinite < 0) {
    nfinite = 0;
    for (const auto& c2 : cand) {
      if (c2.first > 1e-10) ++nfinite;
    }
  }
  nfinite = std::min<int>(nfinite, static_cast<int>(cand.size()));
  ComplexVector z(nfinite);
  for (int i = 0; i < nfinite; ++i) z(i) = cand[static_cast<size_t>(i)].second;
  // Real-valued systems: snap conjugate-pair imprecision in purely real zeros.
  for (int i = 0; i < nfinite; ++i) {
    if (std::abs(z(i).imag()) <= 1e-12 * std::abs(z(i))) z(i) = z(i).real();
  }
  return z;
}

Matrix dcgain(const StateSpace& sys) {
  const int n = sys.nstates();
  if (n == 0) return sys.D();
  const Vector s = detail::balance_scaling(sys.A());
  const Matrix a = s.cwiseInverse().asDiagonal() * sys.A() * s.asDiagonal();
  const Matrix b = s.cwiseInverse().asDiagonal() * sys.B();
  const Matrix c = sys.C() * s.asDiagonal();
  // Continuous: G(0) = D - C A^-1 B; discrete: G(1) = D + C (I - A)^-1 B.
  const Matrix m = sys.is_discrete() ? Matrix(Matrix::Identity(n, n) - a) : Matrix(-a);
  Eigen::PartialPivLU<Matrix> lu(m);
  if (lu.rcond() > 1e-13) return sys.D() + c * lu.solve(b);
  // A pole at s = 0 / z = 1: entries that grow as the frequency goes to 0 are +inf.
  const double f1 = sys.is_discrete() ? 1e-9 / sys.dt() : 1e-9;
  Vector fr(2);
  fr << f1, 2.0 * f1;
  const std::vector<ComplexMatrix> g = frequency_response_mimo(sys, fr);
  Matrix out(sys.noutputs(), sys.ninputs());
  for (int i = 0; i < sys.noutputs(); ++i) {
    for (int j = 0; j < sys.ninputs(); ++j) {
      const double g1 = std::abs(g[0](i, j));
      const double g2 = std::abs(g[1](i, j));
      out(i, j) = (!std::isfinite(g1) || g1 > 1.5 * g2) ? kInf : g[0](i, j).real();
    }
  }
  return out;
}

bool is_stable(const StateSpace& sys) {
  const ComplexVector p = poles(sys);
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    if (sys.is_discrete() ? !(std::abs(p(i)) < 1.0) : !(p(i).real() < 0.0)) return false;
  }
  return true;
}

Vector logspace_hz(double f_lo, double f_hi, int n) {
  if (!(std::isfinite(f_lo) && f_lo > 0.0)) {
    fail("logspace_hz: f_lo = " + fmt(f_lo) + ": must be finite and > 0 Hz");
  }
  if (!(std::isfinite(f_hi) && f_hi > f_lo)) {
    fail("logspace_hz: f_hi = " + fmt(f_hi) + ": must be finite and > f_lo = " + fmt(f_lo) + " Hz");
  }
  if (n < 2) fail("logspace_hz: n = " + std::to_string(n) + ": must be >= 2");
  Vector f(n);
  const double l0 = std::log10(f_lo);
  const double l1 = std::log10(f_hi);
  for (int i = 0; i < n; ++i) f(i) = std::pow(10.0, l0 + (l1 - l0) * i / (n - 1));
  f(0) = f_lo;
  f(n - 1) = f_hi;
  return f;
}

Vector unwrapped_phase_deg(const ComplexVector& response) {
  Vector ph(response.size());
  if (response.size() == 0) return ph;
  double first = arg_deg(response(0));
  if (first > 0.0) first -= 360.0;
  ph(0) = first;
  for (Eigen::Index i = 1; i < response.size(); ++i) {
    ph(i) = ph(i - 1) + wrap_deg(arg_deg(response(i)) - arg_deg(response(i - 1)));
  }
  return ph;
}

namespace {
/// Phase change from f0 to f1 (deg), subdividing while a step exceeds 45 degrees.
double phase_step(const detail::SisoEvaluator& h, double dt, double f0, std::complex<double> g0,
                  double f1, std::complex<double> g1, int depth) {
  const double step = wrap_deg(arg_deg(g1) - arg_deg(g0));
  if (std::abs(step) <= 45.0 || depth >= 40) return step;
  const double fm = (f0 > 0.0) ? std::sqrt(f0 * f1) : 0.5 * (f0 + f1);
  const std::complex<double> gm = h.eval(detail::eval_point(fm, dt));
  return phase_step(h, dt, f0, g0, fm, gm, depth + 1) +
         phase_step(h, dt, fm, gm, f1, g1, depth + 1);
}

/// arg(x - r) in degrees, continuous in x along the j omega axis (dt == 0) or the unit circle
/// (dt > 0) for a root r off that path: each case is written so that the principal argument
/// taken never crosses its branch cut (real part of the argument kept positive).
double continuous_arg_deg(std::complex<double> x, std::complex<double> r, double theta,
                          bool discrete) {
  if (!discrete) {
    if (r.real() <= 0.0) return arg_deg(x - r);  // Re(x - r) = -Re r >= 0
    return 180.0 + arg_deg(r - x);               // Re(r - x) > 0
  }
  if (std::abs(r) < 1.0) return theta * 180.0 / M_PI + arg_deg(1.0 - r / x);  // Re > 0
  return arg_deg(-r) + arg_deg(1.0 - x / r);                                  // Re > 0
}
}  // namespace

Vector unwrapped_phase_deg(const StateSpace& sys, const Vector& freq_hz) {
  require_siso("unwrapped_phase_deg", sys);
  require_freqs("unwrapped_phase_deg", freq_hz);
  const detail::SisoEvaluator h(sys);
  const Eigen::Index nf = freq_hz.size();
  Vector ph(nf);
  if (nf == 0) return ph;
  ComplexVector g(nf);
  for (Eigen::Index i = 0; i < nf; ++i) g(i) = h.eval(detail::eval_point(freq_hz(i), sys.dt()));
  // The phase of k prod(x - z_i) / prod(x - p_i) as a sum of continuous terms picks the branch
  // of each point's phase independently of the grid spacing (a delay of many samples, a
  // lightly damped pair between two grid points). It is used when it agrees with the computed
  // response to within 20 degrees at every point, else (inaccurate zeros) the grid is subdivided.
  const ComplexVector z = zeros(sys);
  const ComplexVector p = poles(sys);
  Vector sum(nf);
  for (Eigen::Index i = 0; i < nf; ++i) {
    const double theta = 2.0 * M_PI * freq_hz(i) * sys.dt();
    const std::complex<double> x = detail::eval_point(freq_hz(i), sys.dt());
    double s = 0.0;
    for (Eigen::Index k = 0; k < z.size(); ++k) {
      s += continuous_arg_deg(x, z(k), theta, sys.is_discrete());
    }
    for (Eigen::Index k = 0; k < p.size(); ++k) {
      s -= continuous_arg_deg(x, p(k), theta, sys.is_discrete());
    }
    sum(i) = s;
  }
  const double offset = arg_deg(g(0)) - sum(0);
  bool consistent = true;
  for (Eigen::Index i = 0; i < nf && consistent; ++i) {
    const double a = arg_deg(g(i));
    const double turns = std::round((sum(i) + offset - a) / 360.0);
    ph(i) = a + 360.0 * turns;
    if (std::abs(sum(i) + offset - ph(i)) > 20.0 || !std::isfinite(ph(i))) consistent = false;
  }
  if (!consistent) {
    ph(0) = arg_deg(g(0));
    for (Eigen::Index i = 1; i < nf; ++i) {
      ph(i) = ph(i - 1) + phase_step(h, sys.dt(), freq_hz(i - 1), g(i - 1), freq_hz(i), g(i), 0);
    }
  }
  // Shift by whole turns so that the first point is in (-360, 0].
  const double shift = -360.0 * std::ceil(ph(0) / 360.0);
  ph.array() += shift;
  return ph;
}

namespace {

/// Root of fn on [lo, hi] (fn(lo), fn(hi) of opposite signs) by bisection in log frequency
/// down to a relative width of 1e-15.
template <typename Fn>
double bisect_log(const Fn& fn, double lo, double hi) {
  double flo = fn(lo);
  for (int it = 0; it < 200 && (hi - lo) > 1e-15 * hi; ++it) {
    const double mid = (lo > 0.0) ? std::sqrt(lo * hi) : 0.5 * (lo + hi);
    if (!(mid > lo && mid < hi)) break;
    const double fm = fn(mid);
    if (fm == 0.0) return mid;
    if ((fm < 0.0) == (flo < 0.0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

/// Maximum of fn on [lo, hi] by golden-section search in log frequency.
template <typename Fn>
double golden_max_log(const Fn& fn, double lo, double hi) {
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = std::log(lo);
  double b = std::log(hi);
  double c = b - r * (b - a);
  double d = a + r * (b - a);
  double fc = fn(std::exp(c));
  double fd = fn(std::exp(d));
  for (int it = 0; it < 100 && (b - a) > 1e-14; ++it) {
    if (fc > fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - r * (b - a);
      fc = fn(std::exp(c));
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + r * (b - a);
      fd = fn(std::exp(d));
    }
  }
  return std::exp(0.5 * (a + b));
}

}  // namespace

StabilityMargins stability_margins(const StateSpace& loop, double f_min_hz, double f_max_hz,
                                   int grid_points) {
  const std::string w = "stability_margins";
  require_siso(w, loop);
  const double nyq = loop.is_discrete() ? 0.5 / loop.dt() : kInf;
  if (f_min_hz == 0.0) f_min_hz = 0.1;
  if (f_max_hz == 0.0) f_max_hz = loop.is_discrete() ? 0.999 * nyq : 1e6;
  if (!(std::isfinite(f_min_hz) && f_min_hz > 0.0)) {
    fail(w + ": f_min_hz = " + fmt(f_min_hz) + ": must be finite and > 0 Hz (0 = default 0.1 Hz)");
  }
  if (!(std::isfinite(f_max_hz) && f_max_hz > f_min_hz && f_max_hz <= nyq)) {
    fail(w + ": f_max_hz = " + fmt(f_max_hz) + ": must be > f_min_hz = " + fmt(f_min_hz) +
         " Hz and <= the Nyquist frequency (" + fmt(nyq) + " Hz)");
  }
  if (grid_points < 10) {
    fail(w + ": grid_points = " + std::to_string(grid_points) + ": must be >= 10");
  }
  const detail::SisoEvaluator h(loop);
  const double dt = loop.dt();
  auto lval = [&](double f) { return h.eval(detail::eval_point(f, dt)); };
  const Vector f = logspace_hz(f_min_hz, f_max_hz, grid_points);
  ComplexVector g(f.size());
  for (Eigen::Index i = 0; i < f.size(); ++i) g(i) = lval(f(i));

  StabilityMargins m;
  m.gain_margin = kInf;
  m.gain_margin_db = kInf;
  m.gm_freq_hz = kNaN;
  m.phase_margin_deg = kInf;
  m.pm_freq_hz = kNaN;
  m.crossover_hz = kNaN;
  auto logmag = [&](double fr) { return std::log(std::abs(lval(fr))); };
  auto imag_part = [&](double fr) { return lval(fr).imag(); };
  for (Eigen::Index i = 0; i + 1 < f.size(); ++i) {
    const double m0 = std::log(std::abs(g(i)));
    const double m1 = std::log(std::abs(g(i + 1)));
    if ((m0 < 0.0) != (m1 < 0.0) && std::isfinite(m0) && std::isfinite(m1)) {
      const double fc = bisect_log(logmag, f(i), f(i + 1));
      m.crossings_hz.push_back(fc);
      // PM = 180 + angle(L), wrapped to (-180, 180]; the minimum over all crossings.
      const double pm = wrap_deg(180.0 + arg_deg(lval(fc)));
      if (pm < m.phase_margin_deg) {
        m.phase_margin_deg = pm;
        m.pm_freq_hz = fc;
      }
    }
    // Phase crossing of -180 deg: Im L changes sign with Re L < 0.
    const double i0 = g(i).imag();
    const double i1 = g(i + 1).imag();
    if ((i0 < 0.0) != (i1 < 0.0) && (g(i).real() < 0.0 || g(i + 1).real() < 0.0)) {
      const double fp = bisect_log(imag_part, f(i), f(i + 1));
      const std::complex<double> lp = lval(fp);
      if (lp.real() < 0.0) {
        const double gm = 1.0 / std::abs(lp);
        if (gm < m.gain_margin) {
          m.gain_margin = gm;
          m.gm_freq_hz = fp;
        }
      }
    }
  }
  if (!m.crossings_hz.empty()) m.crossover_hz = m.crossings_hz.front();
  if (std::isfinite(m.gain_margin)) m.gain_margin_db = 20.0 * std::log10(m.gain_margin);
  // Peak sensitivity max |1/(1 + L)|: grid maximum refined by golden section.
  auto sens = [&](double fr) { return 1.0 / std::abs(1.0 + lval(fr)); };
  Eigen::Index imax = 0;
  double smax = -1.0;
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    const double sv = 1.0 / std::abs(1.0 + g(i));
    if (sv > smax) {
      smax = sv;
      imax = i;
    }
  }
  const double lo = f(std::max<Eigen::Index>(imax - 1, 0));
  const double hi = f(std::min<Eigen::Index>(imax + 1, f.size() - 1));
  const double fs = golden_max_log(sens, lo, hi);
  const double sv = sens(fs);
  if (sv >= smax) {
    m.peak_sensitivity = sv;
    m.peak_sensitivity_hz = fs;
  } else {
    m.peak_sensitivity = smax;
    m.peak_sensitivity_hz = f(imax);
  }
  return m;
}

}  // namespace smlc
