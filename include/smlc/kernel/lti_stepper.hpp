#pragma once
/// A discrete LTI system x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k] for use inside loops:
/// fixed maximum size, no heap, fixed-order scalar arithmetic (so a run gives the same bits for a
/// given build; DESIGN.md section 2). Real-time: step() and output() are noexcept,
/// allocation-free, O(n^2).
///
/// Summation order (the definition, for every Scalar and every caller: the simulator, the
/// batched engine and the benchmarks use this one stepper, so they stay bit-identical):
///   - a row product r = sum_j M[i][j] x[j] over j in [0, n) is a pairwise tree: the range
///     [lo, hi) of length L > 1 is split at lo + P, P the largest power of two below L, and
///     r(lo, hi) = r(lo, lo + P) + r(lo + P, hi); a range of one is the product itself, an empty
///     range is 0. For n = 9: (((p0+p1)+(p2+p3))+((p4+p5)+(p6+p7)))+p8.
///   - the input terms are then added in order: ((r + b0 u0) + b1 u1) ...; the same for D u.
/// The tree shortens the dependency chain of y = C x from n additions to ceil(log2 n) and lets
/// the A x part of the update run while the controller computes u.
///
/// Output prediction (predicted_output()): step() also forms the next sample's output 0 as
///   q[k+1] = (C A) x[k] + (C B) u[k]
/// (the strictly proper part, C x[k+1] in exact arithmetic), as one more row of the update with
/// the same order: the tree over the row (C A)_j x_j, then the input terms (C B)_j u_j in order.
/// The rows C A and C B are formed once at init() in Scalar arithmetic, each entry the tree sum
/// over i of C(0, i) A(i, j) (resp. B(i, j)). Only the term (C B) u of q[k+1] waits for u[k], so
/// a closed loop reading q from the prediction has one multiply and one add between u[k] and
/// q[k+1] instead of the input terms and the whole C x tree. The prediction differs from C x
/// in the last bits (another rounding of the same sum); it is the output a harness reads
/// (sim::LtiPlant, the batched engine) once the stepper has stepped; after init(), reset() or
/// a write access to state() the stepper reads C x itself until the next step(). State counts 1..16
/// are dispatched (a switch on n, taken at every call but always the same way) to code unrolled for
/// that n; larger MaxStates fall back to the same tree order with a run-time length.
#include <array>
#include <cstddef>

