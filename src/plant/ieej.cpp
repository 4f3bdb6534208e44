// The IEEJ HDD benchmark plant (shared/docs/IEEJ.md): 7 modes, exact 10 us delay, 30 cases.
#include "smlc/plant/ieej.hpp"

#include <cmath>
#include <string>

#include "../lti/detail.hpp"

namespace smlc::ieej {

namespace {
constexpr std::array<double, kModes> kFn = {90, 4100, 8200, 12300, 16400, 3000, 5000};
constexpr std::array<double, kModes> kZeta = {0.5, 0.02, 0.02, 0.02, 0.02, 0.005, 0.001};
constexpr std::array<double, kModes> kG = {1, -1, 1, -1, 1, 0.01, 0.03};
// Frequency rows dFn (%) F1..F5 and gain rows dg (%) G1, G2.
constexpr std::array<std::array<double, kModes>, 5> kDfn = {{{0, 0, 0, 0, 0, 0, 0},
                                                             {0, 15, 15, 10, 10, 5, 5},
                                                             {0, -15, -15, -10, -10, -5, -5},
                                                             {0, 15, -15, -10, 10, 5, 5},
                                                             {0, -15, 15, 10, -10, -5, -5}}};
constexpr std::array<std::array<double, kModes>, 2> kDg = {
    {{0, 0, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, -200, -200}}};
constexpr std::array<double, 3> kDk = {0.0, 0.10, -0.10};
}  // namespace

IeejModel ieej_case(int case_number) {
  if (case_number < 1 || case_number > kCases) {
    detail::fail("case = " + std::to_string(case_number) +
                 ": must be an integer from 1 to 30 (IEEJ.md: c = 10 j + m, model m = 1..10, "
                 "loop gain j = 0, 1, 2 for dK = 0, +10 %, -10 %)");
  }
  IeejModel m;
  m.case_number = case_number;
  const int j = (case_number - 1) / 10;
  m.model = (case_number - 1) % 10 + 1;
  const int f_row = (m.model - 1) / 2;  // F1..F5
  const int g_row = (m.model - 1) % 2;  // G1, G2
  for (int i = 0; i < kModes; ++i) {
    m.fn_hz[i] = kFn[i] * (1.0 + kDfn[f_row][i] / 100.0);
    m.g[i] = kG[i] * (1.0 + kDg[g_row][i] / 100.0);
    m.zeta[i] = kZeta[i];
  }
  m.loop_gain = 1.0 + kDk[j];
  return m;
}

StateSpace ieej_delay_free(const IeejModel& m) {
  const int n = 2 * kModes;
  Matrix a = Matrix::Zero(n, n);
  Matrix b = Matrix::Zero(n, 1);
  Matrix c = Matrix::Zero(1, n);
  for (int i = 0; i < kModes; ++i) {
    const double w = 2.0 * M_PI * m.fn_hz[i];
    a(2 * i, 2 * i + 1) = 1.0;
    a(2 * i + 1, 2 * i) = -w * w;
    a(2 * i + 1, 2 * i + 1) = -2.0 * m.zeta[i] * w;
    b(2 * i + 1, 0) = m.g[i] * kForceGain * m.loop_gain;
    c(0, 2 * i) = 1.0;
  }
  return StateSpace(a, b, c, Matrix::Zero(1, 1));
}

std::complex<double> ieej_response(const IeejModel& m, double freq_hz) {
  const std::complex<double> s(0.0, 2.0 * M_PI * freq_hz);
  std::complex<double> sum = 0.0;
  for (int i = 0; i < kModes; ++i) {
    const double w = 2.0 * M_PI * m.fn_hz[i];
    sum += m.g[i] / (s * s + 2.0 * m.zeta[i] * w * s + w * w);
  }
  return m.loop_gain * kForceGain * sum * std::exp(-s * m.delay_s);
}

StateSpace ieej_discrete(const IeejModel& m, double sample_time_s) {
  return c2d_with_input_delay(ieej_delay_free(m), sample_time_s, m.delay_s);
}

}  // namespace smlc::ieej
