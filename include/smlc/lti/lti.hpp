#pragma once
/// The linear-systems toolkit, with python-control's names and the numbers of SciPy and Octave.
/// Conventions: dt == 0 is continuous time, dt > 0 discrete with sample time dt (s); frequencies
/// in Hz (`_hz`), angular frequencies only where named `omega`. Polynomials are coefficient
/// vectors, highest power first (as numpy, MATLAB and Octave write them).
/// Every function validates its input and throws std::invalid_argument with a message naming
/// the argument, its value and the rule broken. Real-time: no (setup and analysis code).
#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

namespace smlc {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;
using ComplexVector = Eigen::VectorXcd;
using ComplexMatrix = Eigen::MatrixXcd;

class TransferFunction;

/// x' = A x + B u, y = C x + D u (continuous, dt == 0) or x[k+1] = A x[k] + B u[k] (dt > 0).
class StateSpace {
 public:
  StateSpace() = default;
  /// Throws std::invalid_argument on non-square A, mismatched B/C/D, non-finite entries, dt < 0.
  StateSpace(Matrix a, Matrix b, Matrix c, Matrix d, double dt = 0.0);

  [[nodiscard]] const Matrix& A() const noexcept { return a_; }
  [[nodiscard]] const Matrix& B() const noexcept { return b_; }
  [[nodiscard]] const Matrix& C() const noexcept { return c_; }
  [[nodiscard]] const Matrix& D() const noexcept { return d_; }
  [[nodiscard]] double dt() const noexcept { return dt_; }
  [[nodiscard]] bool is_discrete() const noexcept { return dt_ > 0; }
  [[nodiscard]] int nstates() const noexcept { return static_cast<int>(a_.rows()); }
  [[nodiscard]] int ninputs() const noexcept { return static_cast<int>(b_.cols()); }
  [[nodiscard]] int noutputs() const noexcept { return static_cast<int>(c_.rows()); }

 private:
  Matrix a_, b_, c_, d_;
  double dt_ = 0.0;
};

/// SISO transfer function num(s)/den(s) (or in z for dt > 0).
class TransferFunction {
 public:
  TransferFunction() = default;
  /// Throws on empty or non-finite coefficients, a zero leading denominator coefficient, dt < 0.
  /// Leading zeros of the numerator are dropped.
  TransferFunction(Vector num, Vector den, double dt = 0.0);

  [[nodiscard]] const Vector& num() const noexcept { return num_; }
  [[nodiscard]] const Vector& den() const noexcept { return den_; }
  [[nodiscard]] double dt() const noexcept { return dt_; }
  [[nodiscard]] bool is_discrete() const noexcept { return dt_ > 0; }
  [[nodiscard]] bool is_proper() const noexcept { return num_.size() <= den_.size(); }
  /// Evaluates at a complex point (s or z).
  [[nodiscard]] std::complex<double> operator()(std::complex<double> x) const;

