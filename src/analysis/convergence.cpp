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
#include <utility>

#include "../lti/detail.hpp"
#include "smlc/control/validate.hpp"
#include "smlc/kernel/phase_clock.hpp"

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
using Complex = std::complex<double>;

void throw_if_problems(const ConvergenceInputs& in) {
  const auto p = find_convergence_problems(in);
  if (p.empty()) return;
  std::string msg = "invalid convergence analysis input:";
  for (const auto& s : p) msg += "\n  " + s;
  throw std::invalid_argument(msg);
}

void say(const ConvergenceInputs& in, const std::string& line) {
  if (in.progress) in.progress(line);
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

// The learning loop of the analysis: G (w~ -> s) and the learning law on the kernel's regressor.
// One sample: w = sum z_now c (coefficients before the update), s = C x + D w, x <- A x + B w,
// then c_i <- c_i - K_L dt z_lag,i s and (leakage) c_i <- c_i - leak_dt z_lag,i c_i over the
// lagged window, as SlidingModeLearningController::step does with Q = 0 and no limit.
class LearningModel {
 public:
  LearningModel(const ConvergenceInputs& in, const Window& w) : p_(w.p) {
    const double dt = 1.0 / in.sample_rate_hz;
    SmlcConfig c = in.smlc;
    c.sp_s = in.smlc.sp_s * (w.period_s / in.smlc.period_s);  // keep sp/h
    c.period_s = w.period_s;
    c.Q = 0;
    c.boundary_layer = 0;
    c.u_limit_a = 0;
    c.max_table_entries = 0;  // the analysis reads the regressor, not the table
    const InitStatus st = kernel_.init(c, dt);
    if (st != InitStatus::kOk) {
      throw std::invalid_argument(std::string("smlc: the kernel refuses the configuration: ") +
                                  to_string(st));
    }
    if (!kernel_.clock().is_rational() ||
        static_cast<std::int64_t>(kernel_.clock().phases_per_window()) != w.p) {
      throw std::runtime_error(
          "convergence analysis: the kernel's phase clock does not repeat after P = " +
          std::to_string(w.p) + " samples");
    }
    const StateSpace g = in.learning_loop ? *in.learning_loop : smlc_learning_loop(in.plant, c);
    n_ = g.nstates();
    a_.resize(static_cast<std::size_t>(n_) * n_);
    b_.resize(static_cast<std::size_t>(n_));
    c_.resize(static_cast<std::size_t>(n_));
    for (int i = 0; i < n_; ++i) {
      for (int j = 0; j < n_; ++j) a_[static_cast<std::size_t>(i * n_ + j)] = g.A()(i, j);
      b_[static_cast<std::size_t>(i)] = g.B()(i, 0);
      c_[static_cast<std::size_t>(i)] = g.C()(0, i);
    }
    d_ = g.D().size() > 0 ? g.D()(0, 0) : 0.0;
    a_matrix_ = g.A();
    gain_dt_ = c.KL * dt;
    leak_dt_ = c.leakage_per_s * dt * c.N / kernel_.normalization_scale();
    n_coeff_ = c.N;
    active_ = kernel_.active_count();
    lead_ = static_cast<std::uint64_t>(c.lead_samples);
  }

  [[nodiscard]] int states() const noexcept { return n_; }
  [[nodiscard]] int coefficients() const noexcept { return n_coeff_; }
  [[nodiscard]] bool learns() const noexcept { return gain_dt_ != 0 || leak_dt_ != 0; }
  [[nodiscard]] int active() const noexcept { return active_; }
  [[nodiscard]] std::int64_t window_samples() const noexcept { return p_; }
  [[nodiscard]] const Matrix& a_matrix() const noexcept { return a_matrix_; }

  // Regressor rows of samples 0 .. P-1 in order: f(k, now index, now z, lag index, lag z),
  // each of active() entries (indices wrapped to 0 .. N-1).
  template <typename F>
  void for_each_row(std::int64_t count, F&& f) const {
    PhaseClock probe = kernel_.clock();
    probe.reset();
    const auto na = static_cast<std::size_t>(active_);
    std::vector<int> in(na), il(na);
    std::vector<double> zn(na), zl(na);
    for (std::int64_t k = 0; k < count; ++k) {
      (void)kernel_.regressor(probe.fraction(), in, zn);
      if (lead_ == 0) {
        il = in;
        zl = zn;
      } else {
        (void)kernel_.regressor(probe.fraction_before(lead_), il, zl);
      }
      f(k, in.data(), zn.data(), il.data(), zl.data());
      probe.advance();
    }
  }

  // One sample on x (states()) and coefficients addressed through the row's indices.
  void step(double* x, double* coef, const int* in, const double* zn, const int* il,
            const double* zl, double* tmp) const noexcept {
    double w = 0.0;
    for (int a = 0; a < active_; ++a) w += zn[a] * coef[in[a]];
    double s = d_ * w;
    for (int i = 0; i < n_; ++i) s += c_[static_cast<std::size_t>(i)] * x[i];
    for (int i = 0; i < n_; ++i) {
      double v = b_[static_cast<std::size_t>(i)] * w;
      const double* row = &a_[static_cast<std::size_t>(i * n_)];
      for (int j = 0; j < n_; ++j) v += row[j] * x[j];
      tmp[i] = v;
    }
    std::copy(tmp, tmp + n_, x);
    if (gain_dt_ == 0 && leak_dt_ == 0) return;
    for (int a = 0; a < active_; ++a) {
      double& ci = coef[il[a]];
      ci -= gain_dt_ * zl[a] * s;
      if (leak_dt_ != 0) ci -= leak_dt_ * zl[a] * ci;
    }
  }

 private:
  Smlc kernel_{};
  std::int64_t p_ = 0;
  int n_ = 0, n_coeff_ = 0, active_ = 0;
  std::vector<double> a_, b_, c_;
  double d_ = 0;
  Matrix a_matrix_;
  double gain_dt_ = 0, leak_dt_ = 0;
  std::uint64_t lead_ = 0;
};

// M's action on (G's state, coefficients): the whole window, the rows precomputed.
class WindowMap {
 public:
  WindowMap(const LearningModel& model, bool with_coefficients) : model_(model) {
    coeffs_ = with_coefficients && model.learns() ? model.coefficients() : 0;
    const auto na = static_cast<std::size_t>(model.active());
    const auto p = static_cast<std::size_t>(model.window_samples());
    in_.resize(p * na);
    il_.resize(p * na);
    zn_.resize(p * na);
    zl_.resize(p * na);
    model.for_each_row(model.window_samples(), [&](std::int64_t k, const int* in, const double* zn,
                                                   const int* il, const double* zl) {
      const std::size_t o = static_cast<std::size_t>(k) * na;
      std::copy(in, in + na, in_.begin() + static_cast<std::ptrdiff_t>(o));
      std::copy(il, il + na, il_.begin() + static_cast<std::ptrdiff_t>(o));
      std::copy(zn, zn + na, zn_.begin() + static_cast<std::ptrdiff_t>(o));
      std::copy(zl, zl + na, zl_.begin() + static_cast<std::ptrdiff_t>(o));
    });
    coef_.assign(static_cast<std::size_t>(std::max(model.coefficients(), 1)), 0.0);
    tmp_.resize(static_cast<std::size_t>(model.states()) + 1);
  }

  [[nodiscard]] int dim() const noexcept { return model_.states() + coeffs_; }
  [[nodiscard]] std::int64_t applications() const noexcept { return applications_; }

  void apply(const double* x, double* y) {
    const int n = model_.states();
    std::copy(x, x + n, y);
    std::fill(coef_.begin(), coef_.end(), 0.0);
    std::copy(x + n, x + n + coeffs_, coef_.begin());
    const auto na = static_cast<std::size_t>(model_.active());
    for (std::size_t k = 0; k < zn_.size(); k += na) {
      model_.step(y, coef_.data(), &in_[k], &zn_[k], &il_[k], &zl_[k], tmp_.data());
    }
    std::copy(coef_.begin(), coef_.begin() + coeffs_, y + n);
    ++applications_;
  }

  [[nodiscard]] Matrix dense(const ConvergenceInputs& in) {
    const int d = dim();
    Matrix m(d, d);
    Vector x = Vector::Zero(d), y(d);
    const int tenth = std::max(d / 10, 1);
    const bool report = static_cast<double>(d) * static_cast<double>(model_.window_samples()) > 2e7;
    for (int j = 0; j < d; ++j) {
      x.setZero();
      x(j) = 1.0;
      apply(x.data(), y.data());
      m.col(j) = y;
      if (report && (j + 1) % tenth == 0) {
        say(in, "convergence analysis: period map, column " + std::to_string(j + 1) + " of " +
                    std::to_string(d));
      }
    }
    return m;
  }

 private:
  const LearningModel& model_;
  int coeffs_ = 0;
  std::vector<int> in_, il_;
  std::vector<double> zn_, zl_, coef_, tmp_;
  std::int64_t applications_ = 0;
};

// Spectra's operator interface over M's action.
struct SpectraOp {
  using Scalar = double;
  WindowMap* map;
  [[nodiscard]] Eigen::Index rows() const { return map->dim(); }
  [[nodiscard]] Eigen::Index cols() const { return map->dim(); }
  void perform_op(const double* x_in, double* y_out) const { map->apply(x_in, y_out); }
};

// --- the structured (co-moving) method --------------------------------------------------------
//
// The hats are uniform: sample k + a sees the regressor of sample k moved by b shape functions
// (a = P/g, b = mN/g, g = gcd(P, mN)). In coordinates that move with the regressor (d_j =
// c_(j + b s) during step s of a samples) every step is the same map F = S F0: F0 runs a
// samples from (x, d) and touches only the window W of coefficients its rows name; S shifts
// the coefficients by b. M = F^g (the shifts add up to mN = 0 mod N), so rho(M) = rho(F)^g.
// An eigenvector of F has d_(i) = lambda^k d_w outside W (i = w + k b, w the last window element
// before i on i's orbit under +b), which leaves n + |W| equations:
//   lambda x = F0_xx x + F0_xW d_W;   lambda^(k_i) d_(pred i) = F0_iW d_W + F0_ix x  (i in W),
// i.e. det T(lambda) = 0 with T of size n + |W|. det T is monic of degree n + N in lambda
// (sum of k_i = N), the characteristic polynomial of F.
class StructuredMap {
 public:
  // Builds F0 and the orbit structure; `why` says what prevents it (empty on success).
  StructuredMap(const LearningModel& model, std::int64_t window_periods, int max_window,
                std::string& why)
      : n_(model.states()) {
    const std::int64_t p = model.window_samples();
    const std::int64_t nc = model.coefficients();
    g_ = std::gcd(p, window_periods * nc);
    a_ = p / g_;
    b_ = window_periods * nc / g_;
    if (g_ < 2) {
      why = "no shift symmetry (gcd(P, m N) = 1)";
      return;
    }
    // Rows of the first step, and the check that every later step repeats them shifted.
    const auto na = static_cast<std::size_t>(model.active());
    std::vector<int> in0(static_cast<std::size_t>(a_) * na), il0(in0.size());
    std::vector<double> zn0(in0.size()), zl0(in0.size());
    double zmax = 0;
    bool symmetric = true;
    auto same = [&](const int* idx, const double* z, const int* ref_idx, const double* ref_z,
                    std::int64_t shift) {
      // The two rows as sparse vectors (index -> z), the reference moved by `shift`.
      const double tol = 1e-9 * std::max(zmax, 1e-300);
      for (std::size_t u = 0; u < na; ++u) {
        double other = 0;
        for (std::size_t v = 0; v < na; ++v) {
          if ((ref_idx[v] + shift) % nc == idx[u]) other = ref_z[v];
        }
        if (std::abs(z[u] - other) > tol) return false;
      }
      for (std::size_t v = 0; v < na; ++v) {
        double other = 0;
        for (std::size_t u = 0; u < na; ++u) {
          if ((ref_idx[v] + shift) % nc == idx[u]) other = z[u];
        }
        if (std::abs(ref_z[v] - other) > tol) return false;
      }
      return true;
    };
    model.for_each_row(p, [&](std::int64_t k, const int* in, const double* zn, const int* il,
                              const double* zl) {
      if (!symmetric) return;
      const std::int64_t r = k % a_;
      const std::size_t o = static_cast<std::size_t>(r) * na;
      if (k < a_) {
        std::copy(in, in + na, in0.begin() + static_cast<std::ptrdiff_t>(o));
        std::copy(il, il + na, il0.begin() + static_cast<std::ptrdiff_t>(o));
        std::copy(zn, zn + na, zn0.begin() + static_cast<std::ptrdiff_t>(o));
        std::copy(zl, zl + na, zl0.begin() + static_cast<std::ptrdiff_t>(o));
        for (std::size_t u = 0; u < na; ++u) zmax = std::max({zmax, std::abs(zn[u])});
        return;
      }
      const std::int64_t shift = (k / a_) * b_ % nc;
      symmetric = same(in, zn, &in0[o], &zn0[o], shift) && same(il, zl, &il0[o], &zl0[o], shift);
    });
    if (!symmetric) {
      why = "the regressor does not repeat under the shift (rounding beyond 1e-9)";
      return;
    }
    // The window W: every coefficient the first step reads or updates.
    std::vector<int> local(static_cast<std::size_t>(nc), -1);
    for (std::size_t u = 0; u < in0.size(); ++u) {
      for (const int i : {in0[u], il0[u]}) {
        if (local[static_cast<std::size_t>(i)] < 0) {
          local[static_cast<std::size_t>(i)] = 0;
          window_.push_back(i);
        }
      }
    }
    std::sort(window_.begin(), window_.end());
    const int nw = static_cast<int>(window_.size());
    if (nw > max_window) {
      why = "the step of " + std::to_string(a_) + " samples touches " + std::to_string(nw) +
            " coefficients (more than " + std::to_string(max_window) + ")";
      return;
    }
    for (int l = 0; l < nw; ++l) local[static_cast<std::size_t>(window_[l])] = l;
    // F0 on (x, d_W), column by column.
    const int d = n_ + nw;
    f0_ = Matrix::Zero(d, d);
    std::vector<int> lin(in0.size()), lil(in0.size());
    for (std::size_t u = 0; u < in0.size(); ++u) {
      lin[u] = local[static_cast<std::size_t>(in0[u])];
      lil[u] = local[static_cast<std::size_t>(il0[u])];
    }
    std::vector<double> x(static_cast<std::size_t>(n_) + 1), coef(static_cast<std::size_t>(nw)),
        tmp(static_cast<std::size_t>(n_) + 1);
    for (int j = 0; j < d; ++j) {
      std::fill(x.begin(), x.end(), 0.0);
      std::fill(coef.begin(), coef.end(), 0.0);
      if (j < n_) {
        x[static_cast<std::size_t>(j)] = 1.0;
      } else {
        coef[static_cast<std::size_t>(j - n_)] = 1.0;
      }
      for (std::int64_t k = 0; k < a_; ++k) {
        const std::size_t o = static_cast<std::size_t>(k) * na;
        model.step(x.data(), coef.data(), &lin[o], &zn0[o], &lil[o], &zl0[o], tmp.data());
      }
      for (int i = 0; i < n_; ++i) f0_(i, j) = x[static_cast<std::size_t>(i)];
      for (int l = 0; l < nw; ++l) f0_(n_ + l, j) = coef[static_cast<std::size_t>(l)];
    }
    // Orbits under +b: for each i in W, the window element before it and the distance.
    pred_.resize(static_cast<std::size_t>(nw));
    gap_.resize(static_cast<std::size_t>(nw));
    std::int64_t total = 0;
    for (int l = 0; l < nw; ++l) {
      std::int64_t j = window_[static_cast<std::size_t>(l)], k = 0;
      do {
        j = ((j - b_) % nc + nc) % nc;
        ++k;
      } while (local[static_cast<std::size_t>(j)] < 0);
      pred_[static_cast<std::size_t>(l)] = local[static_cast<std::size_t>(j)];
      gap_[static_cast<std::size_t>(l)] = k;
      total += k;
    }
    degree_ = n_ + total;  // = n + N
    if (total != nc) {
      why = "internal: the orbits of the shift do not cover the coefficients";
      return;
    }
    ok_ = true;
  }

  [[nodiscard]] bool ok() const noexcept { return ok_; }
  [[nodiscard]] std::int64_t steps() const noexcept { return g_; }
  [[nodiscard]] std::int64_t step_samples() const noexcept { return a_; }
  [[nodiscard]] std::int64_t shift() const noexcept { return b_; }
  [[nodiscard]] int window() const noexcept { return static_cast<int>(window_.size()); }
  [[nodiscard]] std::int64_t degree() const noexcept { return degree_; }

  // T(lambda) at lambda = exp(zeta).
  [[nodiscard]] ComplexMatrix t_of(Complex zeta) const {
    const int d = n_ + window();
    ComplexMatrix t = -f0_.cast<Complex>();
    const Complex lambda = std::exp(zeta);
    for (int i = 0; i < n_; ++i) t(i, i) += lambda;
    for (int l = 0; l < window(); ++l) {
      const auto ul = static_cast<std::size_t>(l);
      t(n_ + l, n_ + pred_[ul]) += std::exp(static_cast<double>(gap_[ul]) * zeta);
    }
    (void)d;
    return t;
  }

  // d log det T / d zeta at exp(zeta) (lambda tr(T^-1 dT/dlambda)); nullopt when singular.
  [[nodiscard]] std::optional<Complex> log_derivative(Complex zeta) const {
    const ComplexMatrix t = t_of(zeta);
    const Eigen::PartialPivLU<ComplexMatrix> lu(t);
    const ComplexMatrix inv = lu.inverse();
    if (!inv.allFinite()) return std::nullopt;
    const Complex lambda = std::exp(zeta);
    Complex tr = 0;
    for (int i = 0; i < n_; ++i) tr += lambda * inv(i, i);
    for (int l = 0; l < window(); ++l) {
      const auto ul = static_cast<std::size_t>(l);
      const double k = static_cast<double>(gap_[ul]);
      tr += k * std::exp(k * zeta) * inv(n_ + pred_[ul], n_ + l);
    }
    if (!std::isfinite(tr.real()) || !std::isfinite(tr.imag())) return std::nullopt;
    return tr;
  }

  [[nodiscard]] Complex det(Complex zeta) const {
    return Eigen::PartialPivLU<ComplexMatrix>(t_of(zeta)).determinant();
  }

  // Roots of det T inside |lambda| < exp(r): the winding number of det T on that circle (the
  // phase of det T exp(-i D theta) followed with steps small enough that it changes by less
  // than 0.5 rad per step). nullopt when the count is not an integer or a step underflows.
  // *near_theta: the angle of the finest step (where a root lies closest to the circle).
  [[nodiscard]] std::optional<std::int64_t> roots_inside(double r,
                                                         double* near_theta = nullptr) const {
    const double two_pi = 2.0 * std::numbers::pi;
    const auto deg = static_cast<double>(degree_);
    const double h_max = two_pi / (8.0 * deg);
    auto deflated = [&](double theta) {
      return det(Complex(r, theta)) * std::polar(1.0, -std::fmod(deg * theta, two_pi));
    };
    double theta = 0, h = h_max, total = 0, h_min = h_max;
    Complex q = deflated(0.0);
    if (!std::isfinite(q.real()) || q == Complex(0)) return std::nullopt;
    while (theta < two_pi) {
      const double next = std::min(theta + h, two_pi);
      const Complex qn = deflated(next);
      if (!std::isfinite(qn.real()) || !std::isfinite(qn.imag()) || qn == Complex(0)) {
        return std::nullopt;
      }
      const double delta = std::arg(qn / q);
      if (std::abs(delta) > 0.25) {
        h *= 0.5;
        if (h < 1e-15) return std::nullopt;
        continue;
      }
      if (h < h_min && near_theta) {
        h_min = h;
        *near_theta = theta;
      }
      total += delta;
      theta = next;
      q = qn;
      h = std::min(2.0 * h, h_max);
    }
    const double winding = total / two_pi;  // = roots inside - D
    const double rounded = std::round(winding);
    if (std::abs(winding - rounded) > 0.05) return std::nullopt;
    return degree_ + static_cast<std::int64_t>(rounded);
  }

  // Newton's method on det T in zeta = log lambda from zeta; nullopt when it does not converge
  // (steps below 1e-13 within 60 iterations).
  [[nodiscard]] std::optional<Complex> newton(Complex zeta) const {
    for (int it = 0; it < 60; ++it) {
      const std::optional<Complex> dl = log_derivative(zeta);
      if (!dl || std::abs(*dl) == 0) return std::nullopt;
      const Complex step = 1.0 / *dl;
      zeta -= step;
      if (!std::isfinite(zeta.real()) || !std::isfinite(zeta.imag()) ||
          std::abs(zeta.real()) > 50.0) {
        return std::nullopt;
      }
      if (std::abs(step) < 1e-13) return zeta;
    }
    return std::nullopt;
  }

 private:
  int n_ = 0;
  std::int64_t g_ = 0, a_ = 0, b_ = 0, degree_ = 0;
  std::vector<int> window_;
  Matrix f0_;
  std::vector<int> pred_;
  std::vector<std::int64_t> gap_;
  bool ok_ = false;
};

// rho(M) by the structured method. ell = log rho(M) = g log rho(F). The count of the roots of
// det T inside |lambda| = e^(ell/g) (argument principle) equals n + N exactly when ell is
// above log rho(M): a bisection on ell with that count brackets log rho(M) to 1e-6 (rho(M) to
// 1e-6 relative). The bracket starts from the largest root Newton's method finds from n + N
// starts on the unit circle (a lower bound: it is a root); the dominant eigenvalue itself is
// then polished by Newton from the angle where the count's circle passes closest to a root.
// Not certified when a count does not resolve or contradicts a root found.
struct StructuredResult {
  bool certified = false;
  Complex dominant_m{};  // the eigenvalue of M: lambda_F^g
  double log_rho_m = 0;  // log rho(M)
  std::string detail;
};

StructuredResult structured_rho(const StructuredMap& map, const ConvergenceInputs& in) {
  StructuredResult out;
  const double two_pi = 2.0 * std::numbers::pi;
  const auto g = static_cast<double>(map.steps());
  const std::int64_t deg = map.degree();
  // Newton from deg starts on the unit circle: a root of largest modulus among those found.
  Complex best{-std::numeric_limits<double>::infinity(), 0};
  std::int64_t found = 0;
  const std::int64_t tenth = std::max<std::int64_t>(deg / 10, 1);
  for (std::int64_t j = 0; j < deg; ++j) {
    const std::optional<Complex> z = map.newton(
        Complex(0.0, two_pi * (static_cast<double>(j) + 0.5) / static_cast<double>(deg)));
    if (z) {
      ++found;
      if (z->real() > best.real()) best = *z;
    }
    if (deg > 2000 && (j + 1) % tenth == 0) {
      say(in, "convergence analysis: Floquet roots, Newton start " + std::to_string(j + 1) +
                  " of " + std::to_string(deg));
    }
  }
  say(in, "convergence analysis: bracketing rho by counting roots (argument principle)");
  constexpr double kTol = 1e-6;  // on log rho(M): rho(M) to 1e-6 relative
  auto count = [&](double ell, double* theta = nullptr) {
    return map.roots_inside(ell / g, theta);
  };
  // lo: below log rho(M) (some root outside); hi: above (all inside).
  double lo = found > 0 ? g * best.real() - kTol : -40.0;
  std::optional<std::int64_t> c = count(lo);
  if (!c) {
    out.detail = "the root count did not resolve";
    return out;
  }
  if (*c == deg) {
    if (found > 0) {
      out.detail = "the root count contradicts the largest root found";
      return out;
    }
    out.certified = true;  // every root inside e^(-40/g): rho(M) < e^-40
    out.log_rho_m = lo;
    out.dominant_m = std::exp(lo);
    out.detail = "rho(M) < e^-40 (every root of the reduced determinant inside that circle)";
    return out;
  }
  double step = 1e-3, hi = lo + step;
  for (c = count(hi); c && *c != deg && hi < lo + 200.0; c = count(hi)) {
    lo = hi;
    step *= 4;
    hi = lo + step;
  }
  if (!c || *c != deg) {
    out.detail = "the root count did not bracket the largest root";
    return out;
  }
  int counts = 0;
  while (hi - lo > kTol) {
    const double mid = 0.5 * (lo + hi);
    c = count(mid);
    if (!c) {
      out.detail = "the root count did not resolve";
      return out;
    }
    (*c == deg ? hi : lo) = mid;
    ++counts;
  }
  double theta = 0;
  (void)count(hi, &theta);
  // The dominant root: Newton from the closest approach of the circle, or the largest Newton
  // root; certified only when a root is found inside the bracket (the count and a root agree).
  for (const Complex start : {Complex(hi / g, theta), best}) {
    if (!std::isfinite(start.real())) continue;
    const std::optional<Complex> z = map.newton(start);
    if (z && g * z->real() >= lo - 1e-9 && g * z->real() <= hi + 1e-9) {
      out.certified = true;
      out.dominant_m = std::exp(g * *z);
      out.log_rho_m = g * z->real();
      out.detail =
          "rho(M) certified to 1e-6 relative: no root of the reduced determinant outside, and "
          "the dominant root by Newton inside, the bracket (argument principle, " +
          std::to_string(counts) + " bisection steps; " + std::to_string(found) + " of " +
          std::to_string(deg) + " Newton starts converged)";
      return out;
    }
  }
  out.detail = "the root count bracketed rho(M) at " + num(std::exp(0.5 * (lo + hi))) +
               " but no root was found there";
  return out;
}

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
    case Verdict::kUndetermined:
      return "undetermined";
  }
  return "unknown";
}

