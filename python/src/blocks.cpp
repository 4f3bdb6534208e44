// The LTI feedback controller (kernel/lti_controller.hpp: a chain of discrete blocks, each at
// its own rate), the plug-in repetitive controller (kernel/repetitive.hpp) and adaptive
// feedforward cancellation (kernel/afc.hpp) as Python classes, with the methods of every block
// (block_binding.hpp). Configurations are validated by the library (control/validate_peers.hpp
// for RC and AFC): every problem raised at once as smlc.ConfigError.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "block_binding.hpp"
#include "smlc/control/validate_peers.hpp"
#include "smlc/kernel/afc.hpp"
#include "smlc/kernel/lti_controller.hpp"
#include "smlc/kernel/repetitive.hpp"
#include "smlc/lti/lti.hpp"

namespace smlc::python {

namespace {

std::vector<double> doubles(const py::handle& list, const char* what) {
  try {
    return list.cast<std::vector<double>>();
  } catch (const py::cast_error&) {
    throw py::value_error(std::string("load_state: ") + what + " must be a list of numbers");
  }
}

// --- the LTI feedback controller u = -C(z) e
struct LtiCtl {
  static constexpr const char* kKind = "lti";
  using Controller = LtiController<double>;  // up to 8 blocks of up to 16 states
  static constexpr int kMaxBlocks = 8, kMaxStates = 16;
  Controller ctl;
  std::vector<int> divisors;