 private:
  Vector num_{Vector::Zero(1)}, den_{Vector::Ones(1)};
  double dt_ = 0.0;
};

// --- construction and conversion (python-control names)
[[nodiscard]] StateSpace ss(const Matrix& a, const Matrix& b, const Matrix& c, const Matrix& d,
                            double dt = 0.0);
/// Controllable canonical realisation; throws if the transfer function is not proper.
[[nodiscard]] StateSpace ss(const TransferFunction& sys);
[[nodiscard]] TransferFunction tf(const Vector& num, const Vector& den, double dt = 0.0);
/// Transfer function from input `input` to output `output`.
[[nodiscard]] TransferFunction tf(const StateSpace& sys, int input = 0, int output = 0);
/// A static gain as a state space with no states.
[[nodiscard]] StateSpace gain(double k, double dt = 0.0);

// --- interconnections: series(a, b) = b * a (a first), as python-control.
[[nodiscard]] StateSpace series(const StateSpace& first, const StateSpace& second);
[[nodiscard]] StateSpace parallel(const StateSpace& a, const StateSpace& b);
/// Closed loop of sys with sys2 in the feedback path; sign = -1 negative feedback (default).
[[nodiscard]] StateSpace feedback(const StateSpace& sys, const StateSpace& sys2, int sign = -1);
[[nodiscard]] StateSpace feedback(const StateSpace& sys, double k = 1.0, int sign = -1);
[[nodiscard]] TransferFunction series(const TransferFunction& first,
                                      const TransferFunction& second);
[[nodiscard]] TransferFunction parallel(const TransferFunction& a, const TransferFunction& b);
[[nodiscard]] TransferFunction feedback(const TransferFunction& sys, const TransferFunction& sys2,
                                        int sign = -1);

// --- discretisation
enum class C2dMethod { kZoh, kTustin, kMatched };
/// Parses "zoh", "tustin" (alias "bilinear"), "matched"; throws otherwise.
[[nodiscard]] C2dMethod parse_c2d_method(const std::string& name);
/// c2d(sys, Ts, method): ZOH is exact (matrix exponential of the augmented [[A B],[0 0]] Ts);
/// Tustin with optional prewarp frequency (Hz, 0 = none); matched pole-zero (SISO).
[[nodiscard]] StateSpace c2d(const StateSpace& sys, double sample_time_s,
                             C2dMethod method = C2dMethod::kZoh, double prewarp_hz = 0.0);
[[nodiscard]] TransferFunction c2d(const TransferFunction& sys, double sample_time_s,
                                   C2dMethod method = C2dMethod::kZoh, double prewarp_hz = 0.0);

/// Pade approximant of e^{-delay s} of the given order (1..10), numerator and denominator of
/// equal order, the denominator monic-normalised as scipy.interpolate.pade / MATLAB pade.
[[nodiscard]] TransferFunction pade(double delay_s, int order);
/// The same approximant as a well-scaled state space: the unit-delay approximant's controllable
/// canonical form with time scaled by delay_s (A/delay_s, B/delay_s), so coefficients stay O(1).
[[nodiscard]] StateSpace pade_ss(double delay_s, int order);

/// A delay split into whole samples and a fraction: delay = whole_samples dt + fraction_s,
/// 0 <= fraction_s < dt (a delay within 1e-9 relative of a whole number of samples counts as
/// whole); stored_inputs = whole_samples + (fraction_s > 0): floor(delay/dt) + 1 unless whole.
struct DelaySplit {
  int whole_samples = 0;
  double fraction_s = 0.0;
  int stored_inputs = 0;
};
[[nodiscard]] DelaySplit split_delay(double delay_s, double sample_time_s);

/// Exact ZOH discretisation of a continuous system with an input delay: floor(delay/dt) whole
/// samples plus a fractional-delay ZOH split, i.e. floor(delay/dt) + 1 stored past inputs
/// (as MATLAB c2d with InputDelay). SISO input.
[[nodiscard]] StateSpace c2d_with_input_delay(const StateSpace& sys, double sample_time_s,
                                              double delay_s);
/// z^-n: a pure n-sample delay as a discrete state space.
[[nodiscard]] StateSpace discrete_delay(int samples, double sample_time_s);

// --- analysis
/// G(j 2 pi f) (continuous) or G(e^{j 2 pi f dt}) (discrete), SISO (input 0 -> output 0).
[[nodiscard]] ComplexVector frequency_response(const StateSpace& sys, const Vector& freq_hz);
[[nodiscard]] ComplexVector frequency_response(const TransferFunction& sys, const Vector& freq_hz);
/// MIMO: one noutputs x ninputs matrix per frequency.
[[nodiscard]] std::vector<ComplexMatrix> frequency_response_mimo(const StateSpace& sys,
                                                                 const Vector& freq_hz);
[[nodiscard]] ComplexVector poles(const StateSpace& sys);
/// Transmission zeros (SISO: the roots of the numerator of tf(sys)).
[[nodiscard]] ComplexVector zeros(const StateSpace& sys);
[[nodiscard]] ComplexVector roots(const Vector& poly);
/// Steady-state gain (noutputs x ninputs); +inf entries where there is a pole at s=0 / z=1.
[[nodiscard]] Matrix dcgain(const StateSpace& sys);
/// True when every pole is in the open left half plane (continuous) or inside the unit circle.
[[nodiscard]] bool is_stable(const StateSpace& sys);

/// Margins of the loop L (SISO open loop; negative unity feedback assumed), from the frequency
/// response on a dense grid refined by root finding, so resonances and delays are handled.
/// Crossover = the lowest 0 dB crossing; gain and phase margins = the minimum over all crossings.
struct StabilityMargins {
  double gain_margin = 0;  ///< absolute (not dB); +inf when the phase never crosses -180
  double gain_margin_db = 0;
  double gm_freq_hz = 0;             ///< where the gain margin is taken (NaN if none)
  double phase_margin_deg = 0;       ///< +inf when |L| never crosses 1
  double pm_freq_hz = 0;             ///< where the phase margin is taken (NaN if none)
  double crossover_hz = 0;           ///< lowest 0 dB crossing (NaN if none)
  std::vector<double> crossings_hz;  ///< every 0 dB crossing
  double peak_sensitivity = 0;       ///< max |1/(1+L)|
  double peak_sensitivity_hz = 0;
};
/// Dense grid: f_min_hz..f_max_hz (default: 0.1 Hz to 0.999 Nyquist, or 1 MHz if continuous).
[[nodiscard]] StabilityMargins stability_margins(const StateSpace& loop, double f_min_hz = 0.0,
                                                 double f_max_hz = 0.0, int grid_points = 20000);

/// A time response with python-control's field names: time (nt), outputs (noutputs x nt),
/// states (nstates x nt), inputs (ninputs x nt).
struct TimeResponse {
  Vector time;
  Matrix outputs;
  Matrix states;
  Matrix inputs;
};
/// Discrete systems only (throws for dt == 0). u: ninputs x nt. x0: initial state (default 0).
[[nodiscard]] TimeResponse forced_response(const StateSpace& sys, const Matrix& u,
                                           const Vector& x0 = Vector());
[[nodiscard]] TimeResponse step_response(const StateSpace& sys, int samples, int input = 0);
[[nodiscard]] TimeResponse impulse_response(const StateSpace& sys, int samples, int input = 0);

/// Unwrapped phase in degrees with its first point in (-360, 0] (DESIGN.md section 6).
[[nodiscard]] Vector unwrapped_phase_deg(const ComplexVector& response);
/// The same for a SISO system on a grid, exact whatever the grid spacing: where the phase jumps
/// by more than 45 degrees between neighbours, the interval is subdivided (response evaluated
/// in between) until each step is below 45 degrees, so lightly damped resonances and long
/// delays are unwrapped correctly even on a coarse grid.
[[nodiscard]] Vector unwrapped_phase_deg(const StateSpace& sys, const Vector& freq_hz);
/// n log-spaced points from f_lo to f_hi inclusive.
[[nodiscard]] Vector logspace_hz(double f_lo, double f_hi, int n);

}  // namespace smlc
