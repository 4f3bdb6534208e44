// Scenario tables [controllers.*] and [blocks.*]: the PD / SMLC controllers' keys and their
// rules (the control library's find_problems), the feedback blocks and lti controllers
// (load_lti.cpp), and each controller's closed loop on the plant. Called by load.cpp's
// build(); the keys are in the key table (keys.cpp).
#include <algorithm>
#include <limits>
#include <map>

#include "loader.hpp"
#include "smlc/analysis/loop_response.hpp"
#include "smlc/control/validate.hpp"
#include "smlc/io/files.hpp"
#include "smlc/scenario/limits.hpp"

namespace smlc::scenario::detail {
namespace {

// The largest basis for which smlc* target_factor tunes K_L (see below).
constexpr int kMaxTunedBasis = 400;

ControllerConfig build_controller(Loader& L, const std::string& name, const Scenario& s) {
  ControllerConfig c;
  c.name = name;
  Access access(L);
  if (is_peer_name(name)) {  // rc*, afc*: load_peers.cpp
    read_peer_controller(access, c, s);
    return c;
  }
  if (!starts_with(name, "pd") && !starts_with(name, "smlc")) {
    read_lti_controller(access, c, s.sample_rate_hz);
    return c;
  }
  c.learning = starts_with(name, "smlc");
  const std::string pre = "controllers." + name + ".";
  const bool plugin = c.learning && read_plugin_keys(access, c);
  const auto required = [&](const char* leaf, const char* what) {
    if (!L.given(pre + leaf)) {
      L.add(pre + leaf, "(missing)", std::string("required: ") + what);
      L.mark_bad(pre + leaf);
    }
  };
  if (!plugin) required("K", "K of Eq. (10) (= K_D), A/(um/s)");
  if (!plugin || c.learn_from == "surface") {
    required("Lambda", "Lambda of Eq. (8) (= K_P/K_D), 1/s");
  }
  const double limit = L.num(pre + "u_limit_a", s.actuator_saturation_a);
  if (!c.learning) {
    c.pid.K = L.num(pre + "K", 0.0);
    c.pid.Lambda = L.num(pre + "Lambda", 0.0);
    c.pid.Gamma = L.num(pre + "Gamma", 0.0);
    c.pid.u_limit_a = limit;
    return c;
  }
  required("KL", "the learning gain K_L of Eq. (13), A/um");
  const bool fourier = L.str(pre + "basis", "hat") == "fourier";
  if (!fourier) {
    required("N", "the number of shape functions on the period (Eq. 14)");
  } else {
    required("H", "the number of harmonics of the Fourier basis (N = 2H + 1 coefficients)");
    if (L.given(pre + "N")) {
      L.add(pre + "N", L.shown(pre + "N"),
            "is the hat basis' size; with basis = \"fourier\" give H, the harmonics (N = 2H + 1)");
    }
  }
  SmlcConfig& k = c.smlc;
  k.basis = fourier ? BasisKind::kFourier : BasisKind::kHat;
  k.K = L.num(pre + "K", 0.0);
  k.Lambda = L.num(pre + "Lambda", 0.0);
  k.Gamma = L.num(pre + "Gamma", 0.0);
  k.Q = L.num(pre + "Q", 0.0);
  k.KL = L.num(pre + "KL", 0.0);
  if (fourier) {
    // Clamped so that N = 2H + 1 fits an int; find_problems reports H out of its bounds.
    k.N = 2 * static_cast<int>(std::clamp<std::int64_t>(L.integer(pre + "H", 1), 0,
                                                        std::int64_t{kMaxFourierHarmonics} + 1)) +
          1;
  } else {
    k.N = static_cast<int>(
        std::clamp<std::int64_t>(L.integer(pre + "N", 2), 0, std::int64_t{kMaxShapeFunctions} + 1));
  }
  k.period_s = L.num(pre + "period_s", s.period_s());
  if (L.given(pre + "sp_s") && L.given(pre + "sp_over_h")) {
    L.add(pre + "sp_over_h", L.shown(pre + "sp_over_h"),
          "give either sp_s (s) or sp_over_h (knot spacings h = T/N), not both");
  }
  if (L.usable(pre + "sp_over_h")) {
    // With N < 2 (reported under N) the span is left at 0 rather than reported twice.
    k.sp_s = k.N >= 2 ? L.num(pre + "sp_over_h", 0.0) * k.period_s / k.N : 0.0;
  } else {
    k.sp_s = L.num(pre + "sp_s", 0.0);
  }
  k.kernel_normalization = L.str(pre + "kernel_normalization", "unit_area") == "peak_one"
                               ? KernelNormalization::kPeakOne
                               : KernelNormalization::kUnitArea;
  // Clamped into int for the rules of find_problems, which report the value as written.
  k.lead_samples = static_cast<int>(std::clamp<std::int64_t>(L.integer(pre + "lead_samples", 0), -1,
                                                             std::numeric_limits<int>::max()));
  k.boundary_layer = L.num(pre + "boundary_layer", 0.0);
  k.leakage_per_s = L.num(pre + "leakage_per_s", 0.0);
  if (L.given(pre + "target_factor")) {
    c.tune_kl = true;
    c.target_factor = L.num(pre + "target_factor", 0.5);
    if (L.usable(pre + "KL") && !(k.KL > 0)) {  // the tuning's grid is KL 2^(k/2)
      L.add(pre + "target_factor", L.shown(pre + "target_factor"),
            "tunes K_L from the KL given, which must then be > 0 (KL = " + L.shown(pre + "KL") +
                ": no learning)");
    }
    // The tuning runs up to 25 convergence analyses at load (smlc validate too), each growing
    // with N: 0.3 s at N = 25, 0.6 s at N = 400, 12 s at N = 5000 on the paper's VCM (Release).
    if (L.usable(pre + "N") && k.N > kMaxTunedBasis) {
      L.add(pre + "target_factor", L.shown(pre + "target_factor"),
            "tunes K_L by up to 25 convergence analyses, offered up to N = " +
                std::to_string(kMaxTunedBasis) + " (N = " + L.shown(pre + "N") +
                ": each analysis takes seconds); give KL without target_factor (`smlc "
                "analyze` prints the factor of a KL)");
    }
  }
  k.u_limit_a = limit;
  k.allow_undersampled_basis = s.allow_undersampled_basis;
  return c;
}

}  // namespace

void build_controllers(Loader& L, Scenario& s) {
  if (const json* blocks = L.find("blocks"); blocks && blocks->is_object()) {
    Access access(L);
    for (const auto& [name, v] : blocks->items()) {
      if (L.is_bad("blocks." + name)) continue;
      s.blocks.push_back(read_block(access, "blocks." + name, name, s.sample_rate_hz));
    }
  }
  // Controllers.
  if (const json* ctl = L.find("controllers"); ctl && ctl->is_object() && !ctl->empty()) {
    for (const auto& [name, v] : ctl->items()) {
      if (L.is_bad("controllers." + name)) continue;
      s.controllers.push_back(build_controller(L, name, s));
    }
  } else {
    L.add("controllers", "(missing)",
          "at least one controller is required: [controllers.pd] (a baseline: K, Lambda) "
          "and/or [controllers.smlc] (learning: K, Lambda, KL, N)");
  }
  // Controller names whose .mat variables would be one (pd-a and pd_a both write e_pd_a_um).
  std::map<std::string, std::string> mat_names;
  for (const ControllerConfig& c : s.controllers) {
    const auto [it, fresh] = mat_names.emplace(io::mat_variable_name(c.name), c.name);
    if (!fresh) {
      L.add("controllers." + c.name, quoted_name(c.name),
            "collides with controllers." + it->second + ": both become the .mat variables " + "*_" +
                it->first + "_* (- is written as _); rename one");
    }
  }
  const double dt = 1.0 / s.sample_rate_hz;
  for (const ControllerConfig& c : s.controllers) {
    if (c.is_lti() || c.is_peer()) continue;  // blocks: check_feedback_blocks; peers: their own
    const std::string pre = "controllers." + c.name;
    std::vector<Problem> found =
        c.learning ? find_problems(c.smlc, dt, pre) : find_problems(c.pid, dt, pre);
    for (Problem& p : found) {
      if (L.is_bad(p.key)) continue;           // already reported (missing or wrong type)
      if (p.key == "sample_time_s") continue;  // sample_rate_hz has its own message
      // The value as the user wrote it (not as the configuration holds it: N = -3 is held as
      // 0, N = 1099511627776 as its clamp); a derived value (sp_s from sp_over_h) as computed.
      const json* given = L.find(p.key);
      const bool scalar = given && !given->is_object() && !given->is_array();
      L.add(p.key, scalar ? L.shown(p.key) : p.value, p.message, p.severity);
    }
  }
  {
    Access access(L);
    check_feedback_blocks(access, s);
  }
}

void check_closed_loops(Loader& L, const Scenario& s) {
  const StateSpace pfs = controller_rate_plant(s);
  for (const ControllerConfig& c : s.controllers) {
    if (c.is_lti() || c.is_plugin()) {
      Access access(L);
      check_feedback_loop(access, s, c);
      continue;
    }
    const PidConfig lin = c.learning ? PidConfig{c.smlc.K, c.smlc.Lambda, c.smlc.Gamma, 0.0}
                                     : PidConfig{c.pid.K, c.pid.Lambda, c.pid.Gamma, 0.0};
    const std::string pre = "controllers." + c.name + ".";
    const auto gain = [&](const char* leaf, double v) {
      return std::string(leaf) + " = " +
             (L.given(pre + leaf) ? L.shown(pre + leaf) : format_value(v));
    };
    const std::string gains =
        gain("K", lin.K) + ", " + gain("Lambda", lin.Lambda) + ", " + gain("Gamma", lin.Gamma);
    try {
      if (!analysis::closed_loop_stable(pfs, lin, s.sensor.delay_samples)) {
        const auto m = analysis::loop_margins(pfs, lin, s.sensor.delay_samples);
        L.add("controllers." + c.name, gains,
              "the closed loop of this controller's feedback part on the plant is unstable (" +
                  analysis::describe_margins(m) + "); lower K or Lambda");
      }
    } catch (const std::exception& e) {
      L.add("controllers." + c.name, gains,
            std::string("the closed loop of this controller's feedback part on the plant "
                        "cannot be analysed (") +
                e.what() + "): gains this large overflow the arithmetic; lower K or Lambda");
    }
  }
}

}  // namespace smlc::scenario::detail
