// Every validation rule of the LTI toolkit, the VCM and the plant registry: the exception names
// the argument, the value at full precision and the rule.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "smlc/lti/lti.hpp"
#include "smlc/plant/builtin.hpp"
#include "smlc/plant/vcm.hpp"
#include "unit/test_lti_helpers.hpp"

using namespace smlc;

namespace {
const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();
Matrix m(int r, int c, double v = 0.0) { return Matrix::Constant(r, c, v); }
Vector v(std::initializer_list<double> x) {
  Vector y(static_cast<Eigen::Index>(x.size()));
  Eigen::Index i = 0;
  for (double d : x) y(i++) = d;
  return y;
}
StateSpace siso() { return StateSpace(m(1, 1, -1), m(1, 1, 1), m(1, 1, 1), m(1, 1)); }
}  // namespace

TEST(Validation, StateSpaceShapes) {
  EXPECT_INVALID_ARG(StateSpace(m(2, 3), m(2, 1), m(1, 2), m(1, 1)),
                     "StateSpace: A is 2x3: A must be square (n x n)");
  EXPECT_INVALID_ARG(StateSpace(m(2, 2), m(3, 1), m(1, 2), m(1, 1)),
                     "StateSpace: B is 3x1 with A 2x2: B must have n = 2 rows");
  EXPECT_INVALID_ARG(StateSpace(m(2, 2), m(2, 1), m(1, 3), m(1, 1)),
                     "StateSpace: C is 1x3 with A 2x2: C must have n = 2 columns");
  EXPECT_INVALID_ARG(StateSpace(m(2, 2), m(2, 1), m(1, 2), m(2, 1)),
                     "StateSpace: D is 2x1 with B 2x1 and C 1x2: D must be (rows of C) x "
                     "(columns of B) = 1x1");
}

TEST(Validation, StateSpaceNonFiniteEntriesAndDt) {
  Matrix a = m(2, 2);
  a(0, 1) = kNan;
  EXPECT_INVALID_ARG(StateSpace(a, m(2, 1), m(1, 2), m(1, 1)),
                     "StateSpace: A(0,1) = nan: entries must be finite");
  Matrix b = m(2, 1);
  b(1, 0) = kInf;
  EXPECT_INVALID_ARG(StateSpace(m(2, 2), b, m(1, 2), m(1, 1)),
                     "StateSpace: B(1,0) = inf: entries must be finite");
  EXPECT_INVALID_ARG(StateSpace(m(2, 2), m(2, 1), m(1, 2), m(1, 1, -kInf)),
                     "StateSpace: D(0,0) = -inf: entries must be finite");
  EXPECT_INVALID_ARG(StateSpace(m(2, 2), m(2, 1), m(1, 2), m(1, 1), -0.001),
                     "StateSpace: dt = -0.001: must be finite and >= 0 s");
  EXPECT_INVALID_ARG(StateSpace(m(2, 2), m(2, 1), m(1, 2), m(1, 1), kNan),
                     "StateSpace: dt = nan: must be finite and >= 0 s");
}

TEST(Validation, TransferFunction) {
  EXPECT_INVALID_ARG(tf(v({1}), v({0, 1})),
                     "TransferFunction: den(0) = 0: the leading (highest-power) denominator "
                     "coefficient must be nonzero");
  EXPECT_INVALID_ARG(tf(v({1, kNan}), v({1, 1})),
                     "TransferFunction: num(1) = nan: coefficients must be finite");
  EXPECT_INVALID_ARG(tf(Vector(0), v({1})), "TransferFunction: num has 0 coefficients");
  EXPECT_INVALID_ARG(tf(v({1}), v({1, 2}), -0.10000000000000001),
                     "TransferFunction: dt = -0.10000000000000001: must be finite and >= 0 s");
  EXPECT_INVALID_ARG(ss(tf(v({1, 0, 0}), v({1, 1}))),
                     "ss: transfer function with numerator degree 2 > denominator degree 1: not "
                     "proper (a state space needs deg num <= deg den)");
  EXPECT_FALSE(tf(v({1, 0, 0}), v({1, 1})).is_proper());
}

