#pragma once
// Private helpers of the LTI toolkit (not installed): message formatting and shared numerics.
#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "smlc/lti/lti.hpp"

namespace smlc::detail {

/// A double at full precision (round-trips), as validation messages print values.
inline std::string fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
inline std::string dims(const Matrix& m) {
  return std::to_string(m.rows()) + "x" + std::to_string(m.cols());
}
[[noreturn]] inline void fail(const std::string& msg) { throw std::invalid_argument(msg); }

/// Throws naming `where`, the argument `name`, the entry and its value when an entry is not finite.
void require_finite(const std::string& where, const std::string& name, const Matrix& m);
void require_finite(const std::string& where, const std::string& name, const Vector& v);
/// dt must be finite and >= 0.
void require_dt(const std::string& where, double dt);
/// Sample time must be finite and > 0.
void require_sample_time(const std::string& where, const std::string& name, double t_s);
/// Both systems share dt (static gains without states adopt the other's dt); returns it.
double common_dt(const std::string& where, const StateSpace& a, const StateSpace& b);
double common_dt(const std::string& where, const TransferFunction& a, const TransferFunction& b);

/// Diagonal scaling by powers of two (exact in floating point) that balances row and column
/// norms (Parlett-Reinsch, as LAPACK dgebal without permutation). Returns d with
/// d^-1 M d balanced.
Vector balance_scaling(const Matrix& m);

/// The eigenvalues of a square matrix (Eigen's EigenSolver), or nullopt when the matrix is not
/// finite or the iteration does not converge: Eigen then returns whatever its workspace held,
/// which must never be read as a result.
std::optional<ComplexVector> try_eigenvalues(const Matrix& a);
/// try_eigenvalues, or std::runtime_error naming `where` (and whether the matrix overflowed).
ComplexVector eigenvalues(const Matrix& a, const std::string& where);

/// Polynomials, highest power first.
Vector polymul(const Vector& a, const Vector& b);
Vector polyadd(const Vector& a, const Vector& b);
Vector poly_from_roots(const ComplexVector& r);
std::complex<double> polyval(const Vector& p, std::complex<double> x);

/// G(x) = c (x I - a)^-1 b + d for one input/output pair, on the balanced realisation.
/// Exact structural reductions first: only the states that the input reaches and that reach the
/// output are kept (the others contribute exactly zero), and those are ordered by the strongly
/// connected components of A's sparsity graph, drivers first. A series connection (a loop
/// P C z^-d) is then block lower-triangular and each point costs the dense solves of its
/// diagonal blocks (a delay line: 1x1 each) plus the nonzero couplings below them, instead of
/// one LU of the whole (x I - A). A system that is one component keeps its state order and is
/// solved exactly as a dense LU with partial pivoting.
struct SisoEvaluator {
  Matrix a;  ///< the kept states, permuted into blocks
  ComplexVector b, c;
  std::complex<double> d;
  std::vector<Eigen::Index> block_start;  ///< block k: states block_start[k] .. [k+1]-1
  struct Coupling {
    Eigen::Index row, col;  ///< a(row, col) != 0, col in an earlier block than row
    double value;
  };
  std::vector<Coupling> lower;           ///< the couplings into block k's rows, block by block
  std::vector<std::size_t> lower_start;  ///< block k's: lower[lower_start[k] .. [k+1]-1]
  explicit SisoEvaluator(const StateSpace& sys, int input = 0, int output = 0);
  [[nodiscard]] std::complex<double> eval(std::complex<double> x) const;
};
/// The complex point at which a system is evaluated for frequency f: j 2 pi f or e^{j 2 pi f dt}.
std::complex<double> eval_point(double freq_hz, double dt);

}  // namespace smlc::detail
