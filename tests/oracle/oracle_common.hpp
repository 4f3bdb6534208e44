#pragma once
// Shared machinery of the oracle tests: the systems compared, the JSON exchange with the
// SciPy/Octave scripts (temp files), running them, and relative-difference measures.
// The oracles FAIL (never skip) when /usr/bin/python3 + scipy or octave-cli + control are
// missing: scripts/setup.sh installs them.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "smlc/lti/lti.hpp"
#include "smlc/plant/vcm.hpp"

namespace oracle {

using json = nlohmann::json;
using smlc::ComplexVector;
using smlc::Matrix;
using smlc::StateSpace;
using smlc::Vector;

/// One system of the comparison, with where and how it is sampled.
struct Case {
  std::string name;
  StateSpace sys;                  ///< continuous (compared after c2d) or discrete (compared as is)
  double sample_time_s = 0;        ///< for c2d of continuous systems
  std::vector<double> freqs_hz;    ///< continuous-time grid
  std::vector<double> freqs_d_hz;  ///< discrete grid (below Nyquist)
  int nsteps = 200;
  double prewarp_hz = 0;  ///< Octave's tustin with prewarp (0: not compared)
  bool matched = false;   ///< Octave's matched (SISO)
};

inline std::vector<double> grid(double lo, double hi, int n) {
  const Vector f = smlc::logspace_hz(lo, hi, n);
  return {f.data(), f.data() + f.size()};
}

inline StateSpace tf_ss(std::initializer_list<double> num, std::initializer_list<double> den,
                        double dt = 0) {
  Vector n(static_cast<Eigen::Index>(num.size()));
  Vector d(static_cast<Eigen::Index>(den.size()));
  Eigen::Index i = 0;
  for (double x : num) n(i++) = x;
  i = 0;
  for (double x : den) d(i++) = x;
  return smlc::ss(smlc::tf(n, d, dt));
}

/// The paper's VCM plus six other kinds of system (DESIGN/issue 2): lightly damped resonance,
/// integrators, non-minimum phase, a Pade-approximated delay, a discrete z^-n delay, MIMO,
/// a notch filter.
inline std::vector<Case> cases(bool include_pade_delay) {
  std::vector<Case> c;
  const double pi2 = 2 * M_PI;
  c.push_back({"vcm_pade3_100k", smlc::vcm_continuous(), 1e-5, grid(1, 50e3, 120),
               grid(1, 0.499e5, 120), 300, 0, false});
  c.push_back({"vcm_pade3_1k", smlc::vcm_continuous(), 1e-3, grid(1, 50e3, 60), grid(1, 499, 80),
               100, 0, false});
  c.push_back({"vcm_delay_free_11k", smlc::vcm_delay_free(), 1.0 / 11000, grid(1, 50e3, 60),
               grid(1, 5499, 80), 200, 0, false});
  const double w0 = pi2 * 1000;
  c.push_back({"resonance_zeta0.005", tf_ss({w0 * w0}, {1, 2 * 0.005 * w0, w0 * w0}), 1e-4,
               grid(10, 1e5, 100), grid(10, 4999, 100), 400, 0, true});
  c.push_back({"double_integrator", tf_ss({1.3e8}, {1, 0, 0}), 1e-3, grid(0.1, 1e4, 50),
               grid(0.1, 499, 50), 100, 0, false});
  c.push_back({"integrator_lead", tf_ss({50, 500}, {1, 100, 0}), 1e-3, grid(0.1, 1e4, 50),
               grid(0.1, 499, 50), 100, 0, true});
  c.push_back({"non_minimum_phase", tf_ss({-1, 100}, {1, 210, 2000}), 1e-3, grid(0.1, 1e4, 50),
               grid(0.1, 499, 50), 100, 0, true});
  const double wn = pi2 * 2000;
  c.push_back({"notch_2kHz", tf_ss({1, 2 * 0.01 * wn, wn * wn}, {1, 2 * 0.5 * wn, wn * wn}),
               1.0 / 20000, grid(10, 1e5, 100), grid(10, 9999, 100), 200, 2000.0, true});
  if (include_pade_delay) {
    c.push_back({"pade5_delay_lowpass", smlc::series(smlc::pade_ss(1e-3, 5), tf_ss({50}, {1, 50})),
                 1e-4, grid(0.1, 1e4, 80), grid(0.1, 4999, 80), 300, 0, false});
  }
  c.push_back({"discrete_z^-7_lowpass",
               smlc::series(smlc::discrete_delay(7, 1e-3), tf_ss({0.2}, {1, -0.8}, 1e-3)),
               1e-3,
               grid(0.1, 499, 60),
               {},
               60,
               0,
               false});
  {
    Matrix a(3, 3);
    a << -1, 2, 0, -2, -1, 0, 0, 0, -5;
    Matrix b(3, 2);
    b << 1, 0, 0, 1, 1, 1;
    Matrix cm(2, 3);
    cm << 1, 0, 1, 0, 1, -1;
    Matrix d(2, 2);
    d << 0, 0.5, 0, 0;
    c.push_back({"mimo_2x2", StateSpace(a, b, cm, d), 0.05, grid(0.01, 100, 40),
                 grid(0.01, 9.99, 40), 80, 0, false});
  }
  return c;
}

inline json mat_json(const Matrix& m) {
  std::vector<double> data;
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) data.push_back(m(i, j));
  }
  return {{"rows", m.rows()}, {"cols", m.cols()}, {"data", data}};
}

