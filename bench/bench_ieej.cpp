// The IEEJ HDD benchmark's whole protocol (issue 13's speed target: 30 cases, R = 1000,
// baseline and SMLC, under 10 s wall on 2 cores), and one case's simulation alone.
#include <benchmark/benchmark.h>

#include "smlc/benchmark/ieej.hpp"

namespace {

using namespace smlc::ieej;

// The protocol as `smlc benchmark ieej` runs it (no files): analyses, 60 simulations, factors.
void BM_IeejBenchmark(benchmark::State& state) {
  BenchmarkOptions o;
  o.revolutions = static_cast<int>(state.range(0));
  o.jobs = 2;
  for (auto _ : state) {
    const BenchmarkResult r = run_benchmark(o);
    benchmark::DoNotOptimize(r.rows.data());
  }
  state.counters["cases"] = kCases;
}
BENCHMARK(BM_IeejBenchmark)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

// One case, R revolutions, one thread: PES samples per second of the dedicated loop.
void BM_IeejCase(benchmark::State& state) {
  const std::vector<double> table = generate_rro_table(1);
  const PlugInConfig p = tuned_plugin();
  RunOptions o;
  o.revolutions = 200;
  const bool learn = state.range(0) != 0;
  for (auto _ : state) {
    const CaseMetrics m = simulate_case(ieej_case(1), table, learn ? &p : nullptr, o);
    benchmark::DoNotOptimize(m.rpe_pp_pct);
  }
  state.SetItemsProcessed(state.iterations() * o.revolutions * kSectors);
}
BENCHMARK(BM_IeejCase)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
