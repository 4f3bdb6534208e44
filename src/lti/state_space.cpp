// StateSpace and TransferFunction: construction, validation, conversion, interconnection.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "detail.hpp"
#include "smlc/lti/lti.hpp"

namespace smlc {
namespace detail {

void require_finite(const std::string& where, const std::string& name, const Matrix& m) {
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      if (!std::isfinite(m(i, j))) {
        fail(where + ": " + name + "(" + std::to_string(i) + "," + std::to_string(j) +
             ") = " + fmt(m(i, j)) + ": entries must be finite");
      }
    }
  }
}

void require_finite(const std::string& where, const std::string& name, const Vector& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v(i))) {
      fail(where + ": " + name + "(" + std::to_string(i) + ") = " + fmt(v(i)) +
           ": coefficients must be finite");
    }
  }
}

void require_dt(const std::string& where, double dt) {
  if (!(std::isfinite(dt) && dt >= 0.0)) {
    fail(where + ": dt = " + fmt(dt) +
         ": must be finite and >= 0 s (0 = continuous, > 0 = sample time in s)");
  }
}

void require_sample_time(const std::string& where, const std::string& name, double t_s) {
  if (!(std::isfinite(t_s) && t_s > 0.0)) {
    fail(where + ": " + name + " = " + fmt(t_s) + ": must be finite and > 0 s");
  }
}

double common_dt(const std::string& where, const StateSpace& a, const StateSpace& b) {
  if (a.dt() == b.dt()) return a.dt();
  if (a.nstates() == 0) return b.dt();
  if (b.nstates() == 0) return a.dt();
  fail(where + ": dt = " + fmt(a.dt()) + " and dt = " + fmt(b.dt()) +
       ": both systems must have the same sample time (0 = continuous)");
}

double common_dt(const std::string& where, const TransferFunction& a, const TransferFunction& b) {
  if (a.dt() == b.dt()) return a.dt();
  if (a.den().size() == 1) return b.dt();
  if (b.den().size() == 1) return a.dt();
  fail(where + ": dt = " + fmt(a.dt()) + " and dt = " + fmt(b.dt()) +
       ": both systems must have the same sample time (0 = continuous)");
}

std::optional<ComplexVector> try_eigenvalues(const Matrix& a) {
  if (!a.allFinite()) return std::nullopt;
  const Eigen::EigenSolver<Matrix> es(a, false);
  if (es.info() != Eigen::Success) return std::nullopt;
  return es.eigenvalues();
}

ComplexVector eigenvalues(const Matrix& a, const std::string& where) {
  std::optional<ComplexVector> ev = try_eigenvalues(a);
  if (!ev) {
    throw std::runtime_error(where + (a.allFinite()
                                          ? ": the eigenvalue iteration did not converge"
                                          : ": the matrix has non-finite entries (overflow)"));
  }
  return std::move(*ev);
}

Vector balance_scaling(const Matrix& m_in) {
  const Eigen::Index n = m_in.rows();
  Matrix m = m_in;
  Vector d = Vector::Ones(n);
  constexpr double kRadix = 2.0;
  constexpr double kRadix2 = 4.0;
  bool converged = false;
  for (int sweep = 0; !converged && sweep < 200; ++sweep) {
    converged = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = 0.0;
      double r = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (j == i) continue;
        c += std::abs(m(j, i));
        r += std::abs(m(i, j));
      }
      if (c == 0.0 || r == 0.0) continue;
      double g = r / kRadix;
      double f = 1.0;
      const double s = c + r;
      while (c < g) {
        f *= kRadix;
        c *= kRadix2;
      }
      g = r * kRadix;
      while (c >= g) {
        f /= kRadix;
        c /= kRadix2;
      }
      if ((c + r) / f < 0.95 * s) {
        converged = false;
        d(i) *= f;
        m.row(i) /= f;
        m.col(i) *= f;
      }
    }
  }
  return d;
}

Vector polymul(const Vector& a, const Vector& b) {
  Vector r = Vector::Zero(a.size() + b.size() - 1);
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    for (Eigen::Index j = 0; j < b.size(); ++j) r(i + j) += a(i) * b(j);
  }
  return r;
}

