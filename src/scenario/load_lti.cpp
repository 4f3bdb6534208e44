// The loader of feedback blocks ([blocks.<name>] and an lti controller's own block), lti
// controllers and the learning plug-in's keys (docs/controller.md). Every problem is reported
// with its key, its value and the rule; the key table (keys.cpp) holds the keys.
#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "detail.hpp"
#include "smlc/analysis/lti_loop.hpp"
#include "smlc/io/files.hpp"
#include "smlc/io/mat_read.hpp"
#include "smlc/lti/design.hpp"
#include "smlc/scenario/keys.hpp"

namespace smlc::scenario {
namespace detail {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Sev = Problem::Severity;

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }

// Which designs each block key applies to ("" = every design).
struct LeafRule {
  const char* leaf;
  std::set<std::string> designs;
};
const std::vector<LeafRule>& leaf_rules() {
  static const std::vector<LeafRule> rules = {
      {"A", {"ss"}},
      {"B", {"ss"}},
      {"C", {"ss"}},
      {"D", {"ss"}},
      {"num", {"tf"}},
      {"den", {"tf"}},
      {"dt_s", {"ss", "tf"}},
      {"file", {"file"}},
      {"k", {"gain"}},
      {"kp", {"pid"}},
      {"ki", {"pid"}},
      {"kd", {"pid"}},
      {"tf_s", {"pid"}},
      {"frequency_hz", {"notch", "peak"}},
      {"zeta_num", {"notch"}},
      {"zeta_den", {"notch"}},
      {"zeta", {"peak", "lowpass"}},
      {"gain", {"peak", "lead_lag"}},
      {"zero_hz", {"lead_lag"}},
      {"pole_hz", {"lead_lag"}},
      {"cutoff_hz", {"lowpass"}},
      {"order", {"lowpass"}},
      {"method", {"ss", "tf", "file", "pid", "notch", "peak", "lead_lag", "lowpass"}},
      {"prewarp_hz", {"ss", "tf", "file", "pid", "notch", "peak", "lead_lag", "lowpass"}},
  };
  return rules;
}

std::string join(const std::set<std::string>& s) {
  std::string out;
  for (const auto& x : s) out += (out.empty() ? "" : ", ") + x;
  return out;
}

Matrix matrix_of(const json& m) {
  const auto rows = static_cast<Eigen::Index>(m.size());
  const auto cols = rows ? static_cast<Eigen::Index>(m[0].size()) : 0;
  Matrix out(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < cols; ++j) out(i, j) = m[i][j].get<double>();
  }
  return out;
}
Vector vector_of(const json& v) {
  Vector out(static_cast<Eigen::Index>(v.size()));
  for (Eigen::Index i = 0; i < out.size(); ++i) out(i) = v[i].get<double>();
  return out;
}
bool rectangular(const json& m) {
  return std::all_of(m.begin(), m.end(), [&](const json& r) { return r.size() == m[0].size(); });
}

// A controller-table key's numeric range (the loader's generic check skips controllers.*).
void check_range(LoaderAccess& L, const std::string& key) {
  const json* v = L.usable(key);
  const KeySpec* spec = find_key(key);
  if (!v || !spec || !v->is_number() || !starts_with(key, "controllers.")) return;
  const double x = v->get<double>();
  const bool ok =
      std::isfinite(x) && (spec->lo_open ? x > spec->lo : x >= spec->lo) && x <= spec->hi;
  if (!ok) L.add(key, value_text(*v), range_rule(*spec));
}