inline json case_json(const Case& c, const std::vector<std::string>& methods) {
  return {{"name", c.name},
          {"A", mat_json(c.sys.A())},
          {"B", mat_json(c.sys.B())},
          {"C", mat_json(c.sys.C())},
          {"D", mat_json(c.sys.D())},
          {"dt", c.sys.dt()},
          {"sample_time_s", c.sample_time_s},
          {"freqs_hz", c.freqs_hz},
          {"freqs_d_hz", c.freqs_d_hz},
          {"nsteps", c.nsteps},
          {"methods", methods},
          {"prewarp_hz", c.prewarp_hz},
          {"matched", c.matched && c.sys.ninputs() == 1 && c.sys.noutputs() == 1}};
}

/// A fresh temporary folder for one test file's exchange.
inline std::filesystem::path exchange_dir(const std::string& tag) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("smlc-oracle-" + tag + "-" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}

/// Runs a command; returns (exit code, combined output).
inline std::pair<int, std::string> run(const std::string& cmd) {
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return {-1, "popen failed"};
  std::string out;
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int st = ::pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

inline json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

inline std::vector<std::complex<double>> complex_of(const json& a, const std::string& key) {
  const std::vector<double> re = a.at(key + "_re").get<std::vector<double>>();
  const std::vector<double> im = a.at(key + "_im").get<std::vector<double>>();
  std::vector<std::complex<double>> z(re.size());
  for (size_t i = 0; i < re.size(); ++i) z[i] = {re[i], im[i]};
  return z;
}

/// Our response as [nf][p][m] flattened (the scripts' layout).
inline std::vector<std::complex<double>> our_freqresp(const StateSpace& s,
                                                      const std::vector<double>& f) {
  const Vector fv = Eigen::Map<const Vector>(f.data(), static_cast<Eigen::Index>(f.size()));
  const std::vector<smlc::ComplexMatrix> g = smlc::frequency_response_mimo(s, fv);
  std::vector<std::complex<double>> out;
  for (const auto& gm : g) {
    for (Eigen::Index i = 0; i < gm.rows(); ++i) {
      for (Eigen::Index j = 0; j < gm.cols(); ++j) out.push_back(gm(i, j));
    }
  }
  return out;
}

/// Our step / unit-pulse responses as [m][p][n] flattened.
inline std::vector<double> our_time(const StateSpace& s, int n, bool step) {
  std::vector<double> out;
  for (int j = 0; j < s.ninputs(); ++j) {
    const smlc::TimeResponse r =
        step ? smlc::step_response(s, n, j) : smlc::impulse_response(s, n, j);
    for (Eigen::Index i = 0; i < r.outputs.rows(); ++i) {
      for (Eigen::Index k = 0; k < r.outputs.cols(); ++k) out.push_back(r.outputs(i, k));
    }
  }
  return out;
}

/// max_i |a_i - b_i| / |b_i|: pointwise relative difference (frequency responses never
/// vanish on our grids).
inline double max_rel_pointwise(const std::vector<std::complex<double>>& a,
                                const std::vector<std::complex<double>>& b) {
  double m = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    m = std::max(m, std::abs(a[i] - b[i]) / std::abs(b[i]));
  }
  return a.size() == b.size() ? m : INFINITY;
}

/// max_i |a_i - b_i| / max_j |b_j| per block of length n: relative to the signal's peak (time
/// responses cross zero, so pointwise relative differences are meaningless there).
inline double max_rel_peak(const std::vector<double>& a, const std::vector<double>& b, size_t n) {
  if (a.size() != b.size() || n == 0) return INFINITY;
  double m = 0;
  for (size_t s = 0; s < a.size(); s += n) {
    double peak = 0;
    for (size_t k = s; k < s + n; ++k) peak = std::max(peak, std::abs(b[k]));
    if (peak == 0) continue;
    for (size_t k = s; k < s + n; ++k) m = std::max(m, std::abs(a[k] - b[k]) / peak);
  }
  return m;
}

/// Prints one measured line (collected by the test log; the report quotes them).
inline void report(const std::string& oracle, const std::string& quantity, const std::string& sys,
                   double rel) {
  std::printf("[oracle] %-6s %-14s %-26s max rel diff %.3e\n", oracle.c_str(), quantity.c_str(),
              sys.c_str(), rel);
}

}  // namespace oracle
