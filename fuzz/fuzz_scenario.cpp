// libFuzzer target: the scenario loader (TOML and JSON) on arbitrary bytes. The checks are
// smlc::faults::check_scenario_input (src/faults/bad_input.cpp): the loader must never throw and
// an accepted scenario must reload from its resolved TOML to the same configuration. Any
// exception escaping, a sanitizer report, a crash or a hang is a finding.
#include <cstddef>
#include <cstdint>

#include "smlc/faults/bad_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  smlc::faults::check_scenario_input(data, size);
  return 0;
}