  // blocks: one system or a list, each a discrete StateSpace or TransferFunction whose sample
  // time is dt / M for an integer rate divisor M that divides substeps.
  LtiCtl(const py::object& blocks, double dt, int substeps) {
    std::vector<py::object> given;
    if (py::isinstance<py::list>(blocks) || py::isinstance<py::tuple>(blocks)) {
      for (auto b : blocks) given.push_back(py::reinterpret_borrow<py::object>(b));
    } else {
      given.push_back(blocks);
    }
    std::vector<Problem> problems;
    auto bad = [&problems](std::string key, std::string value, std::string rule) {
      problems.push_back(
          {std::move(key), std::move(value), std::move(rule), Problem::Severity::kError});
    };
    const bool dt_ok = std::isfinite(dt) && dt > 0;
    if (!dt_ok) bad("dt", format_value(dt), "must be a finite number > 0 s (the controller's Ts)");
    if (substeps < 1 || substeps > kMaxRateDivisor) {
      bad("substeps", std::to_string(substeps),
          "must be an integer in 1.." + std::to_string(kMaxRateDivisor) +
              " (plant substeps per controller sample)");
    }
    if (given.empty() || given.size() > static_cast<std::size_t>(kMaxBlocks)) {
      bad("blocks", std::to_string(given.size()) + " blocks",
          "must hold 1.." + std::to_string(kMaxBlocks) + " discrete systems");
    }
    std::vector<Controller::Block> kernel_blocks;
    for (std::size_t i = 0; i < given.size() && i < static_cast<std::size_t>(kMaxBlocks); ++i) {
      const std::string key = "blocks[" + std::to_string(i) + "]";
      StateSpace sys;
      if (py::isinstance<StateSpace>(given[i])) {
        sys = given[i].cast<StateSpace>();
      } else if (py::isinstance<TransferFunction>(given[i])) {
        sys = ss(given[i].cast<TransferFunction>());
      } else {
        bad(key, std::string(py::repr(given[i])), "must be an smlc StateSpace or TransferFunction");
        continue;
      }
      if (!sys.is_discrete()) {
        bad(key + ".dt", "0", "is continuous: discretise it first (smlc.c2d(sys, dt / M, method))");
        continue;
      }
      if (sys.ninputs() != 1 || sys.noutputs() != 1 || sys.nstates() > kMaxStates) {
        bad(key,
            std::to_string(sys.nstates()) + " states, " + std::to_string(sys.ninputs()) +
                " inputs, " + std::to_string(sys.noutputs()) + " outputs",
            "must be SISO with at most " + std::to_string(kMaxStates) + " states");
        continue;
      }
      if (!dt_ok) continue;
      const double ratio = dt / sys.dt();
      const double m = std::round(ratio);
      if (!(std::abs(ratio - m) <= 1e-9 * ratio) || m < 1 || m > kMaxRateDivisor || substeps < 1 ||
          static_cast<int>(m) > substeps || substeps % static_cast<int>(m) != 0) {
        bad(key + ".dt", format_value(sys.dt()),
            "must be dt / M for an integer rate divisor M dividing substeps = " +
                std::to_string(substeps) + " (dt = " + format_value(dt) + " s)");
        continue;
      }
      Controller::Block k;
      if (k.init(sys.A(), sys.B(), sys.C(), sys.D(), static_cast<int>(m)) != InitStatus::kOk) {
        bad(key, "", "the kernel block refuses it (non-finite entries)");
        continue;
      }
      kernel_blocks.push_back(k);
      divisors.push_back(static_cast<int>(m));
    }
    if (has_errors(problems)) raise_problems(problems, "invalid LTI controller");
    if (ctl.init(kernel_blocks, substeps) != InitStatus::kOk) {
      throw std::logic_error("smlc: the LTI controller refused a validated chain");
    }
  }
  [[nodiscard]] StepResult<double> step(double e) noexcept { return ctl.step(e); }
  [[nodiscard]] double step_substep(int j) noexcept { return ctl.step_substep(j); }
  [[nodiscard]] int substeps() const noexcept { return ctl.substeps(); }
  void reset() noexcept { ctl.reset(); }
  // At a sample boundary the blocks' states and the controller's holds are the whole state.
  [[nodiscard]] py::dict save_state() const {
    py::list states;
    for (int b = 0; b < ctl.chain().size(); ++b) {
      const auto& blk = ctl.chain().block(b);
      states.append(std::vector<double>(blk.state().begin(), blk.state().begin() + blk.states()));
    }
    py::dict d;
    d["kind"] = kKind;
    d["states"] = states;
    d["u_hold"] = ctl.held_output();
    d["e_hold"] = ctl.held_error();
    return d;
  }
  void load_state(const py::dict& d) {
    check_kind(d, kKind);
    const auto states = d["states"].cast<py::list>();
    if (static_cast<int>(states.size()) != ctl.chain().size()) {
      throw py::value_error("load_state: " + std::to_string(states.size()) +
                            " block states for a chain of " + std::to_string(ctl.chain().size()));
    }
    std::vector<std::vector<double>> x;
    for (int b = 0; b < ctl.chain().size(); ++b) {
      x.push_back(doubles(states[static_cast<std::size_t>(b)], "states[i]"));
      if (static_cast<int>(x.back().size()) != ctl.chain().block(b).states()) {
        throw py::value_error("load_state: states[" + std::to_string(b) + "] has " +
                              std::to_string(x.back().size()) + " values for a block of " +
                              std::to_string(ctl.chain().block(b).states()) + " states");
      }
    }
    const double u_hold = get_float(d, "u_hold"), e_hold = get_float(d, "e_hold");
    for (int b = 0; b < ctl.chain().size(); ++b) {
      auto& s = ctl.chain().block(b).state();
      for (std::size_t i = 0; i < x[static_cast<std::size_t>(b)].size(); ++i) {
        s[i] = x[static_cast<std::size_t>(b)][i];
      }
    }
    ctl.set_holds(u_hold, e_hold);
  }
};

// --- the repetitive controller
struct Rc {
  static constexpr const char* kKind = "rc";
  RepetitiveController<double> ctl;

  Rc(const py::dict& config, double dt) {
    ConfigReader r(
        config, {"period_s", "kr", "lead_samples", "q_half_order", "q_cutoff_hz", "max_samples"});
    RepetitiveConfig c;
    r.number("period_s", c.period_s);
    r.number("kr", c.kr);
    r.integer("lead_samples", c.lead_samples);
    r.integer("q_half_order", c.q_half_order);
    r.number("q_cutoff_hz", c.q_cutoff_hz);
    r.integer("max_samples", c.max_samples);
    r.finish(find_problems(c, dt), "invalid repetitive controller configuration");
    if (ctl.init(c, dt) != InitStatus::kOk) {
      throw std::logic_error("smlc: RC init refused a validated configuration");
    }
  }
  [[nodiscard]] StepResult<double> step(double e) noexcept { return ctl.step(e); }
  void reset() noexcept { ctl.reset(); }
  [[nodiscard]] py::dict save_state() const {
    py::dict d;
    d["kind"] = kKind;
    d["period_samples"] = ctl.period_samples();
    d["sample_count"] = ctl.sample_count();
    d["memory"] = std::vector<double>(ctl.memory().begin(), ctl.memory().end());
    return d;
  }
  void load_state(const py::dict& d) {
    check_kind(d, kKind);
    const std::vector<double> v = doubles(d["memory"], "memory");
    const auto n = d["period_samples"].cast<std::int64_t>();
    const auto k = d["sample_count"].cast<std::int64_t>();
    if (n != ctl.period_samples() || v.size() != ctl.memory().size() || k < 0) {
      throw py::value_error("load_state: a state of an RC of " + std::to_string(n) +
                            " samples per period (" + std::to_string(v.size()) +
                            " memory values) for one of " + std::to_string(ctl.period_samples()) +
                            " (" + std::to_string(ctl.memory().size()) + ")");
    }
    std::copy(v.begin(), v.end(), ctl.memory().begin());
    ctl.set_sample_count(k);
  }
};

// --- adaptive feedforward cancellation
struct Afc {
  static constexpr const char* kKind = "afc";
  AdaptiveFeedforwardController<double> ctl;

