#include "smlc/analysis/afc.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include "../lti/detail.hpp"

namespace smlc::analysis {

namespace {
double omega(const AfcHarmonic& h, double period_s, double fs) {
  return 2.0 * std::numbers::pi * h.order / (period_s * fs);  // rad/sample
}
}  // namespace

AfcPrediction predict_afc(const AfcConfig& c, double fs, const StateSpace& g) {
  if (check_config(c, 1.0 / fs) != InitStatus::kOk) {
    throw std::invalid_argument("afc: the kernel refuses the configuration: " +
                                std::string(to_string(check_config(c, 1.0 / fs))));
  }
  if (!g.is_discrete() || g.ninputs() != 1 || g.noutputs() != 1) {
    throw std::invalid_argument("afc: the loop map w -> e must be discrete SISO");
  }
  // States: G's, then per harmonic its filter (2, or 1 for the bias).
  const int ng = g.nstates();
  int nf = 0;
  for (int i = 0; i < c.count; ++i)
    nf += c.harmonics[static_cast<std::size_t>(i)].order == 0 ? 1 : 2;
  // The filters' output y_f = C_f x_f (no feedthrough), w = -sum mu_h y_h; e = C_g x_g + D_g w.
  Matrix af = Matrix::Zero(nf, nf), bf = Matrix::Zero(nf, 1), cf = Matrix::Zero(1, nf);
  int at = 0;
  for (int i = 0; i < c.count; ++i) {
    const AfcHarmonic& h = c.harmonics[static_cast<std::size_t>(i)];
    if (h.order == 0) {
      af(at, at) = 1.0;
      bf(at, 0) = std::cos(h.phase_rad);
      cf(0, at) = -h.mu;
      at += 1;
      continue;
    }
    const double w = omega(h, c.period_s, fs);
    af(at, at) = std::cos(w);
    af(at, at + 1) = -std::sin(w);
    af(at + 1, at) = std::sin(w);
    af(at + 1, at + 1) = std::cos(w);
    bf(at, 0) = std::cos(w - h.phase_rad);
    bf(at + 1, 0) = std::sin(w - h.phase_rad);
    cf(0, at) = -h.mu;
    at += 2;
  }
  const double dg = g.D()(0, 0);
  // x_g+ = A_g x_g + B_g w,  w = cf x_f;  x_f+ = af x_f + bf e,  e = C_g x_g + dg w.
  Matrix a = Matrix::Zero(ng + nf, ng + nf);
  a.topLeftCorner(ng, ng) = g.A();
  a.topRightCorner(ng, nf) = g.B() * cf;
  a.bottomLeftCorner(nf, ng) = bf * g.C();
  a.bottomRightCorner(nf, nf) = af + dg * bf * cf;
  const Eigen::VectorXcd ev = detail::eigenvalues(a, "afc: the closed loop's spectral radius");
  AfcPrediction out;
  for (Eigen::Index i = 0; i < ev.size(); ++i)
    out.spectral_radius = std::max(out.spectral_radius, std::abs(ev(i)));
  out.stable = out.spectral_radius < 1.0;
  const double samples = c.period_s * fs;
  for (int i = 0; i < c.count; ++i) {
    const AfcHarmonic& h = c.harmonics[static_cast<std::size_t>(i)];
    const std::complex<double> target = std::polar(1.0, omega(h, c.period_s, fs));
    double best = INFINITY, mod = 0;
    for (Eigen::Index k = 0; k < ev.size(); ++k) {
      const double d = std::abs(ev(k) - target);
      if (d < best) {
        best = d;
        mod = std::abs(ev(k));
      }
    }
    out.harmonic_hz.push_back(h.order / c.period_s);
    out.factor_per_period.push_back(std::pow(mod, samples));
  }
  return out;
}

AfcConfig tune_afc(const std::vector<int>& orders, double period_s, double fs, const StateSpace& g,
                   double target) {
  AfcConfig c;
  c.period_s = period_s;
  c.count = static_cast<int>(std::min<std::size_t>(orders.size(), kMaxAfcHarmonics));
  Vector f(c.count);
  for (int i = 0; i < c.count; ++i) f(i) = orders[static_cast<std::size_t>(i)] / period_s;
  const ComplexVector r = frequency_response(g, f);
  const double per_sample = 1.0 - std::pow(target, 1.0 / (period_s * fs));
  for (int i = 0; i < c.count; ++i) {
    AfcHarmonic& h = c.harmonics[static_cast<std::size_t>(i)];
    h.order = orders[static_cast<std::size_t>(i)];
    h.phase_rad = std::arg(r(i));
    const double mag = std::abs(r(i));
    h.mu = mag > 0 ? (h.order == 0 ? 1.0 : 2.0) * per_sample / mag : 0.0;
  }
  return c;
}

}  // namespace smlc::analysis
