#pragma once
/// A discrete LTI system x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k] for use inside loops:
/// fixed maximum size, no heap, fixed-order scalar arithmetic (so a run gives the same bits for a
/// given build; DESIGN.md section 2). Real-time: step() and output() are noexcept,
/// allocation-free, O(n^2).
#include <array>
#include <cstddef>

namespace smlc {

template <typename Scalar = double, int MaxStates = 16, int MaxInputs = 2, int MaxOutputs = 2>
class DiscreteLtiStepper {
 public:
  /// Copies the matrices (row-major accessors given as callables or Eigen matrices).
  /// Returns false when a size exceeds the fixed maximum or the shapes do not match
  /// (A n x n, B n x m, C p x n, D p x m); the stepper is then unchanged. Real-time: no.
  template <typename MatA, typename MatB, typename MatC, typename MatD>
  bool init(const MatA& a, const MatB& b, const MatC& c, const MatD& d) noexcept {
    const int n = static_cast<int>(a.rows());
    const int m = static_cast<int>(b.cols());
    const int p = static_cast<int>(c.rows());
    if (n > MaxStates || m > MaxInputs || p > MaxOutputs || n < 0 || m < 1 || p < 1) return false;
    // Mismatched shapes would read outside the matrices: refuse them.
    if (a.cols() != n || b.rows() != n || c.cols() != n || d.rows() != p || d.cols() != m) {
      return false;
    }
    n_ = n;
    m_ = m;
    p_ = p;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) a_[i][j] = Scalar(a(i, j));
      for (int j = 0; j < m; ++j) b_[i][j] = Scalar(b(i, j));
    }
    for (int i = 0; i < p; ++i) {
      for (int j = 0; j < n; ++j) c_[i][j] = Scalar(c(i, j));
      for (int j = 0; j < m; ++j) d_[i][j] = Scalar(d(i, j));
    }
    reset();
    return true;
  }

  void reset() noexcept { x_.fill(Scalar(0)); }

  /// y = C x + D u for output i.
  [[nodiscard]] Scalar output(int i, const Scalar* u) const noexcept {
    Scalar y = Scalar(0);
    for (int j = 0; j < n_; ++j) y = y + c_[i][j] * x_[j];
    for (int j = 0; j < m_; ++j) y = y + d_[i][j] * u[j];
    return y;
  }
  /// y = C x (the strictly proper part: what a sensor reads before the input of this sample).
  [[nodiscard]] Scalar output_state_only(int i = 0) const noexcept {
    Scalar y = Scalar(0);
    for (int j = 0; j < n_; ++j) y = y + c_[i][j] * x_[j];
    return y;
  }

  /// x <- A x + B u.
  void step(const Scalar* u) noexcept {
    std::array<Scalar, MaxStates> nx;
    for (int i = 0; i < n_; ++i) {
      Scalar acc = Scalar(0);
      for (int j = 0; j < n_; ++j) acc = acc + a_[i][j] * x_[j];
      for (int j = 0; j < m_; ++j) acc = acc + b_[i][j] * u[j];
      nx[i] = acc;
    }
    for (int i = 0; i < n_; ++i) x_[i] = nx[i];
  }
  /// x <- A x + B u for a single input; further inputs (if any) are taken as zero.
  void step(Scalar u) noexcept {
    std::array<Scalar, MaxInputs> in{};
    in[0] = u;
    step(in.data());
  }

  [[nodiscard]] int states() const noexcept { return n_; }
  [[nodiscard]] int inputs() const noexcept { return m_; }
  [[nodiscard]] int outputs() const noexcept { return p_; }
  [[nodiscard]] std::array<Scalar, MaxStates>& state() noexcept { return x_; }
  [[nodiscard]] const std::array<Scalar, MaxStates>& state() const noexcept { return x_; }

 private:
  int n_ = 0, m_ = 1, p_ = 1;
  std::array<std::array<Scalar, MaxStates>, MaxStates> a_{};
  std::array<std::array<Scalar, MaxInputs>, MaxStates> b_{};
  std::array<std::array<Scalar, MaxStates>, MaxOutputs> c_{};
  std::array<std::array<Scalar, MaxInputs>, MaxOutputs> d_{};
  std::array<Scalar, MaxStates> x_{};
};

}  // namespace smlc
