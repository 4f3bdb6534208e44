// Simulation benchmarks (DESIGN.md section 6; items = samples, simulation-samples for the
// batched engine), on the workload of issue 6: the paper's VCM (9 states: 6 + Pade(3)) at
// 100 kHz, Eq. (23)'s disturbance at 60 Hz generated per sample, the true error recorded.
//   BM_LtiStep            the dense plant stepper alone (DiscreteLtiStepper, 9 states)
//   BM_ModalStep          the modal plant stepper alone (ModalLtiStepper, 5 blocks: the
//                         simulator's default realisation of the VCM)
//   BM_ClosedLoopPd       one closed loop, PD, through the simulator's harness (run_block)
//   BM_ClosedLoopSmlc     the same with the SMLC (N = 25, sp = 1.5 h: 4 active coefficients)
//   BM_ClosedLoopSmlcDense  the same on the dense plant stepper (what the modal form gains)
//   BM_BatchedSmlc/<threads>  32 SMLC runs with gain and plant variations, batched engine
//   BM_BatchedSmlcTraces/1    the same returning the runs' error traces
// Each runs with repetitions and reports mean, median, stddev, min and max over them: the
// median and the worst case (max time, i.e. min items/s) are what docs/performance.md quotes.
//
// The binary also writes the workload for bench/compare_peers.py:
//   smlc_bench --export-workload=FILE.json [--export-ticks=N]
// (the plant matrices, gains, z table, disturbance and smlc's own error sequences).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "smlc/batch/batch.hpp"
#include "smlc/disturbance/disturbance.hpp"
#include "smlc/kernel/lti_stepper.hpp"
#include "smlc/kernel/modal_stepper.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/lti/modal.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/sim/closed_loop.hpp"
#include "smlc/sim/simulation.hpp"

namespace {

constexpr double kFs = 100e3;
constexpr std::int64_t kBlock = 1024;      // the simulator's block (src/sim/simulation.cpp)
constexpr std::int64_t kRecord = 1 << 17;  // recorded samples kept (a ring: 1.3 s at 100 kHz)

// The workload of the benchmarks and of compare_peers.py: one definition for both.
struct Workload {
  smlc::StateSpace plant = smlc::vcm_discrete(kFs);
  // The gains of scenarios/fig5.toml (the reproduction's working setting).
  smlc::PidConfig pd{3.383e-5, 1466.0, 0.0, 0.0};
  smlc::SmlcConfig smlc = [] {
    smlc::SmlcConfig c;
    c.K = 3.383e-5;
    c.Lambda = 1466.0;
    c.KL = 0.1;
    c.N = 25;
    c.period_s = 1.0 / 60.0;
    c.sp_s = 1.5 * c.period_s / c.N;
    return c;
  }();
  smlc::SignalSpec disturbance = [] {
    smlc::SignalSpec s;
    s.sinusoids.push_back(smlc::eq23_disturbance(60.0, 0.01));
    return s;
  }();
};

const Workload& workload() {
  static const Workload w;
  return w;
}

void add_statistics(benchmark::internal::Benchmark* b) {
  b->Repetitions(7)
      ->ReportAggregatesOnly(true)
      ->ComputeStatistics(
          "min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); })
      ->ComputeStatistics("max", [](const std::vector<double>& v) {
        return *std::max_element(v.begin(), v.end());
      });
}

void BM_LtiStep(benchmark::State& state) {
  const Workload& w = workload();
  smlc::DiscreteLtiStepper<double, 16, 1, 1> p;
  if (!p.init(w.plant.A(), w.plant.B(), w.plant.C(), w.plant.D())) {
    state.SkipWithError("init");
    return;
  }
  std::vector<double> u(4096);
  for (std::size_t k = 0; k < u.size(); ++k) u[k] = 1e-3 * std::sin(0.0123 * double(k));
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.output_state_only(0));
    p.step(u[k]);
    k = (k + 1) & 4095;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LtiStep)->Apply(add_statistics);

void BM_ModalStep(benchmark::State& state) {
  const Workload& w = workload();
  smlc::ModalForm<8> form;
  smlc::ModalLtiStepper<double, 8> p;
  if (!smlc::modal_form(w.plant, form).ok || !p.set_lane(form)) {
    state.SkipWithError("modal form");
    return;
  }
  std::vector<double> u(4096);
  for (std::size_t k = 0; k < u.size(); ++k) u[k] = 1e-3 * std::sin(0.0123 * double(k));
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.output());
    p.step(u[k]);
    k = (k + 1) & 4095;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ModalStep)->Apply(add_statistics);