// A .mat holding A, B, C (D) or num, den (and optionally dt_s).
void read_mat_block(LoaderAccess& L, const std::string& key, BlockConfig& b) {
  const auto var = [&](const char* name) { return io::read_mat_matrix(b.file, name); };
  try {
    const auto a = var("A");
    const auto num = var("num");
    if (a) {
      const auto bm = var("B");
      const auto cm = var("C");
      if (!bm || !cm) {
        L.add(key, "\"" + b.file + "\"",
              std::string("the .mat has A but no ") + (!bm ? "B" : "C") +
                  ": a state-space block needs the variables A, B, C (and D)");
        return;
      }
      b.a = *a;
      b.b = *bm;
      b.c = *cm;
      const auto dm = var("D");
      b.d = dm ? *dm : Matrix::Zero(1, 1);
      b.design = "file";
    } else if (num) {
      const auto den = var("den");
      if (!den) {
        L.add(key, "\"" + b.file + "\"",
              "the .mat has num but no den: a transfer-function block needs both");
        return;
      }
      if (std::min(num->rows(), num->cols()) != 1 || std::min(den->rows(), den->cols()) != 1) {
        L.add(key, "\"" + b.file + "\"", "num and den must be vectors (one row or one column)");
        return;
      }
      b.num = Eigen::Map<const Vector>(num->data(), num->size());
      b.den = Eigen::Map<const Vector>(den->data(), den->size());
    } else {
      std::string names;
      for (const auto& n : io::mat_variable_names(b.file)) names += (names.empty() ? "" : ", ") + n;
      L.add(key, "\"" + b.file + "\"",
            "the .mat holds neither A, B, C (and D) nor num, den (its variables: " +
                (names.empty() ? std::string("none") : names) + ")");
      return;
    }
    if (const auto dt = var("dt_s")) {
      if (dt->size() != 1) {
        L.add(key, "\"" + b.file + "\"", "dt_s in the .mat must be a scalar (s)");
      } else {
        b.dt_s = (*dt)(0, 0);
      }
    }
  } catch (const std::invalid_argument& e) {
    L.add(key, "\"" + b.file + "\"", std::string("cannot be read: ") + e.what());
  }
}

// A .toml or .json block file (the keys of a plant file: A, B, C, D or num, den, dt_s).
void read_text_block(LoaderAccess& L, const std::string& key, BlockConfig& b) {
  std::string text;
  try {
    text = io::read_text_file(b.file);
  } catch (const std::invalid_argument& e) {
    L.add(key, "\"" + b.file + "\"", std::string("cannot be read: ") + e.what());
    return;
  }
  json tree;
  Positions pos;
  std::vector<ScenarioProblem> problems;
  if (!parse_text(text, b.file, fs::path(b.file).extension() == ".json", tree, pos, problems)) {
    for (const auto& p : problems) L.add(key, "\"" + b.file + "\"", p.to_string());
    return;
  }
  static const std::set<std::string> allowed = {"A", "B", "C", "D", "num", "den", "dt_s"};
  for (const auto& [k, v] : tree.items()) {
    if (!allowed.count(k)) {
      L.add(key, "\"" + b.file + "\"",
            "unknown key " + k + " in a block file (allowed: A, B, C, D, num, den, dt_s)");
      return;
    }
    const bool is_matrix =
        v.is_array() && !v.empty() &&
        std::all_of(v.begin(), v.end(),
                    [](const json& r) {
                      return r.is_array() && std::all_of(r.begin(), r.end(), [](const json& x) {
                               return x.is_number();
                             });
                    }) &&
        rectangular(v);
    const bool is_vector = v.is_array() && std::all_of(v.begin(), v.end(),
                                                       [](const json& x) { return x.is_number(); });
    const bool want_matrix = k.size() == 1;
    if ((want_matrix && !is_matrix) || ((k == "num" || k == "den") && !is_vector) ||
        (k == "dt_s" && !v.is_number())) {
      L.add(key, "\"" + b.file + "\"",
            k + " in the block file must be " +
                (want_matrix ? "an array of rows of numbers"
                             : (k == "dt_s" ? "a number (s)" : "an array of numbers")));
      return;
    }
  }
  if (tree.contains("A")) {
    for (const char* m : {"B", "C"}) {
      if (!tree.contains(m)) {
        L.add(key, "\"" + b.file + "\"",
              std::string("the block file has A but no ") + m +
                  ": a state-space block needs A, B, C (and D)");
        return;
      }
    }
    b.a = matrix_of(tree["A"]);
    b.b = matrix_of(tree["B"]);
    b.c = matrix_of(tree["C"]);
    b.d = tree.contains("D") ? matrix_of(tree["D"]) : Matrix::Zero(1, 1);
  } else if (tree.contains("num") && tree.contains("den")) {
    b.num = vector_of(tree["num"]);
    b.den = vector_of(tree["den"]);
  } else {
    L.add(key, "\"" + b.file + "\"", "a block file must give A, B, C (and D) or num and den");
    return;
  }
  if (tree.contains("dt_s")) b.dt_s = tree["dt_s"].get<double>();
}

