#include "smlc/scenario/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "detail.hpp"
#include "smlc/analysis/loop_response.hpp"

namespace smlc::scenario {

sim::SimulationSpec simulation_spec(const Scenario& s) {
  sim::SimulationSpec spec;
  spec.plant.discrete = discrete_plant(s);
  spec.plant.substeps = s.plant.substeps;
  spec.sample_rate_hz = s.sample_rate_hz;
  spec.ticks = s.ticks();
  const DisturbanceConfig& d = s.disturbance;
  CompositeSinusoid cs;
  cs.f0_hz = d.f0_hz;
  cs.bias = d.bias_a;
  for (std::size_t i = 0; i < d.harmonic_orders.size(); ++i) {
    cs.harmonics.push_back({d.harmonic_orders[i], d.harmonic_amplitudes_a[i],
                            i < d.harmonic_phases_rad.size() ? d.harmonic_phases_rad[i] : 0.0});
  }
  spec.input_disturbance.sinusoids.push_back(cs);
  if (d.input_noise_std_a > 0) {
    SignalSpec& at = d.input_noise_at_plant_rate ? spec.fast_input : spec.input_disturbance;
    at.noises.push_back({d.input_noise_std_a, sim::kInputNoiseStream});
  }
  if (s.sensor.noise_std_um > 0) {
    spec.measurement.noises.push_back({s.sensor.noise_std_um, sim::kMeasurementNoiseStream});
  }
  if (!d.rro_um.empty()) spec.reference.runouts.push_back({d.f0_hz, d.rro_um});
  // Sensor-side runout and shaped noise (keys runout.*, flutter.*).
  const RunoutConfig& ro = s.runout;
  if (!ro.harmonic_orders.empty()) {
    CompositeSinusoid h;
    h.f0_hz = d.f0_hz;
    for (std::size_t i = 0; i < ro.harmonic_orders.size(); ++i) {
      h.harmonics.push_back(
          {ro.harmonic_orders[i], ro.harmonic_amplitudes_um[i], ro.harmonic_phases_rad[i]});
    }
    spec.measurement.sinusoids.push_back(h);
  }
  if (!ro.table_um.empty()) spec.measurement.sector_tables.push_back({ro.table_um});
  if (!s.flutter.empty()) {
    ShapedNoise sh;
    for (std::size_t i = 0; i < s.flutter.frequencies_hz.size(); ++i) {
      sh.filters.push_back({s.flutter.frequencies_hz[i], s.flutter.damping[i], s.flutter.gains[i],
                            kFlutterStreamBase + i});
    }
    if (s.flutter.location == "sensor") {
      spec.measurement.shaped.push_back(sh);
    } else {
      spec.fast_input.shaped.push_back(sh);
    }
  }
  spec.sensor.resolution_um = s.sensor.quantization_um;
  spec.sensor.delay_samples = s.sensor.delay_samples;
  spec.actuator.limit_a = s.actuator_saturation_a;
  for (const ControllerConfig& c : s.controllers) {
    sim::ControllerSpec cs2;
    cs2.name = c.name;
    cs2.kind = c.learning ? sim::ControllerKind::kSmlc : sim::ControllerKind::kPid;
    cs2.pid = c.pid;
    cs2.smlc = c.smlc;
    if (c.is_lti() || c.is_plugin()) {
      cs2.kind = c.is_lti() ? sim::ControllerKind::kLti : sim::ControllerKind::kPlugin;
      for (DiscreteBlock& b : controller_blocks(s, c)) {
        cs2.blocks.push_back({std::move(b.sys), b.rate_divisor});
      }
      cs2.inject = c.inject == "before_filters" ? InjectionPoint::kBeforeFilters
                                                : InjectionPoint::kPlantInput;
      cs2.learn = c.learn_from == "feedback" ? LearningSignal::kFeedback : LearningSignal::kSurface;
      if (c.is_peer()) {
        cs2.kind = c.peer == "rc" ? sim::ControllerKind::kRepetitive : sim::ControllerKind::kAfc;
        cs2.rc = c.rc;
        cs2.afc = c.afc;
      }
    }
    spec.controllers.push_back(cs2);
  }
  const auto has = [&](const char* sig) {
    for (const auto& x : s.record.signals) {
      if (x == sig) return true;
    }
    return false;
  };
  spec.record.e = has("e");
  spec.record.u = has("u");
  spec.record.w = has("w");
  spec.record.s = has("s");
  spec.record.measurement = has("y");
  spec.record.decimation = s.record.decimation;
  spec.metrics_period_s = s.period_s();
  spec.divergence.bound_um = s.divergence_bound_um;
  spec.divergence.factor = s.divergence_bound_factor;
  spec.seed = s.seed;
  // [[events]]: the simulator applies each before the tick it falls on, between blocks.
  for (const EventConfig& e : s.events) {
    sim::SimEvent ev;
    ev.tick = e.tick;
    ev.value = e.value;
    if (e.kind == "sensor_dropout") {
      ev.action = sim::EventAction::kMeasurementDropout;
      ev.count = e.samples;
    } else if (e.kind == "measurement_glitch") {
      ev.action = sim::EventAction::kMeasurementOutlier;
    } else if (e.kind == "actuator_limit") {
      ev.action = sim::EventAction::kSetActuatorLimit;
    } else if (e.kind == "disturbance_scale") {
      ev.action = sim::EventAction::kScaleDisturbance;
    } else if (e.kind == "disturbance_phase_jump") {
      ev.action = sim::EventAction::kDisturbancePhaseJump;
    } else if (e.kind == "disturbance_frequency") {
      ev.action = sim::EventAction::kSetDisturbanceFrequency;
    } else if (e.kind == "controller_period") {
      ev.action = sim::EventAction::kSetControllerPeriod;
      for (std::size_t i = 0; i < s.controllers.size(); ++i) {
        if (s.controllers[i].name == e.controller) ev.index = static_cast<int>(i);
      }
    } else {
      throw std::invalid_argument("events: unknown kind \"" + e.kind + "\"");
    }
    spec.events.push_back(ev);
  }
  return spec;
}

void predict_convergence(const Scenario& s, std::vector<ControllerOutcome>& out,
                         std::vector<std::string>& warnings,
                         const std::function<void(const std::string&)>& progress) {
  for (const ControllerConfig& c : s.controllers) {
    if (!c.learning) continue;
    ControllerOutcome* o = nullptr;
    for (auto& x : out) {
      if (x.name == c.name) o = &x;
    }
    if (!o) {
      out.push_back({});
      o = &out.back();
      o->name = c.name;
      o->learning = true;
    }
    if (c.is_peer()) {  // their own analysis: analysis/repetitive, analysis/afc
      try {
        const PeerPrediction p = predict_peer(s, c);
        o->peer_factor = p.factor_per_period;
        o->peer_factor_basis = p.basis;
      } catch (const std::exception& e) {
        o->convergence_error = e.what();
        warnings.push_back("controllers." + c.name +
                           ": convergence analysis not available: " + e.what());
      }
      continue;
    }
    try {
      analysis::ConvergenceInputs in = convergence_inputs(s, c);
      if (progress) {
        in.progress = [&](const std::string& line) {
          progress("controllers." + c.name + ": " + line);
        };
      }
      o->convergence = analysis::analyze_convergence(in);
      const auto& r = *o->convergence;
      if (r.verdict == analysis::Verdict::kUndetermined) {
        warnings.push_back("controllers." + c.name +
                           ": convergence not determined (no verdict): " + r.exact.accuracy);
      }
      if (r.verdict == analysis::Verdict::kDiverges ||
          r.verdict == analysis::Verdict::kFeedbackUnstable) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "predicted to diverge: convergence factor %.6g per period (Q = 0, "
                      "unquantised linearisation), phase limit %.6g Hz",
                      r.exact.factor_per_period, r.frequency.phase_limit_hz);
        std::string w = "controllers." + c.name + ": " + buf;
        for (const auto& h : r.hints) w += "; " + h;
        warnings.push_back(w);
      }
    } catch (const std::exception& e) {
      o->convergence_error = e.what();
      warnings.push_back("controllers." + c.name +
                         ": convergence analysis not available: " + e.what());
    }
  }
}

