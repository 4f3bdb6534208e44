// Stand-alone A/B timing of the hot paths, for changes to the kernel headers on a noisy machine:
// builds in seconds against the built library, and runs every case in interleaved rounds (case 1,
// case 2, ..., then again), so that a burst of load on the machine hits all cases alike. Prints
// CPU ns per sample, the median and the minimum of 9 rounds, for: the PD step, the SMLC step
// (N = 25 at sp = 1.5 h, the bench_kernel.cpp configuration), and the simulator's harness
// ClosedLoop<LtiPlant<16>, controller> through sim::run_block on the paper's 100 kHz VCM under
// Eq. (23)'s disturbance (the gains of scenarios/fig5.toml), with the modal plant stepper (the
// simulator's default) and with the dense one.
//   F="-std=c++20 -O3 -DNDEBUG -ffp-contract=off -Iinclude -I/usr/include/eigen3"
//   g++ $F -o /tmp/kab bench/standalone/kernel_ab.cpp build/libsmlc.a && /tmp/kab
// A/B against an older header: put a copy of it first on the include path (-I/tmp/oldinc); this
// file's own object comes first on the link line, so its inline functions are the ones used.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "smlc/disturbance/disturbance.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/sim/closed_loop.hpp"
#include "smlc/sim/simulation.hpp"

namespace {

double cpu_ns() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e9 + static_cast<double>(t.tv_nsec);
}

volatile double g_sink;

constexpr double kDt = 1e-5;
constexpr int kBlock = 1024;
constexpr int kBlocks = 2000;
constexpr int kRecord = 1 << 17;

// One closed loop on the workload, run block by block as sim::simulate() does.
template <typename Controller, typename Config>
struct LoopCase {
  using Loop = smlc::sim::ClosedLoop<smlc::sim::LtiPlant<16>, Controller>;
  std::unique_ptr<Loop> loop = std::make_unique<Loop>();
  smlc::SignalGenerator gin;
  std::vector<double> d = std::vector<double>(kBlock), m = std::vector<double>(kBlock, 0.0);
  std::vector<double> rec = std::vector<double>(kRecord);
  std::int64_t k0 = 0;

  LoopCase(const smlc::StateSpace& plant, const Config& cfg, bool modal,
           const smlc::SignalSpec& dist)
      : gin(dist, 1.0 / kDt, 0, "input_disturbance") {
    smlc::sim::init_lti_plant(loop->plant, plant, modal);
    loop->controller.init(cfg, kDt);
    loop->configure({}, {}, 1, kDt);
  }
  double run() {
    const double t0 = cpu_ns();
    for (int it = 0; it < kBlocks; ++it) {
      gin.fill(d);
      smlc::sim::BlockOutputs out;
      out.e_um = rec.data() + (k0 & (kRecord - 1));
      smlc::sim::run_block(*loop, k0, kBlock, d.data(), m.data(), nullptr, out);
      k0 += kBlock;
    }
    return (cpu_ns() - t0) / (double(kBlocks) * kBlock);
  }
};

}  // namespace

int main() {
  std::vector<double> err(4096);
  for (std::size_t k = 0; k < err.size(); ++k) {
    err[k] = 0.2 * std::sin(0.0123 * static_cast<double>(k)) +
             0.01 * std::cos(0.71 * static_cast<double>(k));
  }
  constexpr int kSteps = 2000000;
  smlc::PidController<double> pd;
  pd.init({2.3e-5, 2500.0, 0.0, 0.0}, kDt);
  smlc::SmlcConfig step_cfg;
  step_cfg.K = 2.3e-5;
  step_cfg.Lambda = 2500.0;
  step_cfg.KL = 0.02;
  step_cfg.N = 25;
  step_cfg.period_s = 4.0 * 25 * kDt;
  step_cfg.sp_s = 1.5 * step_cfg.period_s / 25;
  smlc::SlidingModeLearningController<double> sc;
  if (sc.init(step_cfg, kDt) != smlc::InitStatus::kOk) return 1;

  const smlc::StateSpace vcm = smlc::vcm_discrete(1.0 / kDt);
  smlc::SignalSpec dist;
  dist.sinusoids.push_back(smlc::eq23_disturbance(60.0, 0.01));
  smlc::SmlcConfig lc;  // scenarios/fig5.toml
  lc.K = 3.383e-5;
  lc.Lambda = 1466.0;
  lc.KL = 0.1;
  lc.N = 25;
  lc.period_s = 1.0 / 60.0;
  lc.sp_s = 1.5 * lc.period_s / 25;
  const smlc::PidConfig pc{3.383e-5, 1466.0, 0.0, 0.0};
  using Smlc = smlc::SlidingModeLearningController<double>;
  using Pd = smlc::PidController<double>;
  LoopCase<Smlc, smlc::SmlcConfig> smlc_modal(vcm, lc, true, dist),
      smlc_dense(vcm, lc, false, dist);
  LoopCase<Pd, smlc::PidConfig> pd_modal(vcm, pc, true, dist), pd_dense(vcm, pc, false, dist);

  const std::vector<std::pair<const char*, std::function<double()>>> cases = {
      {"pd step",
       [&] {
         double acc = 0;
         const double t0 = cpu_ns();
         for (int k = 0; k < kSteps; ++k) acc += pd.step(err[k & 4095]).u;
         g_sink = acc;
         return (cpu_ns() - t0) / kSteps;
       }},
      {"smlc step N=25",
       [&] {
         double acc = 0;
         const double t0 = cpu_ns();
         for (int k = 0; k < kSteps; ++k) acc += sc.step(err[k & 4095]).u;
         g_sink = acc;
         return (cpu_ns() - t0) / kSteps;
       }},
      {"loop smlc, modal", [&] { return smlc_modal.run(); }},
      {"loop smlc, dense", [&] { return smlc_dense.run(); }},
      {"loop pd, modal", [&] { return pd_modal.run(); }},
      {"loop pd, dense", [&] { return pd_dense.run(); }},
  };
  std::vector<std::vector<double>> t(cases.size());
  for (int r = 0; r < 9; ++r) {
    for (std::size_t i = 0; i < cases.size(); ++i) t[i].push_back(cases[i].second());
  }
  for (std::size_t i = 0; i < cases.size(); ++i) {
    std::sort(t[i].begin(), t[i].end());
    std::printf("%-18s median %6.2f ns   min %6.2f ns\n", cases[i].first, t[i][4], t[i][0]);
  }
  const bool ok = smlc_modal.loop->running && smlc_dense.loop->running && pd_modal.loop->running &&
                  pd_dense.loop->running && smlc_modal.loop->plant.modal() &&
                  !smlc_dense.loop->plant.modal();
  std::printf("(loops running, modal and dense as asked: %s)\n", ok ? "yes" : "NO");
  return ok ? 0 : 1;
}
