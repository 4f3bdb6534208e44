// The linear analyses of a scenario's loops (run.hpp): the plant at the controller rate, each
// controller's responses (lifted exactly for multirate loops) and the learning loop of the
// convergence analysis. Apart from the runs: the loader tunes smlc* gains with these.
#include <algorithm>
#include <stdexcept>

#include "detail.hpp"
#include "smlc/analysis/loop_response.hpp"
#include "smlc/scenario/run.hpp"

namespace smlc::scenario {

StateSpace loop_plant(const Scenario& s) {
  Scenario at_fs = s;
  at_fs.plant.substeps = 1;
  if (at_fs.plant.dt_s > 0) at_fs.plant.dt_s = 1.0 / s.sample_rate_hz;
  const StateSpace p = discrete_plant(at_fs);
  if (s.sensor.delay_samples == 0) return p;
  return series(p, discrete_delay(s.sensor.delay_samples, p.dt()));
}

PidConfig linear_part(const ControllerConfig& c) {
  if (!c.learning) return {c.pid.K, c.pid.Lambda, c.pid.Gamma, 0.0};
  return {c.smlc.K, c.smlc.Lambda, c.smlc.Gamma, 0.0};
}

namespace {

// Whether controller c's loop runs anything faster than Ts: a block at Ts/m or the plant at
// Ts/substeps.
bool multirate(const Scenario& s, const std::vector<DiscreteBlock>& blocks) {
  return s.plant.substeps != 1 ||
         std::any_of(blocks.begin(), blocks.end(),
                     [](const DiscreteBlock& b) { return b.rate_divisor != 1; });
}

// C(z) of a single-rate lti controller (or a plug-in's feedback): its blocks in series.
StateSpace chain_controller(const std::vector<DiscreteBlock>& blocks) {
  StateSpace out;
  bool first = true;
  for (const DiscreteBlock& b : blocks) {
    out = first ? b.sys : series(out, b.sys);
    first = false;
  }
  return out;
}

// The responses of a multirate loop at the PES rate Ts, lifted exactly (docs/lti.md
// "Multirate loops"): the open loop L(z) of the loop broken at the sensor sample
// (lifted_open_loop: the chain at Ts, its filters at Ts/m, the hold at Ts/substeps, the plant at
// Ts/substeps with its exact delay, the sensor delay), S and T from it; the disturbance held
// over Ts at the plant input to the sensor's reading from the closed loop lifted
// (lifted_feedback_loop: input d to the true error, then the sensor delay). The controller
// alone has no transfer function at Ts: its output changes within a sample.
StateSpace multirate_response(const Scenario& s, const ControllerConfig& c,
                              const std::vector<DiscreteBlock>& blocks, analysis::Response which) {
  const double ts = 1.0 / s.sample_rate_hz;
  switch (which) {
    case analysis::Response::kLoop:
      return lifted_open_loop(s, c);
    case analysis::Response::kSensitivity:
      return feedback(gain(1.0, ts), lifted_open_loop(s, c));
    case analysis::Response::kComplementary:
      return feedback(lifted_open_loop(s, c), 1.0);
    case analysis::Response::kDisturbance: {
      const StateSpace cl =
          lifted_feedback_loop(s, c, InjectionPoint::kPlantInput, LearningSignal::kFeedback);
      const StateSpace d_to_e(cl.A(), cl.B().rightCols(1), cl.C().topRows(1),
                              cl.D().topRightCorner(1, 1), cl.dt());
      if (s.sensor.delay_samples == 0) return d_to_e;
      return series(d_to_e, discrete_delay(s.sensor.delay_samples, ts));
    }
    case analysis::Response::kPlant:
    case analysis::Response::kController:
      break;
  }
  std::string fast = "the plant runs at Ts/" + std::to_string(s.plant.substeps);
  for (const DiscreteBlock& b : blocks) {
    if (b.rate_divisor != 1) fast = b.key + " runs at Ts/" + std::to_string(b.rate_divisor);
  }
  throw std::invalid_argument(
      "controllers." + c.name + ": " + fast +
      ": a multirate controller has no transfer function at Ts (its output changes within a "
      "sample); its loop, sensitivity, complementary and disturbance responses are lifted "
      "exactly to Ts");
}

}  // namespace

StateSpace scenario_response(const Scenario& s, const std::string& name, analysis::Response which) {
  for (const ControllerConfig& c : s.controllers) {
    if (c.name != name) continue;
    if (c.is_lti() || c.is_plugin()) {
      const std::vector<DiscreteBlock> blocks = controller_blocks(s, c);
      if (multirate(s, blocks)) return multirate_response(s, c, blocks, which);
      return analysis::loop_system(loop_plant(s), chain_controller(blocks), 0, which);
    }
    return analysis::loop_system(loop_plant(s), linear_part(c), 0, which);
  }
  std::string names;
  for (const ControllerConfig& c : s.controllers) names += (names.empty() ? "" : ", ") + c.name;
  throw std::invalid_argument("--controller \"" + name +
                              "\": no such controller (the scenario has " + names + ")");
}

// A plug-in's learning loop G (w~ -> s): the scenario's whole linear loop (baseline chain,
// filters at their rates, the plant at Ts / substeps with its delays, the sensor delay, the
// injection point, the learning signal) lifted exactly to Ts (lifted_feedback_loop), input 0
// to output 1. The states after the loop's own (the surface's previous error and integral)
// only observe it; without Gamma the integral is not read by s and is dropped (it would add a
// spurious eigenvalue 1 that nothing excites).
namespace {
analysis::ConvergenceInputs plugin_convergence_inputs(const Scenario& s,
                                                      const ControllerConfig& c) {
  const StateSpace lifted = lifted_feedback_loop(s, c);
  const int n = lifted.nstates();
  const bool surface = c.learn_from == "surface";
  const int loop_states = surface ? n - 2 : n;
  const int keep = surface && c.smlc.Gamma == 0 ? n - 1 : n;
  analysis::ConvergenceInputs in;
  in.sample_rate_hz = s.sample_rate_hz;
  in.smlc = c.smlc;
  in.learning_loop =
      StateSpace(lifted.A().topLeftCorner(keep, keep), lifted.B().block(0, 0, keep, 1),
                 lifted.C().block(1, 0, 1, keep), lifted.D().block(1, 0, 1, 1), lifted.dt());
  in.feedback_states = loop_states;
  return in;
}
}  // namespace

analysis::ConvergenceInputs convergence_inputs(const Scenario& s, const ControllerConfig& c) {
  if (c.is_plugin()) return plugin_convergence_inputs(s, c);
  analysis::ConvergenceInputs in;
  in.plant = loop_plant(s);
  in.sample_rate_hz = s.sample_rate_hz;
  in.smlc = c.smlc;
  return in;
}

}  // namespace smlc::scenario
