#include "smlc/control/validate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "smlc/control/problem.hpp"
#include "smlc/control/validate_peers.hpp"

namespace smlc {

std::string format_value(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string escape_control(std::string_view text, bool keep_newlines) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u != 0x7f) {
      out += c;
    } else if (keep_newlines && (c == '\n' || c == '\t')) {
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 0xf];
    }
  }
  return out;
}

std::string Problem::to_string() const {
  std::string out = severity == Severity::kWarning ? "warning: " : "";
  out += escape_control(key) + " = " + escape_control(value) + ": " + escape_control(message);
  return out;
}

bool has_errors(const std::vector<Problem>& problems) noexcept {
  for (const Problem& p : problems) {
    if (p.severity == Problem::Severity::kError) return true;
  }
  return false;
}

namespace {

std::vector<Problem> filter(const std::vector<Problem>& problems, Problem::Severity s) {
  std::vector<Problem> out;
  for (const Problem& p : problems) {
    if (p.severity == s) out.push_back(p);
  }
  return out;
}

/// Collects problems under a key prefix.
class Collector {
 public:
  explicit Collector(const std::string& prefix) : prefix_(prefix) {}

  [[nodiscard]] std::string key(const char* field) const {
    return prefix_.empty() ? std::string(field) : prefix_ + "." + field;
  }
  void add(const char* field, std::string value, std::string message,
           Problem::Severity s = Problem::Severity::kError) {
    out_.push_back({key(field), std::move(value), std::move(message), s});
  }
  /// A non-negative finite quantity (a gain or an option); `what` names it with its unit.
  bool non_negative(const char* field, double v, const char* unit, const char* what) {
    if (std::isfinite(v) && v >= 0) return true;
    add(field, format_value(v),
        std::string("must be a finite number >= 0 ") + unit + " (" + what + ")");
    return false;
  }
  /// A positive finite quantity.
  bool positive(const char* field, double v, const char* unit, const char* what) {
    if (std::isfinite(v) && v > 0) return true;
    add(field, format_value(v),
        std::string("must be a finite number > 0 ") + unit + " (" + what + ")");
    return false;
  }
  std::vector<Problem> take() { return std::move(out_); }

 private:
  std::string prefix_;
  std::vector<Problem> out_;
};

bool check_sample_time(std::vector<Problem>& out, double dt) {
  if (std::isfinite(dt) && dt > 0) return true;
  out.push_back({"sample_time_s", format_value(dt),
                 "must be a finite number > 0 s (the controller's sample time dt = 1/fs)",
                 Problem::Severity::kError});
  return false;
}

}  // namespace

std::vector<Problem> errors_of(const std::vector<Problem>& problems) {
  return filter(problems, Problem::Severity::kError);
}
std::vector<Problem> warnings_of(const std::vector<Problem>& problems) {
  return filter(problems, Problem::Severity::kWarning);
}

std::string join_problems(const std::vector<Problem>& problems) {
  std::string out;
  for (const Problem& p : problems) {
    if (!out.empty()) out += '\n';
    out += p.to_string();
  }
  return out;
}

void throw_if_errors(const std::vector<Problem>& problems, const std::string& what) {
  const std::vector<Problem> errors = errors_of(problems);
  if (errors.empty()) return;
  throw std::invalid_argument(what + " (" + std::to_string(errors.size()) +
                              (errors.size() == 1 ? " problem" : " problems") + "):\n" +
                              join_problems(errors));
}

