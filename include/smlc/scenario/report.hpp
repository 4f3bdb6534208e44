#pragma once
/// Text for the terminal: the headline-metrics table of a run. Real-time: no.
#include <string>

#include "smlc/scenario/run.hpp"

namespace smlc::scenario {

/// One line per controller: status, steady RMS, the fundamental's amplitude, periods to 1 %,
/// control effort, predicted convergence factor.
[[nodiscard]] std::string headline_table(const RunOutput& run);
/// With a sensor-side runout: the repeatable / non-repeatable split per controller (RPEpp,
/// NRPE 3 sigma, PES 3 sigma, the RPE's amplitude at each runout harmonic) in the scenario's
/// position unit; "" otherwise. headline_table() ends with it.
[[nodiscard]] std::string repeatable_table(const RunOutput& run);

}  // namespace smlc::scenario