namespace smlc {

namespace detail {

/// Largest power of two strictly below len (len >= 2).
constexpr int lti_tree_split(int len) noexcept {
  int p = 1;
  while (p * 2 < len) p *= 2;
  return p;
}

/// Pairwise-tree sum of term(j) over j in [Lo, Hi) (the order in the header comment).
template <int Lo, int Hi, typename Term>
[[gnu::always_inline]] inline auto lti_tree_sum(const Term& term) noexcept {
  if constexpr (Hi - Lo <= 1) {
    static_assert(Hi - Lo == 1, "an empty range has no terms");
    return term(Lo);
  } else {
    constexpr int kMid = Lo + lti_tree_split(Hi - Lo);
    return lti_tree_sum<Lo, kMid>(term) + lti_tree_sum<kMid, Hi>(term);
  }
}

/// The same tree with a run-time range [lo, hi), hi > lo.
template <typename Term>
inline auto lti_tree_sum(const Term& term, int lo, int hi) noexcept {
  if (hi - lo == 1) return term(lo);
  const int mid = lo + lti_tree_split(hi - lo);
  return lti_tree_sum(term, lo, mid) + lti_tree_sum(term, mid, hi);
}

}  // namespace detail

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
    at_ = {};
    bt_ = {};
    c_ = {};
    d_ = {};
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) at_[j][i] = Scalar(a(i, j));
      for (int j = 0; j < m; ++j) bt_[j][i] = Scalar(b(i, j));
    }
    for (int i = 0; i < p; ++i) {
      for (int j = 0; j < n; ++j) c_[i][j] = Scalar(c(i, j));
      for (int j = 0; j < m; ++j) d_[i][j] = Scalar(d(i, j));
    }
    // Row n of the update: the prediction row C A and its input terms C B (output 0).
    if (n > 0) {
      for (int j = 0; j < n; ++j) {
        at_[j][n] = detail::lti_tree_sum([&](int i) { return c_[0][i] * at_[j][i]; }, 0, n);
      }
      for (int j = 0; j < m; ++j) {
        bt_[j][n] = detail::lti_tree_sum([&](int i) { return c_[0][i] * bt_[j][i]; }, 0, n);
      }
    }
    reset();
    return true;
  }

  void reset() noexcept {
    x_.fill(Scalar(0));
    predicted_ = false;
  }

  /// y = C x + D u for output i (C x in the tree order of the header, then D u in order).
  [[nodiscard]] Scalar output(int i, const Scalar* u) const noexcept {
    Scalar y = output_state_only(i);
    for (int j = 0; j < m_; ++j) y = y + d_[i][j] * u[j];
    return y;
  }
  /// y = C x (the strictly proper part: what a sensor reads before the input of this sample).
  [[nodiscard]] Scalar output_state_only(int i = 0) const noexcept {
    return dispatch([&]<int N>() { return row_dot<N>(c_[i]); });
  }

  /// Output 0's strictly proper part as the harness reads it: the prediction (C A) x + (C B) u
  /// made by the last step() (header comment), or C x (output_state_only(0)) when the state was
  /// set since (init, reset, write access to state()). Real-time: yes.
  [[nodiscard]] Scalar predicted_output() const noexcept {
    return predicted_ ? y_next_ : output_state_only(0);
  }

  /// x <- A x + B u (and the prediction of output 0 for the new x, see predicted_output()).
  void step(const Scalar* u) noexcept {
    dispatch([&]<int N>() {
      step_n<N>(u);
      return 0;
    });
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
  /// Write access to x: the next predicted_output() reads C x of the state written here.
  [[nodiscard]] std::array<Scalar, MaxStates>& state() noexcept {
    predicted_ = false;
    return x_;
  }
  [[nodiscard]] const std::array<Scalar, MaxStates>& state() const noexcept { return x_; }

 private:
  static constexpr int kUnrolled = MaxStates < 16 ? MaxStates : 16;  // sizes with their own code
  static constexpr int kRuntime = -1;                                // N for the run-time tree

  // Calls f.template operator()<N>() with N = n_ for 0 <= n_ <= kUnrolled, else N = kRuntime.
  // When every size is unrolled (MaxStates <= 16) the last size takes the rest (init() keeps
  // n_ <= MaxStates), so no run-time path is compiled (GCC cannot see that bound there).
  template <int N = 0, typename F>
  [[gnu::always_inline]] auto dispatch(F&& f) const noexcept {
    if constexpr (N == kUnrolled && kUnrolled == MaxStates) {
      return f.template operator()<N>();
    } else if constexpr (N > kUnrolled) {
      return f.template operator()<kRuntime>();
    } else {
      if (n_ == N) return f.template operator()<N>();
      return dispatch<N + 1>(static_cast<F&&>(f));
    }
  }

  // Row i of C times x in the tree order.
  template <int N>
  [[nodiscard, gnu::always_inline]] Scalar row_dot(
      const std::array<Scalar, MaxStates>& row) const noexcept {
    const auto term = [&](int j) { return row[j] * x_[j]; };
    if constexpr (N == 0) {
      return Scalar(0);
    } else if constexpr (N == kRuntime) {
      return n_ > 0 ? detail::lti_tree_sum(term, 0, n_) : Scalar(0);
    } else {
      return detail::lti_tree_sum<0, N>(term);
    }
  }

  static constexpr int kRows = MaxStates + 1;  // the n state rows and the prediction row
  using Column = std::array<Scalar, kRows>;

  // A x for all rows at once (rows 0..N-1, and row N: the prediction row C A), column by
  // column: element i of the result is row i's tree sum (the same operations per element as
  // row_dot; the elementwise form vectorises across rows). The partial sums are arrays of
  // exactly N + 1 values (small enough for the compiler to keep in registers also for lanes).
  template <int N, int Lo, int Hi>
  [[nodiscard]] std::array<Scalar, N + 1> a_times_x() const noexcept {
    std::array<Scalar, N + 1> r;
    if constexpr (Hi - Lo == 1) {
      for (int i = 0; i <= N; ++i) r[i] = at_[Lo][i] * x_[Lo];
    } else {
      constexpr int kMid = Lo + detail::lti_tree_split(Hi - Lo);
      r = a_times_x<N, Lo, kMid>();
      const std::array<Scalar, N + 1> t = a_times_x<N, kMid, Hi>();
      for (int i = 0; i <= N; ++i) r[i] = r[i] + t[i];
    }
    return r;
  }

  template <int N>
  [[gnu::always_inline]] void step_n(const Scalar* u) noexcept {
    if constexpr (N == 0) {
      return;
    } else if constexpr (N == kRuntime) {
      Column nx{};  // zeroed: GCC cannot see that n_ > kUnrolled here (-Wmaybe-uninitialized)
      for (int i = 0; i <= n_; ++i) {
        nx[i] = detail::lti_tree_sum([&](int j) { return at_[j][i] * x_[j]; }, 0, n_);
      }
      for (int j = 0; j < m_; ++j) {
        for (int i = 0; i <= n_; ++i) nx[i] = nx[i] + bt_[j][i] * u[j];
      }
      for (int i = 0; i < n_; ++i) x_[i] = nx[i];
      y_next_ = nx[n_];
    } else {
      std::array<Scalar, N + 1> nx = a_times_x<N, 0, N>();
      for (int j = 0; j < m_; ++j) {
        for (int i = 0; i <= N; ++i) nx[i] = nx[i] + bt_[j][i] * u[j];
      }
      for (int i = 0; i < N; ++i) x_[i] = nx[i];
      y_next_ = nx[N];
    }
    predicted_ = true;
  }

  int n_ = 0, m_ = 1, p_ = 1;
  // A transposed, at_[j][i] = A(i, j) for i < n; at_[j][n] = (C A)(0, j), the prediction row.
  std::array<Column, MaxStates> at_{};
  // B transposed, bt_[j][i] = B(i, j) for i < n; bt_[j][n] = (C B)(0, j).
  std::array<Column, MaxInputs> bt_{};
  std::array<std::array<Scalar, MaxStates>, MaxOutputs> c_{};
  std::array<std::array<Scalar, MaxInputs>, MaxOutputs> d_{};
  std::array<Scalar, MaxStates> x_{};
  Scalar y_next_{};         // the prediction of output 0 for x_ (valid when predicted_)
  bool predicted_ = false;  // false: x_ was set from outside since the last step()
};

}  // namespace smlc