std::vector<Problem> find_problems(const SmlcConfig& c, double sample_time_s,
                                   const std::string& key_prefix) {
  Collector col(key_prefix);
  col.non_negative("K", c.K, "A/(um/s)", "K of Eq. (10), the feedback gain on s");
  col.non_negative("Lambda", c.Lambda, "1/s", "Lambda of Eq. (8)");
  col.non_negative("Gamma", c.Gamma, "1/s^2", "Gamma of Eq. (8)");
  col.non_negative("Q", c.Q, "A", "Q of Eq. (10), the switching gain");
  col.non_negative("KL", c.KL, "A/um", "K_L of Eq. (13), the learning gain");
  const bool period_ok =
      col.positive("period_s", c.period_s, "s", "T, the learning period of Eq. (14)");
  const bool fourier = c.basis == BasisKind::kFourier;
  const bool n_ok = fourier
                        ? c.N >= 3 && c.N % 2 == 1 && fourier_harmonics(c) <= kMaxFourierHarmonics
                        : c.N >= 2 && c.N <= kMaxShapeFunctions;
  std::vector<Problem> dt_problems;
  const bool dt_ok = check_sample_time(dt_problems, sample_time_s);
  if (c.basis != BasisKind::kHat && !fourier) {
    col.add("basis", std::to_string(static_cast<int>(c.basis)), "must be hat or fourier");
  } else if (fourier) {
    // The Fourier basis of the paper's Section 4: N = 2H + 1 coefficients (1, cos, sin).
    const int h = fourier_harmonics(c);
    if (c.N < 3 || c.N % 2 == 0) {
      col.add("H", std::to_string(h),
              "must be >= 1: the number of harmonics of the Fourier basis (N = 2H + 1 = " +
                  std::to_string(c.N) + " coefficients must be odd and >= 3)");
    } else if (h > kMaxFourierHarmonics) {
      col.add("H", std::to_string(h),
              "must be <= " + std::to_string(kMaxFourierHarmonics) +
                  " harmonics (every coefficient is updated every sample: the step costs O(H))");
    } else if (period_ok && dt_ok && !basis_fits(c, c.period_s, sample_time_s)) {
      const std::string rule =
          "must be < T/(2 dt) = " + format_value(c.period_s / (2 * sample_time_s)) +
          " so that the highest harmonic H/T = " + format_value(h / c.period_s) +
          " Hz lies below the Nyquist frequency 1/(2 dt) = " + format_value(0.5 / sample_time_s) +
          " Hz";
      if (c.allow_undersampled_basis) {
        col.add("H", std::to_string(h),
                rule + "; allowed by allow_undersampled_basis = true, for demonstration only",
                Problem::Severity::kWarning);
      } else {
        col.add("H", std::to_string(h), rule);
      }
    }
    if (std::isfinite(c.leakage_per_s) && c.leakage_per_s != 0) {
      col.add("leakage_per_s", format_value(c.leakage_per_s),
              "must be 0 with basis = fourier (the leakage is defined through the hats' "
              "positive regressor, whose mean is 1/N; the Fourier regressors have mean 0)");
    }
  }
  if (!fourier && c.N < 2) {
    col.add("N", std::to_string(c.N),
            "must be >= 2: the number of independent shape functions on the periodic axis "
            "(Eq. 14)");
  } else if (!fourier && c.N > kMaxShapeFunctions) {
    col.add("N", std::to_string(c.N),
            "must be <= " + std::to_string(kMaxShapeFunctions) +
                " shape functions (the limit of a controller's setup memory: its coefficients "
                "and z table grow with N; a basis whose support d = 2T/N spans two samples has "
                "N = T/dt)");
  }
  if (!fourier && period_ok && n_ok && dt_ok) {
    const double h = c.period_s / c.N;
    // Same 1e-12 relative slack as the kernel's check_config: T/N computed from a T that is a
    // whole number of samples must not be refused for its last bit.
    if (h < sample_time_s * (1.0 - 1e-12)) {
      const std::string rule = "must be <= T/dt = " + format_value(c.period_s / sample_time_s) +
                               " so that the support d = 2T/N = " + format_value(2.0 * h) +
                               " s of each shape function spans at least two samples of dt = " +
                               format_value(sample_time_s) + " s (Eq. 14; the paper's Section 4)";
      if (c.allow_undersampled_basis) {
        col.add("N", std::to_string(c.N),
                rule + "; allowed by allow_undersampled_basis = true, for demonstration only",
                Problem::Severity::kWarning);
      } else {
        col.add("N", std::to_string(c.N),
                rule + " (set allow_undersampled_basis = true to run it anyway)");
      }
    }
  }
  if (!std::isfinite(c.sp_s) || c.sp_s < 0) {
    col.add("sp_s", format_value(c.sp_s),
            "must be a finite number >= 0 s (the kernel span sp of Fig. 4; 0 = Dirac kernel)");
  } else if (period_ok && c.sp_s > c.period_s) {
    col.add("sp_s", format_value(c.sp_s),
            "must be <= T = " + format_value(c.period_s) +
                " s (the kernel window of Fig. 4 spans at most one period)");
  }
  if (c.sp_s == 0 && c.kernel_normalization == KernelNormalization::kPeakOne) {
    col.add("kernel_normalization", "peak_one",
            "needs sp_s > 0 s: a peak-one kernel of span 0 has zero area, so every z_i would "
            "vanish and nothing would be learned; use unit_area with the Dirac kernel");
  } else if (c.kernel_normalization != KernelNormalization::kUnitArea &&
             c.kernel_normalization != KernelNormalization::kPeakOne) {
    col.add("kernel_normalization", std::to_string(static_cast<int>(c.kernel_normalization)),
            "must be unit_area or peak_one");
  }
  if (c.lead_samples < 0) {
    col.add("lead_samples", std::to_string(c.lead_samples),
            "must be >= 0 samples (the phase lead of the update; 0 = the paper's law)");
  } else if (period_ok && dt_ok && !(c.lead_samples < c.period_s / sample_time_s)) {
    col.add("lead_samples", std::to_string(c.lead_samples),
            "must be < T/dt = " + format_value(c.period_s / sample_time_s) +
                " samples (a lead of a whole period is the same phase again; the useful lead is "
                "about the loop delay)");
  }
  col.non_negative("boundary_layer", c.boundary_layer, "um/s",
                   "phi of sat(s/phi); 0 = sgn(s), the paper's law");
  if (col.non_negative("leakage_per_s", c.leakage_per_s, "1/s",
                       "the mean decay rate sigma of the coefficients; 0 = no leakage") &&
      !fourier && n_ok && dt_ok && c.leakage_per_s > 0 &&
      !(c.leakage_per_s * sample_time_s * c.N < 1.0)) {
    col.add("leakage_per_s", format_value(c.leakage_per_s),
            "must be < 1/(N dt) = " + format_value(1.0 / (c.N * sample_time_s)) +
                " 1/s so that a coefficient's per-sample decay factor 1 - sigma N dt z_i/scale "
                "stays in (0, 1)");
  }
  col.non_negative("u_limit_a", c.u_limit_a, "A", "the actuator limit |u| <= u_limit_a; 0 = none");
  if (c.max_table_entries < 0) {
    col.add("max_table_entries", std::to_string(c.max_table_entries),
            "must be >= 0 entries (the cap of the z table; 0 = always closed form)");
  }
  std::vector<Problem> out = col.take();
  out.insert(out.end(), dt_problems.begin(), dt_problems.end());
  return out;
}

