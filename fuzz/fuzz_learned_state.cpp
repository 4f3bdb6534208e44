// libFuzzer target: the learned-state parser on arbitrary bytes. The first byte's low bit asks
// for the checksum line to be recomputed, so that mutations reach the parser behind the
// checksum; the rest is the file. The checks are smlc::faults::check_learned_state_input
// (src/faults/bad_input.cpp): LearnedStateError or a consistent state, applied in bounds.
#include <cstddef>
#include <cstdint>

#include "smlc/faults/bad_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  smlc::faults::check_learned_state_input(data, size);
  return 0;
}