TEST(Validation, Pade) {
  EXPECT_INVALID_ARG(pade(88e-6, 0), "pade: order = 0: must be in 1..10");
  EXPECT_INVALID_ARG(pade(88e-6, 11), "pade: order = 11: must be in 1..10");
  EXPECT_INVALID_ARG(pade(-88e-6, 3),
                     "pade: delay_s = -8.7999999999999998e-05: must be finite and > 0 s");
  EXPECT_INVALID_ARG(pade_ss(kInf, 3), "pade: delay_s = inf: must be finite and > 0 s");
}

TEST(Validation, Discretisation) {
  EXPECT_INVALID_ARG(c2d(siso(), 0.0), "c2d: sample_time_s = 0: must be finite and > 0 s");
  EXPECT_INVALID_ARG(c2d(c2d(siso(), 0.1), 0.1),
                     "c2d: sys has dt = 0.10000000000000001: must be a continuous system");
  EXPECT_INVALID_ARG(c2d(siso(), 1e-3, C2dMethod::kTustin, 600.0),
                     "c2d: prewarp_hz = 600: must be >= 0 Hz (0 = none) and below the Nyquist "
                     "frequency 500 Hz");
  EXPECT_INVALID_ARG(c2d(siso(), 1e-3, C2dMethod::kZoh, 10.0),
                     "prewarping applies to method tustin only");
  EXPECT_INVALID_ARG(parse_c2d_method("foh"),
                     "method = \"foh\": must be one of zoh, tustin (alias bilinear), matched");
  EXPECT_INVALID_ARG(c2d_with_input_delay(siso(), 1e-3, -1e-6),
                     "c2d_with_input_delay: delay_s = -9.9999999999999995e-07: must be finite "
                     "and >= 0 s");
  EXPECT_INVALID_ARG(discrete_delay(-1, 1e-3), "discrete_delay: samples = -1: must be >= 0");
  const StateSpace two_in(m(1, 1, -1), m(1, 2, 1), m(1, 1, 1), m(1, 2));
  EXPECT_INVALID_ARG(c2d(two_in, 1e-3, C2dMethod::kMatched),
                     "c2d: matched: sys is 1x2: the matched method needs a SISO system");
}

TEST(Validation, Interconnections) {
  EXPECT_INVALID_ARG(series(siso(), c2d(siso(), 1e-3)),
                     "series: dt = 0 and dt = 0.001: both systems must have the same sample time");
  EXPECT_INVALID_ARG(feedback(siso(), siso(), 0),
                     "feedback: sign = 0: must be -1 (negative) or +1 (positive)");
  const StateSpace two_out(m(1, 1, -1), m(1, 1, 1), m(2, 1, 1), m(2, 1));
  EXPECT_INVALID_ARG(series(two_out, siso()), "series: first has 2 outputs, second 1 inputs");
  EXPECT_INVALID_ARG(parallel(two_out, siso()),
                     "parallel: systems are 2x1 and 1x1 (outputs x inputs): they must have the "
                     "same size");
  EXPECT_INVALID_ARG(feedback(gain(1.0), gain(1.0), +1), "feedback: I - sign*D2*D1 is singular");
}

TEST(Validation, Analysis) {
  EXPECT_INVALID_ARG(frequency_response(siso(), v({1.0, kNan})),
                     "frequency_response: freq_hz(1) = nan: frequencies must be finite and >= 0 "
                     "Hz");
  const StateSpace two_out(m(1, 1, -1), m(1, 1, 1), m(2, 1, 1), m(2, 1));
  EXPECT_INVALID_ARG(frequency_response(two_out, v({1.0})),
                     "frequency_response: sys is 2x1 (outputs x inputs): must be SISO");
  EXPECT_INVALID_ARG(zeros(two_out), "zeros: sys is 2x1 (outputs x inputs)");
  EXPECT_INVALID_ARG(stability_margins(c2d(siso(), 1e-3), 1.0, 600.0),
                     "stability_margins: f_max_hz = 600: must be > f_min_hz = 1 Hz and <= the "
                     "Nyquist frequency (500 Hz)");
  EXPECT_INVALID_ARG(stability_margins(siso(), -1.0),
                     "stability_margins: f_min_hz = -1: must be finite and > 0 Hz");
  EXPECT_INVALID_ARG(stability_margins(siso(), 0.0, 0.0, 5),
                     "stability_margins: grid_points = 5: must be >= 10");
  EXPECT_INVALID_ARG(logspace_hz(0.0, 10.0, 5), "logspace_hz: f_lo = 0: must be finite and > 0 Hz");
  EXPECT_INVALID_ARG(logspace_hz(1.0, 1.0, 5), "logspace_hz: f_hi = 1: must be finite and > f_lo");
  EXPECT_INVALID_ARG(logspace_hz(1.0, 10.0, 1), "logspace_hz: n = 1: must be >= 2");
  EXPECT_INVALID_ARG(tf(siso(), 1, 0), "tf: input = 1: must be in 0..0");
}