Vector polyadd(const Vector& a, const Vector& b) {
  const Eigen::Index n = std::max(a.size(), b.size());
  Vector r = Vector::Zero(n);
  r.tail(a.size()) += a;
  r.tail(b.size()) += b;
  return r;
}

Vector poly_from_roots(const ComplexVector& r) {
  Eigen::VectorXcd p = Eigen::VectorXcd::Zero(r.size() + 1);
  p(0) = 1.0;
  for (Eigen::Index k = 0; k < r.size(); ++k) {
    for (Eigen::Index i = k + 1; i >= 1; --i) p(i) -= r(k) * p(i - 1);
  }
  return p.real();
}

std::complex<double> polyval(const Vector& p, std::complex<double> x) {
  std::complex<double> y = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) y = y * x + p(i);
  return y;
}

namespace {

/// States reachable from `from` along edges j -> i where m(i, j) != 0 (forward: i is driven by j)
/// or i -> j (backward: i drives j).
std::vector<char> reach(const Matrix& m, std::vector<char> from, bool forward) {
  const Eigen::Index n = m.rows();
  std::vector<Eigen::Index> stack;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (from[static_cast<size_t>(i)]) stack.push_back(i);
  }
  while (!stack.empty()) {
    const Eigen::Index j = stack.back();
    stack.pop_back();
    for (Eigen::Index i = 0; i < n; ++i) {
      const double e = forward ? m(i, j) : m(j, i);
      if (e != 0.0 && !from[static_cast<size_t>(i)]) {
        from[static_cast<size_t>(i)] = 1;
        stack.push_back(i);
      }
    }
  }
  return from;
}

/// Strongly connected components of the graph i -> j for m(i, j) != 0 (i depends on j) over the
/// states in `keep`, by Tarjan's algorithm without recursion. Components come out dependencies
/// first (Tarjan emits a component after every component it reaches).
std::vector<std::vector<Eigen::Index>> components(const Matrix& m,
                                                  const std::vector<Eigen::Index>& keep) {
  const auto n = static_cast<Eigen::Index>(keep.size());
  constexpr Eigen::Index kUnseen = -1;
  std::vector<Eigen::Index> index(keep.size(), kUnseen), low(keep.size(), 0), next(keep.size(), 0);
  std::vector<char> on_stack(keep.size(), 0);
  std::vector<Eigen::Index> stack, call;
  std::vector<std::vector<Eigen::Index>> out;
  Eigen::Index counter = 0;
  const auto at = [](auto& v, Eigen::Index k) -> auto& { return v[static_cast<size_t>(k)]; };
  for (Eigen::Index root = 0; root < n; ++root) {
    if (at(index, root) != kUnseen) continue;
    call.push_back(root);
    at(index, root) = at(low, root) = counter++;
    stack.push_back(root);
    at(on_stack, root) = 1;
    while (!call.empty()) {
      const Eigen::Index v = call.back();
      Eigen::Index& w = at(next, v);
      if (w < n) {
        const Eigen::Index u = w++;
        if (u == v || m(at(keep, v), at(keep, u)) == 0.0) continue;
        if (at(index, u) == kUnseen) {
          at(index, u) = at(low, u) = counter++;
          stack.push_back(u);
          at(on_stack, u) = 1;
          call.push_back(u);
        } else if (at(on_stack, u)) {
          at(low, v) = std::min(at(low, v), at(index, u));
        }
        continue;
      }
      call.pop_back();
      if (!call.empty()) at(low, call.back()) = std::min(at(low, call.back()), at(low, v));
      if (at(low, v) != at(index, v)) continue;
      std::vector<Eigen::Index> comp;
      Eigen::Index u = kUnseen;
      do {
        u = stack.back();
        stack.pop_back();
        at(on_stack, u) = 0;
        comp.push_back(at(keep, u));
      } while (u != v);
      std::sort(comp.begin(), comp.end());  // a component keeps the system's state order
      out.push_back(std::move(comp));
    }
  }
  return out;
}

}  // namespace

