// The IEEJ benchmark's sample loop on SIMD lanes (case_loop.hpp), one function per instruction
// set at its lane count: AVX-512 at 8 lanes, AVX2 at 4, baseline x86-64 at 2 (the batched
// engine's widths, src/batch/lane_loop.hpp). flatten: the loop's helpers and the per-lane
// random draws inlined into each version. The sanitizer build compiles the 2-lane loop only,
// at the baseline and not flattened (simulate_cases runs that one there). Keep this file to the
// loops.
#include "case_loop.hpp"

namespace smlc::ieej::detail {

#if defined(SMLC_SANITIZE)
#define SMLC_IEEJ_BASE_ATTR
#else
#define SMLC_IEEJ_BASE_ATTR __attribute__((flatten))
#endif

// The attributes go on a function of this file's own: on run_loop_lanes, declared without them,
// C++ would make it another version of a multiversioned function.
#define SMLC_IEEJ_LOOP_AT(W, ATTR)                                                           \
  namespace {                                                                                \
  ATTR void run_loop_##W(const std::array<CaseSetup*, W>& cs, const PluginSetup* plugin,     \
                         const std::array<Mode<double>, 9>& flutter, bool noise, long total, \
                         const std::array<double*, W>& pes, std::array<long, W>& stopped) {  \
    run_loop<Lanes<double, W>>(cs, plugin, flutter, noise, total, pes, stopped);             \
  }                                                                                          \
  }                                                                                          \
  void run_loop_lanes(const std::array<CaseSetup*, W>& cs, const PluginSetup* plugin,        \
                      const std::array<Mode<double>, 9>& flutter, bool noise, long total,    \
                      const std::array<double*, W>& pes, std::array<long, W>& stopped) {     \
    run_loop_##W(cs, plugin, flutter, noise, total, pes, stopped);                           \
  }

#if !defined(SMLC_SANITIZE)
SMLC_IEEJ_LOOP_AT(8, __attribute__((target("avx512f"), flatten)))
SMLC_IEEJ_LOOP_AT(4, __attribute__((target("avx2"), flatten)))
#endif
SMLC_IEEJ_LOOP_AT(2, SMLC_IEEJ_BASE_ATTR)

}  // namespace smlc::ieej::detail