double num_or(LoaderAccess& L, const std::string& key, double def) {
  const json* v = L.usable(key);
  return v && v->is_number() ? v->get<double>() : def;
}

}  // namespace

bool is_lti_table(const json& table) {
  return table.is_object() && table.contains("type") && table["type"].is_string() &&
         table["type"].get<std::string>() == "lti";
}

BlockConfig read_block(LoaderAccess& L, const std::string& prefix, const std::string& name,
                       double fs) {
  BlockConfig b;
  b.name = name;
  b.key = prefix;
  const std::string pre = prefix + ".";
  const json* d = L.usable(pre + "design");
  if (!d) {
    if (!L.given(pre + "design")) {
      L.add(pre + "design", "(missing)",
            "required: the block's design (ss, tf, file, gain, pid, notch, peak, lead_lag, "
            "lowpass)");
    }
    return b;
  }
  b.design = d->get<std::string>();
  // Keys of another design are errors, not silently ignored.
  for (const LeafRule& r : leaf_rules()) {
    const std::string key = pre + r.leaf;
    if (!L.given(key) || r.designs.count(b.design)) continue;
    const json* v = L.usable(key);
    L.add(key, v ? value_text(*v) : "",
          "applies only to design = " + join(r.designs) + " (design is \"" + b.design + "\")");
  }
  for (const LeafRule& r : leaf_rules()) check_range(L, pre + r.leaf);
  check_range(L, pre + "rate_hz");
  const auto need = [&](const char* leaf, const char* what) {
    if (!L.given(pre + leaf)) {
      L.add(pre + leaf, "(missing)", "required with design = \"" + b.design + "\": " + what);
    }
  };
  const auto usable_num = [&](const char* leaf, double def) { return num_or(L, pre + leaf, def); };
  if (b.design == "ss") {
    need("A", "the state matrix");
    need("B", "the input matrix");
    need("C", "the output matrix");
    for (const char* m : {"A", "B", "C", "D"}) {
      const json* v = L.usable(pre + m);
      if (!v) continue;
      if (!rectangular(*v)) {
        L.add(pre + m, value_text(*v), "every row must have the same length");
        continue;
      }
      Matrix x = matrix_of(*v);
      if (m[0] == 'A') b.a = x;
      if (m[0] == 'B') b.b = x;
      if (m[0] == 'C') b.c = x;
      if (m[0] == 'D') b.d = x;
    }
    if (!L.given(pre + "D")) b.d = Matrix::Zero(1, 1);
  } else if (b.design == "tf") {
    need("num", "the numerator");
    need("den", "the denominator");
    if (const json* v = L.usable(pre + "num")) b.num = vector_of(*v);
    if (const json* v = L.usable(pre + "den")) b.den = vector_of(*v);
  } else if (b.design == "file") {
    need("file", "the path of a .toml, .json or .mat");
    if (const json* v = L.usable(pre + "file")) {
      fs::path file = v->get<std::string>();
      if (file.is_relative()) file = L.base() / file;
      std::error_code ec;
      const fs::path abs = fs::weakly_canonical(file, ec);
      b.file = (ec ? file : abs).string();
      if (fs::path(b.file).extension() == ".mat") {
        read_mat_block(L, pre + "file", b);
      } else {
        read_text_block(L, pre + "file", b);
      }
    }
  } else if (b.design == "gain") {
    b.k = usable_num("k", 1.0);
  } else if (b.design == "pid") {
    b.kp = usable_num("kp", 0.0);
    b.ki = usable_num("ki", 0.0);
    b.kd = usable_num("kd", 0.0);
    b.tf_s = usable_num("tf_s", 0.0);
    if (b.kd != 0 && b.tf_s == 0 && !L.given(pre + "tf_s")) {
      L.add(pre + "tf_s", "(missing)",
            "required with kd != 0: the derivative filter's time constant (kd s alone is "
            "improper), s");
    }
  } else if (b.design == "notch") {
    need("frequency_hz", "the centre frequency, Hz");
    need("zeta_num", "the numerator damping");
    need("zeta_den", "the denominator damping");
    b.frequency_hz = usable_num("frequency_hz", 0.0);
    b.zeta_num = usable_num("zeta_num", 0.0);
    b.zeta_den = usable_num("zeta_den", 0.0);
  } else if (b.design == "peak") {
    need("frequency_hz", "the centre frequency, Hz");
    need("zeta", "the damping");
    need("gain", "the gain at the centre frequency");
    b.frequency_hz = usable_num("frequency_hz", 0.0);
    b.zeta = usable_num("zeta", 0.0);
    b.gain = usable_num("gain", 1.0);
    if (!(b.gain > 0) && L.usable(pre + "gain")) {
      L.add(pre + "gain", format_value(b.gain), "must be > 0 (the peak's gain at its centre)");
    }
  } else if (b.design == "lead_lag") {
    need("zero_hz", "the zero, Hz");
    need("pole_hz", "the pole, Hz");
    b.zero_hz = usable_num("zero_hz", 0.0);
    b.pole_hz = usable_num("pole_hz", 0.0);
    b.gain = usable_num("gain", 1.0);
  } else if (b.design == "lowpass") {
    need("cutoff_hz", "the cut-off, Hz");
    b.cutoff_hz = usable_num("cutoff_hz", 0.0);
    const json* o = L.usable(pre + "order");
    b.order = o ? static_cast<int>(o->get<std::int64_t>()) : 1;
    b.zeta = usable_num("zeta", M_SQRT1_2);
  }
  if (b.design == "ss" || b.design == "tf" || b.design == "file") {
    if (b.design != "file") b.dt_s = usable_num("dt_s", 0.0);
  }
  // The rate: fs times an integer m.
  b.rate_hz = usable_num("rate_hz", fs);
  const double m = b.rate_hz / fs;
  const double mr = std::round(m);
  if (!(mr >= 1 && std::abs(m - mr) <= 1e-9 * mr) || mr > kMaxBlockRateDivisor) {
    if (L.usable(pre + "rate_hz")) {
      L.add(pre + "rate_hz", format_value(b.rate_hz),
            "must be sample_rate_hz = " + format_value(fs) + " Hz times an integer m in 1.." +
                std::to_string(kMaxBlockRateDivisor) + " (the block runs at Ts/m; " +
                format_value(m) + " is not an integer)");
    }
    b.rate_divisor = 1;
    b.rate_hz = fs;
  } else {
    b.rate_divisor = static_cast<int>(mr);
  }
  // Discretisation: continuous blocks only; prewarp for tustin only.
  const bool discrete = (b.design == "ss" || b.design == "tf" || b.design == "file") && b.dt_s > 0;
  const json* method = L.usable(pre + "method");
  if (method) b.method = method->get<std::string>();
  if (discrete && L.given(pre + "method")) {
    L.add(pre + "method", method ? value_text(*method) : "",
          "applies to continuous blocks only (dt_s = " + format_value(b.dt_s) +
              " s: the block is discrete already)");
  }
  const bool centred = b.design == "notch" || b.design == "peak";
  b.prewarp_hz = usable_num("prewarp_hz", centred && b.method == "tustin" ? b.frequency_hz : 0.0);
  if (L.usable(pre + "prewarp_hz") && b.method != "tustin" && b.prewarp_hz != 0) {
    L.add(pre + "prewarp_hz", format_value(b.prewarp_hz),
          "applies to method = \"tustin\" only (method is \"" + b.method + "\")");
  }
  return b;
}

