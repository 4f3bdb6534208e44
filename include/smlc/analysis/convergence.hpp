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
///     the learning loop is a discrete LTI system G from the learned input w~ to the learning
///     signal s (for the paper's SMLC: plant, surface and u = w~ - K s; smlc_learning_loop()),
///     and the learning law c_i <- c_i - K_L dt z_i(t_k - lead dt) s[k] on the kernel's own
///     regressor (SlidingModeLearningController::regressor). The state (G's state, the N
///     coefficients) after the P samples in which the sample phases repeat (fs T = P/m: m
///     periods) is M times the state before, and the asymptotic convergence factor per period
///     is rho(M)^(1/m). Three ways to rho(M) (docs/convergence.md):
///       dense: M column by column, Eigen's EigenSolver (small state and window);
///       structured: the hats are uniform, so a shift of a = P/g samples moves the regressor
///         by b = mN/g shape functions (g = gcd(P, mN)); M = (S F0)^g with F0 the map over a
///         samples and S the shift, and the eigenvalues of S F0 are the roots of the
///         determinant of a small matrix T(lambda) (G's states plus the few coefficients F0
///         touches). They are found by Newton's method from N + n starts and the largest is
///         verified by counting the roots outside its circle (argument principle): rho is
///         exact to 1e-6 relative. Seconds for any N;
///       iterative: Spectra's GenEigsSolver (Arnoldi) on M's action (explicit request only:
///         the eigenvalues near the unit circle are too clustered for it at large N).
///     When fs T has no rational form with a small denominator, or the window has no usable
///     shift symmetry for a state too large for the dense method, a nearby period
///     T' = P/(m fs) is analysed and the result says so. When Gamma = 0 the integral does not
///     feed back and is left out of the state (it would add a spurious eigenvalue 1). A method
///     that cannot certify rho gives no verdict (kUndetermined), never "converges".
///
/// Units: frequencies in Hz, time in s, gains as in SmlcConfig. Real-time: no.
#include <complex>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "smlc/kernel/smlc.hpp"
#include "smlc/lti/lti.hpp"

namespace smlc::analysis {

enum class EigenMethod : std::uint8_t { kAuto = 0, kDense = 1, kIterative = 2, kStructured = 3 };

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
  /// auto: dense only while dimension x P (kernel steps to build M) is at most this.
  double dense_max_steps = 4e7;
  int iterative_max_restarts = 2000;  ///< Arnoldi restarts before it gives up (no verdict)
  /// The learning loop G from w~ to s (discrete at 1/sample_rate_hz, SISO, any order up to
  /// 64 states). Empty: the paper's loop, smlc_learning_loop(plant, smlc). Given: `plant`
  /// and smlc's K, Lambda, Gamma are not used (smlc gives the basis and the learning law:
  /// N, period_s, sp_s, kernel_normalization, lead_samples, KL, leakage_per_s).
  std::optional<StateSpace> learning_loop;
  /// With learning_loop: its first feedback_states states are the feedback loop itself (the
  /// rest only observe it, e.g. a surface S(z) that is not the baseline's: compose_learning_loop
  /// says how many); the feedback-alone factor is that block's. 0 = all of G's states.
  int feedback_states = 0;
  /// Progress lines (stage, share done) for long analyses; empty = silent.
  std::function<void(const std::string&)> progress;
};

/// The paper's learning loop as a discrete system from w~ to s: the plant under
/// u = w~ - K s with the kernel's surface s = fs (e - e[k-1]) + Lambda e + Gamma I (I including
/// the current sample), e = y. States: the plant's, e[k-1], and I[k-1] when Gamma != 0.
/// Throws std::invalid_argument when the plant is not discrete, SISO and strictly proper.
[[nodiscard]] StateSpace smlc_learning_loop(const StateSpace& plant, const SmlcConfig& c);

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
  std::string method;     ///< "dense", "structured (...)" or "iterative (Arnoldi, Spectra)"
  bool converged = true;  ///< rho is certified (false: the eigensolver did not converge)
  std::string accuracy;   ///< what rho is accurate to, and how that is known
};