SisoEvaluator::SisoEvaluator(const StateSpace& sys, int input, int output) {
  const Vector dscale = balance_scaling(sys.A());
  const Matrix ab = dscale.cwiseInverse().asDiagonal() * sys.A() * dscale.asDiagonal();
  const Vector bb = dscale.cwiseInverse().asDiagonal() * sys.B().col(input);
  const Vector cb = (sys.C().row(output) * dscale.asDiagonal()).transpose();
  d = sys.D()(output, input);
  const Eigen::Index n = ab.rows();
  std::vector<char> driven(static_cast<size_t>(n)), seen(static_cast<size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    driven[static_cast<size_t>(i)] = bb(i) != 0.0;
    seen[static_cast<size_t>(i)] = cb(i) != 0.0;
  }
  driven = reach(ab, driven, true);
  seen = reach(ab, seen, false);
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (driven[static_cast<size_t>(i)] && seen[static_cast<size_t>(i)]) keep.push_back(i);
  }
  std::vector<Eigen::Index> order;
  for (const auto& comp : components(ab, keep)) {
    block_start.push_back(static_cast<Eigen::Index>(order.size()));
    order.insert(order.end(), comp.begin(), comp.end());
  }
  const auto m = static_cast<Eigen::Index>(order.size());
  block_start.push_back(m);
  a.resize(m, m);
  b.resize(m);
  c.resize(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const Eigen::Index oi = order[static_cast<size_t>(i)];
    for (Eigen::Index j = 0; j < m; ++j) a(i, j) = ab(oi, order[static_cast<size_t>(j)]);
    b(i) = bb(oi);
    c(i) = cb(oi);
  }
  for (size_t k = 0; k + 1 < block_start.size(); ++k) {
    lower_start.push_back(lower.size());
    for (Eigen::Index i = block_start[k]; i < block_start[k + 1]; ++i) {
      for (Eigen::Index j = 0; j < block_start[k]; ++j) {
        if (a(i, j) != 0.0) lower.push_back({i, j, a(i, j)});
      }
    }
  }
  lower_start.push_back(lower.size());
}

std::complex<double> SisoEvaluator::eval(std::complex<double> x) const {
  const Eigen::Index n = a.rows();
  if (n == 0) return d;
  // Block forward substitution on (x I - A) z = b, A block lower-triangular: block k solves
  // (x I - A_kk) z_k = b_k + A_k,<k z_<k (the nonzero couplings only), by LU with partial pivoting
  // on the balanced realisation. (A Hessenberg reduction of the whole would be O(n^2) per point
  // too, but its orthogonal mixing of the rigid-body Jordan block with the 1e5-scale Pade states
  // costs five digits at 1 Hz on the VCM; the permutation here mixes nothing.)
  Eigen::VectorXcd z = b;
  for (size_t k = 0; k + 1 < block_start.size(); ++k) {
    const Eigen::Index s = block_start[k];
    const Eigen::Index len = block_start[k + 1] - s;
    for (size_t q = lower_start[k]; q < lower_start[k + 1]; ++q) {
      z(lower[q].row) += lower[q].value * z(lower[q].col);
    }
    if (len == 1) {
      z(s) /= x - a(s, s);
      continue;
    }
    Eigen::MatrixXcd m = -a.block(s, s, len, len).cast<std::complex<double>>();
    m.diagonal().array() += x;
    const Eigen::VectorXcd rhs = z.segment(s, len);
    z.segment(s, len) = m.partialPivLu().solve(rhs);
  }
  return (c.array() * z.array()).sum() + d;
}

std::complex<double> eval_point(double freq_hz, double dt) {
  const double omega = 2.0 * M_PI * freq_hz;
  if (dt > 0) return std::polar(1.0, omega * dt);
  return {0.0, omega};
}

}  // namespace detail

using detail::dims;
using detail::fail;
using detail::fmt;