StateSpace smlc_learning_loop(const StateSpace& plant, const SmlcConfig& c) {
  if (!plant.is_discrete() || plant.ninputs() != 1 || plant.noutputs() != 1) {
    throw std::invalid_argument("plant: the learning loop needs a discrete SISO plant");
  }
  if (plant.D().size() > 0 && plant.D().cwiseAbs().maxCoeff() != 0.0) {
    throw std::invalid_argument("plant.D = " + num(plant.D()(0, 0)) +
                                ": must be 0 (strictly proper)");
  }
  // e = Cp x, s = alpha e - fs e[k-1] + Gamma I[k-1] with alpha = fs + Lambda + Gamma dt,
  // u = w - K s, x+ = Ap x + Bp u, e[k-1]+ = e, I+ = I + dt e.
  const double dt = plant.dt();
  const double fs = 1.0 / dt;
  const bool integral = c.Gamma != 0;
  const int np = plant.nstates();
  const int n = np + 1 + (integral ? 1 : 0);
  const double alpha = fs + c.Lambda + c.Gamma * dt;
  const Matrix& ap = plant.A();
  const Matrix& bp = plant.B();
  const Matrix& cp = plant.C();
  Matrix a = Matrix::Zero(n, n), b = Matrix::Zero(n, 1), cm = Matrix::Zero(1, n);
  cm.block(0, 0, 1, np) = alpha * cp;
  cm(0, np) = -fs;
  if (integral) cm(0, np + 1) = c.Gamma;
  a.block(0, 0, np, n) = -c.K * bp * cm;
  a.block(0, 0, np, np) += ap;
  a.block(np, 0, 1, np) = cp;
  if (integral) {
    a.block(np + 1, 0, 1, np) = dt * cp;
    a(np + 1, np + 1) = 1.0;
  }
  b.block(0, 0, np, 1) = bp;
  return StateSpace(a, b, cm, Matrix::Zero(1, 1), dt);
}