void read_lti_controller(LoaderAccess& L, ControllerConfig& c, double fs) {
  const std::string pre = "controllers." + c.name;
  c.type = "lti";
  c.learning = false;
  c.block = read_block(L, pre, c.name, fs);
  if (const json* f = L.usable(pre + ".filters")) c.filters = f->get<std::vector<std::string>>();
}

bool read_plugin_keys(LoaderAccess& L, ControllerConfig& c) {
  const std::string pre = "controllers." + c.name + ".";
  const json* fb = L.usable(pre + "feedback");
  if (!fb || fb->get<std::string>().empty()) {
    for (const char* leaf : {"learn_from", "inject"}) {
      if (L.given(pre + leaf)) {
        const json* v = L.usable(pre + leaf);
        L.add(pre + leaf, v ? value_text(*v) : "",
              "applies to the learning plug-in only (give feedback = the name of an lti "
              "controller)");
      }
    }
    return false;
  }
  c.feedback = fb->get<std::string>();
  if (const json* v = L.usable(pre + "learn_from")) c.learn_from = v->get<std::string>();
  if (const json* v = L.usable(pre + "inject")) c.inject = v->get<std::string>();
  if (L.given(pre + "K")) {
    L.add(pre + "K", L.usable(pre + "K") ? value_text(*L.usable(pre + "K")) : "",
          "not used with feedback = \"" + c.feedback +
              "\": the feedback is that controller's "
              "C(z), u = w~ - C(z) e - Q sgn(s); leave K out");
  }
  if (c.learn_from == "feedback") {
    for (const char* leaf : {"Lambda", "Gamma"}) {
      if (L.given(pre + leaf)) {
        L.add(pre + leaf, L.usable(pre + leaf) ? value_text(*L.usable(pre + leaf)) : "",
              "not used with learn_from = \"feedback\" (s is the feedback's own output C e); "
              "leave it out");
      }
    }
  }
  return true;
}

