#pragma once
/// Saving and restoring the learned state of an SMLC, so that a drive keeps its learned
/// compensation across power cycles (issue 3).
///
/// What is saved: the N x Dof coefficients c_i of Eq. (11)-(13), the phase clock's raw state,
/// per degree of freedom the integral and derivative memory of Eq. (8) and the held feedback
/// and s; and what it was learned with: N, T, dt, Dof, the gains (K, Lambda, Gamma, Q, K_L, the
/// kernel normalisation and sp/h) and a 64-bit FNV-1a fingerprint of those gains and of a plant
/// description string the caller passes (e.g. "vcm k=1.3e8 pade3 Td=88e-6").
///
/// Format (version 1): text, one field per line, numbers at full precision (%.17g, which
/// round-trips every double and float), ending with a line `checksum fnv1a64 <16 hex digits>`
/// over every byte before it. Any changed, missing or added byte is detected.
///
/// Restoring refuses (throws LearnedStateError, the controller untouched) a corrupted or
/// truncated file, another format version, and a file learned for another Dof, N, dt, plant or
/// gains, naming each field that differs with both values. A changed T (all else equal) is
/// accepted: the coefficients live on the normalised periodic axis and are carried over to the
/// new period (with peak-one normalisation rescaled so that w~ is unchanged), the phase fraction
/// is kept, and the returned note says so.
/// Real-time: no (files, allocation, exceptions).
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "smlc/control/problem.hpp"
#include "smlc/kernel/phase_clock.hpp"
#include "smlc/kernel/smlc.hpp"