RunOutput::operator analysis::RunResults() const {
  const Scenario& s = scenario;
  analysis::RunDescription d;
  d.name = s.name;
  d.seed = s.seed;
  d.config = detail::resolved_tree(s);
  d.sample_rate_hz = s.sample_rate_hz;
  d.period_s = s.period_s();
  d.f0_hz = s.disturbance.f0_hz;
  d.record_signals = s.record.signals;
  d.position_unit = s.metrics.position_unit;
  d.track_pitch_um = s.metrics.track_pitch_um;
  d.runout_harmonic_orders = s.runout.harmonic_orders;
  return {std::move(d), geometry, sim, controllers, warnings};
}

RunOutput run_scenario(const Scenario& s, const RunOptions& options) {
  RunOutput out;
  out.scenario = s;
  out.geometry = analysis::record_geometry(s.sample_rate_hz, s.period_s());
  for (const ControllerConfig& c : s.controllers) {
    ControllerOutcome o;
    o.name = c.name;
    o.learning = c.learning;
    out.controllers.push_back(o);
  }
  if (options.analyze) predict_convergence(s, out.controllers, out.warnings);
  sim::SimulationSpec spec = simulation_spec(s);
  const std::vector<double> harmonics = s.harmonic_frequencies_hz();
  // The metrics (and the spectrum) stream: their memory does not grow with the run's samples,
  // only the record (record.signals / record.decimation) does.
  const std::int64_t psd_segment =
      options.psd ? analysis::default_segment_samples(out.geometry) : -1;
  std::vector<analysis::MetricsAccumulator> acc;
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    acc.emplace_back(out.geometry, spec.ticks, harmonics, psd_segment);
  }
  // The repeatable / non-repeatable split of the PES over whole revolutions (the repeat
  // window) after the stated discard (default: where the averaging window starts).
  const std::int64_t discard =
      s.metrics.discard_s
          ? static_cast<std::int64_t>(std::ceil(*s.metrics.discard_s * s.sample_rate_hz - 1e-9))
          : analysis::averaging_window(out.geometry, spec.ticks).begin;
  const bool split = out.geometry.repeat_window_exact;
  std::vector<analysis::RepeatableAccumulator> rep;
  for (std::size_t i = 0; i < s.controllers.size() && split; ++i) {
    rep.emplace_back(out.geometry.window_samples, discard);
  }
  spec.on_block = [&](const sim::BlockView& v) {
    const auto c = static_cast<std::size_t>(v.controller);
    auto& a = acc[c];
    if (v.first_tick == 0 && a.samples() > 0) {
      a = analysis::MetricsAccumulator(out.geometry, spec.ticks, harmonics,
                                       psd_segment);  // a rerun pass
      if (split) rep[c] = analysis::RepeatableAccumulator(out.geometry.window_samples, discard);
    }
    a.add(v.e_um, v.u_a);
    if (split) rep[c].add(v.pes_um);
    if (options.on_block) options.on_block(v);
  };
  for (sim::ControllerSpec& c : spec.controllers) {
    const std::string name = c.name;
    if (c.kind == sim::ControllerKind::kRepetitive) {
      if (options.on_rc_start) {
        c.on_rc_start = [&options, name](RepetitiveController<double>& l) {
          options.on_rc_start(name, l);
        };
      }
      if (options.on_rc_end) {
        c.on_rc_end = [&options, name](const RepetitiveController<double>& l) {
          options.on_rc_end(name, l);
        };
      }
    }
    if (c.kind == sim::ControllerKind::kAfc) {
      if (options.on_afc_start) {
        c.on_afc_start = [&options, name](AdaptiveFeedforwardController<double>& l) {
          options.on_afc_start(name, l);
        };
      }
      if (options.on_afc_end) {
        c.on_afc_end = [&options, name](const AdaptiveFeedforwardController<double>& l) {
          options.on_afc_end(name, l);
        };
      }
    }
    if (c.kind != sim::ControllerKind::kSmlc) continue;
    if (options.on_learning_start) {
      c.on_start = [&options, name](LearningController& ctl) {
        options.on_learning_start(name, ctl);
      };
    }
    if (options.on_learning_end) {
      c.on_end = [&options, name](const LearningController& ctl) {
        options.on_learning_end(name, ctl);
      };
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  out.sim = sim::simulate(spec);
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    ControllerOutcome& o = out.controllers[i];
    const sim::ControllerResult& r = out.sim.controllers[i];
    o.status = r.status;
    o.diverged_at_s = r.diverged_at_s;
    o.diverged_cause = r.status == sim::RunStatus::kDiverged ? to_string(r.diverged_cause) : "";
    o.metrics = acc[i].finish();
    if (split) o.metrics.repeatable = rep[i].finish();
    if (options.psd && o.status == sim::RunStatus::kOk) {
      if (auto psd = acc[i].psd()) o.psd = std::move(*psd);
    }
  }
  finish_outcomes(out.controllers);
  return out;
}

void finish_outcomes(std::vector<ControllerOutcome>& outcomes) {
  double baseline_rms = std::nan("");
  for (ControllerOutcome& o : outcomes) {
    if (o.status == sim::RunStatus::kDiverged) {
      // A diverged controller has no steady state: its window metrics are null.
      const auto periods = o.metrics.period_rms_um;
      const auto p2p = o.metrics.period_peak_to_peak_um;
      const auto peak = o.metrics.u_peak_a;
      o.metrics = {};
      o.metrics.period_rms_um = periods;
      o.metrics.period_peak_to_peak_um = p2p;
      o.metrics.u_peak_a = peak;
    }
    if (!o.learning && std::isnan(baseline_rms) && o.name.rfind("pd", 0) == 0 &&
        o.metrics.steady_rms_um) {
      baseline_rms = *o.metrics.steady_rms_um;
    }
  }
  for (ControllerOutcome& o : outcomes) {
    if (o.status == sim::RunStatus::kOk) analysis::set_periods_to_fraction(o.metrics, baseline_rms);
  }
}

}  // namespace smlc::scenario