void check_feedback_blocks(LoaderAccess& L, const Scenario& s) {
  const double fs = s.sample_rate_hz;
  const int substeps = std::max(s.plant.substeps, 1);
  std::string block_names;
  for (const BlockConfig& b : s.blocks) block_names += (block_names.empty() ? "" : ", ") + b.name;
  // Every block, once: discretisation, Nyquist, stability, rate against the plant's.
  const auto check_block = [&](const BlockConfig& b) {
    if (b.design.empty()) return;
    // A block file that could not be read was reported where it was read.
    if (b.design == "file" && b.a.size() == 0 && b.num.size() == 0) return;
    const std::string pre = b.key + ".";
    if (substeps % b.rate_divisor != 0) {
      L.add(pre + "rate_hz", format_value(b.rate_hz),
            "the block runs at Ts/" + std::to_string(b.rate_divisor) +
                ", which must divide the plant's step Ts/" + std::to_string(substeps) +
                " (plant.substeps = " + std::to_string(substeps) + " must be a multiple of " +
                std::to_string(b.rate_divisor) + ")");
      return;
    }
    if ((b.design == "notch" || b.design == "peak") && b.frequency_hz >= 0.5 * b.rate_hz) {
      L.add(pre + "frequency_hz", format_value(b.frequency_hz),
            "must be below the block's Nyquist frequency rate_hz/2 = " +
                format_value(0.5 * b.rate_hz) + " Hz");
      return;
    }
    if (b.prewarp_hz >= 0.5 * b.rate_hz) {
      L.add(pre + "prewarp_hz", format_value(b.prewarp_hz),
            "must be below the block's Nyquist frequency rate_hz/2 = " +
                format_value(0.5 * b.rate_hz) + " Hz");
      return;
    }
    if ((b.design == "ss" || b.design == "tf" || b.design == "file") && b.dt_s > 0 &&
        !(std::abs(b.dt_s * b.rate_hz - 1.0) <= 1e-9)) {
      L.add(pre + "dt_s", format_value(b.dt_s),
            "must be 0 (continuous) or the block's sample time 1/rate_hz = " +
                format_value(1.0 / b.rate_hz) + " s (to 1e-9 relative)");
      return;
    }
    if (b.den.size() > 0 && b.num.size() > b.den.size()) {
      L.add(b.design == "file" ? pre + "file" : pre + "num",
            std::to_string(b.num.size() - 1) + " > " + std::to_string(b.den.size() - 1),
            "improper: the numerator's degree exceeds the denominator's (a block cannot "
            "respond before its input)");
      return;
    }
    try {
      const DiscreteBlock d = discrete_block(b, fs);
      if (d.sys.nstates() > 16) {
        L.add(b.key, std::to_string(d.sys.nstates()) + " states",
              "a block has at most 16 states (the kernel's fixed size)");
        return;
      }
      double worst = 0;
      const ComplexVector p = poles(d.sys);
      for (Eigen::Index i = 0; i < p.size(); ++i) worst = std::max(worst, std::abs(p(i)));
      // 1e-9: a pole on the unit circle (an integrator at z = 1) computed with rounding.
      if (worst > 1.0 + 1e-9) {
        L.add(b.key, "pole of modulus " + format_value(worst),
              "unstable block: every pole must be inside the unit circle (|z| <= 1; an "
              "integrator at z = 1 is allowed)");
      }
    } catch (const std::invalid_argument& e) {
      L.add(b.key, b.design, std::string("cannot be built: ") + e.what());
    }
  };
  for (const BlockConfig& b : s.blocks) check_block(b);
  std::string lti_names;
  for (const ControllerConfig& c : s.controllers) {
    if (c.is_lti()) lti_names += (lti_names.empty() ? "" : ", ") + c.name;
  }
  for (const ControllerConfig& c : s.controllers) {
    const std::string pre = "controllers." + c.name + ".";
    if (c.is_lti()) {
      check_block(c.block);
      if (c.filters.size() + 1 > static_cast<std::size_t>(kMaxChainBlocks)) {
        L.add(pre + "filters", std::to_string(c.filters.size()) + " filters",
              "at most " + std::to_string(kMaxChainBlocks - 1) +
                  " filters after the controller's own block");
      }
      for (const std::string& f : c.filters) {
        const bool found = std::any_of(s.blocks.begin(), s.blocks.end(),
                                       [&](const BlockConfig& b) { return b.name == f; });
        if (!found) {
          L.add(pre + "filters", "\"" + f + "\"",
                "no [blocks." + f + "] table (blocks: " +
                    (block_names.empty() ? std::string("none") : block_names) + ")");
        }
      }
      continue;
    }
    if (!c.is_plugin()) continue;
    const auto it = std::find_if(s.controllers.begin(), s.controllers.end(),
                                 [&](const ControllerConfig& x) { return x.name == c.feedback; });
    if (it == s.controllers.end() || !it->is_lti()) {
      L.add(pre + "feedback", "\"" + c.feedback + "\"",
            "must name an lti controller of this file (lti controllers: " +
                (lti_names.empty() ? std::string("none") : lti_names) + ")");
      continue;
    }
    if (c.inject == "before_filters" && it->filters.empty()) {
      L.add(pre + "inject", "\"before_filters\"",
            "controllers." + c.feedback +
                " has no filters: inject before_filters needs "
                "filters after its own block (or use plant_input)");
    }
    if (c.learn_from == "feedback") {
      // The blocks before the injection point run at Ts (s is formed once per sample).
      std::vector<const BlockConfig*> before{&it->block};
      if (c.inject == "plant_input") {
        for (const std::string& f : it->filters) {
          for (const BlockConfig& b : s.blocks) {
            if (b.name == f) before.push_back(&b);
          }
        }
      }
      for (const BlockConfig* b : before) {
        if (b->rate_divisor != 1) {
          L.add(pre + "learn_from", "\"feedback\"",
                b->key + " runs at Ts/" + std::to_string(b->rate_divisor) +
                    ": the blocks before the injection point must run at the controller rate "
                    "to form s once per sample (inject before_filters, or learn_from surface)");
        }
      }
    }
  }
}