StateSpace compose_learning_loop(const LoopParts& parts, int* feedback_states) {
  const StateSpace& p = parts.plant;
  const double dt = p.dt();
  auto check = [&](const StateSpace& s, const char* name) {
    if (!s.is_discrete() || s.ninputs() != 1 || s.noutputs() != 1 ||
        !(std::abs(s.dt() / dt - 1.0) <= 1e-9)) {
      throw std::invalid_argument(std::string(name) + ": must be discrete SISO at dt = " + num(dt) +
                                  " s (the plant's)");
    }
  };
  if (!p.is_discrete()) throw std::invalid_argument("plant: must be discrete");
  check(p, "plant");
  if (p.D().size() > 0 && p.D().cwiseAbs().maxCoeff() != 0.0) {
    throw std::invalid_argument("plant.D = " + num(p.D()(0, 0)) + ": must be 0 (strictly proper)");
  }
  check(parts.feedback, "feedback");
  if (parts.filters) check(*parts.filters, "filters");
  if (parts.surface) check(*parts.surface, "surface");
  const int np = p.nstates(), nc = parts.feedback.nstates();
  const int nf = parts.filters ? parts.filters->nstates() : 0;
  const int ns = parts.surface ? parts.surface->nstates() : 0;
  const int n = np + nc + nf + ns;
  const int oc = np, of = np + nc, os = np + nc + nf;
  using Row = Eigen::RowVectorXd;
  const StateSpace& c = parts.feedback;
  Row r_e = Row::Zero(n);
  r_e.segment(0, np) = p.C().row(0);
  Row r_uc = c.D()(0, 0) * r_e;  // u_c = C(z) e
  if (nc > 0) r_uc.segment(oc, nc) += c.C().row(0);
  const double w_fin = parts.inject == Injection::kBeforeFilters ? 1.0 : 0.0;
  const Row r_fin = -r_uc;  // the filters' input: v (+ w~ before the filters)
  Row r_u = r_fin;
  double w_u = w_fin;
  if (parts.filters) {
    const StateSpace& f = *parts.filters;
    r_u = f.D()(0, 0) * r_fin;
    if (nf > 0) r_u.segment(of, nf) += f.C().row(0);
    w_u = f.D()(0, 0) * w_fin;
  }
  if (parts.inject == Injection::kPlantInput) w_u += 1.0;
  Matrix a = Matrix::Zero(n, n), b = Matrix::Zero(n, 1), cg = Matrix::Zero(1, n);
  a.block(0, 0, np, n) = p.B() * r_u;
  a.block(0, 0, np, np) += p.A();
  b.block(0, 0, np, 1) = p.B() * w_u;
  if (nc > 0) {
    a.block(oc, 0, nc, n) = c.B() * r_e;
    a.block(oc, oc, nc, nc) += c.A();
  }
  if (nf > 0) {
    const StateSpace& f = *parts.filters;
    a.block(of, 0, nf, n) = f.B() * r_fin;
    a.block(of, of, nf, nf) += f.A();
    b.block(of, 0, nf, 1) = f.B() * w_fin;
  }
  if (parts.surface) {
    const StateSpace& sf = *parts.surface;
    if (ns > 0) {
      a.block(os, 0, ns, n) = sf.B() * r_e;
      a.block(os, os, ns, ns) += sf.A();
      cg.block(0, os, 1, ns) = sf.C();
    }
    cg.row(0) += sf.D()(0, 0) * r_e;
  } else {
    cg.row(0) = parts.signal_gain * r_uc;
  }
  if (feedback_states) *feedback_states = np + nc + nf;
  return StateSpace(a, b, cg, Matrix::Zero(1, 1), dt);
}