enum class Verdict : std::uint8_t {
  kConverges = 0,         ///< factor per period < 1
  kDiverges = 1,          ///< factor per period > 1
  kMarginal = 2,          ///< |factor - 1| <= 1e-12
  kFeedbackUnstable = 3,  ///< the feedback loop without learning is not stable
  kUndetermined = 4,      ///< the eigensolver could not certify rho: no verdict
};
[[nodiscard]] const char* to_string(Verdict v) noexcept;

struct ConvergenceReport {
  FrequencyCheck frequency;
  ExactCheck exact;
  Verdict verdict = Verdict::kConverges;
  double natural_gain = 0;  ///< K_L h / K (unit-area kernel; x (sp/2)^2 for peak_one)
  /// How natural_gain is defined: "K_L h/K"; for a learning_loop without K (a plug-in, K = 0)
  /// "K_L h |G(1/T)|", G's gain at the fundamental standing for 1/K.
  std::string natural_gain_definition = "K_L h/K";
  std::vector<std::string> hints;  ///< what to change (reduce N, lower K_L, add phase lead)
  std::vector<std::string> notes;  ///< approximations made
};

/// Where the learned input w~ enters a general loop.
enum class Injection : std::uint8_t {
  kPlantInput = 0,     ///< u = F(z) v + w~: straight to the plant input
  kBeforeFilters = 1,  ///< u = F(z) (v + w~): through the filters (notches)
};

/// The parts of a single-rate linear loop with a learning plug-in (issue 12), every block a
/// discrete SISO system at the controller rate:
///   e = y (the plant's output; strictly proper plant), v = -C(z) e (the baseline, a negative
///   feedback: C = K (fs (1 - z^-1) + Lambda) is the paper's PD), u = F(z) v + w~ or
///   F(z) (v + w~) (F = 1 without filters), and the learning signal s = S(z) e when a surface S
///   is given, else s = signal_gain C(z) e (the baseline's own output; signal_gain = 1/K with
///   C = K S shares the states, as the paper's SMLC does).
struct LoopParts {
  StateSpace plant;
  StateSpace feedback;
  std::optional<StateSpace> filters;
  Injection inject = Injection::kPlantInput;
  std::optional<StateSpace> surface;
  double signal_gain = 1.0;
};

/// G (w~ -> s) of a loop for ConvergenceInputs::learning_loop. States: the plant's, C's, F's,
/// then S's; *feedback_states (if given) = the count before S's (the loop itself). Throws
/// std::invalid_argument when a block is not discrete SISO at the plant's dt, or the plant is
/// not strictly proper.
[[nodiscard]] StateSpace compose_learning_loop(const LoopParts& parts,
                                               int* feedback_states = nullptr);

/// Every problem with the inputs (messages name the field, value and rule).
[[nodiscard]] std::vector<std::string> find_convergence_problems(const ConvergenceInputs& in);

/// (a). Throws std::invalid_argument on bad inputs.
[[nodiscard]] FrequencyCheck frequency_check(const ConvergenceInputs& in);
/// (b). Throws std::invalid_argument on bad inputs, std::runtime_error when P is too large.
[[nodiscard]] ExactCheck exact_check(const ConvergenceInputs& in);
/// Both, with the verdict and hints.
[[nodiscard]] ConvergenceReport analyze_convergence(const ConvergenceInputs& in);

/// The discrete map w~ -> K s (with the lead), at the given frequencies: for plots and tests.
/// With a learning_loop given: the map w~ -> s of that loop (times z^lead); the phase check
/// needs only its sign of Re.
[[nodiscard]] ComplexVector learning_loop_response(const ConvergenceInputs& in,
                                                   const Vector& freq_hz);

/// The simulated counterpart of factor_per_period, from an error trace e of a run from rest
/// under a periodic disturbance: D_w = RMS over repeat window w (P = window_samples samples)
/// of e[k] - e[k - P], which follows the deviation from the periodic steady state; the factor
/// is (D_last / D_(last - windows))^(1 / (windows m)) over the last `windows` windows above the
/// rounding floor (D_w < 1e-12 RMS(e) over the window). NaN when fewer windows are available.
[[nodiscard]] double simulated_factor_per_period(const std::vector<double>& e,
                                                 std::int64_t window_samples,
                                                 std::int64_t window_periods, int windows);

/// A few lines for a terminal: the verdict first.
[[nodiscard]] std::string format_report(const ConvergenceReport& r);

}  // namespace smlc::analysis
