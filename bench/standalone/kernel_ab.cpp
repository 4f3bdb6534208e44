// Stand-alone timing of the kernel's hot paths, header only (no smlc_lib: builds in seconds on a
// loaded machine, for A/B runs while changing a kernel header). Prints CPU ns per sample, the
// median of 7 rounds, for: the PD step, the SMLC step (N = 25 and 10 000 at sp = 1.5 h, the
// bench_kernel.cpp configuration), the 9-state stepper in a feedback loop, and the simulator's
// harness ClosedLoop<LtiPlant<16>, SMLC> through sim::run_block (random stable 9-state plant:
// the VCM's size, so the same operation count; the SMLC of the workload).
//   F="-std=c++20 -O3 -DNDEBUG -ffp-contract=off -Iinclude -I/usr/include/eigen3"
//   g++ $F -o /tmp/kab bench/standalone/kernel_ab.cpp && /tmp/kab
// A/B against an older header: put a copy of it first on the include path (-I/tmp/oldinc).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <memory>
#include <vector>

#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/sim/closed_loop.hpp"

namespace {

double cpu_ns() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e9 + static_cast<double>(t.tv_nsec);
}

template <typename F>
double median_ns(F&& f, std::int64_t samples_per_round) {
  std::vector<double> v;
  for (int r = 0; r < 7; ++r) {
    const double t0 = cpu_ns();
    f();
    v.push_back((cpu_ns() - t0) / static_cast<double>(samples_per_round));
  }
  std::sort(v.begin(), v.end());
  return v[3];
}

volatile double g_sink;

}  // namespace

int main() {
  constexpr double kDt = 1e-5;
  std::vector<double> err(4096);
  for (std::size_t k = 0; k < err.size(); ++k) {
    err[k] = 0.2 * std::sin(0.0123 * static_cast<double>(k)) +
             0.01 * std::cos(0.71 * static_cast<double>(k));
  }
  constexpr int kSteps = 4000000;

  smlc::PidController<double> pd;
  pd.init({2.3e-5, 2500.0, 0.0, 0.0}, kDt);
  std::printf("pd step:          %.2f ns\n", median_ns(
                                                 [&] {
                                                   double acc = 0;
                                                   for (int k = 0; k < kSteps; ++k) {
                                                     acc += pd.step(err[k & 4095]).u;
                                                   }
                                                   g_sink = acc;
                                                 },
                                                 kSteps));
  for (int n : {25, 10000}) {
    smlc::SmlcConfig cfg;
    cfg.K = 2.3e-5;
    cfg.Lambda = 2500.0;
    cfg.KL = 0.02;
    cfg.N = n;
    cfg.period_s = 4.0 * n * kDt;
    cfg.sp_s = 1.5 * cfg.period_s / n;
    smlc::SlidingModeLearningController<double> c;
    if (c.init(cfg, kDt) != smlc::InitStatus::kOk) return 1;
    std::printf("smlc step N=%-5d: %.2f ns (active %d)\n", n,
                median_ns(
                    [&] {
                      double acc = 0;
                      for (int k = 0; k < kSteps; ++k) acc += c.step(err[k & 4095]).u;
                      g_sink = acc;
                    },
                    kSteps),
                c.active_count());
  }

  std::srand(1);  // Eigen's Random uses std::rand: the same plant every run
  const Eigen::MatrixXd a = Eigen::MatrixXd::Random(9, 9) * 0.09;
  const Eigen::MatrixXd b = Eigen::MatrixXd::Ones(9, 1), c = Eigen::MatrixXd::Ones(1, 9) * 0.1;
  const Eigen::MatrixXd d = Eigen::MatrixXd::Zero(1, 1);
  smlc::sim::LtiPlant<16> s;
  s.init(a, b, c, d);
  std::printf("stepper loop:     %.2f ns\n", median_ns(
                                                 [&] {
                                                   double acc = 0;
                                                   for (int k = 0; k < kSteps; ++k) {
                                                     const double y = s.output();
                                                     acc = acc + y;
                                                     s.step(-0.3 * y + 1e-3 * (k & 7), kDt);
                                                   }
                                                   g_sink = acc;
                                                 },
                                                 kSteps));

  using Loop =
      smlc::sim::ClosedLoop<smlc::sim::LtiPlant<16>, smlc::SlidingModeLearningController<double>>;
  auto loop = std::make_unique<Loop>();
  loop->plant.init(a, b, c, d);
  smlc::SmlcConfig cfg;
  cfg.K = 1e-6;
  cfg.Lambda = 1000;
  cfg.KL = 1e-3;
  cfg.N = 25;
  cfg.period_s = 1.0 / 60.0;
  cfg.sp_s = 1.5 * cfg.period_s / 25;
  if (loop->controller.init(cfg, kDt) != smlc::InitStatus::kOk) return 1;
  loop->configure({}, {}, 1, kDt);
  const int block = 1024;
  std::vector<double> dist(block), meas(block, 0.0), rec(block);
  for (int i = 0; i < block; ++i) dist[i] = 1e-3 * std::sin(0.01 * i);
  std::int64_t k0 = 0;
  constexpr int kBlocks = 3000;
  std::printf("closed loop smlc: %.2f ns\n", median_ns(
                                                 [&] {
                                                   for (int it = 0; it < kBlocks; ++it) {
                                                     smlc::sim::BlockOutputs out;
                                                     out.e_um = rec.data();
                                                     smlc::sim::run_block(*loop, k0, block,
                                                                          dist.data(), meas.data(),
                                                                          nullptr, out);
                                                     k0 += block;
                                                   }
                                                 },
                                                 std::int64_t{kBlocks} * block));
  std::printf("(running %d, e %.17g)\n", static_cast<int>(loop->running), rec[100]);
  return loop->running ? 0 : 1;
}
