// The modal plant stepper (smlc/kernel/modal_stepper.hpp, smlc/lti/modal.hpp): the paper's VCM
// has a verified block-diagonal form at the simulator's rates; the modal stepper follows the
// dense one to a stated tolerance, in open and in closed loop; SIMD lanes give the bits of
// scalar steppers; the state round-trips through the change of coordinates; a plant that cannot
// be split into blocks of two is refused with a reason, and the simulator then keeps the dense
// stepper.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include "smlc/kernel/simd_lanes.hpp"
#include "smlc/lti/modal.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/sim/simulation.hpp"

namespace {

constexpr int W = 8;
using L = smlc::Lanes<double, W>;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(ModalForm, TheVcmSplitsIntoFiveBlocks) {
  // 100 kHz (Figs. 5-7), 11 kHz (Table 1's rate), 20 kHz (Section 4).
  for (const double fs : {100e3, 11e3, 20e3}) {
    const smlc::StateSpace sys = smlc::vcm_discrete(fs);
    smlc::ModalForm<8> f;
    const smlc::ModalReport r = smlc::modal_form(sys, f);
    ASSERT_TRUE(r.ok) << fs << ": " << r.reason;
    EXPECT_EQ(f.states, 9);
    EXPECT_EQ(f.blocks, 5);
    // modal_form's own acceptance bound; measured 8e-12 .. 2.4e-11.
    EXPECT_LE(r.impulse_error, 1e-10) << fs;
    EXPECT_GT(r.impulse_error, 0.0) << fs << ": a check that compares nothing";
    EXPECT_TRUE(std::isfinite(r.transform_cond) && r.transform_cond >= 1.0) << fs;
  }
}

TEST(ModalForm, RefusesATripleIntegratorWithAReason) {
  // 1/s^3 discretised: one Jordan block of three at z = 1, which no 2 x 2 blocks can hold.
  smlc::Matrix a(3, 3), b(3, 1), c(1, 3);
  a << 1, 1, 0.5, 0, 1, 1, 0, 0, 1;
  b << 1.0 / 6, 0.5, 1;
  c << 1, 0, 0;
  smlc::ModalForm<8> f;
  const smlc::ModalReport r = smlc::modal_form<8>(a, b, c, f);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("group of 3 states"), std::string::npos) << r.reason;
  // The simulator's set-up then keeps the dense stepper, which runs the system exactly.
  smlc::sim::LtiPlant<16> p;
  ASSERT_TRUE(smlc::sim::init_lti_plant(p, smlc::StateSpace(a, b, c, smlc::Matrix::Zero(1, 1))));
  EXPECT_FALSE(p.modal());
  p.step(1.0, 0.0);
  EXPECT_EQ(p.output(), 1.0 / 6);
}

TEST(ModalStepper, FollowsTheDenseStepperInOpenLoop) {
  const smlc::StateSpace sys = smlc::vcm_discrete(100e3);
  smlc::sim::LtiPlant<16> dense, modal;
  ASSERT_TRUE(smlc::sim::init_lti_plant(dense, sys, false));
  ASSERT_TRUE(smlc::sim::init_lti_plant(modal, sys));
  ASSERT_FALSE(dense.modal());
  ASSERT_TRUE(modal.modal());
  // A zero-mean input (the rigid body integrates it twice: the output wanders, as a VCM does
  // without feedback) over 20 000 samples (0.2 s).
  double peak = 0, worst = 0;
  for (int k = 0; k < 20000; ++k) {
    const double u = 1e-3 * (std::sin(0.0021 * k) + 0.3 * std::sin(0.37 * k));
    const double yd = dense.output(), ym = modal.output();
    peak = std::max(peak, std::abs(yd));
    worst = std::max(worst, std::abs(yd - ym));
    dense.step(u, 0.0);
    modal.step(u, 0.0);
  }
  ASSERT_GT(peak, 1.0);  // the output moved (um)
  // Two roundings of the same system: the change of coordinates costs a few cond x eps per
  // sample, and without feedback the rigid body's double pole at 1 sums the differences twice
  // (measured 1.9e-10 of the 127 um peak; 1e-9 allows for another input of this size).
  EXPECT_LE(worst, 1e-9 * peak) << "worst " << worst << " of peak " << peak;
  EXPECT_GT(worst, 0.0) << "the two steppers are not independent here";
}