void check_feedback_loop(LoaderAccess& L, const Scenario& s, const ControllerConfig& c) {
  if (!c.is_lti()) return;  // a plug-in's feedback is an lti controller, checked itself
  try {
    const StateSpace loop = lifted_feedback_loop(s, c);
    const ComplexVector p = poles(loop);
    double worst = 0;
    for (Eigen::Index i = 0; i < p.size(); ++i) worst = std::max(worst, std::abs(p(i)));
    if (!(worst < 1.0)) {
      L.add("controllers." + c.name, "closed-loop pole of modulus " + format_value(worst),
            "the closed loop of this controller on the plant is unstable (every pole of the "
            "loop lifted to the controller rate must be inside the unit circle)");
    }
  } catch (const std::invalid_argument& e) {
    L.add("controllers." + c.name, "", std::string("its loop cannot be built: ") + e.what());
  }
}

}  // namespace detail

namespace {
// The lifted loop's spec of controller c on the scenario (its blocks, the plant at Ts /
// substeps, the sensor delay, the surface's gains).
analysis::LiftedLoopSpec loop_spec(const Scenario& s, const ControllerConfig& c) {
  analysis::LiftedLoopSpec spec;
  spec.plant = discrete_plant(s);
  spec.substeps = s.plant.substeps;
  spec.sensor_delay_samples = s.sensor.delay_samples;
  for (DiscreteBlock& b : controller_blocks(s, c)) {
    spec.blocks.push_back({std::move(b.sys), b.rate_divisor});
  }
  spec.lambda = c.smlc.Lambda;
  spec.gamma = c.smlc.Gamma;
  return spec;
}
}  // namespace

StateSpace lifted_feedback_loop(const Scenario& s, const ControllerConfig& c, InjectionPoint inject,
                                LearningSignal learn) {
  analysis::LiftedLoopSpec spec = loop_spec(s, c);
  spec.inject = inject;
  spec.learn = learn;
  return analysis::lifted_loop(spec);
}