StateSpace::StateSpace(Matrix a, Matrix b, Matrix c, Matrix d, double dt)
    : a_(std::move(a)), b_(std::move(b)), c_(std::move(c)), d_(std::move(d)), dt_(dt) {
  const std::string w = "StateSpace";
  if (a_.rows() != a_.cols()) fail(w + ": A is " + dims(a_) + ": A must be square (n x n)");
  const Eigen::Index n = a_.rows();
  if (b_.rows() != n) {
    fail(w + ": B is " + dims(b_) + " with A " + dims(a_) +
         ": B must have n = " + std::to_string(n) + " rows");
  }
  if (c_.cols() != n) {
    fail(w + ": C is " + dims(c_) + " with A " + dims(a_) +
         ": C must have n = " + std::to_string(n) + " columns");
  }
  if (d_.rows() != c_.rows() || d_.cols() != b_.cols()) {
    fail(w + ": D is " + dims(d_) + " with B " + dims(b_) + " and C " + dims(c_) +
         ": D must be (rows of C) x (columns of B) = " + std::to_string(c_.rows()) + "x" +
         std::to_string(b_.cols()));
  }
  if (b_.cols() < 1 || c_.rows() < 1) {
    fail(w + ": D is " + dims(d_) + ": a system needs at least one input and one output");
  }
  detail::require_finite(w, "A", a_);
  detail::require_finite(w, "B", b_);
  detail::require_finite(w, "C", c_);
  detail::require_finite(w, "D", d_);
  detail::require_dt(w, dt_);
}

TransferFunction::TransferFunction(Vector num, Vector den, double dt)
    : num_(std::move(num)), den_(std::move(den)), dt_(dt) {
  const std::string w = "TransferFunction";
  if (num_.size() == 0) fail(w + ": num has 0 coefficients: must have at least one");
  if (den_.size() == 0) fail(w + ": den has 0 coefficients: must have at least one");
  detail::require_finite(w, "num", num_);
  detail::require_finite(w, "den", den_);
  if (den_(0) == 0.0) {
    fail(w + ": den(0) = " + fmt(den_(0)) +
         ": the leading (highest-power) denominator coefficient must be nonzero");
  }
  detail::require_dt(w, dt_);
  Eigen::Index first = 0;
  while (first + 1 < num_.size() && num_(first) == 0.0) ++first;
  if (first > 0) num_ = Vector(num_.tail(num_.size() - first));
}

std::complex<double> TransferFunction::operator()(std::complex<double> x) const {
  return detail::polyval(num_, x) / detail::polyval(den_, x);
}

StateSpace ss(const Matrix& a, const Matrix& b, const Matrix& c, const Matrix& d, double dt) {
  return StateSpace(a, b, c, d, dt);
}

StateSpace ss(const TransferFunction& sys) {
  const Eigen::Index n = sys.den().size() - 1;
  const Eigen::Index nn = sys.num().size() - 1;
  if (nn > n) {
    fail("ss: transfer function with numerator degree " + std::to_string(nn) +
         " > denominator degree " + std::to_string(n) +
         ": not proper (a state space needs deg num <= deg den)");
  }
  const double a0 = sys.den()(0);
  const Vector den = sys.den() / a0;
  Vector num = Vector::Zero(n + 1);
  num.tail(nn + 1) = sys.num() / a0;
  Matrix a = Matrix::Zero(n, n);
  Matrix b = Matrix::Zero(n, 1);
  Matrix c = Matrix::Zero(1, n);
  Matrix d = Matrix::Constant(1, 1, num(0));
  if (n > 0) {
    a.row(0) = -den.tail(n).transpose();
    for (Eigen::Index i = 1; i < n; ++i) a(i, i - 1) = 1.0;
    b(0, 0) = 1.0;
    c.row(0) = (num.tail(n) - num(0) * den.tail(n)).transpose();
  }
  return StateSpace(a, b, c, d, sys.dt());
}

TransferFunction tf(const Vector& num, const Vector& den, double dt) {
  return TransferFunction(num, den, dt);
}

namespace {
void require_io(const std::string& where, const StateSpace& sys, int input, int output) {
  if (input < 0 || input >= sys.ninputs()) {
    fail(where + ": input = " + std::to_string(input) + ": must be in 0.." +
         std::to_string(sys.ninputs() - 1));
  }
  if (output < 0 || output >= sys.noutputs()) {
    fail(where + ": output = " + std::to_string(output) + ": must be in 0.." +
         std::to_string(sys.noutputs() - 1));
  }
}
}  // namespace

