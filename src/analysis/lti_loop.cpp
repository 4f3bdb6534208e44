// The lifted linear loop of a feedback chain and the learning plug-in (lti_loop.hpp): the
// harness's sample executed symbolically, each signal a row of coefficients on [X; w~; d].
#include "smlc/analysis/lti_loop.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace smlc::analysis {

StateSpace lifted_loop(const LiftedLoopSpec& spec) {
  const StateSpace& p = spec.plant;
  const int S = spec.substeps;
  if (S < 1) throw std::invalid_argument("lifted_loop: substeps = " + std::to_string(S) + ": >= 1");
  if (!p.is_discrete() || p.ninputs() != 1 || p.noutputs() != 1 ||
      p.D().cwiseAbs().maxCoeff() != 0) {
    throw std::invalid_argument("lifted_loop: the plant must be discrete, SISO, strictly proper");
  }
  const double ts = p.dt() * S;
  const int nb = static_cast<int>(spec.blocks.size());
  if (spec.inject == InjectionPoint::kBeforeFilters && nb < 2) {
    throw std::invalid_argument("lifted_loop: inject before the filters needs filters");
  }
  for (int b = 0; b < nb; ++b) {
    const ChainBlockModel& m = spec.blocks[static_cast<std::size_t>(b)];
    const double want = ts / m.rate_divisor;
    if (m.rate_divisor < 1 || S % m.rate_divisor != 0 ||
        !(std::abs(m.sys.dt() - want) <= 1e-9 * want) || m.sys.ninputs() != 1 ||
        m.sys.noutputs() != 1) {
      throw std::invalid_argument("lifted_loop: block " + std::to_string(b) +
                                  ": must be SISO at Ts/rate_divisor with rate_divisor | substeps");
    }
  }
  const int D = spec.sensor_delay_samples;
  const bool surface = spec.learn == LearningSignal::kSurface;
  // State layout: plant, delay line (z_1 = q[k-1] .. z_D = q[k-D]), blocks, (e_prev, I).
  const int np = p.nstates();
  std::vector<int> off(static_cast<std::size_t>(nb));
  int n = np + D;
  for (int b = 0; b < nb; ++b) {
    off[static_cast<std::size_t>(b)] = n;
    n += spec.blocks[static_cast<std::size_t>(b)].sys.nstates();
  }
  const int i_eprev = n;
  if (surface) n += 2;
  const int N = n + 2;  // coefficients on [X; w; d]
  const int iw = n, id = n + 1;
  // Current expressions of each state group (rows of coefficients on the tick's start).
  Matrix xp = Matrix::Zero(np, N);
  xp.leftCols(np).setIdentity();
  std::vector<Matrix> xb(static_cast<std::size_t>(nb));
  for (int b = 0; b < nb; ++b) {
    const int nbs = spec.blocks[static_cast<std::size_t>(b)].sys.nstates();
    xb[static_cast<std::size_t>(b)] = Matrix::Zero(nbs, N);
    xb[static_cast<std::size_t>(b)].middleCols(off[static_cast<std::size_t>(b)], nbs).setIdentity();
  }
  const auto unit = [&](int i) {
    Matrix r = Matrix::Zero(1, N);
    r(0, i) = 1.0;
    return r;
  };
  const Matrix q = p.C() * xp;  // 1 x N
  const Matrix y = D == 0 ? q : unit(np + D - 1);
  const bool open = spec.open_at_sensor;
  const Matrix e_in = open ? unit(iw) : Matrix(-y);  // the chain's input
  Matrix s = Matrix::Zero(1, N);
  Matrix eprev_new, integ_new;
  if (surface) {
    const double fs = 1.0 / ts;
    integ_new = unit(i_eprev + 1) + ts * y;
    s = (y - unit(i_eprev)) * fs + spec.lambda * y + spec.gamma * integ_new;
    eprev_new = y;
  }
  const int split = spec.inject == InjectionPoint::kPlantInput ? nb : 1;
  std::vector<Matrix> held(static_cast<std::size_t>(nb), Matrix::Zero(1, N));
  const auto run = [&](int first, int last, int j, Matrix x) {
    for (int b = first; b < last; ++b) {
      const auto bi = static_cast<std::size_t>(b);
      const ChainBlockModel& m = spec.blocks[bi];
      if (j % (S / m.rate_divisor) == 0) {
        held[bi] = m.sys.C() * xb[bi] + m.sys.D() * x;
        xb[bi] = m.sys.A() * xb[bi] + m.sys.B() * x;
      }
      x = held[bi];
    }
    return x;
  };
  for (int j = 0; j < S; ++j) {
    const Matrix pre = run(0, split, j, e_in);
    if (!surface && j == 0) s = -pre;
    const Matrix u = run(split, nb, j, open ? pre : Matrix(pre + unit(iw)));
    xp = p.A() * xp + p.B() * (u + unit(id));
  }
  // The new state, row by row.
  Matrix next = Matrix::Zero(n, N);
  next.topRows(np) = xp;
  for (int i = 0; i < D; ++i) next.row(np + i) = i == 0 ? q : unit(np + i - 1);
  for (int b = 0; b < nb; ++b) {
    const auto bi = static_cast<std::size_t>(b);
    next.middleRows(off[bi], xb[bi].rows()) = xb[bi];
  }
  if (surface) {
    next.row(i_eprev) = eprev_new;
    next.row(i_eprev + 1) = integ_new;
  }
  Matrix out(2, N);
  out.row(0) = open ? y : q;
  out.row(1) = s;
  return StateSpace(next.leftCols(n), next.rightCols(2), out.leftCols(n), out.rightCols(2), ts);
}

}  // namespace smlc::analysis
