#pragma once
/// A two-link planar arm in a vertical plane: the n = 2 mechanical system of Eq. (1),
///   M(q) q'' + C(q, q') q' + G(q) = u,
/// with M(q) symmetric positive definite, C(q, q') from M by the Christoffel formula of
/// Condition 2 (so that M' - 2C is skew-symmetric, Eq. 3) and G(q) gravity. Joint angles q in rad
/// (q1 from the horizontal, q2 relative to link 1), torques u in N m, lengths in m, masses in kg.
/// Integrated with fixed-step RK4 between controller samples, the torque held (ZOH).
/// Real-time: the dynamics functions are allocation-free (fixed-size Eigen); no claim is made.
#include <Eigen/Core>

namespace smlc {

struct TwoLinkArmParameters {
  double m1_kg = 1.0;       ///< mass of link 1
  double m2_kg = 0.8;       ///< mass of link 2
  double l1_m = 0.5;        ///< length of link 1
  double lc1_m = 0.25;      ///< joint 1 to the centre of mass of link 1
  double lc2_m = 0.2;       ///< joint 2 to the centre of mass of link 2
  double i1_kg_m2 = 0.02;   ///< inertia of link 1 about its centre of mass
  double i2_kg_m2 = 0.012;  ///< inertia of link 2 about its centre of mass
  double g_m_s2 = 9.81;     ///< gravity (0 for a horizontal arm)
};

class TwoLinkArm {
 public:
  using Vec2 = Eigen::Vector2d;
  using Mat2 = Eigen::Matrix2d;
  using State = Eigen::Vector4d;  ///< (q1, q2, q1', q2'), rad and rad/s

  explicit TwoLinkArm(const TwoLinkArmParameters& p = {});

  /// M(q), kg m^2.
  [[nodiscard]] Mat2 inertia(const Vec2& q) const;
  /// dM/dq_k (k = 0, 1), kg m^2/rad.
  [[nodiscard]] Mat2 inertia_partial(const Vec2& q, int k) const;
  /// C(q, q') by Condition 2's formula:
  ///   C_ij = 1/2 [ q'^T dM_ij/dq + sum_k (dM_ik/dq_j - dM_jk/dq_i) q'_k ].
  [[nodiscard]] Mat2 coriolis(const Vec2& q, const Vec2& qdot) const;
  /// G(q), N m.
  [[nodiscard]] Vec2 gravity(const Vec2& q) const;
  /// q'' = M^-1 (u - C q' - G).
  [[nodiscard]] Vec2 acceleration(const Vec2& q, const Vec2& qdot, const Vec2& u) const;
  /// The torque that produces q'' along (q, q'): M q'' + C q' + G (inverse dynamics).
  [[nodiscard]] Vec2 torque(const Vec2& q, const Vec2& qdot, const Vec2& qddot) const;

  /// Advances `x` by `dt_s` with the torque held, in `substeps` RK4 steps.
  /// Throws std::invalid_argument for dt_s <= 0 or substeps < 1.
  void step(State& x, const Vec2& u, double dt_s, int substeps = 1) const;

  [[nodiscard]] const TwoLinkArmParameters& parameters() const noexcept { return p_; }

 private:
  [[nodiscard]] State derivative(const State& x, const Vec2& u) const;
  TwoLinkArmParameters p_;
  double a_, b_, d_;  // M = [[a + 2 b cos q2, d + b cos q2], [d + b cos q2, d]]
};

}  // namespace smlc
