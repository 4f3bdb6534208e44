#pragma once
/// Status codes returned by every real-time call. Stable integer values: firmware may log them.
#include <cstdint>

namespace smlc {

/// Result of one controller sample. Real-time: yes.
enum class StepStatus : std::uint8_t {
  kOk = 0,              ///< normal sample
  kNonFiniteInput = 1,  ///< measurement was NaN/inf: output held, learned state frozen
  kSaturated = 2,       ///< output clamped at the actuator limit: integral and learning frozen
};

/// Result of a kernel initialisation (the kernel never throws; the library's factories do).
enum class InitStatus : std::uint8_t {
  kOk = 0,
  kBadGain = 1,           ///< a gain is negative or not finite
  kBadBasis = 2,          ///< N < 2, or the shape-function support spans fewer than two samples
  kBadSpan = 3,           ///< sp < 0, sp > T, or sp = 0 with peak-one normalisation
  kBadPeriod = 4,         ///< T <= 0 or not finite
  kBadSampleTime = 5,     ///< dt <= 0 or not finite
  kBadOption = 6,         ///< lead, boundary layer, leakage or limit out of range
};

/// A readable name for logs.
constexpr const char* to_string(StepStatus s) noexcept {
  switch (s) {
    case StepStatus::kOk: return "ok";
    case StepStatus::kNonFiniteInput: return "non_finite_input";
    case StepStatus::kSaturated: return "saturated";
  }
  return "unknown";
}

constexpr const char* to_string(InitStatus s) noexcept {
  switch (s) {
    case InitStatus::kOk: return "ok";
    case InitStatus::kBadGain: return "bad_gain";
    case InitStatus::kBadBasis: return "bad_basis";
    case InitStatus::kBadSpan: return "bad_span";
    case InitStatus::kBadPeriod: return "bad_period";
    case InitStatus::kBadSampleTime: return "bad_sample_time";
    case InitStatus::kBadOption: return "bad_option";
  }
  return "unknown";
}

}  // namespace smlc
