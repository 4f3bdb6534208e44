// Step cost of the real-time controllers (DESIGN.md section 6): BM_PdStep and
// BM_SmlcStep/<N>/<sp_over_h>, items = samples. The SMLC step touches only the shape functions
// in the kernel window, so its cost depends on sp/h, not on N: the N sweep (10 to 10 000) at
// fixed sp/h shows it flat. The period is T = 4 N dt (h = 4 dt >= dt for every N), at 100 kHz.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/smlc.hpp"

namespace {

constexpr double kDt = 1e-5;

// A precomputed error sequence (a sinusoid plus a small fast component), so the benchmark times
// the step, not a sin() call; 4096 entries stay in L1.
const std::vector<double>& errors() {
  static const std::vector<double> e = [] {
    std::vector<double> v(4096);
    for (std::size_t k = 0; k < v.size(); ++k) {
      v[k] = 0.2 * std::sin(0.0123 * static_cast<double>(k)) +
             0.01 * std::cos(0.71 * static_cast<double>(k));
    }
    return v;
  }();
  return e;
}

void BM_PdStep(benchmark::State& state) {
  smlc::PidController<double> pd;
  if (pd.init({2.3e-5, 2500.0, 0.0, 0.0}, kDt) != smlc::InitStatus::kOk) {
    state.SkipWithError("init");
    return;
  }
  const std::vector<double>& e = errors();
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(pd.step(e[k]));
    k = (k + 1) & 4095;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PdStep);

void smlc_step(benchmark::State& state, int n, double sp_over_h) {
  smlc::SmlcConfig cfg;
  cfg.K = 2.3e-5;
  cfg.Lambda = 2500.0;
  cfg.KL = 0.02;
  cfg.N = n;
  cfg.period_s = 4.0 * n * kDt;  // h = 4 dt
  cfg.sp_s = sp_over_h * cfg.period_s / n;
  smlc::SlidingModeLearningController<double> c;
  if (c.init(cfg, kDt) != smlc::InitStatus::kOk) {
    state.SkipWithError("init");
    return;
  }
  const std::vector<double>& e = errors();
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(c.step(e[k]));
    k = (k + 1) & 4095;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["active"] = c.active_count();
  state.counters["table"] = c.uses_table() ? 1 : 0;
}

// Names as DESIGN.md section 6 gives them: BM_SmlcStep/<N>/<sp_over_h> (0 = Dirac kernel).
const bool kRegistered = [] {
  for (int n : {10, 25, 100, 1000, 10000}) {
    for (const char* sp : {"0", "1.5", "3"}) {
      const double sp_over_h = std::stod(sp);
      benchmark::RegisterBenchmark(
          ("BM_SmlcStep/" + std::to_string(n) + "/" + sp).c_str(),
          [n, sp_over_h](benchmark::State& st) { smlc_step(st, n, sp_over_h); });
    }
  }
  return true;
}();

}  // namespace
