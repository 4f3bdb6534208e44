#include "smlc/lti/modal.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace smlc {
namespace {

// Largest entry allowed in a decoupling solution X: above it the group takes the next block in
// (MATLAB's bdschur uses a bound of this kind on the transform's condition).
constexpr double kMaxCoupling = 1e4;
// The impulse-response check of modal_form().
constexpr int kCheckSamples = 1000;
constexpr double kCheckTolerance = 1e-10;

// Solves t11 X - X t22 = -t12 (Kronecker form: vec(t11 X) = (I (x) t11) vec X and
// vec(X t22) = (t22^T (x) I) vec X). False when the system is singular.
bool solve_sylvester(const Matrix& t11, const Matrix& t22, const Matrix& t12, Matrix& x) {
  const Eigen::Index g = t11.rows();
  const Eigen::Index m = t22.rows();
  Matrix k = Matrix::Zero(g * m, g * m);
  for (Eigen::Index j = 0; j < m; ++j) {
    k.block(j * g, j * g, g, g) += t11;
    for (Eigen::Index l = 0; l < m; ++l) {
      k.block(j * g, l * g, g, g) -= t22(l, j) * Matrix::Identity(g, g);
    }
  }
  const Vector rhs = -Eigen::Map<const Vector>(Matrix(t12).data(), g * m);
  const Eigen::FullPivLU<Matrix> lu(k);
  if (!lu.isInvertible()) return false;
  const Vector sol = lu.solve(rhs);
  if (!sol.allFinite()) return false;
  x = Eigen::Map<const Matrix>(sol.data(), g, m);
  return true;
}

// Balances a in place (Parlett and Reinsch, as LAPACK's dgebal without permutations): a <-
// D^-1 a D with D diagonal, powers of two (exact), so that each state's row and column have
// comparable norms. The plants of this field are badly scaled (a gain of 1e8 between um and A);
// without this the decoupling transform would carry entries of 1e6 and more. Returns D.
Vector balance(Matrix& a) {
  const Eigen::Index n = a.rows();
  Vector d = Vector::Ones(n);
  for (bool done = false; !done;) {
    done = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = a.col(i).cwiseAbs().sum() - std::abs(a(i, i));
      const double r = a.row(i).cwiseAbs().sum() - std::abs(a(i, i));
      if (c == 0.0 || r == 0.0) continue;
      const double s = c + r;
      double f = 1.0;
      while (c < r / 2) {
        f *= 2;
        c *= 4;
      }
      while (c > r * 2) {
        f /= 2;
        c /= 4;
      }
      if ((c + r) / f < 0.95 * s) {
        done = false;
        d(i) *= f;
        a.row(i) /= f;
        a.col(i) *= f;
      }
    }
  }
  return d;
}

}  // namespace

