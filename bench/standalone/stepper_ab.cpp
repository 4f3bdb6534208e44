// Stand-alone A/B timing of DiscreteLtiStepper, header only (no smlc_lib: quick to build on a
// loaded machine). Prints CPU ns per sample for (1) the stepper alone in a feedback loop and
// (2) the simulator's harness ClosedLoop<LtiPlant<16>, SMLC> through sim::run_block, on a random
// stable 9-state plant (the VCM's size). Not part of smlc_bench (bench/*.cpp is not recursive).
// A/B against an older stepper: put a copy of the old header first on the include path:
//   mkdir -p /tmp/oldinc/smlc/kernel
//   git show 27a0055~1:include/smlc/kernel/lti_stepper.hpp >
//   /tmp/oldinc/smlc/kernel/lti_stepper.hpp F="-std=c++20 -O3 -DNDEBUG -ffp-contract=off -Iinclude
//   -I/usr/include/eigen3" g++ $F -o /tmp/ab_new bench/standalone/stepper_ab.cpp g++ -I/tmp/oldinc
//   $F -o /tmp/ab_old bench/standalone/stepper_ab.cpp /tmp/ab_old; /tmp/ab_new   # interleave
//   several runs, take medians
#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <memory>
#include <vector>

#include "smlc/sim/closed_loop.hpp"

namespace {

double cpu_ns() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e9 + static_cast<double>(t.tv_nsec);
}

}  // namespace

int main() {
  std::srand(1);  // Eigen's Random uses std::rand: the same plant every run
  const Eigen::MatrixXd a = Eigen::MatrixXd::Random(9, 9) * 0.09;
  const Eigen::MatrixXd b = Eigen::MatrixXd::Ones(9, 1), c = Eigen::MatrixXd::Ones(1, 9) * 0.1;
  const Eigen::MatrixXd d = Eigen::MatrixXd::Zero(1, 1);

  smlc::DiscreteLtiStepper<double, 16, 1, 1> s;
  s.init(a, b, c, d);
  const int k_steps = 2000000;
  double acc = 0;
  double t0 = cpu_ns();
  for (int k = 0; k < k_steps; ++k) {
    const double y = s.output_state_only(0);
    acc = acc + y;
    s.step(-0.3 * y + 1e-3 * (k & 7));
  }
  std::printf("stepper alone: %.2f ns/sample (checksum %.17g)\n", (cpu_ns() - t0) / k_steps, acc);

  using Loop =
      smlc::sim::ClosedLoop<smlc::sim::LtiPlant<16>, smlc::SlidingModeLearningController<double>>;
  auto loop = std::make_unique<Loop>();
  loop->plant.init(a, b, c, d);
  smlc::SmlcConfig cfg;
  cfg.K = 1e-6;
  cfg.Lambda = 1000;
  cfg.KL = 1e-3;
  cfg.N = 25;
  cfg.period_s = 4 * 25 * 1e-5;
  cfg.sp_s = 1.5 * cfg.period_s / 25;  // 4 active coefficients per step
  if (loop->controller.init(cfg, 1e-5) != smlc::InitStatus::kOk) return 1;
  loop->configure({}, {}, 1, 1e-5);
  const int block = 4096;
  std::vector<double> dist(block), meas(block, 0.0), rec(block);
  for (int i = 0; i < block; ++i) dist[i] = 1e-3 * std::sin(0.01 * i);
  std::int64_t k0 = 0;
  t0 = cpu_ns();
  for (int it = 0; it < 300; ++it) {
    smlc::sim::BlockOutputs out;
    out.e_um = rec.data();
    smlc::sim::run_block(*loop, k0, block, dist.data(), meas.data(), nullptr, out);
    k0 += block;
  }
  std::printf("closed loop (SMLC): %.2f ns/sample (running %d, e %.17g)\n",
              (cpu_ns() - t0) / static_cast<double>(k0), static_cast<int>(loop->running), rec[100]);
  return loop->running ? 0 : 1;
}
