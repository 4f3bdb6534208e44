#pragma once
/// Library-side validation of the controllers' configurations, and the factories that use it.
/// Every problem is reported at once, with the dotted key, the value at full precision (%.17g)
/// and the rule with its unit (STYLE.md). The kernel's own init() only returns a status code
/// (it builds with -fno-exceptions); these functions are the throwing check on user input.
/// Real-time: no.
#include <stdexcept>
#include <string>
#include <vector>

#include "smlc/control/problem.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/smlc.hpp"

namespace smlc {

/// Every problem of an SMLC configuration at sample time dt (s). Keys are key_prefix + "." +
/// the field name (DESIGN.md section 6: K, Lambda, Gamma, Q, KL, N, period_s, sp_s,
/// kernel_normalization, lead_samples, boundary_layer, leakage_per_s, u_limit_a,
/// max_table_entries); the sample time is reported under "sample_time_s". Rules:
///  - gains K, Lambda, Gamma, Q, KL (Eqs. 8, 10, 13) finite and >= 0;
///  - period_s (T) finite and > 0; N >= 2 (Eq. 14, N independent coefficients);
///  - h = T/N >= dt, i.e. the support d = 2T/N spans at least two samples (Eq. 14; the paper's
///    Section 4), an error unless allow_undersampled_basis, then a warning;
///  - 0 <= sp_s <= T (Fig. 4); sp_s = 0 with peak_one refused (z would vanish);
///  - lead_samples >= 0; boundary_layer, u_limit_a finite and >= 0;
///  - leakage_per_s finite, >= 0 and < 1/(N dt) (the per-sample decay factor stays in (0, 1));
///  - max_table_entries >= 0.
///  - N <= kMaxShapeFunctions (setup memory: the coefficients and the z table grow with N);
///  - lead_samples below the samples of a period T/dt (a lead of a period is no lead);
///  - basis = fourier (reported under H, the harmonics, N = 2H + 1): 1 <= H <=
///  kMaxFourierHarmonics,
///    H/T below the Nyquist frequency 1/(2 dt) (a warning with allow_undersampled_basis), no
///    leakage; the hat-only rules on N (h >= dt, N <= kMaxShapeFunctions) do not apply.
[[nodiscard]] std::vector<Problem> find_problems(const SmlcConfig& config, double sample_time_s,
                                                 const std::string& key_prefix = "");

/// The most shape functions a controller takes (2^20: 8 MiB of coefficients; the largest basis
/// with d = 2T/N of two samples at 100 kHz has N = T/dt, 100 000 for a 1 s period).
inline constexpr int kMaxShapeFunctions = 1 << 20;

/// The most harmonics of a Fourier basis (basis = fourier: N = 2H + 1 coefficients, all of them
/// updated every sample, so the step costs O(H): 2049 coefficients is about 10 us per sample).
inline constexpr int kMaxFourierHarmonics = 1024;

/// Every problem of a PD/PID configuration (K, Lambda, Gamma, u_limit_a finite and >= 0).
[[nodiscard]] std::vector<Problem> find_problems(const PidConfig& config, double sample_time_s,
                                                 const std::string& key_prefix = "");

/// Throws std::invalid_argument with every error of `problems`, one per line, after `what`.
void throw_if_errors(const std::vector<Problem>& problems, const std::string& what);

/// Validates and constructs an SMLC. Throws std::invalid_argument listing every error (nothing
/// is constructed); warnings (e.g. an undersampled basis allowed by allow_undersampled_basis)
/// are appended to *warnings when given.
template <typename Scalar = double, int Dof = 1>
[[nodiscard]] SlidingModeLearningController<Scalar, Dof> make_smlc(
    const SmlcConfig& config, double sample_time_s, const std::string& key_prefix = "",
    std::vector<Problem>* warnings = nullptr) {
  const std::vector<Problem> problems = find_problems(config, sample_time_s, key_prefix);
  throw_if_errors(problems, "invalid SMLC configuration");
  SlidingModeLearningController<Scalar, Dof> c;
  const InitStatus st = c.init(config, sample_time_s);
  if (st != InitStatus::kOk) {
    // find_problems checks everything init() checks: reaching here is a bug in smlc.
    throw std::logic_error(std::string("smlc: SMLC init refused a validated configuration: ") +
                           to_string(st));
  }
  if (warnings) {
    for (const Problem& p : problems) {
      if (p.severity == Problem::Severity::kWarning) warnings->push_back(p);
    }
  }
  return c;
}

/// Validates and constructs a PD/PID. Throws std::invalid_argument listing every error.
template <typename Scalar = double>
[[nodiscard]] PidController<Scalar> make_pid(const PidConfig& config, double sample_time_s,
                                             const std::string& key_prefix = "") {
  throw_if_errors(find_problems(config, sample_time_s, key_prefix), "invalid PID configuration");
  PidController<Scalar> c;
  const InitStatus st = c.init(config, sample_time_s);
  if (st != InitStatus::kOk) {
    throw std::logic_error(std::string("smlc: PID init refused a validated configuration: ") +
                           to_string(st));
  }
  return c;
}

}  // namespace smlc