template <int MaxBlocks>
ModalReport modal_form(const Matrix& a, const Matrix& b, const Matrix& c,
                       ModalForm<MaxBlocks>& out) {
  ModalReport rep;
  const Eigen::Index n = a.rows();
  if (n < 1 || n > 2 * MaxBlocks) {
    rep.reason = "the plant has " + std::to_string(n) + " states (the modal stepper takes 1.." +
                 std::to_string(2 * MaxBlocks) + ")";
    return rep;
  }
  if (a.cols() != n || b.rows() != n || b.cols() != 1 || c.rows() != 1 || c.cols() != n) {
    rep.reason = "not a SISO realisation";
    return rep;
  }
  if (!a.allFinite() || !b.allFinite() || !c.allFinite()) {
    rep.reason = "non-finite entries";
    return rep;
  }
  Matrix ab = a;
  const Vector scale = balance(ab);  // ab = D^-1 a D
  const Eigen::RealSchur<Matrix> schur(ab);
  if (schur.info() != Eigen::Success) {
    rep.reason = "the real Schur form did not converge";
    return rep;
  }
  Matrix t = schur.matrixT();
  // x = D U w: the working coordinates w of the Schur form.
  Matrix v = scale.asDiagonal() * schur.matrixU();
  Vector bw = schur.matrixU().transpose() * scale.cwiseInverse().asDiagonal() * b;
  Matrix cw = c * v;
  // End of the Schur diagonal block that starts at i (a 2 x 2 block: a complex pair).
  auto block_end = [&](Eigen::Index i) { return i + 1 < n && t(i + 1, i) != 0.0 ? i + 2 : i + 1; };
  std::vector<std::pair<Eigen::Index, Eigen::Index>> groups;  // (first, size)
  Eigen::Index g0 = 0;
  Eigen::Index gend = block_end(0);
  while (g0 < n) {
    if (gend == n) {
      groups.emplace_back(g0, n - g0);
      break;
    }
    const Eigen::Index g = gend - g0;
    const Eigen::Index m = n - gend;
    Matrix x;
    if (solve_sylvester(t.block(g0, g0, g, g), t.block(gend, gend, m, m), t.block(g0, gend, g, m),
                        x) &&
        x.cwiseAbs().maxCoeff() <= kMaxCoupling) {
      // S = [[I, X], [0, I]] on [g0, n): T <- S^-1 T S decouples the group; V <- V S,
      // B <- S^-1 B, C <- C S.
      t.block(g0, gend, g, m).setZero();
      v.middleCols(gend, m) += v.middleCols(g0, g) * x;
      bw.segment(g0, g) -= x * bw.segment(gend, m);
      cw.middleCols(gend, m) += cw.middleCols(g0, g) * x;
      groups.emplace_back(g0, g);
      g0 = gend;
      gend = block_end(g0);
    } else {
      gend = block_end(gend);
    }
  }
  std::vector<Eigen::Index> singles;
  std::vector<std::array<Eigen::Index, 2>> slots;  // working index per modal state (-1: padding)
  for (const auto& [first, size] : groups) {
    if (size > 2) {
      rep.reason = "poles too close to decouple into blocks of two (a group of " +
                   std::to_string(size) + " states)";
      return rep;
    }
    if (size == 2) {
      slots.push_back({first, first + 1});
    } else {
      singles.push_back(first);
    }
  }
  for (std::size_t i = 0; i < singles.size(); i += 2) {
    slots.push_back({singles[i], i + 1 < singles.size() ? singles[i + 1] : -1});
  }
  const Eigen::FullPivLU<Matrix> vlu(v);
  if (!vlu.isInvertible()) {
    rep.reason = "the change of coordinates is singular";
    return rep;
  }
  const Matrix v_inv = vlu.inverse();
  // The condition of the rounding part U S (D is exact powers of two).
  const Eigen::JacobiSVD<Matrix> svd(scale.cwiseInverse().asDiagonal() * v);
  const Vector sv = svd.singularValues();
  rep.transform_cond = sv(0) / sv(sv.size() - 1);

  out = ModalForm<MaxBlocks>{};
  out.states = static_cast<int>(n);
  out.blocks = static_cast<int>(slots.size());
  for (int blk = 0; blk < out.blocks; ++blk) {
    const auto [i, j] = slots[static_cast<std::size_t>(blk)];
    const bool pair = j >= 0;
    // One group of two (a complex pair's Schur block, or two close real poles with their
    // coupling): the whole block; two single poles side by side: the diagonal only.
    const bool joint = pair && j == i + 1;
    out.a00[blk] = t(i, i);
    out.a01[blk] = joint ? t(i, j) : 0.0;
    out.a10[blk] = joint ? t(j, i) : 0.0;
    out.a11[blk] = pair ? t(j, j) : 0.0;
    out.b0[blk] = bw(i);
    out.b1[blk] = pair ? bw(j) : 0.0;
    out.c0[blk] = cw(0, i);
    out.c1[blk] = pair ? cw(0, j) : 0.0;
    out.p0[blk] = out.c0[blk] * out.a00[blk] + out.c1[blk] * out.a10[blk];
    out.p1[blk] = out.c0[blk] * out.a01[blk] + out.c1[blk] * out.a11[blk];
    for (Eigen::Index r = 0; r < n; ++r) {
      out.v[r][2 * blk] = v(r, i);
      out.v_inv[2 * blk][r] = v_inv(i, r);
      if (pair) {
        out.v[r][2 * blk + 1] = v(r, j);
        out.v_inv[2 * blk + 1][r] = v_inv(j, r);
      }
    }
  }
  out.cb = (c * b)(0, 0);

  // The check: impulse responses of both realisations (plain loops on fixed arrays: it runs
  // for every loop a simulation sets up).
  constexpr int kMax = 2 * MaxBlocks;
  const int ns = static_cast<int>(n);
  std::array<double, kMax * kMax> ad{};
  std::array<double, kMax> x{}, xn{}, cd{};
  std::array<double, MaxBlocks> z0{}, z1{};
  for (int i = 0; i < ns; ++i) {
    for (int j = 0; j < ns; ++j) ad[j * kMax + i] = a(i, j);
    x[i] = b(i, 0);
    cd[i] = c(0, i);
  }
  for (int blk = 0; blk < out.blocks; ++blk) {
    z0[blk] = out.b0[blk];
    z1[blk] = out.b1[blk];
  }
  double peak = 0.0;
  double worst = 0.0;
  for (int k = 0; k < kCheckSamples; ++k) {
    double hd = 0.0, hm = 0.0;
    for (int i = 0; i < ns; ++i) hd += cd[i] * x[i];
    for (int blk = 0; blk < out.blocks; ++blk) hm += out.c0[blk] * z0[blk] + out.c1[blk] * z1[blk];
    if (!std::isfinite(hd) || !std::isfinite(hm)) break;  // an unstable plant: up to here
    peak = std::max(peak, std::abs(hd));
    worst = std::max(worst, std::abs(hd - hm));
    xn.fill(0.0);
    for (int j = 0; j < ns; ++j) {
      for (int i = 0; i < ns; ++i) xn[i] += ad[j * kMax + i] * x[j];  // ad holds A^T
    }
    x = xn;
    for (int blk = 0; blk < out.blocks; ++blk) {
      const double n0 = out.a00[blk] * z0[blk] + out.a01[blk] * z1[blk];
      z1[blk] = out.a10[blk] * z0[blk] + out.a11[blk] * z1[blk];
      z0[blk] = n0;
    }
  }
  rep.impulse_error = peak > 0 ? worst / peak : worst;
  if (!(rep.impulse_error <= kCheckTolerance)) {
    rep.reason = "the modal realisation's impulse response is off by " +
                 std::to_string(rep.impulse_error) + " of its peak";
    return rep;
  }
  rep.ok = true;
  return rep;
}

template ModalReport modal_form<8>(const Matrix&, const Matrix&, const Matrix&, ModalForm<8>&);

std::string realisation_key(const StateSpace& sys) {
  std::string key;
  for (const Matrix* m : {&sys.A(), &sys.B(), &sys.C(), &sys.D()}) {
    const Eigen::Index dims[2] = {m->rows(), m->cols()};
    key.append(reinterpret_cast<const char*>(dims), sizeof dims);
    key.append(reinterpret_cast<const char*>(m->data()),
               static_cast<std::size_t>(m->size()) * sizeof(double));
  }
  const double dt = sys.dt();
  key.append(reinterpret_cast<const char*>(&dt), sizeof dt);
  return key;
}

}  // namespace smlc