TEST(ModalStepper, FollowsTheDenseStepperInClosedLoop) {
  // The simulator's loop: PD and SMLC of Fig. 5 on the 100 kHz VCM under d1, 0.5 s, both
  // plant realisations; the error sequences agree far below the 0.1 um encoder step.
  const smlc::StateSpace sys = smlc::vcm_discrete(100e3);
  smlc::SignalSpec d;
  d.sinusoids.push_back(smlc::eq23_disturbance(60.0, 0.01));
  smlc::SmlcConfig sc;
  sc.K = 3.383e-5;
  sc.Lambda = 1466.0;
  sc.KL = 0.1;
  sc.N = 25;
  sc.period_s = 1.0 / 60.0;
  sc.sp_s = 1.5 * sc.period_s / sc.N;
  using Loop =
      smlc::sim::ClosedLoop<smlc::sim::LtiPlant<16>, smlc::SlidingModeLearningController<double>>;
  auto dense = std::make_unique<Loop>(), modal = std::make_unique<Loop>();
  ASSERT_TRUE(smlc::sim::init_lti_plant(dense->plant, sys, false));
  ASSERT_TRUE(smlc::sim::init_lti_plant(modal->plant, sys));
  for (Loop* l : {dense.get(), modal.get()}) {
    ASSERT_EQ(l->controller.init(sc, 1e-5), smlc::InitStatus::kOk);
    l->configure({}, {}, 1, 1e-5);
  }
  smlc::SignalGenerator gen(d, 100e3, 0, "input_disturbance");
  double peak = 0, worst = 0;
  for (int k = 0; k < 50000; ++k) {
    const double dk = gen.next();
    const smlc::sim::TickValues a = dense->tick(dk, 0.0, 0.0);
    const smlc::sim::TickValues b = modal->tick(dk, 0.0, 0.0);
    peak = std::max(peak, std::abs(a.e_um));
    worst = std::max(worst, std::abs(a.e_um - b.e_um));
  }
  ASSERT_GT(peak, 0.01);
  // The loop is stable: differences of the two roundings do not accumulate (measured 5.6e-15
  // of the peak, 7e-16 um); 1e-12 leaves a factor 200 and is still 1e-8 of the encoder step.
  EXPECT_LE(worst, 1e-12 * peak) << "worst " << worst << " um of peak " << peak << " um";
}

TEST(ModalStepper, LanesGiveTheBitsOfScalarSteppers) {
  std::array<smlc::ModalForm<8>, W> forms;
  smlc::ModalLtiStepper<L, 8> lanes;
  std::array<smlc::ModalLtiStepper<double, 8>, W> one;
  for (int l = 0; l < W; ++l) {
    smlc::VcmParameters p;
    p.gain *= 1.0 + 0.01 * l;
    p.f1_hz *= 1.0 + 0.02 * (l % 3 - 1);
    ASSERT_TRUE(smlc::modal_form(smlc::vcm_discrete(100e3, p), forms[l]).ok) << l;
    ASSERT_TRUE(lanes.set_lane(forms[l], l));
    ASSERT_TRUE(one[l].set_lane(forms[l]));
  }
  for (int k = 0; k < 1000; ++k) {
    L u;
    for (int l = 0; l < W; ++l) u.set(l, 1e-3 * std::sin(0.01 * k * (l + 1)));
    lanes.step(u);
    for (int l = 0; l < W; ++l) {
      one[l].step(u[l]);
      ASSERT_TRUE(same_bits(lanes.predicted_output()[l], one[l].predicted_output()))
          << "k=" << k << " lane " << l;
      ASSERT_TRUE(same_bits(lanes.output()[l], one[l].output())) << "k=" << k << " lane " << l;
    }
  }
  // A lane with another block count is refused.
  smlc::ModalForm<8> small = forms[0];
  small.blocks = 4;
  EXPECT_FALSE(lanes.set_lane(small, 3));
}

TEST(ModalStepper, StateRoundTripsThroughTheChangeOfCoordinates) {
  const smlc::StateSpace sys = smlc::vcm_discrete(100e3);
  smlc::sim::LtiPlant<16> dense, modal;
  ASSERT_TRUE(smlc::sim::init_lti_plant(dense, sys, false));
  ASSERT_TRUE(smlc::sim::init_lti_plant(modal, sys));
  std::vector<double> x(9);
  for (int i = 0; i < 9; ++i) x[i] = 0.1 * (i + 1) * (i % 2 ? -1 : 1);
  dense.set_state(x);
  modal.set_state(x);
  std::vector<double> back(9);
  modal.get_state(back);
  // V^-1 then V costs up to cond(V) eps of the largest entry (cond of the whole V, balancing
  // included: the states' scales differ by orders of magnitude); a factor 10 for the sums.
  smlc::ModalForm<8> f;
  ASSERT_TRUE(smlc::modal_form(sys, f).ok);
  smlc::Matrix v(9, 9);
  for (int i = 0; i < 9; ++i) {
    for (int j = 0; j < 9; ++j) v(i, j) = f.v[i][j];
  }
  const Eigen::JacobiSVD<smlc::Matrix> svd(v);
  const double cond = svd.singularValues()(0) / svd.singularValues()(8);
  const double xmax = 0.9;
  for (int i = 0; i < 9; ++i) {
    EXPECT_NEAR(back[i], x[i], 10 * cond * 0x1p-52 * xmax) << i << " (cond " << cond << ")";
  }
  // The output after a set state is C x in both, and a step later they still agree.
  EXPECT_NEAR(modal.output(), dense.output(), 1e-10 * std::abs(dense.output()));
  dense.step(1e-3, 0.0);
  modal.step(1e-3, 0.0);
  EXPECT_NEAR(modal.output(), dense.output(), 1e-10 * std::abs(dense.output()));
}

}  // namespace
