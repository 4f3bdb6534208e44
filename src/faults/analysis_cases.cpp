// Issue 17 item 13: the convergence analysis on large bases, predicted against simulated.
// Before: f0 = 1 Hz, N = 5000 took 287 s in Arnoldi, which did not converge, and the empty list
// of converged eigenvalues was read as rho = 0: "CONVERGES with factor 0.000000".
#include <cmath>
#include <string>
#include <vector>

#include "rig.hpp"
#include "smlc/analysis/convergence.hpp"
#include "smlc/faults/large_basis.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/sim/simulation.hpp"

namespace smlc::faults {
namespace {

// The gains of docs/convergence.md (`smlc analyze` defaults): crossover 700 Hz, Lambda =
// omega_c / 3, natural learning gain K_L h / K = 1, Dirac kernel, no lead.
const double kLambdaDoc = 2.0 * 3.14159265358979323846 * 700.0 / 3.0;
const double kKDoc = 2.0 * 3.14159265358979323846 * 700.0 / (1.3e8 * std::sqrt(1.0 + 1.0 / 9.0));

struct LargeCase {
  int n;
  int periods;  // simulated periods (from rest)
  int windows;  // repeat windows of the measured ratio (the last ones above the floor)
  double tol;   // relative tolerance of simulated against predicted
};

FaultRow large_basis_row(const StateSpace& plant, const LargeCase& c) {
  SmlcConfig cfg;
  cfg.K = kKDoc;
  cfg.Lambda = kLambdaDoc;
  cfg.N = c.n;
  cfg.period_s = 1.0;
  cfg.KL = kKDoc / (cfg.period_s / c.n);
  analysis::ConvergenceInputs in;
  in.plant = plant;
  in.sample_rate_hz = detail::kFs;
  in.smlc = cfg;
  const analysis::ConvergenceReport r = analysis::analyze_convergence(in);
  sim::SimulationSpec spec;
  spec.plant.discrete = plant;
  spec.sample_rate_hz = detail::kFs;
  spec.ticks = static_cast<std::int64_t>(c.periods * detail::kFs);
  spec.input_disturbance.sinusoids.push_back(eq23_disturbance(1.0));
  sim::ControllerSpec sm;
  sm.name = "smlc";
  sm.kind = sim::ControllerKind::kSmlc;
  sm.smlc = cfg;
  spec.controllers = {sm};
  spec.divergence.bound_um = 1e200;  // let a divergence reach its asymptotic rate
  const sim::SimulationResult res = sim::simulate(spec);
  const double simulated = analysis::simulated_factor_per_period(
      res.controllers[0].trace.e_um, r.exact.window_samples, r.exact.window_periods, c.windows);
  const double predicted = r.exact.factor_per_period;
  FaultRow row;
  row.id = "analysis_large_basis_N" + std::to_string(c.n);
  row.title = "Convergence analysis, large basis (N = " + std::to_string(c.n) + ")";
  row.command = "smlc analyze --N " + std::to_string(c.n) + " --f0-hz 1";
  row.injected =
      "f0 = 1 Hz, N = " + std::to_string(c.n) + ": P = " + std::to_string(r.exact.window_samples) +
      " samples, state dimension " + std::to_string(r.exact.dimension) + "; " +
      std::to_string(r.frequency.harmonics_beyond_hz.size()) + " harmonics beyond the phase limit";
  row.pd = "-";
  row.smlc = "verdict " + std::string(analysis::to_string(r.verdict)) + ", predicted " +
             detail::fmt(predicted, 5) + " per period (" + r.exact.method + "); simulated " +
             detail::fmt(simulated, 5) + " (last " + std::to_string(c.windows) + " of " +
             std::to_string(c.periods) + " periods)";
  row.criterion =
      "a certified factor and a verdict (never 'converges' on an uncertified one), "
      "within " +
      detail::fmt(c.tol * 100, 2) + " % of the simulated decay";
  row.measured = "predicted " + detail::fmt(predicted, 6) + ", simulated " +
                 detail::fmt(simulated, 6) + ", " + r.exact.accuracy;
  row.pass = r.exact.converged && r.verdict != analysis::Verdict::kUndetermined &&
             std::isfinite(simulated) && std::abs(simulated / predicted - 1.0) <= c.tol &&
             (r.verdict == analysis::Verdict::kConverges) == (predicted < 1.0);
  row.values["predicted"] = predicted;
  row.values["simulated"] = simulated;
  row.values["certified"] = r.exact.converged ? 1.0 : 0.0;
  row.values["dimension"] = r.exact.dimension;
  return row;
}

}  // namespace

std::vector<FaultRow> large_basis_analysis() {
  const StateSpace plant = vcm_discrete(detail::kFs);
  // 40 periods from rest, the ratio over the last 8 windows (periods 32-39), tolerance 1.5 %:
  // N = 1000 falls at 0.33 per period while the low harmonics learn, then at the dominant
  // 0.5875 (the measured ratio creeps up to it from below: 0.5800, 0.5812, 0.5821 at windows
  // 31, 35, 39, the share of the nearby harmonics, whose factors differ from it by less than a
  // percent, still dying out; the error reaches 1e-14 um, above the rounding floor of the
  // criterion). N = 5000 falls at 0.33 for 7 periods, then grows; the ratio creeps up to the
  // predicted 1.5236 (1.5067, 1.5091, 1.5110 at windows 31, 35, 39). Measured: 1.1 % and 0.9 %
  // below the prediction.
  const LargeCase cases[] = {
      {1000, 40, 8, 0.015},
      {5000, 40, 8, 0.015},
  };
  std::vector<FaultRow> rows;
  for (const LargeCase& c : cases) rows.push_back(large_basis_row(plant, c));
  return rows;
}

}  // namespace smlc::faults