TransferFunction tf(const StateSpace& sys, int input, int output) {
  require_io("tf", sys, input, output);
  const double d = sys.D()(output, input);
  if (sys.nstates() == 0)
    return TransferFunction(Vector::Constant(1, d), Vector::Ones(1), sys.dt());
  // As scipy.signal.ss2tf: num = poly(A - b c) + (d - 1) poly(A), on the balanced realisation.
  const Vector s = detail::balance_scaling(sys.A());
  const Matrix a = s.cwiseInverse().asDiagonal() * sys.A() * s.asDiagonal();
  const Vector b = s.cwiseInverse().asDiagonal() * sys.B().col(input);
  const Eigen::RowVectorXd c = sys.C().row(output) * s.asDiagonal();
  const Vector den = detail::poly_from_roots(detail::eigenvalues(a, "ss2tf: poles"));
  const Matrix abc = a - b * c;
  const Vector pz = detail::poly_from_roots(detail::eigenvalues(abc, "ss2tf: zeros"));
  Vector num = pz - den + d * den;
  num(0) = d;  // the monic leading terms cancel exactly
  return TransferFunction(num, den, sys.dt());
}

StateSpace gain(double k, double dt) {
  if (!std::isfinite(k)) fail("gain: k = " + fmt(k) + ": must be finite");
  return StateSpace(Matrix::Zero(0, 0), Matrix::Zero(0, 1), Matrix::Zero(1, 0),
                    Matrix::Constant(1, 1, k), dt);
}

StateSpace series(const StateSpace& first, const StateSpace& second) {
  const double dt = detail::common_dt("series", first, second);
  if (first.noutputs() != second.ninputs()) {
    fail("series: first has " + std::to_string(first.noutputs()) + " outputs, second " +
         std::to_string(second.ninputs()) +
         " inputs: the outputs of the first must feed the inputs of the second");
  }
  const int n1 = first.nstates();
  const int n2 = second.nstates();
  Matrix a = Matrix::Zero(n1 + n2, n1 + n2);
  a.topLeftCorner(n1, n1) = first.A();
  a.bottomRightCorner(n2, n2) = second.A();
  a.bottomLeftCorner(n2, n1) = second.B() * first.C();
  Matrix b(n1 + n2, first.ninputs());
  b << first.B(), second.B() * first.D();
  Matrix c(second.noutputs(), n1 + n2);
  c << second.D() * first.C(), second.C();
  const Matrix d = second.D() * first.D();
  return StateSpace(a, b, c, d, dt);
}

StateSpace parallel(const StateSpace& a_sys, const StateSpace& b_sys) {
  const double dt = detail::common_dt("parallel", a_sys, b_sys);
  if (a_sys.ninputs() != b_sys.ninputs() || a_sys.noutputs() != b_sys.noutputs()) {
    fail("parallel: systems are " + std::to_string(a_sys.noutputs()) + "x" +
         std::to_string(a_sys.ninputs()) + " and " + std::to_string(b_sys.noutputs()) + "x" +
         std::to_string(b_sys.ninputs()) + " (outputs x inputs): they must have the same size");
  }
  const int n1 = a_sys.nstates();
  const int n2 = b_sys.nstates();
  Matrix a = Matrix::Zero(n1 + n2, n1 + n2);
  a.topLeftCorner(n1, n1) = a_sys.A();
  a.bottomRightCorner(n2, n2) = b_sys.A();
  Matrix b(n1 + n2, a_sys.ninputs());
  b << a_sys.B(), b_sys.B();
  Matrix c(a_sys.noutputs(), n1 + n2);
  c << a_sys.C(), b_sys.C();
  return StateSpace(a, b, c, a_sys.D() + b_sys.D(), dt);
}

namespace {
void require_sign(const std::string& where, int sign) {
  if (sign != 1 && sign != -1) {
    fail(where + ": sign = " + std::to_string(sign) + ": must be -1 (negative) or +1 (positive)");
  }
}
}  // namespace

