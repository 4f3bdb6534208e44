#pragma once
/// Issue 17 item 13: the convergence analysis on large bases, a case of the faults suite.
#include <vector>

#include "smlc/faults/faults.hpp"

namespace smlc::faults {

/// The convergence analysis on large bases (f0 = 1 Hz at 100 kHz, N = 1000 and 5000:
/// P = 100 000 samples, state dimension 1010 and 5010), its certified factor against the decay
/// simulated from rest under Eq. (23) at 1 Hz; one row per N.
[[nodiscard]] std::vector<FaultRow> large_basis_analysis();

}  // namespace smlc::faults