// One closed loop through the simulator's own harness, block by block as simulate() runs it:
// disturbance and (empty) measurement generated per block, the error recorded.
template <typename Controller, typename Config>
void closed_loop(benchmark::State& state, const Config& cfg, bool modal = true) {
  const Workload& w = workload();
  using Loop = smlc::sim::ClosedLoop<smlc::sim::LtiPlant<16>, Controller>;
  auto loop = std::make_unique<Loop>();
  if (!smlc::sim::init_lti_plant(loop->plant, w.plant, modal) || loop->plant.modal() != modal) {
    state.SkipWithError("plant init");
    return;
  }
  if (loop->controller.init(cfg, 1.0 / kFs) != smlc::InitStatus::kOk) {
    state.SkipWithError("init");
    return;
  }
  loop->configure({}, {}, 1, 1.0 / kFs);
  smlc::SignalGenerator gin(w.disturbance, kFs, 0, "input_disturbance");
  smlc::SignalGenerator gmeas(smlc::SignalSpec{}, kFs, 0, "measurement");
  std::vector<double> d(kBlock), m(kBlock), rec(kRecord);
  std::int64_t k0 = 0;
  for (auto _ : state) {
    gin.fill(d);
    gmeas.fill(m);
    smlc::sim::BlockOutputs out;
    out.e_um = rec.data() + (k0 & (kRecord - 1));
    benchmark::DoNotOptimize(
        smlc::sim::run_block(*loop, k0, kBlock, d.data(), m.data(), nullptr, out));
    k0 += kBlock;
  }
  if (!loop->running) state.SkipWithError("the loop diverged");
  benchmark::DoNotOptimize(rec.data());
  state.SetItemsProcessed(state.iterations() * kBlock);
}

void BM_ClosedLoopPd(benchmark::State& state) {
  closed_loop<smlc::PidController<double>>(state, workload().pd);
}
BENCHMARK(BM_ClosedLoopPd)->Apply(add_statistics);

void BM_ClosedLoopSmlc(benchmark::State& state) {
  closed_loop<smlc::SlidingModeLearningController<double>>(state, workload().smlc);
}
BENCHMARK(BM_ClosedLoopSmlc)->Apply(add_statistics);

void BM_ClosedLoopSmlcDense(benchmark::State& state) {
  closed_loop<smlc::SlidingModeLearningController<double>>(state, workload().smlc, false);
}
BENCHMARK(BM_ClosedLoopSmlcDense)->Apply(add_statistics);

// 32 runs (4 lane groups of 8 on AVX-512, 8 of 4 on AVX2): K and K_L varied by run, the plant
// gain and first resonance varied by run; 0.5 s each, the error recorded in full.
smlc::batch::BatchSpec batched_workload(int threads) {
  const Workload& w = workload();
  smlc::batch::BatchSpec b;
  b.sample_rate_hz = kFs;
  b.ticks = 50000;
  b.input_disturbance = w.disturbance;
  b.threads = threads;
  for (int i = 0; i < 32; ++i) {
    smlc::batch::RunSpec r;
    smlc::VcmParameters p;
    p.gain *= 1.0 + 0.01 * (i % 5 - 2);
    p.f1_hz *= 1.0 + 0.02 * (i % 3 - 1);
    r.plant = smlc::vcm_discrete(kFs, p);
    r.controller.kind = smlc::sim::ControllerKind::kSmlc;
    r.controller.smlc = w.smlc;
    r.controller.smlc.K *= 1.0 + 0.02 * (i % 4);
    r.controller.smlc.KL *= 1.0 + 0.05 * (i % 7);
    r.seed = static_cast<std::uint64_t>(i);
    b.runs.push_back(r);
  }
  return b;
}

