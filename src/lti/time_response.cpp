// Time responses of discrete systems (as scipy.signal.dlsim / dstep / dimpulse).
#include <cmath>

#include "detail.hpp"
#include "smlc/lti/lti.hpp"

namespace smlc {

using detail::fail;

namespace {
void require_discrete(const std::string& where, const StateSpace& sys) {
  if (!sys.is_discrete()) {
    fail(where + ": sys has dt = " + detail::fmt(sys.dt()) +
         ": time responses are computed for discrete systems (dt > 0) only; discretise with c2d");
  }
}
void require_samples(const std::string& where, int samples) {
  if (samples < 1) fail(where + ": samples = " + std::to_string(samples) + ": must be >= 1");
}
void require_input(const std::string& where, const StateSpace& sys, int input) {
  if (input < 0 || input >= sys.ninputs()) {
    fail(where + ": input = " + std::to_string(input) + ": must be in 0.." +
         std::to_string(sys.ninputs() - 1));
  }
}
}  // namespace

TimeResponse forced_response(const StateSpace& sys, const Matrix& u, const Vector& x0) {
  const std::string w = "forced_response";
  require_discrete(w, sys);
  if (u.rows() != sys.ninputs()) {
    fail(w + ": u is " + detail::dims(u) + ": must have ninputs = " +
         std::to_string(sys.ninputs()) + " rows (one column per sample)");
  }
  detail::require_finite(w, "u", u);
  const int n = sys.nstates();
  Vector x = Vector::Zero(n);
  if (x0.size() != 0) {
    if (x0.size() != n) {
      fail(w + ": x0 has " + std::to_string(x0.size()) +
           " entries: must have nstates = " + std::to_string(n) + " (or be empty for zero)");
    }
    detail::require_finite(w, "x0", x0);
    x = x0;
  }
  const Eigen::Index nt = u.cols();
  TimeResponse r;
  r.time = Vector(nt);
  r.outputs = Matrix(sys.noutputs(), nt);
  r.states = Matrix(n, nt);
  r.inputs = u;
  for (Eigen::Index k = 0; k < nt; ++k) {
    r.time(k) = static_cast<double>(k) * sys.dt();
    r.states.col(k) = x;
    r.outputs.col(k) = sys.C() * x + sys.D() * u.col(k);
    const Vector xn = sys.A() * x + sys.B() * u.col(k);
    x = xn;
  }
  return r;
}

TimeResponse step_response(const StateSpace& sys, int samples, int input) {
  require_discrete("step_response", sys);
  require_samples("step_response", samples);
  require_input("step_response", sys, input);
  Matrix u = Matrix::Zero(sys.ninputs(), samples);
  u.row(input).setOnes();
  return forced_response(sys, u);
}

TimeResponse impulse_response(const StateSpace& sys, int samples, int input) {
  require_discrete("impulse_response", sys);
  require_samples("impulse_response", samples);
  require_input("impulse_response", sys, input);
  Matrix u = Matrix::Zero(sys.ninputs(), samples);
  u(input, 0) = 1.0;
  return forced_response(sys, u);
}

}  // namespace smlc
