#pragma once
/// The linear loop of a feedback chain (smlc/kernel/lti_controller.hpp), with the learning
/// plug-in's injection point and learning signal, on a plant stepped at Ts/S, lifted exactly
/// to the controller rate Ts: one step of the returned system is one controller sample of the
/// harness (closed_loop.hpp, docs/simulator.md), every substep composed:
///   at tick k: q = C x_p; the sensor reads y = q[k - D]; the chain gets -y; at substep
///   j = 0..S-1 each block steps when j is a multiple of S/m_b (else holds), w~ is added at the
///   injection point, and the plant steps with u_j + d.
///   X[k+1] = A X[k] + B [w~[k]; d[k]],   [e[k]; s[k]] = C X[k] + D [w~[k]; d[k]],   dt = Ts
/// e is the true error q[k]; s the learning signal (Eq. 8's surface from Lambda, Gamma on y, or
/// the output C e of the blocks before the injection point). w~ and d are held over the sample.
/// The learning part is the linear map from w~ to s (input 0 -> output 1); Q = 0 (the switching
/// term is not linear). X holds the plant's state, the sensor delay line, the blocks' states and
/// (surface) the previous error and the integral. Exact: no single-rate approximation.
/// With open_at_sensor the loop is broken at the sensor instead (LiftedLoopSpec).
/// Real-time: no.
#include <vector>

#include "smlc/kernel/lti_controller.hpp"
#include "smlc/lti/lti.hpp"

namespace smlc::analysis {

struct ChainBlockModel {
  StateSpace sys;        ///< discrete SISO at Ts / rate_divisor
  int rate_divisor = 1;  ///< divides substeps
};

struct LiftedLoopSpec {
  StateSpace plant;                     ///< discrete SISO, strictly proper, dt = Ts / substeps
  int substeps = 1;                     ///< S
  int sensor_delay_samples = 0;         ///< D (whole controller samples)
  std::vector<ChainBlockModel> blocks;  ///< the chain C (block 0) and its filters F
  InjectionPoint inject = InjectionPoint::kPlantInput;
  LearningSignal learn = LearningSignal::kFeedback;
  double lambda = 0, gamma = 0;  ///< the surface (learn = kSurface), 1/s and 1/s^2
  /// The loop broken at the sensor (smlc bode and margins on a multirate loop): the chain's
  /// input is input 0 instead of -y (no w~ is added anywhere) and output 0 is the sensor's
  /// reading y (after the sensor delay), so input 0 -> output 0 is the open loop L(z) at Ts
  /// that v = -y closes. Exact: the only signal crossing the break is the Ts-rate sample.
  bool open_at_sensor = false;
};

/// The lifted loop (header comment). Throws std::invalid_argument naming the problem (a plant
/// that is not discrete SISO strictly proper, a block's sample time not Ts / rate_divisor, a
/// divisor that does not divide substeps, kBeforeFilters without filters).
[[nodiscard]] StateSpace lifted_loop(const LiftedLoopSpec& spec);

}  // namespace smlc::analysis