StateSpace lifted_open_loop(const Scenario& s, const ControllerConfig& c) {
  analysis::LiftedLoopSpec spec = loop_spec(s, c);
  spec.open_at_sensor = true;
  const StateSpace l = analysis::lifted_loop(spec);
  return StateSpace(l.A(), l.B().leftCols(1), l.C().topRows(1), l.D().topLeftCorner(1, 1), l.dt());
}

StateSpace lifted_feedback_loop(const Scenario& s, const ControllerConfig& c) {
  if (!c.is_plugin()) {
    return lifted_feedback_loop(s, c, InjectionPoint::kPlantInput, LearningSignal::kFeedback);
  }
  return lifted_feedback_loop(
      s, c,
      c.inject == "before_filters" ? InjectionPoint::kBeforeFilters : InjectionPoint::kPlantInput,
      c.learn_from == "feedback" ? LearningSignal::kFeedback : LearningSignal::kSurface);
}

DiscreteBlock discrete_block(const BlockConfig& b, double fs) {
  DiscreteBlock out;
  out.key = b.key;
  out.rate_divisor = b.rate_divisor;
  const double ts = 1.0 / b.rate_hz;
  const C2dMethod method = parse_c2d_method(b.method);
  TransferFunction g;
  bool continuous_tf = true;
  if (b.design == "pid") {
    g = design::pid(b.kp, b.ki, b.kd, b.tf_s);
  } else if (b.design == "notch") {
    g = design::notch(b.frequency_hz, b.zeta_num, b.zeta_den);
  } else if (b.design == "peak") {
    g = design::peak(b.frequency_hz, b.zeta, b.gain);
  } else if (b.design == "lead_lag") {
    g = design::lead_lag(b.zero_hz, b.pole_hz, b.gain);
  } else if (b.design == "lowpass") {
    g = design::lowpass(b.cutoff_hz, b.order, b.zeta);
  } else if (b.design == "gain") {
    out.sys = smlc::gain(b.k, ts);
    return out;
  } else if (b.design == "ss" || (b.design == "file" && b.num.size() == 0)) {
    const StateSpace sys(b.a, b.b, b.c, b.d, b.dt_s);
    if (sys.ninputs() != 1 || sys.noutputs() != 1) {
      throw std::invalid_argument(std::to_string(sys.ninputs()) + " inputs, " +
                                  std::to_string(sys.noutputs()) +
                                  " outputs: a feedback block is SISO");
    }
    out.sys = b.dt_s > 0 ? StateSpace(b.a, b.b, b.c, b.d, ts) : c2d(sys, ts, method, b.prewarp_hz);
    return out;
  } else {
    g = TransferFunction(b.num, b.den, b.dt_s);
    continuous_tf = b.dt_s == 0;
    if (!continuous_tf) {
      if (!g.is_proper()) throw std::invalid_argument("improper transfer function");
      out.sys = ss(TransferFunction(b.num, b.den, ts));
      return out;
    }
  }
  (void)fs;
  out.sys = ss(design::discretize(g, ts, method, b.prewarp_hz));
  return out;
}

std::vector<DiscreteBlock> controller_blocks(const Scenario& s, const ControllerConfig& c) {
  const ControllerConfig* lti = &c;
  if (c.is_plugin()) {
    lti = nullptr;
    for (const ControllerConfig& x : s.controllers) {
      if (x.name == c.feedback && x.is_lti()) lti = &x;
    }
    if (!lti) {
      throw std::invalid_argument("controllers." + c.name + ".feedback = \"" + c.feedback +
                                  "\": no lti controller of that name");
    }
  }
  std::vector<DiscreteBlock> out;
  if (!lti->is_lti()) return out;
  out.push_back(discrete_block(lti->block, s.sample_rate_hz));
  for (const std::string& f : lti->filters) {
    const auto it = std::find_if(s.blocks.begin(), s.blocks.end(),
                                 [&](const BlockConfig& b) { return b.name == f; });
    if (it == s.blocks.end()) {
      throw std::invalid_argument("controllers." + lti->name + ".filters: no [blocks." + f + "]");
    }
    out.push_back(discrete_block(*it, s.sample_rate_hz));
  }
  return out;
}

}  // namespace smlc::scenario