// The error of every run streamed (BatchSpec::on_block) into a buffer of its own that is kept
// across iterations, as BM_ClosedLoopSmlc records into its ring: the same work per lane. The
// set-up (modal forms, z tables, lane groups) is inside the timing.
void BM_BatchedSmlc(benchmark::State& state) {
  smlc::batch::BatchSpec b = batched_workload(static_cast<int>(state.range(0)));
  b.record_e = false;
  std::vector<std::vector<double>> rec(b.runs.size(),
                                       std::vector<double>(static_cast<std::size_t>(b.ticks)));
  b.on_block = [&rec](const smlc::batch::LaneBlock& v) {
    std::copy(v.e_um.begin(), v.e_um.end(), rec[v.run].begin() + v.first_tick);
  };
  std::int64_t diverged = 0;
  for (auto _ : state) {
    const smlc::batch::BatchResult r = smlc::batch::run_batch(b);
    for (const auto& run : r.runs) diverged += run.status != smlc::sim::RunStatus::kOk;
    benchmark::DoNotOptimize(rec.data());
  }
  if (diverged > 0) state.SkipWithError("a run diverged");
  state.SetItemsProcessed(state.iterations() * b.ticks * static_cast<std::int64_t>(b.runs.size()));
  state.SetLabel(smlc::batch::batch_isa());
}
BENCHMARK(BM_BatchedSmlc)
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Apply(add_statistics);

// The same batch returning every run's error trace (BatchResult::runs[i].e_um): fresh memory on
// every call, whose first touch (page faults; under a hypervisor, its faults too) costs more
// than the simulation on this machine (docs/performance.md).
void BM_BatchedSmlcTraces(benchmark::State& state) {
  const smlc::batch::BatchSpec b = batched_workload(static_cast<int>(state.range(0)));
  std::int64_t diverged = 0;
  for (auto _ : state) {
    const smlc::batch::BatchResult r = smlc::batch::run_batch(b);
    for (const auto& run : r.runs) diverged += run.status != smlc::sim::RunStatus::kOk;
    benchmark::DoNotOptimize(r.runs.data());
  }
  if (diverged > 0) state.SkipWithError("a run diverged");
  state.SetItemsProcessed(state.iterations() * b.ticks * static_cast<std::int64_t>(b.runs.size()));
  state.SetLabel(smlc::batch::batch_isa());
}
BENCHMARK(BM_BatchedSmlcTraces)
    ->Arg(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Apply(add_statistics);

// ---- the workload for bench/compare_peers.py ------------------------------------------------

void write_array(std::FILE* f, const char* name, const double* v, std::size_t n,
                 bool comma = true) {
  std::fprintf(f, "\"%s\": [", name);
  for (std::size_t i = 0; i < n; ++i) std::fprintf(f, "%s%.17g", i ? "," : "", v[i]);
  std::fprintf(f, "]%s\n", comma ? "," : "");
}

void write_matrix(std::FILE* f, const char* name, const smlc::Matrix& m) {
  std::fprintf(f, "\"%s\": [", name);
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    std::fprintf(f, "%s[", i ? "," : "");
    for (Eigen::Index j = 0; j < m.cols(); ++j) std::fprintf(f, "%s%.17g", j ? "," : "", m(i, j));
    std::fprintf(f, "]");
  }
  std::fprintf(f, "],\n");
}

// smlc's error sequence of one controller on the workload, through simulate().
std::vector<double> simulate_error(const smlc::sim::ControllerSpec& c, std::int64_t ticks) {
  const Workload& w = workload();
  smlc::sim::SimulationSpec s;
  s.plant.discrete = w.plant;
  s.sample_rate_hz = kFs;
  s.ticks = ticks;
  s.input_disturbance = w.disturbance;
  s.controllers = {c};
  s.record.u = false;
  return smlc::sim::simulate(s).controllers.at(0).trace.e_um;
}