StateSpace feedback(const StateSpace& sys, const StateSpace& sys2, int sign) {
  require_sign("feedback", sign);
  const double dt = detail::common_dt("feedback", sys, sys2);
  if (sys2.ninputs() != sys.noutputs() || sys2.noutputs() != sys.ninputs()) {
    fail("feedback: sys is " + std::to_string(sys.noutputs()) + "x" +
         std::to_string(sys.ninputs()) + " and sys2 " + std::to_string(sys2.noutputs()) + "x" +
         std::to_string(sys2.ninputs()) +
         " (outputs x inputs): sys2 must map the outputs of sys back to its inputs");
  }
  const double s = sign;
  const int n1 = sys.nstates();
  const int n2 = sys2.nstates();
  const int m1 = sys.ninputs();
  // e = r + s (C2 x2 + D2 y), y = C1 x1 + D1 e  =>  (I - s D2 D1) e = r + s D2 C1 x1 + s C2 x2.
  const Matrix f = Matrix::Identity(m1, m1) - s * sys2.D() * sys.D();
  Eigen::FullPivLU<Matrix> lu(f);
  if (!lu.isInvertible()) {
    fail("feedback: I - sign*D2*D1 is singular (D1 = " + fmt(sys.D()(0, 0)) +
         ", D2 = " + fmt(sys2.D()(0, 0)) + "): the algebraic loop has no solution");
  }
  const Matrix e = lu.inverse();
  const Matrix ex1 = s * e * sys2.D() * sys.C();  // e = ex1 x1 + ex2 x2 + e r
  const Matrix ex2 = s * e * sys2.C();
  Matrix a = Matrix::Zero(n1 + n2, n1 + n2);
  a.topLeftCorner(n1, n1) = sys.A() + sys.B() * ex1;
  a.topRightCorner(n1, n2) = sys.B() * ex2;
  a.bottomLeftCorner(n2, n1) = sys2.B() * (sys.C() + sys.D() * ex1);
  a.bottomRightCorner(n2, n2) = sys2.A() + sys2.B() * sys.D() * ex2;
  Matrix b(n1 + n2, m1);
  b << sys.B() * e, sys2.B() * sys.D() * e;
  Matrix c(sys.noutputs(), n1 + n2);
  c << sys.C() + sys.D() * ex1, sys.D() * ex2;
  const Matrix d = sys.D() * e;
  return StateSpace(a, b, c, d, dt);
}

StateSpace feedback(const StateSpace& sys, double k, int sign) {
  if (sys.ninputs() != 1 || sys.noutputs() != 1) {
    fail("feedback: sys is " + std::to_string(sys.noutputs()) + "x" +
         std::to_string(sys.ninputs()) + ": a scalar feedback gain needs a SISO system");
  }
  return feedback(sys, gain(k, sys.dt()), sign);
}

TransferFunction series(const TransferFunction& first, const TransferFunction& second) {
  const double dt = detail::common_dt("series", first, second);
  return TransferFunction(detail::polymul(first.num(), second.num()),
                          detail::polymul(first.den(), second.den()), dt);
}

TransferFunction parallel(const TransferFunction& a, const TransferFunction& b) {
  const double dt = detail::common_dt("parallel", a, b);
  return TransferFunction(
      detail::polyadd(detail::polymul(a.num(), b.den()), detail::polymul(b.num(), a.den())),
      detail::polymul(a.den(), b.den()), dt);
}

TransferFunction feedback(const TransferFunction& sys, const TransferFunction& sys2, int sign) {
  require_sign("feedback", sign);
  const double dt = detail::common_dt("feedback", sys, sys2);
  // G / (1 - sign G H) = n1 d2 / (d1 d2 - sign n1 n2)
  const Vector num = detail::polymul(sys.num(), sys2.den());
  const Vector den =
      detail::polyadd(detail::polymul(sys.den(), sys2.den()),
                      -static_cast<double>(sign) * detail::polymul(sys.num(), sys2.num()));
  Eigen::Index first = 0;
  while (first + 1 < den.size() && den(first) == 0.0) ++first;
  if (den(first) == 0.0) fail("feedback: the closed-loop denominator is identically zero");
  return TransferFunction(num, Vector(den.tail(den.size() - first)), dt);
}

}  // namespace smlc
