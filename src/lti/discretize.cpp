// Discretisation (ZOH, Tustin, matched), Pade approximants and exact discrete delays.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <unsupported/Eigen/MatrixFunctions>

#include "detail.hpp"
#include "smlc/lti/lti.hpp"

namespace smlc {

using detail::fail;
using detail::fmt;

C2dMethod parse_c2d_method(const std::string& name) {
  if (name == "zoh") return C2dMethod::kZoh;
  if (name == "tustin" || name == "bilinear") return C2dMethod::kTustin;
  if (name == "matched") return C2dMethod::kMatched;
  fail("method = \"" + name + "\": must be one of zoh, tustin (alias bilinear), matched");
}

namespace {

void require_continuous(const std::string& where, double dt) {
  if (dt != 0.0) {
    fail(where + ": sys has dt = " + fmt(dt) +
         ": must be a continuous system (dt = 0) to be discretised");
  }
}

/// exp([[A B],[0 0]] T) computed on a power-of-two-balanced copy (an exact similarity), so the
/// scaling-and-squaring Pade of Eigen's MatrixFunctions sees a well-scaled matrix even when A
/// holds omega^2 ~ 1e9 next to ones (the VCM's modes). Returns (Phi, Gamma) for horizon h.
std::pair<Matrix, Matrix> zoh_blocks(const Matrix& a, const Matrix& b, double h) {
  const Eigen::Index n = a.rows();
  const Eigen::Index m = b.cols();
  if (n == 0) return {Matrix::Zero(0, 0), Matrix::Zero(0, m)};
  const Vector s = detail::balance_scaling(a);
  const Matrix ab = s.cwiseInverse().asDiagonal() * a * s.asDiagonal();
  const Matrix bb = s.cwiseInverse().asDiagonal() * b;
  Vector su = Vector::Ones(m);  // input scaling, powers of two: |B col| ~ |A|
  const double anorm = std::max(ab.cwiseAbs().colwise().sum().maxCoeff(), 1e-300);
  for (Eigen::Index j = 0; j < m; ++j) {
    const double bn = bb.col(j).cwiseAbs().sum();
    if (bn > 0) su(j) = std::exp2(std::round(std::log2(anorm / bn)));
  }
  Matrix aug = Matrix::Zero(n + m, n + m);
  aug.topLeftCorner(n, n) = ab * h;
  aug.topRightCorner(n, m) = bb * su.asDiagonal() * h;
  const Matrix e = aug.exp();
  const Matrix phi = s.asDiagonal() * e.topLeftCorner(n, n) * s.cwiseInverse().asDiagonal();
  const Matrix gam = s.asDiagonal() * e.topRightCorner(n, m) * su.cwiseInverse().asDiagonal();
  return {phi, gam};
}

/// Discrete transfer function from zeros, poles and a gain.
TransferFunction zpk_to_tf(const ComplexVector& z, const ComplexVector& p, double k, double dt) {
  return TransferFunction(k * detail::poly_from_roots(z), detail::poly_from_roots(p), dt);
}

/// Matched pole-zero map, as Octave's control package (c2d 'matched'): z = e^{sT} for poles and
/// finite zeros; zeros at infinity go to z = -1 except one; gain matched at the real point s = w_c
/// (0, or stepped by 0.1/T past poles/zeros near it), z = e^{w_c T}. "Near": within
/// max(sqrt(eps), 1e-6/T) rad/s: Octave uses sqrt(eps) on exact roots; computed eigenvalues of a
/// double integrator split by ~sqrt(eps |A|), hence the allowance relative to 1/T.
TransferFunction matched_from(const ComplexVector& zc, const ComplexVector& pc,
                              const std::function<std::complex<double>(double)>& gc, double t) {
  ComplexVector pd = (pc * t).array().exp();
  const Eigen::Index extra = std::max<Eigen::Index>(pc.size() - zc.size() - 1, 0);
  ComplexVector zd(zc.size() + extra);
  zd.head(zc.size()) = (zc * t).array().exp();
  zd.tail(extra).setConstant(-1.0);
  double wc = 0.0;
  const double tol = std::max(std::sqrt(std::numeric_limits<double>::epsilon()), 1e-6 / t);
  auto near = [&](double w) {
    for (Eigen::Index i = 0; i < pc.size(); ++i) {
      if (std::abs(pc(i) - w) < tol) return true;
    }
    for (Eigen::Index i = 0; i < zc.size(); ++i) {
      if (std::abs(zc(i) - w) < tol) return true;
    }
    return false;
  };
  while (near(wc)) wc += 0.1 / t;
  const std::complex<double> wd = std::exp(wc * t);
  std::complex<double> ratio = gc(wc);
  for (Eigen::Index i = 0; i < pd.size(); ++i) ratio *= (wd - pd(i));
  for (Eigen::Index i = 0; i < zd.size(); ++i) ratio /= (wd - zd(i));
  if (!std::isfinite(ratio.real()) || !pd.allFinite() || !zd.allFinite()) {
    fail("c2d: matched: the discrete poles, zeros or gain are not finite (gain " +
         fmt(ratio.real()) + " matched at s = " + fmt(wc) + " rad/s)");
  }
  return zpk_to_tf(zd, pd, ratio.real(), t);
}

}  // namespace

StateSpace c2d(const StateSpace& sys, double sample_time_s, C2dMethod method, double prewarp_hz) {
  require_continuous("c2d", sys.dt());
  detail::require_sample_time("c2d", "sample_time_s", sample_time_s);
  const double t = sample_time_s;
  if (!(std::isfinite(prewarp_hz) && prewarp_hz >= 0.0 && prewarp_hz < 0.5 / t)) {
    fail("c2d: prewarp_hz = " + fmt(prewarp_hz) + ": must be >= 0 Hz (0 = none) and below " +
         "the Nyquist frequency " + fmt(0.5 / t) + " Hz");
  }
  if (prewarp_hz > 0.0 && method != C2dMethod::kTustin) {
    fail("c2d: prewarp_hz = " + fmt(prewarp_hz) + ": prewarping applies to method tustin only");
  }
  const Eigen::Index n = sys.nstates();
  switch (method) {
    case C2dMethod::kZoh: {
      auto [phi, gam] = zoh_blocks(sys.A(), sys.B(), t);
      return StateSpace(phi, gam, sys.C(), sys.D(), t);
    }
    case C2dMethod::kTustin: {
      // s = beta (z - 1)/(z + 1), beta = 2/T, or w0 / tan(w0 T/2) with prewarp (rad/s w0).
      double tt = t;
      if (prewarp_hz > 0.0) {
        const double w0 = 2.0 * M_PI * prewarp_hz;
        tt = 2.0 * std::tan(w0 * t / 2.0) / w0;
      }
      const Matrix eye = Matrix::Identity(n, n);
      const Matrix ima = eye - 0.5 * tt * sys.A();
      Eigen::PartialPivLU<Matrix> lu(ima);
      if (n > 0 && std::abs(lu.determinant()) == 0.0) {
        fail("c2d: tustin: I - A T/2 is singular (a pole at s = 2/T = " + fmt(2.0 / tt) +
             " rad/s)");
      }
      const Matrix ad = lu.solve(eye + 0.5 * tt * sys.A());
      const Matrix bd = lu.solve(tt * sys.B());
      const Matrix imat = ima.transpose();
      const Matrix cd = imat.partialPivLu().solve(sys.C().transpose()).transpose();
      const Matrix dd = sys.D() + 0.5 * sys.C() * bd;
      return StateSpace(ad, bd, cd, dd, t);
    }
    case C2dMethod::kMatched: {
      if (sys.ninputs() != 1 || sys.noutputs() != 1) {
        fail("c2d: matched: sys is " + std::to_string(sys.noutputs()) + "x" +
             std::to_string(sys.ninputs()) + ": the matched method needs a SISO system");
      }
      const detail::SisoEvaluator h(sys);
      const TransferFunction g = matched_from(
          zeros(sys), poles(sys), [&](double w) { return h.eval(w); }, t);
      return ss(g);
    }
  }
  fail("c2d: unknown method");
}

TransferFunction c2d(const TransferFunction& sys, double sample_time_s, C2dMethod method,
                     double prewarp_hz) {
  if (method == C2dMethod::kMatched) {
    require_continuous("c2d", sys.dt());
    detail::require_sample_time("c2d", "sample_time_s", sample_time_s);
    if (prewarp_hz != 0.0) {
      fail("c2d: prewarp_hz = " + fmt(prewarp_hz) + ": prewarping applies to method tustin only");
    }
    return matched_from(
        roots(sys.num()), roots(sys.den()),
        [&](double w) { return sys(std::complex<double>(w, 0.0)); }, sample_time_s);
  }
  return tf(c2d(ss(sys), sample_time_s, method, prewarp_hz));
}

namespace {
void require_pade(double delay_s, int order) {
  if (!(std::isfinite(delay_s) && delay_s > 0.0)) {
    fail("pade: delay_s = " + fmt(delay_s) + ": must be finite and > 0 s");
  }
  if (order < 1 || order > 10) {
    fail("pade: order = " + std::to_string(order) + ": must be in 1..10");
  }
}
/// c_k = (2n - k)! n! / ((2n)! k! (n - k)!), k = 0..n, by the recurrence
/// c_{k+1} = c_k (n - k) / ((2n - k)(k + 1)).
std::vector<double> pade_factorial_coefficients(int n) {
  std::vector<double> c(static_cast<size_t>(n) + 1);
  c[0] = 1.0;
  for (int k = 0; k < n; ++k) {
    c[static_cast<size_t>(k) + 1] =
        c[static_cast<size_t>(k)] * (n - k) / (static_cast<double>(2 * n - k) * (k + 1));
  }
  return c;
}
}  // namespace

TransferFunction pade(double delay_s, int order) {
  require_pade(delay_s, order);
  // e^{-sT} ~ sum_k (-1)^k c_k (sT)^k / sum_k c_k (sT)^k; monic: divide by c_n T^n.
  const std::vector<double> c = pade_factorial_coefficients(order);
  Vector num(order + 1);
  Vector den(order + 1);
  const double lead = c[static_cast<size_t>(order)] * std::pow(delay_s, order);
  for (int k = 0; k <= order; ++k) {
    const double v = c[static_cast<size_t>(k)] * std::pow(delay_s, k) / lead;
    den(order - k) = v;
    num(order - k) = (k % 2 == 0) ? v : -v;
  }
  return TransferFunction(num, den);
}

StateSpace pade_ss(double delay_s, int order) {
  require_pade(delay_s, order);
  // Realise the unit-delay approximant (coefficients O(1)), then scale time: G(s) = G1(s T) has
  // the realisation (A1/T, B1/T, C1, D1). Keeps the states well scaled for any delay.
  const StateSpace unit = ss(pade(1.0, order));
  return StateSpace(unit.A() / delay_s, unit.B() / delay_s, unit.C(), unit.D());
}

StateSpace c2d_with_input_delay(const StateSpace& sys, double sample_time_s, double delay_s) {
  const std::string w = "c2d_with_input_delay";
  require_continuous(w, sys.dt());
  detail::require_sample_time(w, "sample_time_s", sample_time_s);
  if (!(std::isfinite(delay_s) && delay_s >= 0.0)) {
    fail(w + ": delay_s = " + fmt(delay_s) + ": must be finite and >= 0 s");
  }
  if (sys.ninputs() != 1) {
    fail(w + ": sys has " + std::to_string(sys.ninputs()) + " inputs: must have exactly one");
  }
  const double t = sample_time_s;
  const DelaySplit split = split_delay(delay_s, t);
  const int d = split.whole_samples;
  const double tau = split.fraction_s;  // in [0, T)
  const int stored = split.stored_inputs;
  const int n = sys.nstates();
  const int p = sys.noutputs();
  // Over [kT, (k+1)T) the delayed input is u[k-d-1] for the first tau seconds, u[k-d] after:
  // x[k+1] = Phi x[k] + Gamma_a u[k-d-1] + Gamma_b u[k-d],
  // Gamma_b = int_0^{T-tau} e^{A s} ds B, Gamma_a = e^{A (T-tau)} int_0^{tau} e^{A s} ds B.
  auto [phi, gam] = zoh_blocks(sys.A(), sys.B(), t);
  auto [phi_b, gam_b] = zoh_blocks(sys.A(), sys.B(), t - tau);
  Matrix gam_a = gam - gam_b;  // Gamma = Gamma_a + Gamma_b
  if (tau == 0.0) gam_a.setZero();
  // State: [x; w_1..w_stored], w_j[k] = u[k-j].
  const int ns = n + stored;
  Matrix a = Matrix::Zero(ns, ns);
  Matrix b = Matrix::Zero(ns, 1);
  Matrix c = Matrix::Zero(p, ns);
  Matrix dd = Matrix::Zero(p, 1);
  a.topLeftCorner(n, n) = phi;
  c.leftCols(n) = sys.C();
  // Gamma_b multiplies u[k-d]: the input itself when d = 0, else w_d.
  if (d == 0) {
    b.topRows(n) = gam_b;
  } else {
    a.block(0, n + d - 1, n, 1) = gam_b;
  }
  if (tau > 0.0) a.block(0, n + d, n, 1) = gam_a;  // w_{d+1} = u[k-d-1]
  if (stored > 0) {
    b(n, 0) = 1.0;  // w_1[k+1] = u[k]
    for (int j = 1; j < stored; ++j) a(n + j, n + j - 1) = 1.0;
  }
  // y[k] = C x[k] + D u(kT - delay): u[k-d-1] when tau > 0, u[k-d] when tau = 0.
  const int lag = tau > 0.0 ? d + 1 : d;
  if (lag == 0) {
    dd = sys.D();
  } else {
    c.col(n + lag - 1) = sys.D().col(0);
  }
  return StateSpace(a, b, c, dd, t);
}

DelaySplit split_delay(double delay_s, double sample_time_s) {
  detail::require_sample_time("split_delay", "sample_time_s", sample_time_s);
  if (!(std::isfinite(delay_s) && delay_s >= 0.0)) {
    fail("split_delay: delay_s = " + fmt(delay_s) + ": must be finite and >= 0 s");
  }
  const double ratio = delay_s / sample_time_s;
  double whole = std::floor(ratio);
  // A delay that is a whole number of samples up to rounding (3e-5 / 1e-5 = 2.9999999999999996)
  // is taken as whole.
  if (std::abs(ratio - std::round(ratio)) <= 1e-9 * std::max(1.0, ratio)) whole = std::round(ratio);
  DelaySplit s;
  s.whole_samples = static_cast<int>(whole);
  s.fraction_s = std::max(0.0, delay_s - whole * sample_time_s);
  if (std::abs(ratio - whole) <= 1e-9 * std::max(1.0, ratio)) s.fraction_s = 0.0;
  s.stored_inputs = s.whole_samples + (s.fraction_s > 0.0 ? 1 : 0);
  return s;
}

StateSpace discrete_delay(int samples, double sample_time_s) {
  detail::require_sample_time("discrete_delay", "sample_time_s", sample_time_s);
  if (samples < 0) {
    fail("discrete_delay: samples = " + std::to_string(samples) + ": must be >= 0");
  }
  if (samples == 0) return gain(1.0, sample_time_s);
  Matrix a = Matrix::Zero(samples, samples);
  for (int j = 1; j < samples; ++j) a(j, j - 1) = 1.0;
  Matrix b = Matrix::Zero(samples, 1);
  b(0, 0) = 1.0;
  Matrix c = Matrix::Zero(1, samples);
  c(0, samples - 1) = 1.0;
  return StateSpace(a, b, c, Matrix::Zero(1, 1), sample_time_s);
}

}  // namespace smlc
