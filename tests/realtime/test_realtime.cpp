// Real-time properties of the kernel (STYLE.md, issue 3): step() is noexcept and allocation-free
// over 1e5 steps, whatever N, for the SMLC (table and closed form, every option), the PD/PID,
// the LTI stepper, and the peers (repetitive controller, AFC) alone and on an LTI chain.
// Allocations are counted by interposing malloc and friends (Eigen allocates with malloc, operator
// new ends in malloc too); in the sanitizer build, which owns malloc, by the sanitizer's allocation
// hooks instead.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <vector>

#include "smlc/kernel/lti_controller.hpp"
#include "smlc/kernel/lti_stepper.hpp"
#include "smlc/kernel/peer_plugin.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/repetitive.hpp"
#include "smlc/kernel/simd_lanes.hpp"
#include "smlc/kernel/smlc.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
inline void note_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  }
}
}  // namespace

#if defined(SMLC_SANITIZE) && SMLC_SANITIZE
#if __has_include(<sanitizer/allocator_interface.h>)
#include <sanitizer/allocator_interface.h>
#else
// GCC's libasan exports the hook but Debian's g++ ships no header for it (clang's does).
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                             std::size_t),
                                                         void (*free_hook)(const volatile void*));
#endif
namespace {
void on_malloc(const volatile void*, std::size_t) { note_allocation(); }
void on_free(const volatile void*) {}
const int kHooksInstalled = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace
#else
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  note_allocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  note_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  note_allocation();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t align, std::size_t n) {
  note_allocation();
  return __libc_memalign(align, n);
}
void* aligned_alloc(std::size_t align, std::size_t n) {
  note_allocation();
  return __libc_memalign(align, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) {
  note_allocation();
  void* p = __libc_memalign(align, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void free(void* p) { __libc_free(p); }
}
namespace {
const int kHooksInstalled = 1;
}  // namespace
#endif

namespace {

/// Counts the allocations made while `body` runs.
template <typename F>
long allocations_during(F&& body) {
  g_allocations.store(0);
  g_counting.store(true);
  body();
  g_counting.store(false);
  return g_allocations.load();
}

constexpr int kSteps = 100000;
constexpr double kDt = 1e-5;

smlc::SmlcConfig config(int n, double period_s, double sp_over_h) {
  smlc::SmlcConfig c;
  c.K = 2.3e-5;
  c.Lambda = 2500.0;
  c.Gamma = 1e4;
  c.Q = 1e-5;
  c.KL = 0.02;
  c.N = n;
  c.period_s = period_s;
  c.sp_s = sp_over_h * period_s / n;
  return c;
}

// The compile-time part: every real-time call is noexcept.
using Smlc1 = smlc::SlidingModeLearningController<double>;
using Smlc2 = smlc::SlidingModeLearningController<double, 2>;
static_assert(noexcept(std::declval<Smlc1&>().step(0.0)));
static_assert(noexcept(std::declval<Smlc2&>().step(std::declval<const Smlc2::Vec&>(),
                                                   std::declval<Smlc2::Vec&>())));
static_assert(noexcept(std::declval<Smlc1&>().change_period(0.02)));
static_assert(noexcept(std::declval<Smlc1&>().reset()));
static_assert(noexcept(std::declval<smlc::PidController<double>&>().step(0.0)));
static_assert(noexcept(std::declval<smlc::DiscreteLtiStepper<double>&>().step(0.0)));
static_assert(noexcept(std::declval<smlc::PhaseClock&>().advance()));
static_assert(noexcept(std::declval<smlc::LtiController<double>&>().step(0.0)));
static_assert(noexcept(std::declval<smlc::LtiController<double>&>().step_substep(1)));
static_assert(noexcept(std::declval<smlc::LearningPlugin<double>&>().step(0.0)));
static_assert(noexcept(std::declval<smlc::LearningPlugin<double>&>().step_substep(1)));

double error_at(int k) {
  if (k % 9973 == 5) return std::nan("");  // non-finite samples take the safe path
  return 0.2 * std::sin(2 * M_PI * 60 * k * kDt) + 0.01 * std::cos(0.37 * k);
}

void run_smlc(const smlc::SmlcConfig& cfg, bool change_period_midway) {
  Smlc1 c;
  ASSERT_EQ(c.init(cfg, kDt), smlc::InitStatus::kOk);
  double sink = 0;
  const long n = allocations_during([&] {
    for (int k = 0; k < kSteps; ++k) {
      if (change_period_midway && k == kSteps / 2) (void)c.change_period(cfg.period_s * 1.01);
      sink += c.step(error_at(k)).u;
    }
  });
  EXPECT_EQ(n, 0) << "N=" << cfg.N << " table=" << c.uses_table();
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(RealTime, TheAllocationCounterWorks) {
  ASSERT_EQ(kHooksInstalled, 1);
  void* (*volatile do_malloc)(std::size_t) = std::malloc;
  void (*volatile do_free)(void*) = std::free;
  const long n = allocations_during([&] { do_free(do_malloc(64)); });
  EXPECT_EQ(n, 1);  // the guard can fail
  const long m = allocations_during([] {
    Eigen::MatrixXd big = Eigen::MatrixXd::Identity(7, 7);  // Eigen's heap goes through malloc
    EXPECT_EQ(big.rows(), 7);
  });
  EXPECT_GE(m, 1);
}

TEST(RealTime, SmlcN25TableNoAllocation) { run_smlc(config(25, 1.0 / 60.0, 1.5), false); }
TEST(RealTime, SmlcN100DiracNoAllocation) { run_smlc(config(100, 1.0 / 60.0, 0.0), false); }
TEST(RealTime, SmlcLargeNLongPeriodNoAllocation) {
  run_smlc(config(10000, 10000 * 4 * kDt, 3.0), false);
}
TEST(RealTime, SmlcClosedFormNoAllocation) {
  smlc::SmlcConfig c = config(100, 1.0 / 61.37, 1.5);  // not rational with a small denominator
  run_smlc(c, false);
  smlc::SmlcConfig no_table = config(25, 1.0 / 60.0, 3.0);
  no_table.max_table_entries = 0;  // rational clock, but z in closed form
  run_smlc(no_table, false);
}
TEST(RealTime, SmlcAllOptionsAndPeriodChangeNoAllocation) {
  smlc::SmlcConfig c = config(100, 1.0 / 60.0, 1.5);
  c.lead_samples = 17;
  c.boundary_layer = 300.0;
  c.leakage_per_s = 0.5;
  c.u_limit_a = 0.004;
  run_smlc(c, true);
}

// step_fixed<K, plain>() (the batched engine's entry: the active-count dispatch taken by the
// caller) on a scalar and on 8 double lanes, with NaN dropouts in some lanes (the mixed path).
using SmlcLanes = smlc::SlidingModeLearningController<smlc::Lanes<double, 8>>;
static_assert(noexcept(std::declval<Smlc1&>().step_fixed<4, true>(0.0)));
static_assert(noexcept(std::declval<SmlcLanes&>().step_fixed<4, true>(smlc::Lanes<double, 8>())));
static_assert(noexcept(std::declval<SmlcLanes&>().step(smlc::Lanes<double, 8>())));
TEST(RealTime, SmlcStepFixedScalarAndLanesNoAllocation) {
  const smlc::SmlcConfig cfg = config(25, 1.0 / 60.0, 1.5);
  Smlc1 c;
  ASSERT_EQ(c.init(cfg, kDt), smlc::InitStatus::kOk);
  ASSERT_EQ(c.fixed_active(), 4);
  ASSERT_TRUE(c.plain_law());
  SmlcLanes v;
  ASSERT_EQ(v.init(cfg, kDt), smlc::InitStatus::kOk);
  ASSERT_EQ(v.fixed_active(), 4);
  double sink = 0;
  const long n = allocations_during([&] {
    for (int k = 0; k < kSteps; ++k) {
      sink += c.step_fixed<4, true>(error_at(k)).u;
      smlc::Lanes<double, 8> e;
      for (int l = 0; l < 8; ++l) e.set(l, error_at(k + 3 * l * (l % 2)));
      sink += v.step_fixed<4, true>(e).u[k % 8];
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

// The Fourier basis (basis = fourier, N = 2H + 1 global regressors): table, closed form (an
// irrational period; the table disabled), phase lead and a period change (closed form after it).
smlc::SmlcConfig fourier(int harmonics, double period_s, double sp_over_h) {
  smlc::SmlcConfig c = config(2 * harmonics + 1, period_s, sp_over_h);
  c.basis = smlc::BasisKind::kFourier;
  return c;
}
TEST(RealTime, SmlcFourierTableNoAllocation) { run_smlc(fourier(5, 1.0 / 60.0, 1.5), false); }
TEST(RealTime, SmlcFourierClosedFormLeadAndPeriodChangeNoAllocation) {
  run_smlc(fourier(20, 1.0 / 61.37, 0.0), false);
  smlc::SmlcConfig c = fourier(3, 1.0 / 60.0, 0.0);
  c.max_table_entries = 0;
  c.lead_samples = 9;
  c.boundary_layer = 300.0;
  c.u_limit_a = 0.004;
  run_smlc(c, true);
}

// The repetitive controller (kernel/repetitive.hpp): alone with a Q-filter and a lead, and
// plugged into a PD chain; non-finite inputs included.
static_assert(noexcept(std::declval<smlc::RepetitiveController<double>&>().step(0.0)));
static_assert(noexcept(std::declval<smlc::RepetitivePlugin<double>&>().step(0.0)));
static_assert(noexcept(std::declval<smlc::RepetitivePlugin<double>&>().step_substep(1)));
TEST(RealTime, RepetitiveNoAllocation) {
  const smlc::RepetitiveConfig rc{.period_s = 1.0 / 60.0,
                                  .kr = 0.5,
                                  .lead_samples = 5,
                                  .q_half_order = 16,
                                  .q_cutoff_hz = 3000.0};
  smlc::RepetitiveController<double> c;
  ASSERT_EQ(c.init(rc, kDt), smlc::InitStatus::kOk);
  smlc::RepetitivePlugin<double> p;
  const std::array<double, 2> num{3.43259478, -3.383}, den{1.0, 0.0};
  std::array<smlc::RepetitivePlugin<double>::Block, 1> pd{};
  ASSERT_EQ(pd[0].init_tf(num, den), smlc::InitStatus::kOk);
  ASSERT_EQ(p.init(rc, kDt, pd, 1), smlc::InitStatus::kOk);
  double sink = 0;
  const long n = allocations_during([&] {
    for (int k = 0; k < kSteps; ++k) {
      sink += c.step(error_at(k)).w;
      sink += p.step(error_at(k)).u;
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(RealTime, SmlcTwoDofNoAllocation) {
  Smlc2 c;
  ASSERT_EQ(c.init(config(50, 1.0 / 60.0, 1.5), kDt), smlc::InitStatus::kOk);
  double sink = 0;
  const long n = allocations_during([&] {
    for (int k = 0; k < kSteps; ++k) {
      Smlc2::Vec u{};
      (void)c.step({error_at(k), -error_at(k + 7)}, u);
      sink += u[0] + u[1];
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(RealTime, PidNoAllocation) {
  smlc::PidController<double> pid;
  ASSERT_EQ(pid.init({2.3e-5, 2500.0, 1e4, 0.01}, kDt), smlc::InitStatus::kOk);
  double sink = 0;
  const long n = allocations_during([&] {
    for (int k = 0; k < kSteps; ++k) sink += pid.step(error_at(k)).u;
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(RealTime, LtiStepperNoAllocation) {
  // A 9-state system (the VCM with Pade(3) has 9): a stable random-ish A, set up with Eigen.
  Eigen::MatrixXd a = 0.5 * Eigen::MatrixXd::Identity(9, 9);
  for (int i = 0; i + 1 < 9; ++i) a(i, i + 1) = 0.1;
  const Eigen::MatrixXd b = Eigen::MatrixXd::Ones(9, 1);
  const Eigen::MatrixXd c = Eigen::MatrixXd::Ones(1, 9);
  const Eigen::MatrixXd d = Eigen::MatrixXd::Zero(1, 1);
  smlc::DiscreteLtiStepper<double> lti;
  ASSERT_TRUE(lti.init(a, b, c, d));
  double sink = 0;
  const long n = allocations_during([&] {
    for (int k = 0; k < kSteps; ++k) {
      const double u = std::sin(0.01 * k);
      sink += lti.output(0, &u);
      lti.step(u);
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

// A PID (2 states) at Ts and two notches at Ts/2 (2 states each), written as difference
// equations (no design library in this executable: the kernel only).
std::array<smlc::LtiBlock<double>, 3> pid_and_notches() {
  std::array<smlc::LtiBlock<double>, 3> b;
  const std::array<double, 3> pid_num{2.1e-3, -4.0e-3, 1.9e-3}, pid_den{1.0, -1.6, 0.6};
  const std::array<double, 3> n_num{0.98, -1.9, 0.98}, n_den{1.0, -1.9, 0.96};
  EXPECT_EQ(b[0].init_tf(pid_num, pid_den, 1), smlc::InitStatus::kOk);
  EXPECT_EQ(b[1].init_tf(n_num, n_den, 2), smlc::InitStatus::kOk);
  EXPECT_EQ(b[2].init_tf(n_num, n_den, 2), smlc::InitStatus::kOk);
  return b;
}

TEST(RealTime, LtiControllerMultirateNoAllocation) {
  smlc::LtiController<double> c;
  ASSERT_EQ(c.init(pid_and_notches(), 2), smlc::InitStatus::kOk);
  double sink = 0;
  const long n = allocations_during([&] {
    for (int k = 0; k < kSteps; ++k) {
      sink += c.step(error_at(k)).u;
      sink += c.step_substep(1);
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(RealTime, LearningPluginNoAllocation) {
  for (const auto learn : {smlc::LearningSignal::kSurface, smlc::LearningSignal::kFeedback}) {
    smlc::LearningPlugin<double> c;
    ASSERT_EQ(c.init(config(25, 1.0 / 60.0, 1.5), kDt, pid_and_notches(), 2,
                     smlc::InjectionPoint::kBeforeFilters, learn),
              smlc::InitStatus::kOk);
    double sink = 0;
    const long n = allocations_during([&] {
      for (int k = 0; k < kSteps; ++k) {
        sink += c.step(error_at(k)).u;
        sink += c.step_substep(1);
      }
    });
    EXPECT_EQ(n, 0);
    EXPECT_TRUE(std::isfinite(sink));
  }
}

// The peers on an LTI chain (kernel/peer_plugin.hpp, the rc*/afc* scenario controllers): the
// repetitive controller and the AFC on the PID + notches chain at two substeps, at both injection
// points, through non-finite samples and a reset midway; the AFC alone too.
using RcPeer = smlc::PeerPlugin<smlc::RepetitiveController<double>>;
using AfcPeerD = smlc::PeerPlugin<smlc::AdaptiveFeedforwardController<double>>;
static_assert(noexcept(std::declval<RcPeer&>().step(0.0)));
static_assert(noexcept(std::declval<RcPeer&>().step_substep(1)));
static_assert(noexcept(std::declval<RcPeer&>().reset()));
static_assert(noexcept(std::declval<AfcPeerD&>().step(0.0)));
static_assert(noexcept(std::declval<AfcPeerD&>().step_substep(1)));
static_assert(noexcept(std::declval<AfcPeerD&>().reset()));
static_assert(noexcept(std::declval<smlc::AdaptiveFeedforwardController<double>&>().step(0.0)));

smlc::AfcConfig afc_config() {
  smlc::AfcConfig a;
  a.period_s = 1.0 / 60.0;
  const std::array<int, 4> orders{0, 1, 2, 5};
  a.count = static_cast<int>(orders.size());
  for (std::size_t i = 0; i < orders.size(); ++i) {
    a.harmonics[i] = {.order = orders[i],
                      .mu = 1e-3 * static_cast<double>(i + 1),
                      .phase_rad = 0.3 * static_cast<double>(i)};
  }
  return a;
}

template <typename Peer, typename Config>
void run_peer(const Config& cfg) {
  for (const auto where :
       {smlc::InjectionPoint::kPlantInput, smlc::InjectionPoint::kBeforeFilters}) {
    Peer p;
    ASSERT_EQ(p.init(cfg, kDt, pid_and_notches(), 2, where), smlc::InitStatus::kOk);
    double sink = 0;
    const long n = allocations_during([&] {
      for (int k = 0; k < kSteps; ++k) {
        if (k == kSteps / 2) p.reset();
        const smlc::StepResult<double> r = p.step(error_at(k));
        sink += r.u + r.w;
        sink += p.step_substep(1);
      }
    });
    EXPECT_EQ(n, 0) << "injection block " << p.injection_block();
    EXPECT_TRUE(std::isfinite(sink));
  }
}

TEST(RealTime, RepetitivePeerOnLtiChainNoAllocation) {
  run_peer<RcPeer>(smlc::RepetitiveConfig{.period_s = 1.0 / 60.0,
                                          .kr = 0.5,
                                          .lead_samples = 5,
                                          .q_half_order = 16,
                                          .q_cutoff_hz = 3000.0});
}

TEST(RealTime, AfcPeerOnLtiChainNoAllocation) { run_peer<AfcPeerD>(afc_config()); }

TEST(RealTime, AfcNoAllocation) {
  smlc::AdaptiveFeedforwardController<double> c;
  ASSERT_EQ(c.init(afc_config(), kDt), smlc::InitStatus::kOk);
  double sink = 0;
  const long n = allocations_during([&] {
    for (int k = 0; k < kSteps; ++k) sink += c.step(error_at(k)).w;
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
