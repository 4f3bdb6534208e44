#pragma once
/// The IEEJ HDD track-following benchmark's plant (version 1), shared/docs/IEEJ.md:
///   P(s) = (1 + dK) (Kf / m / Tp) sum_{i=1..7} g_i / (s^2 + 2 zeta_i w_i s + w_i^2) e^{-s Td}
/// with w_i = 2 pi Fn_i, Td = 10 us exact, and its 30 cases = 10 mechanical models (frequency
/// rows F1..F5 x gain rows G1, G2) x 3 loop gains (dK = 0, +10 %, -10 %): case c = 10 j + m.
/// Units: input coil current A, output head position in tracks (track pitch 2.54e-7 m), time s.
/// The loop gain (1 + dK) multiplies the plant input, so it is part of the model here.
/// Real-time: no (setup and analysis code).
#include <array>
#include <complex>

#include "smlc/lti/lti.hpp"

namespace smlc::ieej {

inline constexpr int kCases = 30;
inline constexpr int kModes = 7;
inline constexpr double kMassKg = 1e-3;
inline constexpr double kForceConstantNPerA = 0.9512;
inline constexpr double kTrackPitchM = 2.54e-7;
inline constexpr double kTrackPitchUm = 0.254;  ///< the same pitch in um (a scenario's unit)
/// Kf / m / Tp, track / (A s^2) (3.745e9).
inline constexpr double kForceGain = kForceConstantNPerA / kMassKg / kTrackPitchM;
inline constexpr double kDelayS = 10e-6;  ///< the input delay Td (exact)
inline constexpr int kSectors = 220;      ///< servo sectors per revolution
inline constexpr double kRpm = 7200.0;
/// The PES (and controller) sample time Ts = 60 / 7200 / 220 s (37.879 us).
inline constexpr double kSampleTimeS = 60.0 / kRpm / kSectors;
/// The plant input (ZOH) and filter rate: Tu = Ts / 2.
inline constexpr double kFastSampleTimeS = kSampleTimeS / 2.0;

/// One of the 30 cases: the mechanical model's modal parameters and the loop gain factor.
struct IeejModel {
  int case_number = 1;  ///< 1..30
  int model = 1;        ///< 1..10: (F1,G1), (F1,G2), (F2,G1), ..., (F5,G2)
  std::array<double, kModes> fn_hz{};
  std::array<double, kModes> zeta{};
  std::array<double, kModes> g{};
  double loop_gain = 1.0;  ///< 1 + dK
  double delay_s = kDelayS;
};

/// The parameters of case c (1..30, IEEJ.md's numbering). Throws std::invalid_argument naming
/// the value and the rule otherwise.
[[nodiscard]] IeejModel ieej_case(int case_number);

/// The delay-free continuous model (14 states: per mode [position track; velocity track/s],
/// modes in IEEJ.md's order), the loop gain included in B.
[[nodiscard]] StateSpace ieej_delay_free(const IeejModel& m);
/// The formula itself, delay e^{-j w Td} exact: P(j 2 pi f) in track / A.
[[nodiscard]] std::complex<double> ieej_response(const IeejModel& m, double freq_hz);
/// The plant at sample time dt with the exact input delay (ZOH): for Td < dt,
/// x+ = Phi x + G0 u[k] + G1 u[k-1], i.e. 15 states (the 14 modal states, then u[k-1]).
[[nodiscard]] StateSpace ieej_discrete(const IeejModel& m, double sample_time_s = kFastSampleTimeS);

}  // namespace smlc::ieej