  Afc(const py::dict& config, double dt) {
    ConfigReader r(config, {"period_s", "harmonics"});
    AfcConfig c;
    r.number("period_s", c.period_s);
    if (const auto list = r.raw("harmonics")) {
      if (!py::isinstance<py::list>(*list) && !py::isinstance<py::tuple>(*list)) {
        r.add({"harmonics", std::string(py::repr(*list)),
               "must be a list of dicts {order, mu, phase_rad}", Problem::Severity::kError});
      } else {
        c.count = static_cast<int>(py::len(*list));
        int i = 0;
        for (auto item : *list) {
          const std::string pre = "harmonics[" + std::to_string(i) + "]";
          if (!py::isinstance<py::dict>(item)) {
            r.add({pre, std::string(py::repr(item)), "must be a dict {order, mu, phase_rad}",
                   Problem::Severity::kError});
          } else if (i < kMaxAfcHarmonics) {
            ConfigReader h(item.cast<py::dict>(), {"order", "mu", "phase_rad"});
            AfcHarmonic& hc = c.harmonics[static_cast<std::size_t>(i)];
            h.integer("order", hc.order);
            h.number("mu", hc.mu);
            h.number("phase_rad", hc.phase_rad);
            for (Problem p : h.problems()) {
              p.key = pre + "." + p.key;
              r.add(std::move(p));
            }
          }
          ++i;
        }
      }
    }  // absent: count 0, which find_problems reports under "harmonics"
    r.finish(find_problems(c, dt), "invalid AFC configuration");
    if (ctl.init(c, dt) != InitStatus::kOk) {
      throw std::logic_error("smlc: AFC init refused a validated configuration");
    }
  }
  [[nodiscard]] StepResult<double> step(double e) noexcept { return ctl.step(e); }
  void reset() noexcept { ctl.reset(); }
  [[nodiscard]] py::dict save_state() const {
    const int n = ctl.config().count;
    const auto& a = ctl.cos_coefficients();
    const auto& b = ctl.sin_coefficients();
    const PhaseClock::Raw raw = ctl.clock().raw();
    py::dict clock;
    clock["rational"] = raw.rational;
    clock["p"] = raw.p;
    clock["q"] = raw.q;
    clock["residue"] = raw.residue;
    clock["acc"] = raw.acc;
    clock["inc"] = raw.inc;
    py::dict d;
    d["kind"] = kKind;
    d["cos"] = std::vector<double>(a.begin(), a.begin() + n);
    d["sin"] = std::vector<double>(b.begin(), b.begin() + n);
    d["clock"] = clock;
    return d;
  }
  void load_state(const py::dict& d) {
    check_kind(d, kKind);
    const int n = ctl.config().count;
    const std::vector<double> a = doubles(d["cos"], "cos"), b = doubles(d["sin"], "sin");
    const auto clock = d["clock"].cast<py::dict>();
    PhaseClock::Raw raw{};
    raw.rational = clock["rational"].cast<bool>();
    raw.p = clock["p"].cast<std::uint64_t>();
    raw.q = clock["q"].cast<std::uint64_t>();
    raw.residue = clock["residue"].cast<std::uint64_t>();
    raw.acc = clock["acc"].cast<std::uint64_t>();
    raw.inc = clock["inc"].cast<std::uint64_t>();
    const PhaseClock::Raw now = ctl.clock().raw();
    if (static_cast<int>(a.size()) != n || static_cast<int>(b.size()) != n ||
        raw.rational != now.rational || raw.p != now.p || raw.q != now.q || raw.inc != now.inc ||
        (raw.rational && raw.residue >= raw.p)) {
      throw py::value_error(
          "load_state: the state of another AFC (harmonics, or period and sample time differ)");
    }
    std::copy(a.begin(), a.end(), ctl.cos_coefficients().begin());
    std::copy(b.begin(), b.end(), ctl.sin_coefficients().begin());
    ctl.clock().set_raw(raw);
  }
};

}  // namespace

void bind_blocks(py::module_& m) {
  bind_block<LtiCtl>(
      m, "LtiController",
      "The feedback law u = -C(z) e of a chain C of discrete LTI blocks in series "
      "(kernel/lti_controller.hpp; DESIGN.md's sign: C designed with positive gains is a "
      "negative feedback). LtiController(blocks, dt, substeps=1): blocks one system or a list "
      "(StateSpace or TransferFunction, discrete), block i at sample time dt / M_i with M_i "
      "dividing substeps (the plant substeps per controller sample): a notch at Ts/2 has "
      "dt = Ts/2 with substeps = 2. Each block steps at its own rate and holds its output in "
      "between. Raises smlc.ConfigError with every problem.")
      .def(py::init([](const py::object& blocks, double dt, int substeps) {
             return LtiCtl(blocks, dt, substeps);
           }),
           "blocks"_a, "dt"_a, "substeps"_a = 1)
      .def("step_substep", &LtiCtl::step_substep, "j"_a,
           "Substep j = 1..substeps-1 of the sample step() began (its error held): the u of that "
           "substep (A)")
      .def_property_readonly("substeps", &LtiCtl::substeps)
      .def_property_readonly("rate_divisors", [](const LtiCtl& c) { return c.divisors; });

  bind_block<Rc>(
      m, "RC",
      "The plug-in repetitive controller (kernel/repetitive.hpp, docs/controllers.md): "
      "v[i] = w[i] + kr e[i + k], w[k] = sum_j q_j v[k - N + j], N = round(T/dt). "
      "RC(config, dt) with the keys period_s, kr, lead_samples (k), q_half_order (m: 2m + 1 "
      "taps, 0 = Q = 1), q_cutoff_hz, max_samples (or keywords). Added to the error a baseline "
      "controller sees (u = -C(e + w)). Raises smlc.ConfigError with every problem.",
      "One sample: e (um) -> (w, the learned correction in um, status: 0 ok, 1 non-finite "
      "input). Real-time kernel call: use step_many for arrays.")
      .def(py::init([](const py::object& config, double dt, const py::kwargs& kw) {
             return Rc(merged(config, kw), dt);
           }),
           "config"_a = py::none(), "dt"_a)
      .def_property_readonly("period_samples", [](const Rc& r) { return r.ctl.period_samples(); })
      .def_property_readonly(
          "taps",
          [](const Rc& r) { return std::vector<double>(r.ctl.taps().begin(), r.ctl.taps().end()); })
      .def_property_readonly("memory_bytes", [](const Rc& r) { return r.ctl.memory_bytes(); });

  bind_block<Afc>(
      m, "AFC",
      "Adaptive feedforward cancellation of selected harmonics (kernel/afc.hpp, "
      "docs/controllers.md): w = sum_h a_h cos(theta_h) + b_h sin(theta_h), the coefficients "
      "updated by -mu_h e cos/sin(theta_h + phi_h). AFC(config, dt) with the keys period_s and "
      "harmonics = [{'order': n, 'mu': mu, 'phase_rad': phi}, ...] (or keywords). Raises "
      "smlc.ConfigError with every problem.",
      "One sample: e -> (w, the cancelling signal in e's unit, status: 0 ok, 1 non-finite "
      "input). Real-time kernel call: use step_many for arrays.")
      .def(py::init([](const py::object& config, double dt, const py::kwargs& kw) {
             return Afc(merged(config, kw), dt);
           }),
           "config"_a = py::none(), "dt"_a)
      .def_property_readonly("cos_coefficients",
                             [](const Afc& a) {
                               const auto& c = a.ctl.cos_coefficients();
                               return std::vector<double>(c.begin(),
                                                          c.begin() + a.ctl.config().count);
                             })
      .def_property_readonly("sin_coefficients",
                             [](const Afc& a) {
                               const auto& c = a.ctl.sin_coefficients();
                               return std::vector<double>(c.begin(),
                                                          c.begin() + a.ctl.config().count);
                             })
      .def_property_readonly("memory_bytes", [](const Afc& a) { return a.ctl.memory_bytes(); });
}

}  // namespace smlc::python