std::vector<Problem> find_problems(const PidConfig& c, double sample_time_s,
                                   const std::string& key_prefix) {
  Collector col(key_prefix);
  col.non_negative("K", c.K, "A/(um/s)", "K = K_D of the equivalent PD, Section 3");
  col.non_negative("Lambda", c.Lambda, "1/s", "Lambda = K_P/K_D");
  col.non_negative("Gamma", c.Gamma, "1/s^2", "Gamma = K_I/K_D; 0 = the PD");
  col.non_negative("u_limit_a", c.u_limit_a, "A", "the actuator limit |u| <= u_limit_a; 0 = none");
  std::vector<Problem> out = col.take();
  check_sample_time(out, sample_time_s);
  return out;
}

std::vector<Problem> find_problems(const RepetitiveConfig& c, double sample_time_s,
                                   const std::string& key_prefix) {
  Collector col(key_prefix);
  std::vector<Problem> dt_problems;
  const bool dt_ok = check_sample_time(dt_problems, sample_time_s);
  const bool t_ok = col.positive("period_s", c.period_s, "s", "T, the period learned");
  col.non_negative("kr", c.kr, "(dimensionless)", "the learning gain k_r");
  const bool lead_ok = c.lead_samples >= 0;
  if (!lead_ok) {
    col.add("lead_samples", std::to_string(c.lead_samples),
            "must be an integer >= 0 (k, the phase lead z^k in samples)");
  }
  const bool m_ok = c.q_half_order >= 0 && c.q_half_order <= kMaxQFilterHalfOrder;
  if (!m_ok) {
    col.add("q_half_order", std::to_string(c.q_half_order),
            "must be an integer in 0.." + std::to_string(kMaxQFilterHalfOrder) +
                " (m: the Q-filter has 2m + 1 taps; 0 = Q = 1)");
  }
  if (m_ok && c.q_half_order > 0 && dt_ok &&
      !(std::isfinite(c.q_cutoff_hz) && c.q_cutoff_hz > 0 && c.q_cutoff_hz < 0.5 / sample_time_s)) {
    col.add("q_cutoff_hz", format_value(c.q_cutoff_hz),
            "must be a finite number in (0, " + format_value(0.5 / sample_time_s) +
                ") Hz: the Q-filter's cut-off, below the Nyquist frequency 1/(2 dt) (the sample "
                "rate / 2)");
  }
  if (c.max_samples < 1) {
    col.add("max_samples", std::to_string(c.max_samples), "must be an integer >= 1");
  }
  if (dt_ok && t_ok && lead_ok && m_ok) {
    const double n = std::round(c.period_s / sample_time_s);
    const double need = c.q_half_order + c.lead_samples + 1.0;
    if (!(n >= need)) {
      col.add("period_s", format_value(c.period_s),
              "gives N = round(T/dt) = " + format_value(n) +
                  " samples: the memory of one period needs N >= q_half_order + lead_samples + "
                  "1, m + k + 1 = " +
                  format_value(need) + " (the Q-filter's and the lead's reach)");
    } else if (c.max_samples >= 1 && !(n <= static_cast<double>(c.max_samples))) {
      col.add("period_s", format_value(c.period_s),
              "gives N = round(T/dt) = " + format_value(n) + " samples of memory: more than " +
                  "max_samples = " + std::to_string(c.max_samples));
    }
  }
  std::vector<Problem> out = col.take();
  out.insert(out.end(), dt_problems.begin(), dt_problems.end());
  return out;
}

