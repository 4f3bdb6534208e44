#pragma once
/// What a run produced, below both the scenario layer that runs it (scenario/run.hpp) and io
/// that writes it (io/results.hpp): each controller's outcome, a run's folder and overrides,
/// and the view of a run the results files are written from (what they record of the
/// configuration, and references to the run's traces and outcomes). Real-time: no.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "smlc/analysis/convergence.hpp"
#include "smlc/analysis/metrics.hpp"
#include "smlc/sim/simulation.hpp"

namespace smlc::analysis {

struct ControllerOutcome {
  std::string name;
  bool learning = false;
  sim::RunStatus status = sim::RunStatus::kOk;
  std::optional<double> diverged_at_s;
  std::string diverged_cause;  ///< "non_finite" | "bound" | ""
  ControllerMetrics metrics;
  std::optional<ConvergenceReport> convergence;  ///< learning controllers, analyzed
  std::optional<std::string> convergence_error;  ///< why the analysis failed
  /// The peers (rc*, afc*), analyzed: their own analysis's predicted factor per period
  /// (scenario::predict_peer) and what it is.
  std::optional<double> peer_factor;
  std::string peer_factor_basis;
  Psd psd;  ///< Welch PSD of e over the averaging window (empty if none), um^2/Hz
};

/// One [[runs]] entry of a scenario: its folder and its "key=value" overrides.
struct RunSpec {
  std::string name;  ///< the run's folder
  std::vector<std::string> set;
};

/// What the results files record of a run's configuration (the scenario layer fills it from
/// the resolved scenario: scenario::RunOutput converts to RunResults).
struct RunDescription {
  std::string name;  ///< the scenario's name (names the .mat)
  std::uint64_t seed = 0;
  nlohmann::ordered_json config;  ///< the resolved configuration (summary.json's "config")
  double sample_rate_hz = 0;
  double period_s = 0;  ///< the metrics' period
  double f0_hz = 0;     ///< the disturbance's fundamental
  std::vector<std::string> record_signals;
  std::string position_unit = "um";  ///< "um" or "track"
  double track_pitch_um = 0;         ///< 0: none
  std::vector<int> runout_harmonic_orders;
};

/// A run as the results files see it: its description, and references into the run's output
/// (valid while that output lives).
struct RunResults {
  RunDescription info;
  const RecordGeometry& geometry;
  const sim::SimulationResult& sim;
  const std::vector<ControllerOutcome>& controllers;  ///< in scenario order
  const std::vector<std::string>& warnings;           ///< printed before the run by the CLI
};

}  // namespace smlc::analysis
