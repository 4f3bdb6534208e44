// Designers of feedback blocks: PID, notch, peak, lead-lag, low-pass (continuous prototypes).
#include "smlc/lti/design.hpp"

#include <cmath>

#include "detail.hpp"

namespace smlc::design {

using detail::fail;
using detail::fmt;

namespace {

Vector vec(std::initializer_list<double> v) {
  Vector out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) out(i++) = x;
  return out;
}

void finite(const char* where, const char* name, double v) {
  if (!std::isfinite(v)) fail(std::string(where) + ": " + name + " = " + fmt(v) + ": not finite");
}
void positive(const char* where, const char* name, double v, const char* unit) {
  if (!(std::isfinite(v) && v > 0)) {
    fail(std::string(where) + ": " + name + " = " + fmt(v) + ": must be > 0" + unit);
  }
}

TransferFunction second_order(double frequency_hz, double zeta_num, double zeta_den) {
  const double w = 2.0 * M_PI * frequency_hz;
  return TransferFunction(vec({1.0, 2.0 * zeta_num * w, w * w}),
                          vec({1.0, 2.0 * zeta_den * w, w * w}));
}

}  // namespace

TransferFunction pid(double kp, double ki, double kd, double tf_s) {
  finite("pid", "kp", kp);
  finite("pid", "ki", ki);
  finite("pid", "kd", kd);
  if (!(std::isfinite(tf_s) && tf_s >= 0)) {
    fail("pid: tf_s = " + fmt(tf_s) + ": must be >= 0 s (the derivative filter's time constant)");
  }
  if (kd != 0 && tf_s == 0) {
    fail("pid: tf_s = 0 with kd = " + fmt(kd) +
         ": an unfiltered derivative kd s is improper; give tf_s > 0 s");
  }
  // kp + ki/s + kd s/(tf s + 1) over the common denominator s (tf s + 1), with the factors
  // that are not there (ki = 0: no s; kd = 0: no filter) left out, so no pole-zero pair cancels.
  const bool integral = ki != 0;
  const bool filter = kd != 0;
  if (integral && filter) {
    return TransferFunction(vec({kp * tf_s + kd, kp + ki * tf_s, ki}), vec({tf_s, 1.0, 0.0}));
  }
  if (integral) return TransferFunction(vec({kp, ki}), vec({1.0, 0.0}));
  if (filter) return TransferFunction(vec({kp * tf_s + kd, kp}), vec({tf_s, 1.0}));
  return TransferFunction(vec({kp}), vec({1.0}));
}

TransferFunction notch(double frequency_hz, double zeta_num, double zeta_den) {
  positive("notch", "frequency_hz", frequency_hz, " Hz");
  if (!(std::isfinite(zeta_num) && zeta_num >= 0)) {
    fail("notch: zeta_num = " + fmt(zeta_num) + ": must be >= 0 (the numerator's damping)");
  }
  positive("notch", "zeta_den", zeta_den, " (the denominator's damping)");
  return second_order(frequency_hz, zeta_num, zeta_den);
}

TransferFunction peak(double frequency_hz, double zeta, double gain) {
  positive("peak", "frequency_hz", frequency_hz, " Hz");
  positive("peak", "zeta", zeta, " (the denominator's damping)");
  positive("peak", "gain", gain, " (the gain at the centre frequency)");
  return second_order(frequency_hz, gain * zeta, zeta);
}

TransferFunction lead_lag(double zero_hz, double pole_hz, double gain) {
  positive("lead_lag", "zero_hz", zero_hz, " Hz");
  positive("lead_lag", "pole_hz", pole_hz, " Hz");
  finite("lead_lag", "gain", gain);
  const double wz = 2.0 * M_PI * zero_hz;
  const double wp = 2.0 * M_PI * pole_hz;
  return TransferFunction(vec({gain / wz, gain}), vec({1.0 / wp, 1.0}));
}

TransferFunction lowpass(double cutoff_hz, int order, double zeta) {
  positive("lowpass", "cutoff_hz", cutoff_hz, " Hz");
  const double w = 2.0 * M_PI * cutoff_hz;
  if (order == 1) return TransferFunction(vec({w}), vec({1.0, w}));
  if (order != 2) fail("lowpass: order = " + std::to_string(order) + ": must be 1 or 2");
  positive("lowpass", "zeta", zeta, " (the damping of the order-2 filter)");
  return TransferFunction(vec({w * w}), vec({1.0, 2.0 * zeta * w, w * w}));
}

TransferFunction discretize(const TransferFunction& sys, double sample_time_s, C2dMethod method,
                            double prewarp_hz) {
  if (sys.is_discrete()) {
    fail("discretize: sys has dt = " + fmt(sys.dt()) + ": must be a continuous design (dt = 0)");
  }
  if (!sys.is_proper()) {
    fail("discretize: sys has a numerator of degree " + std::to_string(sys.num().size() - 1) +
         " over a denominator of degree " + std::to_string(sys.den().size() - 1) +
         ": must be proper (a feedback block cannot predict its input)");
  }
  return c2d(sys, sample_time_s, method, prewarp_hz);
}

}  // namespace smlc::design
