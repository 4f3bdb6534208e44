// The paper's VCM, Eq. (22) with Table 1.
#include "smlc/plant/vcm.hpp"

#include <cmath>
#include <stdexcept>

#include "../lti/detail.hpp"

namespace smlc {

using detail::fail;
using detail::fmt;

DelayModel parse_delay_model(const std::string& name) {
  if (name == "pade") return DelayModel::kPade;
  if (name == "exact") return DelayModel::kExact;
  if (name == "none") return DelayModel::kNone;
  fail("delay = \"" + name + "\": must be one of pade, exact, none");
}

std::string to_string(DelayModel m) {
  switch (m) {
    case DelayModel::kPade:
      return "pade";
    case DelayModel::kExact:
      return "exact";
    case DelayModel::kNone:
      return "none";
  }
  return "unknown";
}

void validate(const VcmParameters& p) {
  const std::string w = "VcmParameters";
  auto positive = [&](const char* name, double v, const char* unit) {
    if (!(std::isfinite(v) && v > 0.0)) {
      fail(w + ": " + name + " = " + fmt(v) + ": must be finite and > 0" + unit);
    }
  };
  auto finite = [&](const char* name, double v) {
    if (!std::isfinite(v)) fail(w + ": " + name + " = " + fmt(v) + ": must be finite");
  };
  finite("gain", p.gain);
  if (p.gain == 0.0) fail(w + ": gain = 0: must be nonzero (um/(A s^2))");
  positive("f1_hz", p.f1_hz, " Hz");
  positive("f2_hz", p.f2_hz, " Hz");
  if (!(std::isfinite(p.zeta1) && p.zeta1 >= 0.0)) {
    fail(w + ": zeta1 = " + fmt(p.zeta1) + ": must be finite and >= 0");
  }
  if (!(std::isfinite(p.zeta2) && p.zeta2 >= 0.0)) {
    fail(w + ": zeta2 = " + fmt(p.zeta2) + ": must be finite and >= 0");
  }
  finite("gamma1", p.gamma1);
  finite("gamma2", p.gamma2);
  if (!(std::isfinite(p.delay_s) && p.delay_s >= 0.0)) {
    fail(w + ": delay_s = " + fmt(p.delay_s) + ": must be finite and >= 0 s");
  }
}

StateSpace vcm_delay_free(const VcmParameters& p) {
  validate(p);
  // x0 = q_rigid (um), x1 = dq_rigid/dt (um/s); mode i: x = modal position (um), x' (um/s).
  // Rigid: x1' = k u. Mode: x'' = -2 zeta w x' - w^2 x + k gamma u. q = x0 + x_m1 + x_m2.
  Matrix a = Matrix::Zero(6, 6);
  Matrix b = Matrix::Zero(6, 1);
  Matrix c = Matrix::Zero(1, 6);
  a(0, 1) = 1.0;
  b(1, 0) = p.gain;
  c(0, 0) = 1.0;
  const double f[2] = {p.f1_hz, p.f2_hz};
  const double z[2] = {p.zeta1, p.zeta2};
  const double g[2] = {p.gamma1, p.gamma2};
  for (int i = 0; i < 2; ++i) {
    const int j = 2 + 2 * i;
    const double w = 2.0 * M_PI * f[i];
    a(j, j + 1) = 1.0;
    a(j + 1, j) = -w * w;
    a(j + 1, j + 1) = -2.0 * z[i] * w;
    b(j + 1, 0) = p.gain * g[i];
    c(0, j) = 1.0;
  }
  return StateSpace(a, b, c, Matrix::Zero(1, 1));
}

StateSpace vcm_continuous(const VcmParameters& p, DelayModel delay, int pade_order) {
  const StateSpace plant = vcm_delay_free(p);
  switch (delay) {
    case DelayModel::kNone:
      return plant;
    case DelayModel::kPade:
      if (p.delay_s == 0.0) return plant;
      return series(pade_ss(p.delay_s, pade_order), plant);  // delay first in the input path
    case DelayModel::kExact:
      break;
  }
  fail(
      "vcm_continuous: delay = exact: an exact delay exists only in discrete time "
      "(use vcm_discrete, or delay = pade)");
}

StateSpace vcm_discrete(double sample_rate_hz, const VcmParameters& p, DelayModel delay,
                        int pade_order) {
  if (!(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0)) {
    fail("vcm_discrete: sample_rate_hz = " + fmt(sample_rate_hz) + ": must be finite and > 0 Hz");
  }
  const double t = 1.0 / sample_rate_hz;
  if (delay == DelayModel::kExact) return c2d_with_input_delay(vcm_delay_free(p), t, p.delay_s);
  return c2d(vcm_continuous(p, delay, pade_order), t);
}

StateSpace vcm_rigid_body(const VcmParameters& p) {
  validate(p);
  Matrix a(2, 2);
  a << 0.0, 1.0, 0.0, 0.0;
  Matrix b(2, 1);
  b << 0.0, p.gain;
  Matrix c(1, 2);
  c << 1.0, 0.0;
  return StateSpace(a, b, c, Matrix::Zero(1, 1));
}

ComplexVector vcm_frequency_response_exact(const VcmParameters& p, const Vector& freq_hz) {
  validate(p);
  ComplexVector g(freq_hz.size());
  const double f[2] = {p.f1_hz, p.f2_hz};
  const double z[2] = {p.zeta1, p.zeta2};
  const double gm[2] = {p.gamma1, p.gamma2};
  for (Eigen::Index k = 0; k < freq_hz.size(); ++k) {
    if (!(std::isfinite(freq_hz(k)) && freq_hz(k) >= 0.0)) {
      fail("vcm_frequency_response_exact: freq_hz(" + std::to_string(k) + ") = " + fmt(freq_hz(k)) +
           ": frequencies must be finite and >= 0 Hz");
    }
    const double om = 2.0 * M_PI * freq_hz(k);
    const std::complex<double> s(0.0, om);
    std::complex<double> sum = 1.0 / (s * s);
    for (int i = 0; i < 2; ++i) {
      const double w = 2.0 * M_PI * f[i];
      sum += gm[i] / (s * s + 2.0 * z[i] * w * s + w * w);
    }
    g(k) = p.gain * sum * std::polar(1.0, -om * p.delay_s);
  }
  return g;
}

}  // namespace smlc