TEST(Validation, TimeResponses) {
  EXPECT_INVALID_ARG(step_response(siso(), 10),
                     "step_response: sys has dt = 0: time responses are computed for discrete "
                     "systems (dt > 0) only");
  const StateSpace d = c2d(siso(), 1e-3);
  EXPECT_INVALID_ARG(forced_response(d, m(2, 5)),
                     "forced_response: u is 2x5: must have ninputs = 1 rows");
  EXPECT_INVALID_ARG(forced_response(d, m(1, 5), v({1, 2})),
                     "forced_response: x0 has 2 entries: must have nstates = 1");
  EXPECT_INVALID_ARG(forced_response(d, m(1, 2, kNan)),
                     "forced_response: u(0,0) = nan: entries must be finite");
  EXPECT_INVALID_ARG(impulse_response(d, 0), "impulse_response: samples = 0: must be >= 1");
  EXPECT_INVALID_ARG(step_response(d, 3, 2), "step_response: input = 2: must be in 0..0");
}

TEST(Validation, VcmAndRegistry) {
  VcmParameters p;
  p.f1_hz = -5200;
  EXPECT_INVALID_ARG(vcm_delay_free(p), "VcmParameters: f1_hz = -5200: must be finite and > 0 Hz");
  p = {};
  p.zeta2 = kNan;
  EXPECT_INVALID_ARG(vcm_delay_free(p), "VcmParameters: zeta2 = nan: must be finite and >= 0");
  p = {};
  p.delay_s = -1e-6;
  EXPECT_INVALID_ARG(vcm_continuous(p),
                     "VcmParameters: delay_s = -9.9999999999999995e-07: must be finite and >= 0 s");
  EXPECT_INVALID_ARG(vcm_continuous({}, DelayModel::kExact),
                     "vcm_continuous: delay = exact: an exact delay exists only in discrete time");
  EXPECT_INVALID_ARG(vcm_continuous({}, DelayModel::kPade, 12),
                     "pade: order = 12: must be in 1..10");
  EXPECT_INVALID_ARG(vcm_discrete(0.0),
                     "vcm_discrete: sample_rate_hz = 0: must be finite and > 0 Hz");
  EXPECT_INVALID_ARG(parse_delay_model("thiran"),
                     "delay = \"thiran\": must be one of pade, exact, none");
  EXPECT_INVALID_ARG(parse_delay_convention("half"),
                     "delay_convention = \"half\": must be one of table1 (alias full), transport");
  EXPECT_INVALID_ARG(builtin_plant_continuous("vcm2"),
                     "plant = \"vcm2\": unknown built-in plant (known: vcm, vcm_rigid, ieej_v1)");
  VcmParameters q;
  EXPECT_INVALID_ARG(set_vcm_parameter(q, "K", 1.0),
                     "vcm parameter \"K\": unknown key (Table 1 keys: k, f1_hz, f2_hz, zeta1, "
                     "zeta2, gamma1, gamma2, Td_s)");
  PlantOptions o;
  o.vcm.delay_s = 1e-5;
  o.delay_convention = DelayConvention::kTransportOnly;
  EXPECT_INVALID_ARG(effective_delay_s(o),
                     "Td_s = 1.0000000000000001e-05: with delay_convention = transport it must "
                     "be >= the 11 kHz half sample");
  PlantOptions e;
  e.delay = DelayModel::kExact;
  e.method = C2dMethod::kTustin;
  EXPECT_INVALID_ARG(builtin_plant_discrete("vcm", 1e5, e),
                     "method: delay = exact is a ZOH discretisation: method must be zoh");
}
