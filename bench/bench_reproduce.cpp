// BM_Reproduce (DESIGN.md section 6, issue 6): the whole reproduction of the paper, as
// `smlc reproduce --no-plots` does it, through the library's entry points: every paper
// scenario of scenarios/ run on a pool of all cores (reproduce::run_paper_scenarios), the
// results contract written to a temporary directory (write_scenario_results, the plot tables,
// claims.json, report.md) and the claims evaluated. Plots off (matplotlib is not smlc's cost).
// One iteration (a reproduction takes seconds), repeated 3 times; wall time, since the pool runs
// on every core. No items: the wall time of the whole reproduction is the number.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "smlc/io/files.hpp"
#include "smlc/reproduce/claims.hpp"
#include "smlc/reproduce/reproduce.hpp"

namespace {

void BM_Reproduce(benchmark::State& state) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "smlc_bench_reproduce";
  smlc::reproduce::ReproduceOptions ro;
  ro.scenarios_dir = fs::path(SMLC_SOURCE_DIR) / "scenarios";
  ro.jobs = 0;  // every core, as `smlc reproduce` by default
  std::size_t claims = 0;
  for (auto _ : state) {
    const std::vector<smlc::reproduce::ScenarioResult> results =
        smlc::reproduce::run_paper_scenarios(ro);
    smlc::io::ensure_directory(dir);
    for (const auto& r : results) smlc::reproduce::write_scenario_results(r, dir);
    const std::vector<smlc::reproduce::Claim> c = smlc::reproduce::evaluate_claims(results);
    for (const auto& [rel, text] : smlc::reproduce::plot_tables(results)) {
      smlc::io::write_file_atomic(dir / rel, text);
    }
    smlc::io::write_file_atomic(dir / "claims.json", smlc::reproduce::claims_json(c));
    smlc::io::write_file_atomic(dir / "report.md", smlc::reproduce::report_markdown(results, c));
    claims = c.size();
    benchmark::DoNotOptimize(results.data());
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  state.counters["claims"] = static_cast<double>(claims);
}
BENCHMARK(BM_Reproduce)
    ->Iterations(1)
    ->Repetitions(3)
    ->UseRealTime()
    ->Unit(benchmark::kSecond)
    ->ReportAggregatesOnly(true);

}  // namespace