int export_workload(const std::string& path, std::int64_t ticks) {
  const Workload& w = workload();
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "smlc_bench: --export-workload=%s: cannot open for writing\n",
                 path.c_str());
    return 1;
  }
  std::fprintf(f, "{\n\"sample_rate_hz\": %.17g,\n\"ticks\": %lld,\n", kFs,
               static_cast<long long>(ticks));
  write_matrix(f, "A", w.plant.A());
  write_matrix(f, "B", w.plant.B());
  write_matrix(f, "C", w.plant.C());
  write_matrix(f, "D", w.plant.D());
  std::fprintf(f, "\"pd\": {\"K\": %.17g, \"Lambda\": %.17g},\n", w.pd.K, w.pd.Lambda);
  const smlc::SmlcConfig& c = w.smlc;
  std::fprintf(f,
               "\"smlc\": {\"K\": %.17g, \"Lambda\": %.17g, \"KL\": %.17g, \"N\": %d, "
               "\"period_s\": %.17g, \"sp_s\": %.17g},\n",
               c.K, c.Lambda, c.KL, c.N, c.period_s, c.sp_s);
  // The z table per sample phase, from the kernel's own regressor(): phase residue r of
  // P (r advances by Q per sample), first active index and the active z values.
  smlc::SlidingModeLearningController<double> ctrl;
  ctrl.init(c, 1.0 / kFs);
  const auto raw = ctrl.clock().raw();
  const int active = ctrl.active_count();
  std::vector<int> first(raw.p);
  std::vector<double> z(raw.p * static_cast<std::size_t>(active));
  std::vector<int> idx(static_cast<std::size_t>(active));
  for (std::uint64_t r = 0; r < raw.p; ++r) {
    ctrl.regressor(static_cast<double>(r) / static_cast<double>(raw.p), idx,
                   std::span<double>(z.data() + r * static_cast<std::size_t>(active),
                                     static_cast<std::size_t>(active)));
    first[r] = idx[0];
  }
  std::fprintf(f, "\"phase\": {\"P\": %llu, \"Q\": %llu, \"active\": %d, \"first\": [",
               static_cast<unsigned long long>(raw.p), static_cast<unsigned long long>(raw.q),
               active);
  for (std::size_t r = 0; r < first.size(); ++r) std::fprintf(f, "%s%d", r ? "," : "", first[r]);
  std::fprintf(f, "],\n");
  write_array(f, "z", z.data(), z.size(), false);
  std::fprintf(f, "},\n");
  smlc::SignalGenerator gin(w.disturbance, kFs, 0, "input_disturbance");
  std::vector<double> d(static_cast<std::size_t>(ticks));
  gin.fill(d);
  write_array(f, "d", d.data(), d.size());
  smlc::sim::ControllerSpec pd;
  pd.name = "pd";
  pd.kind = smlc::sim::ControllerKind::kPid;
  pd.pid = w.pd;
  smlc::sim::ControllerSpec sm;
  sm.name = "smlc";
  sm.kind = smlc::sim::ControllerKind::kSmlc;
  sm.smlc = w.smlc;
  const std::vector<double> e_pd = simulate_error(pd, ticks);
  const std::vector<double> e_smlc = simulate_error(sm, ticks);
  write_array(f, "e_pd", e_pd.data(), e_pd.size());
  write_array(f, "e_smlc", e_smlc.data(), e_smlc.size(), false);
  std::fprintf(f, "}\n");
  const bool ok = std::fclose(f) == 0;
  if (!ok) std::fprintf(stderr, "smlc_bench: --export-workload=%s: write failed\n", path.c_str());
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string export_path;
  std::int64_t ticks = 100000;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--export-workload=", 0) == 0) export_path = a.substr(18);
    if (a.rfind("--export-ticks=", 0) == 0) ticks = std::stoll(a.substr(15));
  }
  if (!export_path.empty()) {
    if (ticks < 1) {
      std::fprintf(stderr, "smlc_bench: --export-ticks=%lld: must be >= 1 (samples)\n",
                   static_cast<long long>(ticks));
      return 2;
    }
    return export_workload(export_path, ticks);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