std::vector<std::string> find_convergence_problems(const ConvergenceInputs& in) {
  std::vector<std::string> out;
  const double fs = in.sample_rate_hz;
  const bool fs_ok = std::isfinite(fs) && fs > 0;
  if (!fs_ok) out.push_back("sample_rate_hz = " + num(fs) + ": must be positive and finite (Hz)");
  if (!in.learning_loop) {  // the paper's loop is built from the plant
    const StateSpace& s = in.plant;
    if (!s.is_discrete()) {
      out.push_back("plant.dt = " + num(s.dt()) +
                    ": the plant must be discrete at 1/sample_rate_hz");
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
  }
  if (fs_ok) {
    for (const Problem& pr : errors_of(find_problems(in.smlc, 1.0 / fs, "smlc"))) {
      out.push_back(pr.to_string());
    }
  }
  if (in.learning_loop) {
    const StateSpace& g = *in.learning_loop;
    if (!g.is_discrete() || g.ninputs() != 1 || g.noutputs() != 1) {
      out.push_back("learning_loop: must be a discrete SISO system from w~ to s");
    } else if (fs_ok && !(std::abs(g.dt() * fs - 1.0) <= 1e-9)) {
      out.push_back("learning_loop.dt = " + num(g.dt()) +
                    " s: must equal 1/sample_rate_hz = " + num(1.0 / fs) + " s");
    }
    if (in.feedback_states < 0 || in.feedback_states > g.nstates()) {
      out.push_back("feedback_states = " + std::to_string(in.feedback_states) + ": must be 0 .. " +
                    std::to_string(g.nstates()) + " (the learning loop's states)");
    }
    if (g.nstates() > 64) {
      out.push_back("learning_loop: " + std::to_string(g.nstates()) +
                    " states: at most 64 are supported");
    }
  }
  if (in.iterative_max_restarts < 1) {
    out.push_back("iterative_max_restarts = " + std::to_string(in.iterative_max_restarts) +
                  ": must be >= 1");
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
  if (in.learning_loop) {  // any loop: G (w~ -> s) times the lead's z^lead
    ComplexVector g = frequency_response(*in.learning_loop, freq_hz);
    for (Eigen::Index i = 0; i < freq_hz.size(); ++i) {
      g(i) *= std::polar(1.0, 2.0 * std::numbers::pi * freq_hz(i) * dt * in.smlc.lead_samples);
    }
    return g;
  }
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
  // Hats: content up to about N/(2T); the Fourier basis: exactly its harmonics, H/T.
  out.basis_content_hz = in.smlc.basis == BasisKind::kFourier ? fourier_harmonics(in.smlc) / period
                                                              : in.smlc.N / (2.0 * period);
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
  Window w = choose_window(in);
  std::optional<LearningModel> model;
  model.emplace(in, w);
  ExactCheck out;
  auto set_window = [&](const Window& win) {
    out.window_samples = win.p;
    out.window_periods = win.m;
    out.period_used_s = win.period_s;
    out.rational_approximation = win.approximate;
  };
  set_window(w);
  out.dimension = model->states() + (model->learns() ? model->coefficients() : 0);
  const double dim = out.dimension;
  const bool dense_small =
      out.dimension <= in.dense_max_dim && dim * static_cast<double>(w.p) <= in.dense_max_steps;
  EigenMethod method = in.method;
  if (!model->learns()) method = EigenMethod::kDense;  // only G's states: small
  const bool fourier = in.smlc.basis == BasisKind::kFourier;
  if (method == EigenMethod::kAuto) {
    // The structured method uses the hats' shift symmetry: the Fourier basis has none (a shift
    // rotates its coefficients), so beyond the dense size it takes the iterative method.
    method = dense_small ? EigenMethod::kDense
                         : (fourier ? EigenMethod::kIterative : EigenMethod::kStructured);
  }
  if (method == EigenMethod::kStructured && fourier) {
    throw std::invalid_argument(
        "convergence analysis: the structured method needs the hat basis' shift symmetry; "
        "basis = fourier takes --method dense or iterative");
  }
  std::string structured_note;
  std::optional<StructuredMap> sm;
  if (method == EigenMethod::kStructured) {
    say(in, "convergence analysis: N = " + std::to_string(in.smlc.N) +
                ", P = " + std::to_string(w.p) + " samples: structured (co-moving) Floquet method");
    std::string why;
    sm.emplace(*model, w.m, 160, why);
    if (!sm->ok()) {
      // A nearby period with q = a/den samples per shape function (den <= 4): P' = N a / den
      // samples in one period, which repeats under a shift of den shape functions.
      const double per_hat = in.sample_rate_hz * w.period_s / in.smlc.N;
      Window best;
      double best_err = std::numeric_limits<double>::infinity();
      for (std::int64_t den = 1; den <= 4; ++den) {
        const auto a = static_cast<std::int64_t>(std::round(per_hat * static_cast<double>(den)));
        if (a < den || (in.smlc.N * a) % den != 0) continue;
        const std::int64_t p = in.smlc.N * a / den;
        if (p > in.max_window_samples) continue;
        const double err = std::abs(static_cast<double>(p) / (in.sample_rate_hz * w.period_s) - 1);
        if (err < best_err) {
          best_err = err;
          best = {p, 1, static_cast<double>(p) / in.sample_rate_hz, true};
        }
      }
      std::string why2;
      if (best.p > 0) {
        model.emplace(in, best);
        sm.emplace(*model, best.m, 160, why2);
      }
      if (best.p > 0 && sm->ok()) {
        structured_note = "the period map at T has no usable shift symmetry (" + why +
                          "): analysed at the nearby T' = " + num(best.period_s) +
                          " s = " + std::to_string(best.p) + " samples (relative change " +
                          num(best.period_s / in.smlc.period_s - 1.0) +
                          "), where the samples per shape function repeat";
        w = best;
        set_window(w);
      } else {
        if (in.method == EigenMethod::kStructured) {
          throw std::runtime_error("convergence analysis: the structured method does not apply: " +
                                   why);
        }
        model.emplace(in, w);
        method = out.dimension <= 2500 ? EigenMethod::kDense : EigenMethod::kIterative;
        sm.reset();
      }
    }
  }
  const double inv_m = 1.0 / static_cast<double>(w.m);
  {
    // Feedback alone (K_L = 0): M restricted to G's states is A^P.
    const int nfb = in.learning_loop && in.feedback_states > 0
                        ? std::min(in.feedback_states, model->states())
                        : model->states();
    const double rho_a =
        nfb > 0
            ? std::abs(dominant(smlc::detail::eigenvalues(model->a_matrix().topLeftCorner(nfb, nfb),
                                                          "convergence analysis: the feedback "
                                                          "loop's A")))
            : 0.0;
    out.feedback_factor_per_period = std::pow(rho_a, static_cast<double>(w.p) * inv_m);
  }
  if (sm && sm->ok()) {
    const StructuredResult r = structured_rho(*sm, in);
    out.method = "structured (co-moving Floquet: " + std::to_string(sm->steps()) + " steps of " +
                 std::to_string(sm->step_samples()) + " samples, shift " +
                 std::to_string(sm->shift()) + ", reduced size " +
                 std::to_string(model->states() + sm->window()) + ")";
    out.converged = r.certified;
    out.accuracy = r.detail;
    if (!structured_note.empty()) out.accuracy += "; " + structured_note;
    if (r.certified) {
      out.dominant_eigenvalue = r.dominant_m;
      out.rho_window = std::exp(r.log_rho_m);
      out.factor_per_period = std::exp(r.log_rho_m * inv_m);
    } else {
      out.rho_window = out.factor_per_period = std::numeric_limits<double>::quiet_NaN();
    }
    return out;
  }
  WindowMap map(*model, true);
  if (method == EigenMethod::kDense) {
    if (!dense_small) {
      say(in, "convergence analysis: dense period map of dimension " + std::to_string(map.dim()) +
                  " over P = " + std::to_string(w.p) + " samples");
    }
    const Matrix m = map.dense(in);
    out.method = "dense";
    // A map whose entries left the double range has no eigenvalues to compute: Eigen's solver
    // on it returned whatever its workspace held (seen: 0, 1e57, 1e88 for one configuration,
    // changing with the heap; a factor 0 read as "converges").
    const std::optional<ComplexVector> ev = smlc::detail::try_eigenvalues(m);
    if (!ev) {
      out.converged = false;
      out.accuracy = m.allFinite()
                         ? "Eigen's EigenSolver did not converge on the period map: rho unknown"
                         : "the period map M over P = " + std::to_string(w.p) +
                               " samples overflows the double range (the loop grows by more "
                               "than 1e308 over the window from some state): rho(M) not computed";
      out.rho_window = out.factor_per_period = std::numeric_limits<double>::quiet_NaN();
      return out;
    }
    out.dominant_eigenvalue = dominant(*ev);
    out.accuracy = "all eigenvalues of M (Eigen's EigenSolver): rounding only";
  } else {
    say(in, "convergence analysis: Arnoldi (Spectra) on the period map of dimension " +
                std::to_string(map.dim()));
    SpectraOp op{&map};
    const Eigen::Index nev = 4;
    const Eigen::Index ncv = std::min<Eigen::Index>(map.dim(), 40);
    Spectra::GenEigsSolver<SpectraOp> eigs(op, nev, ncv);
    eigs.init();
    eigs.compute(Spectra::SortRule::LargestMagn, in.iterative_max_restarts, 1e-12);
    out.converged = eigs.info() == Spectra::CompInfo::Successful && eigs.eigenvalues().size() > 0;
    out.method = "iterative (Arnoldi, Spectra)";
    if (!out.converged) {
      out.accuracy = "the Arnoldi iteration did not converge after " +
                     std::to_string(map.applications()) + " applications of M: rho unknown";
      out.rho_window = out.factor_per_period = std::numeric_limits<double>::quiet_NaN();
      return out;
    }
    out.dominant_eigenvalue = dominant(eigs.eigenvalues());
    out.accuracy = "Arnoldi, tolerance 1e-12 on the 4 eigenvalues of largest magnitude";
  }
  out.rho_window = std::abs(out.dominant_eigenvalue);
  out.factor_per_period = std::pow(out.rho_window, inv_m);
  if (!std::isfinite(out.factor_per_period)) {
    out.converged = false;
    out.accuracy += "; the dominant eigenvalue is not finite: rho unknown";
  }
  return out;
}

ConvergenceReport analyze_convergence(const ConvergenceInputs& in) {
  ConvergenceReport r;
  r.frequency = frequency_check(in);
  r.exact = exact_check(in);
  r.natural_gain = natural_gain(in.smlc);
  if (in.learning_loop && !(in.smlc.K > 0)) {
    // A general loop (a plug-in: no K): the gain of G at the fundamental stands for 1/K (for
    // the paper's loop K G = T ~ 1 there).
    Vector f0(1);
    f0(0) = 1.0 / in.smlc.period_s;
    const double g0 = std::abs(frequency_response(*in.learning_loop, f0)(0));
    SmlcConfig unit = in.smlc;
    unit.K = 1.0;
    r.natural_gain = natural_gain(unit) * g0;
    r.natural_gain_definition = "K_L h |G(1/T)|";
  }
  const std::string& ng = r.natural_gain_definition;
  const double fpp = r.exact.factor_per_period;
  if (!(r.exact.feedback_factor_per_period < 1.0)) {
    r.verdict = Verdict::kFeedbackUnstable;
  } else if (!r.exact.converged || !std::isfinite(fpp)) {
    r.verdict = Verdict::kUndetermined;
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
    r.notes.push_back("no verdict: the eigensolver could not certify the spectral radius (" +
                      r.exact.accuracy + "); try --method structured or dense");
  } else if (!r.exact.accuracy.empty()) {
    r.notes.push_back("accuracy: " + r.exact.accuracy);
  }
  r.notes.push_back("factor of the Q = 0, unquantised, unsaturated linearisation");
  if (r.verdict == Verdict::kUndetermined) return r;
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
      r.hints.push_back("lower K_L: the natural gain " + ng + " = " + fixed(r.natural_gain, 3) +
                        " (fastest near 3, divergent above about 5)");
    } else {
      r.hints.push_back("lowering K_L (natural gain " + ng + " = " + fixed(r.natural_gain, 3) +
                        ") only slows this divergence");
    }
  } else if (fpp > 0.95) {
    r.hints.push_back("converges slowly (factor " + fixed(fpp, 4) +
                      " per period): raise K_L (natural gain " + ng + " = " +
                      fixed(r.natural_gain, 3) + "; fastest near 3)");
  }
  return r;
}

