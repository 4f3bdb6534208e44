// Built with -fno-exceptions -fno-rtti: the kernel headers compile as float (and double) in a
// firmware-like build, and the float controller behaves. Returns non-zero on a failed check.
#if defined(__cpp_exceptions) || defined(__GXX_RTTI)
#error "this translation unit must be compiled with -fno-exceptions -fno-rtti"
#endif

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdio>

#include "smlc/kernel/lti_controller.hpp"
#include "smlc/kernel/lti_stepper.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/smlc.hpp"

namespace {

int failures = 0;
void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "FAILED: %s\n", what);
    ++failures;
  }
}

}  // namespace

int main() {
  smlc::SmlcConfig cfg;
  cfg.K = 2e-5;
  cfg.Lambda = 2000.0;
  cfg.KL = 0.05;
  cfg.N = 25;
  cfg.period_s = 1.0 / 60.0;
  cfg.sp_s = 1.5 * cfg.period_s / cfg.N;
  cfg.lead_samples = 3;
  cfg.boundary_layer = 100.0;
  cfg.Q = 1e-4;

  smlc::SlidingModeLearningController<float> cf;
  check(cf.init(cfg, 1e-5) == smlc::InitStatus::kOk, "float SMLC init");
  smlc::SlidingModeLearningController<double, 3> cd3;
  check(cd3.init(cfg, 1e-5) == smlc::InitStatus::kOk, "double 3-dof SMLC init");
  smlc::SlidingModeLearningController<float, 2> cf2;
  check(cf2.init(cfg, 1e-5) == smlc::InitStatus::kOk, "float 2-dof SMLC init");
  smlc::PidController<float> pid;
  check(pid.init({2e-5, 2000.0, 1e4, 0.5}, 1e-5) == smlc::InitStatus::kOk, "float PID init");

  float last_u = 0;
  for (int k = 0; k < 5000; ++k) {
    const float e = 0.1f * std::sin(0.0377f * static_cast<float>(k));
    const auto r = cf.step(e);
    const auto p = pid.step(e);
    std::array<float, 2> u2{};
    (void)cf2.step({e, -e}, u2);
    std::array<double, 3> u3{};
    (void)cd3.step({e, 0.0, -e}, u3);
    check(std::isfinite(r.u) && std::isfinite(p.u), "finite outputs");
    last_u = r.u;
  }
  check(last_u != 0.0f, "the float controller produced an output");
  check(cf.step(std::nanf("")).status == smlc::StepStatus::kNonFiniteInput, "NaN status");
  check(cf.change_period(1.0 / 59.0), "change_period");
  bool learned = false;
  for (float c : cf.coefficients()) learned = learned || c != 0.0f;
  check(learned, "the float controller learned");

  Eigen::Matrix2d a;
  a << 1.0, 1e-5, 0.0, 1.0;
  Eigen::Vector2d b(0.5e-10, 1e-5);
  Eigen::RowVector2d c(1.0, 0.0);
  Eigen::Matrix<double, 1, 1> d;
  d << 0.0;
  smlc::DiscreteLtiStepper<float, 4, 1, 1> lti;
  check(lti.init(a, b, c, d), "float LTI stepper init");
  for (int k = 0; k < 100; ++k) lti.step(1.0f);
  check(lti.output_state_only() > 0.0f, "float LTI stepper moves");

  // A float PID-like block at Ts and a notch at Ts/2 in a learning plug-in.
  std::array<smlc::LtiBlock<float, 4>, 2> blocks;
  const std::array<double, 3> pid_num{2.1e-3, -4.0e-3, 1.9e-3}, pid_den{1.0, -1.6, 0.6};
  const std::array<double, 3> n_num{0.98, -1.9, 0.98}, n_den{1.0, -1.9, 0.96};
  check(blocks[0].init_tf(pid_num, pid_den, 1) == smlc::InitStatus::kOk, "float block init");
  check(blocks[1].init_tf(n_num, n_den, 2) == smlc::InitStatus::kOk, "float notch init");
  smlc::LearningPlugin<float, 2, 4> plug;
  check(plug.init(cfg, 1e-5, blocks, 2, smlc::InjectionPoint::kBeforeFilters,
                  smlc::LearningSignal::kSurface) == smlc::InitStatus::kOk,
        "float plug-in init");
  float plug_u = 0;
  for (int k = 0; k < 2000; ++k) {
    plug_u = plug.step(0.1f * std::sin(0.0377f * static_cast<float>(k))).u;
    plug_u += plug.step_substep(1);
  }
  check(std::isfinite(plug_u) && plug_u != 0.0f, "float plug-in output");

  if (failures == 0) std::puts("kernel: float, -fno-exceptions -fno-rtti: ok");
  return failures == 0 ? 0 : 1;
}
