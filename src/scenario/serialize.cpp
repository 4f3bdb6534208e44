// The resolved configuration as JSON (summary.json's `config`) and as TOML (a scenario file).
#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "detail.hpp"
#include "smlc/scenario/keys.hpp"
#include "smlc/scenario/scenario.hpp"

namespace smlc::scenario {
namespace detail {

using ojson = nlohmann::ordered_json;

namespace {

ojson matrix_json(const Matrix& m) {
  ojson rows = ojson::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    ojson row = ojson::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}
ojson vector_json(const Vector& v) {
  ojson a = ojson::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

// A feedback block's keys (those of its design only, resolved).
void block_json(const BlockConfig& b, ojson& g) {
  g["design"] = b.design;
  const std::string& d = b.design;
  if (d == "ss") {
    g["A"] = matrix_json(b.a);
    g["B"] = matrix_json(b.b);
    g["C"] = matrix_json(b.c);
    g["D"] = matrix_json(b.d);
  } else if (d == "tf") {
    g["num"] = vector_json(b.num);
    g["den"] = vector_json(b.den);
  } else if (d == "file") {
    g["file"] = b.file;
  } else if (d == "gain") {
    g["k"] = b.k;
  } else if (d == "pid") {
    g["kp"] = b.kp;
    g["ki"] = b.ki;
    g["kd"] = b.kd;
    g["tf_s"] = b.tf_s;
  } else if (d == "notch") {
    g["frequency_hz"] = b.frequency_hz;
    g["zeta_num"] = b.zeta_num;
    g["zeta_den"] = b.zeta_den;
  } else if (d == "peak") {
    g["frequency_hz"] = b.frequency_hz;
    g["zeta"] = b.zeta;
    g["gain"] = b.gain;
  } else if (d == "lead_lag") {
    g["zero_hz"] = b.zero_hz;
    g["pole_hz"] = b.pole_hz;
    g["gain"] = b.gain;
  } else if (d == "lowpass") {
    g["cutoff_hz"] = b.cutoff_hz;
    g["order"] = b.order;
    if (b.order == 2) g["zeta"] = b.zeta;
  }
  const bool discrete = (d == "ss" || d == "tf") && b.dt_s > 0;
  if (d == "ss" || d == "tf") g["dt_s"] = b.dt_s;
  if (d != "gain" && !discrete && !(d == "file" && b.dt_s > 0)) {
    g["method"] = b.method;
    if (b.method == "tustin") g["prewarp_hz"] = b.prewarp_hz;
  }
  g["rate_hz"] = b.rate_hz;
}

}  // namespace

ojson resolved_tree(const Scenario& s) {
  ojson o;
  o["name"] = s.name;
  o["description"] = s.description;
  o["seed"] = s.seed;
  o["sample_rate_hz"] = s.sample_rate_hz;
  if (s.duration_periods) {
    o["duration_periods"] = *s.duration_periods;
  } else {
    o["duration_s"] = s.duration_s;
  }
  o["allow_undersampled_basis"] = s.allow_undersampled_basis;
  o["divergence_bound_factor"] = s.divergence_bound_factor;
  o["divergence_bound_um"] = s.divergence_bound_um;
  const PlantConfig& p = s.plant;
  ojson& pl = o["plant"];
  pl["type"] = p.type;
  if (p.type == "vcm") {
    pl["k"] = p.vcm.gain;
    pl["f1_hz"] = p.vcm.f1_hz;
    pl["f2_hz"] = p.vcm.f2_hz;
    pl["zeta1"] = p.vcm.zeta1;
    pl["zeta2"] = p.vcm.zeta2;
    pl["gamma1"] = p.vcm.gamma1;
    pl["gamma2"] = p.vcm.gamma2;
    pl["delay_s"] = p.vcm.delay_s;
    pl["delay_convention"] = p.delay_convention;
  } else if (p.type != "ieej_v1") {  // the benchmark's plant has its own, fixed delay
    pl["delay_s"] = p.delay_s;
  }
  pl["delay_model"] = to_string(p.delay_model);
  pl["pade_order"] = p.pade_order;
  pl["substeps"] = p.substeps;
  if (p.type == "ss") {
    pl["A"] = matrix_json(p.a);
    pl["B"] = matrix_json(p.b);
    pl["C"] = matrix_json(p.c);
    pl["D"] = matrix_json(p.d);
  } else if (p.type == "tf") {
    pl["num"] = vector_json(p.num);
    pl["den"] = vector_json(p.den);
  } else if (p.type == "file") {
    pl["file"] = p.file;
  } else if (p.type == "ieej_v1") {
    pl["case"] = p.ieej_case;
  }
  if (p.type == "ss" || p.type == "tf") pl["dt_s"] = p.dt_s;
  const DisturbanceConfig& d = s.disturbance;
  ojson& di = o["disturbance"];
  di["f0_hz"] = d.f0_hz;
  di["bias_a"] = d.bias_a;
  di["harmonic_orders"] = d.harmonic_orders;
  di["harmonic_amplitudes_a"] = d.harmonic_amplitudes_a;
  di["harmonic_phases_rad"] = d.harmonic_phases_rad;
  di["input_noise_std_a"] = d.input_noise_std_a;
  if (d.input_noise_at_plant_rate) di["input_noise_at_plant_rate"] = true;
  di["rro_um"] = d.rro_um;
  o["sensor"]["noise_std_um"] = s.sensor.noise_std_um;
  o["sensor"]["quantization_um"] = s.sensor.quantization_um;
  o["sensor"]["delay_samples"] = s.sensor.delay_samples;
  if (!s.runout.empty()) {
    ojson& r = o["runout"];
    r["harmonic_orders"] = s.runout.harmonic_orders;
    r["harmonic_amplitudes_um"] = s.runout.harmonic_amplitudes_um;
    r["harmonic_phases_rad"] = s.runout.harmonic_phases_rad;
    r["table_um"] = s.runout.table_um;  // resolved (a file's values, scaled)
  }
  if (!s.flutter.empty()) {
    ojson& f = o["flutter"];
    f["location"] = s.flutter.location;
    f["frequencies_hz"] = s.flutter.frequencies_hz;
    f["damping"] = s.flutter.damping;
    f["gains"] = s.flutter.gains;
  }
  if (!s.metrics.is_default()) {
    ojson& m = o["metrics"];
    if (s.metrics.discard_s) m["discard_s"] = *s.metrics.discard_s;
    m["position_unit"] = s.metrics.position_unit;
    m["track_pitch_um"] = s.metrics.track_pitch_um;
  }
  o["actuator"]["saturation_a"] = s.actuator_saturation_a;
  o["record"]["signals"] = s.record.signals;
  o["record"]["decimation"] = s.record.decimation;
  ojson& cs = o["controllers"];
  cs = ojson::object();
  for (const ControllerConfig& c : s.controllers) {
    ojson& g = cs[c.name];
    if (c.is_lti()) {
      g["type"] = c.type;
      block_json(c.block, g);
      g["filters"] = c.filters;
      continue;
    }
    if (c.is_peer()) {  // rc*, afc*: resolved (tuned) gains, rerun as given
      g["feedback"] = c.feedback;
      g["inject"] = c.inject;
      g["target_factor"] = c.target_factor;
      if (c.peer == "rc") {
        g["period_s"] = c.rc.period_s;
        g["kr"] = c.rc.kr;
        g["lead_samples"] = c.rc.lead_samples;
        g["q_half_order"] = c.rc.q_half_order;
        if (c.rc.q_half_order > 0) g["q_cutoff_hz"] = c.rc.q_cutoff_hz;
      } else {
        g["period_s"] = c.afc.period_s;
        std::vector<int> orders;
        std::vector<double> mu, phase;
        for (int i = 0; i < c.afc.count; ++i) {
          const AfcHarmonic& h = c.afc.harmonics[static_cast<std::size_t>(i)];
          orders.push_back(h.order);
          mu.push_back(h.mu);
          phase.push_back(h.phase_rad);
        }
        g["harmonics"] = orders;
        g["mu"] = mu;
        g["phase_rad"] = phase;
      }
      continue;
    }
    if (!c.learning) {
      g["K"] = c.pid.K;
      g["Lambda"] = c.pid.Lambda;
      g["Gamma"] = c.pid.Gamma;
      g["u_limit_a"] = c.pid.u_limit_a;
      continue;
    }
    const SmlcConfig& k = c.smlc;
    g["K"] = k.K;
    g["Lambda"] = k.Lambda;
    g["Gamma"] = k.Gamma;
    g["u_limit_a"] = k.u_limit_a;
    g["Q"] = k.Q;
    g["KL"] = k.KL;
    g["N"] = k.N;
    g["period_s"] = k.period_s;
    g["sp_s"] = k.sp_s;
    g["kernel_normalization"] =
        k.kernel_normalization == KernelNormalization::kPeakOne ? "peak_one" : "unit_area";
    g["lead_samples"] = k.lead_samples;
    g["boundary_layer"] = k.boundary_layer;
    g["leakage_per_s"] = k.leakage_per_s;
    if (k.basis == BasisKind::kFourier) {  // absent: the hats (the paper's bytes unchanged)
      g["basis"] = "fourier";
      g["H"] = fourier_harmonics(k);
      g.erase("N");
    }
    if (c.is_plugin()) {  // the learning plug-in (absent: the paper's SMLC, bytes unchanged)
      g.erase("K");
      if (c.learn_from == "feedback") {
        g.erase("Lambda");
        g.erase("Gamma");
      }
      g["feedback"] = c.feedback;
      g["learn_from"] = c.learn_from;
      g["inject"] = c.inject;
    }
  }
  if (!s.blocks.empty()) {
    ojson& bs = o["blocks"];
    for (const BlockConfig& b : s.blocks) block_json(b, bs[b.name]);
  }
  if (!s.events.empty()) {
    ojson& ev = o["events"];
    ev = ojson::array();
    for (const EventConfig& e : s.events) {
      ojson t;
      t["kind"] = e.kind;
      if (e.time_s) t["time_s"] = *e.time_s;
      if (e.time_periods) t["time_periods"] = *e.time_periods;
      const std::string vkey(event_value_key(e.kind));
      if (vkey == "samples") {
        t[vkey] = e.samples;
      } else {
        t[vkey] = e.value;
      }
      if (!e.controller.empty()) t["controller"] = e.controller;
      ev.push_back(t);
    }
  }
  if (!s.runs.empty()) {
    ojson& rs = o["runs"];
    rs = ojson::array();
    for (const RunSpec& r : s.runs) rs.push_back({{"name", r.name}, {"set", r.set}});
  }
  return o;
}

}  // namespace detail

std::string to_json(const Scenario& s, int indent) { return detail::resolved_tree(s).dump(indent); }

namespace {

std::string toml_number(double v, bool is_float) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string out(buf, r.ptr);
  if (is_float && out.find_first_of(".en") == std::string::npos) out += ".0";
  return out;
}

std::string toml_value(const nlohmann::ordered_json& v) {
  if (v.is_string()) {
    std::string out = "\"";
    for (char c : v.get<std::string>()) {
      if (c == '"' || c == '\\') {
        out += '\\';
        out += c;
      } else if (c == '\n') {
        out += "\\n";
      } else {
        out += c;
      }
    }
    return out + "\"";
  }
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_float()) return toml_number(v.get<double>(), true);
  if (v.is_number_unsigned()) return std::to_string(v.get<std::uint64_t>());
  if (v.is_number_integer()) return std::to_string(v.get<std::int64_t>());
  if (v.is_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + toml_value(v[i]);
    return out + "]";
  }
  return "\"?\"";
}

bool array_of_tables(const nlohmann::ordered_json& v) {
  return v.is_array() && !v.empty() && v.front().is_object();
}

void toml_table(std::ostringstream& o, const nlohmann::ordered_json& t, const std::string& path) {
  for (const auto& [k, v] : t.items()) {
    if (!v.is_object() && !array_of_tables(v)) o << k << " = " << toml_value(v) << "\n";
  }
  for (const auto& [k, v] : t.items()) {
    if (!v.is_object()) continue;
    const std::string sub = path.empty() ? k : path + "." + k;
    bool has_values = false;
    for (const auto& [k2, v2] : v.items()) has_values = has_values || !v2.is_object();
    if (has_values) o << "\n[" << sub << "]\n";
    toml_table(o, v, sub);
  }
  // [[events]], [[runs]] last (the reproduce layer reads [[runs]] as the file's tail).
  for (const auto& [k, v] : t.items()) {
    if (!array_of_tables(v)) continue;
    for (const auto& item : v) {
      o << "\n[[" << (path.empty() ? k : path + "." + k) << "]]\n";
      for (const auto& [k2, v2] : item.items()) o << k2 << " = " << toml_value(v2) << "\n";
    }
  }
}

}  // namespace

std::string to_toml(const Scenario& s) {
  std::ostringstream o;
  o << "# Resolved configuration written by smlc (every key, defaults included).\n";
  toml_table(o, detail::resolved_tree(s), "");
  return o.str();
}

std::optional<double> numeric_value(const Scenario& s, const std::string& key) {
  const nlohmann::ordered_json tree = detail::resolved_tree(s);
  const nlohmann::ordered_json* node = &tree;
  std::size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? dot : dot - start);
    if (!node->is_object() || !node->contains(part)) return std::nullopt;
    node = &(*node)[part];
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  if (node->is_number()) return node->get<double>();
  if (node->is_boolean()) return node->get<bool>() ? 1.0 : 0.0;
  return std::nullopt;
}

}  // namespace smlc::scenario
