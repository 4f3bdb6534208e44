#pragma once
/// A convergence report as JSON text: `smlc analyze --json`'s entry for one controller, and the
/// Python package's smlc.analyze (issue 16). Real-time: no.
#include <string>

#include "smlc/analysis/convergence.hpp"

namespace smlc::analysis {

/// {"verdict", "convergence_factor", "phase_limit_hz" (null when infinite),
///  "rational_approximation", "hints", "notes"} with `indent` (-1: one line).
[[nodiscard]] std::string report_json(const ConvergenceReport& r, int indent = -1);

}  // namespace smlc::analysis