double simulated_factor_per_period(const std::vector<double>& e, std::int64_t window_samples,
                                   std::int64_t window_periods, int windows) {
  const std::int64_t p = window_samples;
  std::vector<double> d;
  for (std::int64_t w = 1; p > 0 && (w + 1) * p <= static_cast<std::int64_t>(e.size()); ++w) {
    double acc = 0, acc_e = 0;
    for (std::int64_t k = w * p; k < (w + 1) * p; ++k) {
      const double ek = e[static_cast<std::size_t>(k)];
      const double x = ek - e[static_cast<std::size_t>(k - p)];
      acc += x * x;
      acc_e += ek * ek;
    }
    if (!(acc > 1e-24 * acc_e)) break;
    d.push_back(std::sqrt(acc / static_cast<double>(p)));
  }
  const auto n = static_cast<int>(d.size());
  if (windows < 1 || n <= windows) return std::numeric_limits<double>::quiet_NaN();
  const double ratio =
      d[static_cast<std::size_t>(n - 1)] / d[static_cast<std::size_t>(n - 1 - windows)];
  return std::pow(ratio, 1.0 / static_cast<double>(windows * window_periods));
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
    case Verdict::kUndetermined:
      os << "verdict: NONE (the eigensolver could not certify the convergence factor)\n";
      break;
  }
  if (e.converged) {
    os << "exact check: rho(M) = " << num(e.rho_window) << " over P = " << e.window_samples
       << " samples = " << e.window_periods << " period(s); dimension " << e.dimension << ", "
       << e.method << "\n";
  } else {
    os << "exact check: not certified over P = " << e.window_samples
       << " samples = " << e.window_periods << " period(s); dimension " << e.dimension << ", "
       << e.method << "\n";
  }
  os << "feedback alone: factor " << num(e.feedback_factor_per_period) << " per period\n";
  const FrequencyCheck& f = r.frequency;
  os << "phase limit (w~ -> " << (r.natural_gain_definition == "K_L h/K" ? "K s" : "s")
     << " leaves +-90 deg): "
     << (std::isfinite(f.phase_limit_hz) ? fixed(f.phase_limit_hz, 1) + " Hz" : "none") << "\n";
  os << "basis content N/(2T): " << fixed(f.basis_content_hz, 1) << " Hz ("
     << (f.basis_beyond_limit ? "beyond" : "within")
     << " the limit); harmonics of 1/T: " << f.harmonics_within << " within, "
     << f.harmonics_beyond_hz.size() << " beyond";
  if (!f.harmonics_beyond_hz.empty()) {
    os << " (from " << fixed(f.harmonics_beyond_hz.front(), 1) << " Hz)";
  }
  os << "\nnatural learning gain " << r.natural_gain_definition << ": " << fixed(r.natural_gain, 4)
     << "\n";
  for (const auto& h : r.hints) os << "hint: " << h << "\n";
  for (const auto& n : r.notes) os << "note: " << n << "\n";
  return os.str();
}

}  // namespace smlc::analysis