namespace smlc::io {

/// Thrown for a corrupted, truncated or incompatible learned-state file.
class LearnedStateError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The learned state as plain data (doubles whatever the controller's Scalar).
struct LearnedState {
  int version = 1;
  int dof = 1;
  int n = 0;                 ///< N, shape functions
  double period_s = 0;       ///< T, s
  double sample_time_s = 0;  ///< dt, s
  double K = 0, Lambda = 0, Gamma = 0, Q = 0, KL = 0;
  KernelNormalization kernel_normalization = KernelNormalization::kUnitArea;
  BasisKind basis = BasisKind::kHat;  ///< a line `basis fourier` only for the Fourier basis
  double sp_over_h = 0;               ///< kernel span in knot spacings
  double norm_scale = 1;          ///< z scale the coefficients were learned with (1 or sp/2 in s)
  std::uint64_t plant_hash = 0;   ///< FNV-1a 64 of the plant description
  std::uint64_t fingerprint = 0;  ///< FNV-1a 64 of the gains and the plant description
  PhaseClock::Raw clock{};
  std::vector<double> coefficients;  ///< c_i for i = 0..N-1, Dof values each (i * Dof + d)
  std::vector<double> e_prev, integral, feedback_hold, s_hold;  ///< one per Dof
  std::vector<int> restart_derivative;                          ///< one per Dof, 0 or 1
};

/// FNV-1a 64-bit hash of bytes.
[[nodiscard]] std::uint64_t fnv1a64(std::string_view bytes) noexcept;

/// A 64-bit value as 16 lower-case hex digits, as the state files write hashes.
[[nodiscard]] std::string hex64(std::uint64_t v);

/// The fingerprint of a configuration's gains (K, Lambda, Gamma, Q, KL, normalisation, sp/h to
/// 12 significant digits so that it does not depend on T) and of a plant description.
[[nodiscard]] std::uint64_t learned_state_fingerprint(const LearnedState& gains_and_plant);

/// Text of a learned state, checksum line included.
[[nodiscard]] std::string serialize_learned_state(const LearnedState& state);

/// Parses and verifies (checksum, version, sizes, values) a learned-state text. `source` names
/// the file in messages. Throws LearnedStateError.
[[nodiscard]] LearnedState parse_learned_state(std::string_view text, const std::string& source);

/// Compares a saved state with a controller's current one (same layout). Throws
/// LearnedStateError naming every field that differs (Dof, N, dt, plant, each gain); returns ""
/// when T is equal, or a note describing the carry-over to the new period.
[[nodiscard]] std::string check_compatible(const LearnedState& saved, const LearnedState& current,
                                           const std::string& source);

/// The controller's learned state, tagged with the plant description.
template <typename Scalar, int Dof>
[[nodiscard]] LearnedState capture_learned_state(
    const SlidingModeLearningController<Scalar, Dof>& c, const std::string& plant_description) {
  LearnedState s;
  const SmlcConfig& cfg = c.config();
  s.dof = Dof;
  s.n = cfg.N;
  s.period_s = cfg.period_s;
  s.sample_time_s = c.sample_time_s();
  s.K = cfg.K;
  s.Lambda = cfg.Lambda;
  s.Gamma = cfg.Gamma;
  s.Q = cfg.Q;
  s.KL = cfg.KL;
  s.kernel_normalization = cfg.kernel_normalization;
  s.basis = cfg.basis;
  s.sp_over_h = c.span_over_spacing();
  s.norm_scale = c.normalization_scale();
  s.plant_hash = fnv1a64(plant_description);
  s.fingerprint = learned_state_fingerprint(s);
  s.clock = c.clock().raw();
  for (Scalar x : c.coefficients()) s.coefficients.push_back(static_cast<double>(x));
  for (int d = 0; d < Dof; ++d) {
    s.e_prev.push_back(static_cast<double>(c.surface(d).e_prev));
    s.integral.push_back(static_cast<double>(c.surface(d).integral));
    s.restart_derivative.push_back(c.surface(d).restart_derivative ? 1 : 0);
    s.feedback_hold.push_back(static_cast<double>(c.feedback_hold()[d]));
    s.s_hold.push_back(static_cast<double>(c.sliding_hold()[d]));
  }
  return s;
}

/// Applies a saved state to a controller after check_compatible() accepted it: the exact
/// clock state when T and the clock's representation are unchanged, else the nearest sample
/// phase to the saved phase fraction. Returns a note ("" when everything was restored as is).
template <typename Scalar, int Dof>
std::string apply_learned_state(const LearnedState& saved,
                                SlidingModeLearningController<Scalar, Dof>& c) {
  std::string note;
  const double rescale =
      saved.norm_scale / c.normalization_scale();  // 1 unless peak-one and T changed
  auto coeff = c.coefficients();
  for (std::size_t i = 0; i < coeff.size(); ++i) {
    coeff[i] = static_cast<Scalar>(rescale == 1.0 ? saved.coefficients[i]
                                                  : saved.coefficients[i] * rescale);
  }
  for (int d = 0; d < Dof; ++d) {
    c.surface(d).e_prev = static_cast<Scalar>(saved.e_prev[d]);
    c.surface(d).integral = static_cast<Scalar>(saved.integral[d]);
    c.surface(d).restart_derivative = saved.restart_derivative[d] != 0;
    c.feedback_hold()[d] = static_cast<Scalar>(saved.feedback_hold[d]);
    c.sliding_hold()[d] = static_cast<Scalar>(saved.s_hold[d]);
  }
  const PhaseClock::Raw mine = c.clock().raw();
  const bool same_clock = mine.rational == saved.clock.rational &&
                          (mine.rational ? (mine.p == saved.clock.p && mine.q == saved.clock.q)
                                         : mine.inc == saved.clock.inc);
  if (same_clock && saved.period_s == c.config().period_s) {
    c.clock().set_raw(saved.clock);
    return note;
  }
  PhaseClock probe;
  probe.set_raw(saved.clock);
  const double f = probe.fraction();
  PhaseClock::Raw r = mine;
  if (r.rational) {
    r.residue = static_cast<std::uint64_t>(std::llround(f * static_cast<double>(r.p))) % r.p;
  } else {
    r.acc = static_cast<std::uint64_t>(static_cast<long double>(f) * 0x1.0p64L);
  }
  c.clock().set_raw(r);
  return "phase fraction " + format_value(f) +
         " mapped to the nearest sample phase of the "
         "controller's clock";
}

/// Saves to `path` atomically (temporary file + rename). Throws std::runtime_error naming the
/// path on an I/O failure.
template <typename Scalar, int Dof>
void save_learned_state(const std::filesystem::path& path,
                        const SlidingModeLearningController<Scalar, Dof>& c,
                        const std::string& plant_description);

/// Restores from `path` into `c`, which must be initialised with the configuration to run.
/// Throws LearnedStateError (controller untouched) when the file is missing, corrupted or
/// incompatible; returns a note when the period changed ("" otherwise).
template <typename Scalar, int Dof>
std::string restore_learned_state(const std::filesystem::path& path,
                                  SlidingModeLearningController<Scalar, Dof>& c,
                                  const std::string& plant_description);

/// Non-template helpers of the two above.
void write_learned_state_file(const std::filesystem::path& path, const LearnedState& state);
[[nodiscard]] LearnedState read_learned_state_file(const std::filesystem::path& path);

template <typename Scalar, int Dof>
void save_learned_state(const std::filesystem::path& path,
                        const SlidingModeLearningController<Scalar, Dof>& c,
                        const std::string& plant_description) {
  write_learned_state_file(path, capture_learned_state(c, plant_description));
}

template <typename Scalar, int Dof>
std::string restore_learned_state(const std::filesystem::path& path,
                                  SlidingModeLearningController<Scalar, Dof>& c,
                                  const std::string& plant_description) {
  const LearnedState saved = read_learned_state_file(path);
  const LearnedState current = capture_learned_state(c, plant_description);
  std::string note = check_compatible(saved, current, path.string());
  const std::string clock_note = apply_learned_state(saved, c);
  if (!clock_note.empty()) note += (note.empty() ? "" : "; ") + clock_note;
  return note;
}

}  // namespace smlc::io