std::vector<Problem> find_problems(const AfcConfig& c, double sample_time_s,
                                   const std::string& key_prefix) {
  Collector col(key_prefix);
  std::vector<Problem> dt_problems;
  const bool dt_ok = check_sample_time(dt_problems, sample_time_s);
  const bool t_ok = col.positive("period_s", c.period_s, "s", "T, the period of the harmonics");
  if (c.count < 1 || c.count > kMaxAfcHarmonics) {
    col.add("harmonics", std::to_string(c.count),
            "holds " + std::to_string(c.count) + " harmonics: must hold 1.." +
                std::to_string(kMaxAfcHarmonics));
  }
  const int count = std::clamp(c.count, 0, kMaxAfcHarmonics);
  for (int i = 0; i < count; ++i) {
    const AfcHarmonic& h = c.harmonics[static_cast<std::size_t>(i)];
    const std::string pre = "harmonics[" + std::to_string(i) + "].";
    if (h.order < 0) {
      col.add((pre + "order").c_str(), std::to_string(h.order),
              "must be an integer >= 0 (the harmonic n / T; 0 = the bias)");
    } else if (dt_ok && t_ok && !(2.0 * h.order * sample_time_s < c.period_s)) {
      col.add((pre + "order").c_str(), std::to_string(h.order),
              "harmonic " + std::to_string(h.order) +
                  " / T = " + format_value(h.order / c.period_s) +
                  " Hz must be below the Nyquist frequency 1/(2 dt) = " +
                  format_value(0.5 / sample_time_s) + " Hz");
    }
    for (int j = 0; j < i; ++j) {
      if (c.harmonics[static_cast<std::size_t>(j)].order == h.order) {
        col.add((pre + "order").c_str(), std::to_string(h.order),
                "order " + std::to_string(h.order) + " is listed twice (harmonics[" +
                    std::to_string(j) + "].order too): orders must be distinct");
        break;
      }
    }
    col.non_negative((pre + "mu").c_str(), h.mu, "per sample", "the adaptation gain mu");
    if (!std::isfinite(h.phase_rad)) {
      col.add((pre + "phase_rad").c_str(), format_value(h.phase_rad),
              "must be a finite number (rad, the phase compensation)");
    }
  }
  std::vector<Problem> out = col.take();
  out.insert(out.end(), dt_problems.begin(), dt_problems.end());
  return out;
}

}  // namespace smlc
