// The registry of built-in plants.
#include "smlc/plant/builtin.hpp"

#include <sstream>

#include "../lti/detail.hpp"
#include "smlc/plant/ieej.hpp"

namespace smlc {

using detail::fail;
using detail::fmt;

DelayConvention parse_delay_convention(const std::string& name) {
  if (name == "table1" || name == "full") return DelayConvention::kTable1;
  if (name == "transport") return DelayConvention::kTransportOnly;
  fail("delay_convention = \"" + name + "\": must be one of table1 (alias full), transport");
}

std::string to_string(DelayConvention c) {
  return c == DelayConvention::kTable1 ? "table1" : "transport";
}

std::vector<std::string> vcm_parameter_keys() {
  return {"k", "f1_hz", "f2_hz", "zeta1", "zeta2", "gamma1", "gamma2", "Td_s"};
}

void set_vcm_parameter(VcmParameters& p, const std::string& key, double value) {
  if (key == "k") {
    p.gain = value;
  } else if (key == "f1_hz") {
    p.f1_hz = value;
  } else if (key == "f2_hz") {
    p.f2_hz = value;
  } else if (key == "zeta1") {
    p.zeta1 = value;
  } else if (key == "zeta2") {
    p.zeta2 = value;
  } else if (key == "gamma1") {
    p.gamma1 = value;
  } else if (key == "gamma2") {
    p.gamma2 = value;
  } else if (key == "Td_s") {
    p.delay_s = value;
  } else {
    std::string keys;
    for (const auto& k : vcm_parameter_keys()) keys += (keys.empty() ? "" : ", ") + k;
    fail("vcm parameter \"" + key + "\": unknown key (Table 1 keys: " + keys + ")");
  }
}

double effective_delay_s(const PlantOptions& o) {
  if (o.delay_convention == DelayConvention::kTable1) return o.vcm.delay_s;
  const double td = o.vcm.delay_s - 0.5 / kTable1SampleRateHz;
  if (!(td >= 0.0)) {
    fail("Td_s = " + fmt(o.vcm.delay_s) +
         ": with delay_convention = transport it must be >= the 11 kHz half sample " +
         fmt(0.5 / kTable1SampleRateHz) + " s");
  }
  return td;
}

std::vector<BuiltinPlantInfo> builtin_plants() {
  return {{"vcm", "the paper's VCM, Eq. (22) with Table 1: k/s^2 + two resonances, delay Td"},
          {"vcm_rigid", "the nominal rigid-body model k/s^2 (Table 1's k), no delay"},
          {"ieej_v1",
           "the IEEJ HDD benchmark's plant (IEEJ.md), case 1..30: 7 modes, loop gain, 10 us "
           "delay; A -> tracks"}};
}

bool is_builtin_plant(const std::string& name) {
  for (const auto& p : builtin_plants()) {
    if (p.name == name) return true;
  }
  return false;
}

namespace {
void require_known(const std::string& name) {
  if (is_builtin_plant(name)) return;
  std::string names;
  for (const auto& p : builtin_plants()) names += (names.empty() ? "" : ", ") + p.name;
  fail("plant = \"" + name + "\": unknown built-in plant (known: " + names + ")");
}
VcmParameters resolved(const PlantOptions& o) {
  VcmParameters p = o.vcm;
  p.delay_s = effective_delay_s(o);
  return p;
}
}  // namespace

StateSpace builtin_plant_continuous(const std::string& name, const PlantOptions& o) {
  require_known(name);
  if (name == "ieej_v1") {
    const ieej::IeejModel m = ieej::ieej_case(o.ieej_case);
    if (o.delay == DelayModel::kNone) return ieej::ieej_delay_free(m);
    if (o.delay == DelayModel::kExact) {
      fail(
          "delay = exact: an exact delay exists only in discrete time (ieej_v1 continuous: "
          "choose pade or none)");
    }
    return series(pade_ss(m.delay_s, o.pade_order), ieej::ieej_delay_free(m));
  }
  if (name == "vcm_rigid") return vcm_rigid_body(o.vcm);
  return vcm_continuous(resolved(o), o.delay, o.pade_order);
}

StateSpace builtin_plant_discrete(const std::string& name, double sample_rate_hz,
                                  const PlantOptions& o) {
  require_known(name);
  if (!(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0)) {
    fail("sample_rate_hz = " + fmt(sample_rate_hz) + ": must be finite and > 0 Hz");
  }
  const double t = 1.0 / sample_rate_hz;
  if (name == "ieej_v1" && o.delay == DelayModel::kExact) {
    if (o.method != C2dMethod::kZoh) {
      fail("method: delay = exact is a ZOH discretisation: method must be zoh");
    }
    return ieej::ieej_discrete(ieej::ieej_case(o.ieej_case), t);
  }
  if (name == "vcm" && o.delay == DelayModel::kExact) {
    if (o.method != C2dMethod::kZoh) {
      fail("method: delay = exact is a ZOH discretisation: method must be zoh");
    }
    return c2d_with_input_delay(vcm_delay_free(o.vcm), t, effective_delay_s(o));
  }
  return c2d(builtin_plant_continuous(name, o), t, o.method);
}

std::string builtin_plant_description(const std::string& name, const PlantOptions& o,
                                      double sample_rate_hz) {
  require_known(name);
  std::ostringstream s;
  const VcmParameters& p = o.vcm;
  const char* methods[] = {"zoh", "tustin", "matched"};
  if (name == "ieej_v1") {
    const ieej::IeejModel m = ieej::ieej_case(o.ieej_case);
    s << "ieej_v1: IEEJ HDD benchmark V1, case " << m.case_number << " (model " << m.model
      << ", loop gain " << fmt(m.loop_gain) << ")\n"
      << "  P(s) = (1 + dK) Kf/m/Tp sum_i g_i/(s^2 + 2 zeta_i w_i s + w_i^2) e^{-Td s}, Kf/m/Tp = "
      << fmt(ieej::kForceGain) << " track/(A s^2), Td = " << fmt(m.delay_s) << " s ("
      << to_string(o.delay) << ")\n";
    for (int i = 0; i < ieej::kModes; ++i) {
      s << "  mode " << i + 1 << ": Fn = " << fmt(m.fn_hz[i]) << " Hz, zeta = " << fmt(m.zeta[i])
        << ", g = " << fmt(m.g[i]) << "\n";
    }
    if (sample_rate_hz > 0) {
      s << "  discrete: fs = " << fmt(sample_rate_hz) << " Hz, method "
        << methods[static_cast<int>(o.method)] << "\n";
    } else {
      s << "  continuous\n";
    }
    s << "  input: u, coil current (A); output: head position (track)\n  states:\n";
    int k = 0;
    if (o.delay == DelayModel::kPade) {
      for (int i = 0; i < o.pade_order; ++i)
        s << "    x" << k++ << ": Pade delay state " << i << "\n";
    }
    for (int i = 0; i < ieej::kModes; ++i) {
      s << "    x" << k++ << ": mode " << i + 1 << " position (track)\n";
      s << "    x" << k++ << ": mode " << i + 1 << " velocity (track/s)\n";
    }
    if (o.delay == DelayModel::kExact && sample_rate_hz > 0) {
      const DelaySplit d = split_delay(m.delay_s, 1.0 / sample_rate_hz);
      for (int j = 1; j <= d.stored_inputs; ++j) {
        s << "    x" << k++ << ": stored input u[k-" << j << "] (A)\n";
      }
    }
    return s.str();
  }
  if (name == "vcm_rigid") {
    s << "vcm_rigid: P(s) = k/s^2, k = " << fmt(p.gain)
      << " um/(A s^2); input u (A), output q (um)\n";
  } else {
    s << "vcm: Eq. (22), P(s) = k (1/s^2 + sum_i gamma_i/(s^2 + 2 zeta_i w_i s + w_i^2)) e^{-Td "
         "s}\n"
      << "  k = " << fmt(p.gain) << " um/(A s^2), f1 = " << fmt(p.f1_hz)
      << " Hz, f2 = " << fmt(p.f2_hz) << " Hz, zeta1 = " << fmt(p.zeta1)
      << ", zeta2 = " << fmt(p.zeta2) << ", gamma1 = " << fmt(p.gamma1)
      << ", gamma2 = " << fmt(p.gamma2) << "\n"
      << "  delay: " << to_string(o.delay);
    if (o.delay == DelayModel::kPade) s << " order " << o.pade_order;
    s << ", convention " << to_string(o.delay_convention) << ", Td = " << fmt(effective_delay_s(o))
      << " s\n";
  }
  if (sample_rate_hz > 0) {
    s << "  discrete: fs = " << fmt(sample_rate_hz) << " Hz, method "
      << methods[static_cast<int>(o.method)] << "\n";
  } else {
    s << "  continuous\n";
  }
  s << "  input: u, coil current (A); output: q, head position (um)\n  states:\n";
  int k = 0;
  const bool delay_first =
      name == "vcm" && o.delay == DelayModel::kPade && effective_delay_s(o) > 0;
  if (delay_first) {
    for (int i = 0; i < o.pade_order; ++i) {
      s << "    x" << k++ << ": Pade delay state " << i << " (A s^" << i + 1 << ", scaled by Td)\n";
    }
  }
  s << "    x" << k++ << ": rigid-body position (um)\n";
  s << "    x" << k++ << ": rigid-body velocity (um/s)\n";
  if (name == "vcm") {
    s << "    x" << k++ << ": mode 1 position (um)\n";
    s << "    x" << k++ << ": mode 1 velocity (um/s)\n";
    s << "    x" << k++ << ": mode 2 position (um)\n";
    s << "    x" << k++ << ": mode 2 velocity (um/s)\n";
    if (o.delay == DelayModel::kExact && sample_rate_hz > 0) {
      const DelaySplit d = split_delay(effective_delay_s(o), 1.0 / sample_rate_hz);
      for (int j = 1; j <= d.stored_inputs; ++j) {
        s << "    x" << k++ << ": stored input u[k-" << j << "] (A)\n";
      }
    }
  }
  return s.str();
}

}  // namespace smlc
