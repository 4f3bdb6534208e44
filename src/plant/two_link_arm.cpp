#include "smlc/plant/two_link_arm.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "smlc/control/problem.hpp"

namespace smlc {

TwoLinkArm::TwoLinkArm(const TwoLinkArmParameters& p) : p_(p) {
  a_ = p.i1_kg_m2 + p.i2_kg_m2 + p.m1_kg * p.lc1_m * p.lc1_m +
       p.m2_kg * (p.l1_m * p.l1_m + p.lc2_m * p.lc2_m);
  b_ = p.m2_kg * p.l1_m * p.lc2_m;
  d_ = p.i2_kg_m2 + p.m2_kg * p.lc2_m * p.lc2_m;
}

TwoLinkArm::Mat2 TwoLinkArm::inertia(const Vec2& q) const {
  const double c2 = std::cos(q(1));
  Mat2 m;
  m << a_ + 2 * b_ * c2, d_ + b_ * c2, d_ + b_ * c2, d_;
  return m;
}

TwoLinkArm::Mat2 TwoLinkArm::inertia_partial(const Vec2& q, int k) const {
  if (k == 0) return Mat2::Zero();  // M depends on q2 only
  const double s2 = std::sin(q(1));
  Mat2 m;
  m << -2 * b_ * s2, -b_ * s2, -b_ * s2, 0.0;
  return m;
}

TwoLinkArm::Mat2 TwoLinkArm::coriolis(const Vec2& q, const Vec2& qdot) const {
  const Mat2 dm[2] = {inertia_partial(q, 0), inertia_partial(q, 1)};
  Mat2 c;
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      double sum = 0.0;
      for (int k = 0; k < 2; ++k) {
        sum += dm[k](i, j) * qdot(k) + (dm[j](i, k) - dm[i](j, k)) * qdot(k);
      }
      c(i, j) = 0.5 * sum;
    }
  }
  return c;
}

TwoLinkArm::Vec2 TwoLinkArm::gravity(const Vec2& q) const {
  const double c1 = std::cos(q(0)), c12 = std::cos(q(0) + q(1));
  const double g = p_.g_m_s2;
  return {(p_.m1_kg * p_.lc1_m + p_.m2_kg * p_.l1_m) * g * c1 + p_.m2_kg * p_.lc2_m * g * c12,
          p_.m2_kg * p_.lc2_m * g * c12};
}

TwoLinkArm::Vec2 TwoLinkArm::acceleration(const Vec2& q, const Vec2& qdot, const Vec2& u) const {
  const Mat2 m = inertia(q);
  const Vec2 rhs = u - coriolis(q, qdot) * qdot - gravity(q);
  const double det = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);  // > 0: M is positive definite
  return {(m(1, 1) * rhs(0) - m(0, 1) * rhs(1)) / det, (m(0, 0) * rhs(1) - m(1, 0) * rhs(0)) / det};
}

TwoLinkArm::Vec2 TwoLinkArm::torque(const Vec2& q, const Vec2& qdot, const Vec2& qddot) const {
  return inertia(q) * qddot + coriolis(q, qdot) * qdot + gravity(q);
}

TwoLinkArm::State TwoLinkArm::derivative(const State& x, const Vec2& u) const {
  const Vec2 q = x.head<2>(), qd = x.tail<2>();
  const Vec2 qdd = acceleration(q, qd, u);
  State dx;
  dx << qd, qdd;
  return dx;
}

void TwoLinkArm::step(State& x, const Vec2& u, double dt_s, int substeps) const {
  if (!(dt_s > 0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("TwoLinkArm::step: dt_s = " + format_value(dt_s) +
                                ": must be a finite number > 0 s");
  }
  if (substeps < 1) {
    throw std::invalid_argument("TwoLinkArm::step: substeps = " + std::to_string(substeps) +
                                ": must be >= 1");
  }
  const double h = dt_s / substeps;
  for (int s = 0; s < substeps; ++s) {
    const State k1 = derivative(x, u);
    const State k2 = derivative(x + 0.5 * h * k1, u);
    const State k3 = derivative(x + 0.5 * h * k2, u);
    const State k4 = derivative(x + h * k3, u);
    x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
}

}  // namespace smlc
