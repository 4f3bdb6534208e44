#pragma once
/// Convergence analysis of the learning loop (DESIGN.md section 3, docs/convergence.md).
///
/// The learning law of Eq. (13) is a gradient rule: c_i accumulates -K_L z_i s, so it converges
/// only for the components of w~ that reach K s with a phase within +-90 deg. Two checks:
///
/// (a) Frequency domain (approximate, explains why). The map from w~ to K s is
///     T(z) = L(z) / (1 + L(z)),  L(z) = K F(z) P(z),
///     F(z) = fs (1 - z^-1) + Lambda + Gamma dt / (1 - z^-1)       (the kernel's discrete Eq. 8),
///     times z^lead with the phase-lead option (the update pairs s[k] with z_i(t_k - lead dt)).
///     phase_limit_hz is the lowest frequency where the phase of that map leaves +-90 deg
///     (Re T = 0); the basis carries content up to roughly N/(2T), and the harmonics n/T of the
///     controller's period that lie beyond the limit are listed.
///
/// (b) Exact for Q = 0 without quantiser or saturation (the loop is then linear and periodic):
///     the state (plant x, the controller's e[k-1] and integral, the N coefficients) after the
///     P samples in which the sample phases repeat (fs T = P/m: m periods) is M times the state
///     before, and the asymptotic convergence factor per period is rho(M)^(1/m). M's action is
///     computed by running the real kernel (SlidingModeLearningController) and plant stepper
///     in the simulator's own closed loop (sim/closed_loop.hpp) with zero disturbance, so the
///     analysis cannot drift from the controller. Dense (M column by column, Eigen's
///     EigenSolver) up to dense_max_dim, else Spectra's GenEigsSolver (Arnoldi) on M's action.
///     When fs T has no rational form with a small denominator, a nearby period T' = P/(m fs)
///     is analysed and the result says so. When Gamma = 0 the integral does not feed back and
///     is left out of the state (it would add a spurious eigenvalue 1).
///
/// Units: frequencies in Hz, time in s, gains as in SmlcConfig. Real-time: no.
#include <complex>
#include <cstdint>
#include <string>
#include <vector>

#include "smlc/kernel/smlc.hpp"
#include "smlc/lti/lti.hpp"

namespace smlc::analysis {

enum class EigenMethod : std::uint8_t { kAuto = 0, kDense = 1, kIterative = 2 };

struct ConvergenceInputs {
  /// Plant at the controller rate: discrete, SISO, strictly proper (D = 0), <= 16 states.
  StateSpace plant;
  double sample_rate_hz = 0;  ///< fs, Hz; must match 1/plant.dt()
  /// Gains and basis. Q, boundary_layer and u_limit_a are ignored (set to 0): the analysis is
  /// that of the Q = 0, unsaturated linearisation.
  SmlcConfig smlc{};
  EigenMethod method = EigenMethod::kAuto;
  int dense_max_dim = 1200;                   ///< auto: dense up to this state dimension
  std::int64_t max_denominator = 1000;        ///< m <= this for an exact window
  std::int64_t max_window_samples = 4000000;  ///< P limit (cost: dimension x P kernel steps)
  int frequency_grid_points = 20000;          ///< grid of the phase scan, 0 .. Nyquist
};

/// (a) The frequency-domain check.
struct FrequencyCheck {
  /// Lowest frequency where the phase of T e^{j w lead dt} leaves +-90 deg; +inf when it
  /// stays within up to Nyquist.
  double phase_limit_hz = 0;
  double basis_content_hz = 0;  ///< N / (2T): the highest harmonic the basis represents
  bool basis_beyond_limit = false;
  int harmonics_within = 0;  ///< harmonics n/T (n = 1 .. N/2, below Nyquist) under the limit
  std::vector<double> harmonics_beyond_hz;  ///< those at or above it
};

/// (b) The exact check.
struct ExactCheck {
  double rho_window = 0;  ///< spectral radius of M (over P samples)
  std::complex<double> dominant_eigenvalue{};
  double factor_per_period = 0;  ///< rho^(1/m): asymptotic error ratio from period to period
  double feedback_factor_per_period = 0;  ///< the same with K_L = 0 (feedback loop alone)
  std::int64_t window_samples = 0;        ///< P
  std::int64_t window_periods = 0;        ///< m
  bool rational_approximation = false;    ///< true: analysed at period_used_s, not the given T
  double period_used_s = 0;
  int dimension = 0;      ///< state dimension of M
  std::string method;     ///< "dense" or "iterative (Arnoldi, Spectra)"
  bool converged = true;  ///< the iterative eigensolver converged
};

enum class Verdict : std::uint8_t {
  kConverges = 0,         ///< factor per period < 1
  kDiverges = 1,          ///< factor per period > 1
  kMarginal = 2,          ///< |factor - 1| <= 1e-12
  kFeedbackUnstable = 3,  ///< the feedback loop without learning is not stable
};
[[nodiscard]] const char* to_string(Verdict v) noexcept;

struct ConvergenceReport {
  FrequencyCheck frequency;
  ExactCheck exact;
  Verdict verdict = Verdict::kConverges;
  double natural_gain = 0;         ///< K_L h / K (unit-area kernel; x (sp/2)^2 for peak_one)
  std::vector<std::string> hints;  ///< what to change (reduce N, lower K_L, add phase lead)
  std::vector<std::string> notes;  ///< approximations made
};

/// Every problem with the inputs (messages name the field, value and rule).
[[nodiscard]] std::vector<std::string> find_convergence_problems(const ConvergenceInputs& in);

/// (a). Throws std::invalid_argument on bad inputs.
[[nodiscard]] FrequencyCheck frequency_check(const ConvergenceInputs& in);
/// (b). Throws std::invalid_argument on bad inputs, std::runtime_error when P is too large.
[[nodiscard]] ExactCheck exact_check(const ConvergenceInputs& in);
/// Both, with the verdict and hints.
[[nodiscard]] ConvergenceReport analyze_convergence(const ConvergenceInputs& in);

/// The discrete map w~ -> K s (with the lead), at the given frequencies: for plots and tests.
[[nodiscard]] ComplexVector learning_loop_response(const ConvergenceInputs& in,
                                                   const Vector& freq_hz);

/// A few lines for a terminal: the verdict first.
[[nodiscard]] std::string format_report(const ConvergenceReport& r);

}  // namespace smlc::analysis
