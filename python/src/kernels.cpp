// The real-time blocks as Python classes: each with step(e) -> (u, status), step_many(e) (the
// loop in C++ over a float64 array, read in place and written into a new or given array, the
// GIL released), reset(), save_state() -> dict and load_state(dict).
//
// Adding a block: a wrapper struct (below: Smlc, Pid) with
//   static constexpr const char* kKind;        // the "kind" of its saved state
//   Wrapper(const py::dict& config, double dt) // validates, raises ConfigError with every problem
//   StepResult<double> step(double e) noexcept;  void reset() noexcept;
//   py::dict save_state() const;  void load_state(const py::dict&);
// and one bind_block<Wrapper>(m, "Name", doc) call in bind_kernels(). The config dict reader
// (ConfigReader) reports unknown keys and wrong types with the key, the value and the rule.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "smlc/control/validate.hpp"
#include "smlc/io/learned_state.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/smlc.hpp"

namespace smlc::python {

namespace {

using namespace pybind11::literals;

/// Reads a block's configuration from a dict (and keyword arguments): every unknown key and
/// every value of the wrong type becomes a problem; the block's own validation adds the rest.
class ConfigReader {
 public:
  ConfigReader(const py::dict& config, std::set<std::string> known) : known_(std::move(known)) {
    for (auto item : config) {
      const std::string key = py::str(item.first);
      if (!known_.count(key)) {
        problems_.push_back({key, repr(item.second), "unknown key (known: " + known_list() + ")",
                             Problem::Severity::kError});
        continue;
      }
      values_[key] = py::reinterpret_borrow<py::object>(item.second);
    }
  }
  [[nodiscard]] bool has(const std::string& key) const { return values_.count(key) > 0; }

  void number(const std::string& key, double& out) {
    const auto it = values_.find(key);
    if (it == values_.end()) return;
    const py::object& v = it->second;
    if (py::isinstance<py::bool_>(v) ||
        !(py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v) ||
          py::hasattr(v, "__float__"))) {
      problems_.push_back({key, repr(v), "must be a number", Problem::Severity::kError});
      return;
    }
    out = v.cast<double>();
  }
  template <typename Int>
  void integer(const std::string& key, Int& out) {
    const auto it = values_.find(key);
    if (it == values_.end()) return;
    const py::object& v = it->second;
    if (py::isinstance<py::bool_>(v) || !py::hasattr(v, "__index__")) {
      problems_.push_back({key, repr(v), "must be an integer", Problem::Severity::kError});
      return;
    }
    const auto x = v.cast<long long>();
    if (x < static_cast<long long>(std::numeric_limits<Int>::min()) ||
        x > static_cast<long long>(std::numeric_limits<Int>::max())) {
      problems_.push_back({key, repr(v), "is out of range", Problem::Severity::kError});
      return;
    }
    out = static_cast<Int>(x);
  }
  void boolean(const std::string& key, bool& out) {
    const auto it = values_.find(key);
    if (it == values_.end()) return;
    if (!py::isinstance<py::bool_>(it->second)) {
      problems_.push_back(
          {key, repr(it->second), "must be true or false", Problem::Severity::kError});
      return;
    }
    out = it->second.cast<bool>();
  }
  std::optional<std::string> text(const std::string& key) {
    const auto it = values_.find(key);
    if (it == values_.end()) return std::nullopt;
    if (!py::isinstance<py::str>(it->second)) {
      problems_.push_back({key, repr(it->second), "must be a string", Problem::Severity::kError});
      return std::nullopt;
    }
    return it->second.cast<std::string>();
  }
  void add(Problem p) { problems_.push_back(std::move(p)); }
  /// Raises ConfigError with every error (the reader's and `more`); warns the warnings.
  void finish(const std::vector<Problem>& more, const std::string& what) {
    std::vector<Problem> all = problems_;
    all.insert(all.end(), more.begin(), more.end());
    if (has_errors(all)) {
      std::vector<ProblemRecord> records;
      for (const Problem& p : errors_of(all)) records.push_back(record_of(p));
      throw ConfigErrorEx(what + " (" + std::to_string(records.size()) +
                              (records.size() == 1 ? " problem" : " problems") + "):\n" +
                              join_problems(errors_of(all)),
                          records);
    }
    warn_problems(all);
  }

 private:
  static std::string repr(const py::handle& v) { return py::repr(v); }
  [[nodiscard]] std::string known_list() const {
    std::string s;
    for (const auto& k : known_) s += (s.empty() ? "" : ", ") + k;
    return s;
  }
  std::set<std::string> known_;
  std::map<std::string, py::object> values_;
  std::vector<Problem> problems_;
};

py::dict merged(const py::object& config, const py::kwargs& kwargs) {
  py::dict d;
  if (!config.is_none()) {
    if (!py::isinstance<py::dict>(config)) {
      throw py::type_error("config must be a dict of the block's keys (or None with keywords)");
    }
    for (auto item : config.cast<py::dict>()) d[item.first] = item.second;
  }
  for (auto item : kwargs) d[item.first] = item.second;
  return d;
}

double get_float(const py::dict& d, const char* key) { return d[key].cast<double>(); }

void check_kind(const py::dict& state, const char* kind) {
  if (!state.contains("kind") || state["kind"].cast<std::string>() != kind) {
    throw py::value_error(std::string("load_state: not a saved state of a ") + kind +
                          " block (its 'kind' differs)");
  }
}

// --- the SMLC (include/smlc/kernel/smlc.hpp)
struct Smlc {
  static constexpr const char* kKind = "smlc";
  SlidingModeLearningController<double, 1> ctl;
  std::string plant;  // the plant description its learned state is tagged with

  Smlc(const py::dict& config, double dt, std::string plant_description)
      : plant(std::move(plant_description)) {
    ConfigReader r(config,
                   {"K", "Lambda", "Gamma", "Q", "KL", "N", "period_s", "sp_s", "sp_over_h",
                    "kernel_normalization", "lead_samples", "boundary_layer", "leakage_per_s",
                    "u_limit_a", "allow_undersampled_basis", "max_table_entries"});
    SmlcConfig c;
    r.number("K", c.K);
    r.number("Lambda", c.Lambda);
    r.number("Gamma", c.Gamma);
    r.number("Q", c.Q);
    r.number("KL", c.KL);
    r.integer("N", c.N);
    r.number("period_s", c.period_s);
    r.number("sp_s", c.sp_s);
    r.integer("lead_samples", c.lead_samples);
    r.number("boundary_layer", c.boundary_layer);
    r.number("leakage_per_s", c.leakage_per_s);
    r.number("u_limit_a", c.u_limit_a);
    r.boolean("allow_undersampled_basis", c.allow_undersampled_basis);
    r.integer("max_table_entries", c.max_table_entries);
    if (const auto kn = r.text("kernel_normalization")) {
      if (*kn == "unit_area") {
        c.kernel_normalization = KernelNormalization::kUnitArea;
      } else if (*kn == "peak_one") {
        c.kernel_normalization = KernelNormalization::kPeakOne;
      } else {
        r.add({"kernel_normalization", "'" + *kn + "'", "must be 'unit_area' or 'peak_one'",
               Problem::Severity::kError});
      }
    }
    if (r.has("sp_over_h")) {
      double sp_over_h = 0;
      r.number("sp_over_h", sp_over_h);
      if (r.has("sp_s")) {
        r.add({"sp_over_h", format_value(sp_over_h), "give sp_s or sp_over_h, not both",
               Problem::Severity::kError});
      } else if (!(std::isfinite(sp_over_h) && sp_over_h >= 0)) {
        r.add({"sp_over_h", format_value(sp_over_h),
               "must be a finite number >= 0 (the kernel span in knot spacings h = T/N)",
               Problem::Severity::kError});
      } else if (c.N > 0) {
        c.sp_s = sp_over_h * c.period_s / c.N;  // as the scenario loader resolves it
      }
    }
    r.finish(find_problems(c, dt), "invalid SMLC configuration");
    if (ctl.init(c, dt) != InitStatus::kOk) {
      throw std::logic_error("smlc: SMLC init refused a validated configuration");
    }
  }
  [[nodiscard]] StepResult<double> step(double e) noexcept { return ctl.step(e); }
  void reset() noexcept { ctl.reset(); }
  // The learned-state text of the io layer (io/learned_state.hpp): checksummed, and refused on
  // load by another controller (N, dt, gains, plant), the period change carried over.
  [[nodiscard]] py::dict save_state() const {
    py::dict d;
    d["kind"] = kKind;
    d["text"] = io::serialize_learned_state(io::capture_learned_state(ctl, plant));
    return d;
  }
  void load_state(const py::dict& d) {
    check_kind(d, kKind);
    std::string note;
    try {
      const io::LearnedState saved =
          io::parse_learned_state(d["text"].cast<std::string>(), "saved state");
      const io::LearnedState current = io::capture_learned_state(ctl, plant);
      note = io::check_compatible(saved, current, "saved state");
      const std::string clock_note = io::apply_learned_state(saved, ctl);
      if (!clock_note.empty()) note += (note.empty() ? "" : "; ") + clock_note;
    } catch (const io::LearnedStateError& e) {
      throw py::value_error(std::string("load_state: ") + e.what());  // controller untouched
    }
    if (!note.empty() && PyErr_WarnEx(PyExc_UserWarning, note.c_str(), 1) != 0) {
      throw py::error_already_set();
    }
  }
};

// --- the PD / PID of Section 3 (include/smlc/kernel/pid.hpp)
struct Pid {
  static constexpr const char* kKind = "pid";
  PidController<double> ctl;

  Pid(const py::dict& config, double dt) {
    ConfigReader r(config, {"K", "Lambda", "Gamma", "u_limit_a"});
    PidConfig c;
    r.number("K", c.K);
    r.number("Lambda", c.Lambda);
    r.number("Gamma", c.Gamma);
    r.number("u_limit_a", c.u_limit_a);
    r.finish(find_problems(c, dt), "invalid PID configuration");
    if (ctl.init(c, dt) != InitStatus::kOk) {
      throw std::logic_error("smlc: PID init refused a validated configuration");
    }
  }
  [[nodiscard]] StepResult<double> step(double e) noexcept { return ctl.step(e); }
  void reset() noexcept { ctl.reset(); }
  [[nodiscard]] py::dict save_state() const {
    py::dict d;
    d["kind"] = kKind;
    d["e_prev"] = ctl.surface().e_prev;
    d["integral"] = ctl.surface().integral;
    d["restart_derivative"] = static_cast<bool>(ctl.surface().restart_derivative);
    d["u_hold"] = ctl.u_hold();
    d["s_hold"] = ctl.s_hold();
    return d;
  }
  void load_state(const py::dict& d) {
    check_kind(d, kKind);
    auto& s = ctl.surface();
    const double e_prev = get_float(d, "e_prev"), integral = get_float(d, "integral");
    const double u_hold = get_float(d, "u_hold"), s_hold = get_float(d, "s_hold");
    const bool restart = d["restart_derivative"].cast<bool>();
    s.e_prev = e_prev;
    s.integral = integral;
    s.restart_derivative = restart;
    ctl.set_holds(u_hold, s_hold);
  }
};

using InArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// The methods every block has (the header comment's contract).
template <typename Block>
void def_block_methods(py::class_<Block>& c) {
  c.def(
      "step",
      [](Block& b, double e) {
        const StepResult<double> r = b.step(e);
        return py::make_tuple(r.u, static_cast<int>(r.status));
      },
      "e"_a,
      "One sample: e (um) -> (u in A, status: 0 ok, 1 non-finite input, 2 saturated). "
      "Real-time kernel call; in Python about a microsecond per call: use step_many for arrays.");
  c.def(
      "step_many",
      [](Block& b, const InArray& e, const py::object& u_out, const py::object& status_out) {
        if (e.ndim() != 1) throw py::value_error("step_many: e must be a 1-D array of samples");
        const py::ssize_t n = e.shape(0);
        // A given output array is written in place: it must be exactly what it will hold.
        auto output = [n](const py::object& given, auto type_tag, const char* name) {
          using T = decltype(type_tag);
          if (given.is_none()) return py::array(py::array_t<T>(n));
          if (!py::isinstance<py::array_t<T>>(given)) {  // dtype T exactly (no conversion)
            throw py::value_error(std::string("step_many: ") + name + " must be a numpy array " +
                                  "of dtype " + std::string(py::str(py::dtype::of<T>())));
          }
          py::array a = py::reinterpret_borrow<py::array>(given);
          if (a.ndim() != 1 || a.shape(0) != n || !(a.flags() & py::array::c_style) ||
              !a.writeable()) {
            throw py::value_error(std::string("step_many: ") + name +
                                  " must be a writeable contiguous 1-D array of len(e)");
          }
          return a;
        };
        py::array u = output(u_out, double{}, "u_out");
        py::array st = output(status_out, std::uint8_t{}, "status_out");
        const double* in = e.data();
        auto* uo = static_cast<double*>(u.mutable_data());
        auto* so = static_cast<std::uint8_t*>(st.mutable_data());
        {
          py::gil_scoped_release unlocked;
          for (py::ssize_t k = 0; k < n; ++k) {
            const StepResult<double> r = b.step(in[k]);
            uo[k] = r.u;
            so[k] = static_cast<std::uint8_t>(r.status);
          }
        }
        return py::make_tuple(u, st);
      },
      "e"_a, "u_out"_a = py::none(), "status_out"_a = py::none(),
      "step() over a 1-D array in one C++ loop: returns (u, status) arrays (float64, uint8). "
      "A contiguous float64 e is read in place; u_out / status_out, when given, are written in "
      "place (no allocation).");
  c.def("reset", &Block::reset, "Back to the initial state (learned state, memories, phase)");
  c.def("save_state", &Block::save_state,
        "The block's state as a dict of plain values (picklable, JSON-able)");
  c.def("load_state", &Block::load_state, "state"_a,
        "Restores a save_state() dict; raises ValueError for another block's state");
}

template <typename Block>
py::class_<Block> bind_block(py::module_& m, const char* name, const char* doc) {
  py::class_<Block> c(m, name, doc);
  def_block_methods(c);
  return c;
}

}  // namespace

void bind_kernels(py::module_& m) {
  auto smlc_class = bind_block<Smlc>(
      m, "SMLC",
      "The sliding-mode based learning controller (include/smlc/kernel/smlc.hpp): "
      "u = w~ - K s - Q sgn(s), s = de/dt + Lambda e + Gamma int e, w~ = sum c_i z_i. "
      "SMLC(config, dt, plant='') with config a dict of the keys K, Lambda, Gamma, Q, KL, N, "
      "period_s, sp_s (or sp_over_h), kernel_normalization, lead_samples, boundary_layer, "
      "leakage_per_s, u_limit_a, allow_undersampled_basis, max_table_entries (or keywords). "
      "Raises smlc.ConfigError with every problem.");
  smlc_class
      .def(py::init([](const py::object& config, double dt, const std::string& plant,
                       const py::kwargs& kw) { return Smlc(merged(config, kw), dt, plant); }),
           "config"_a = py::none(), "dt"_a, "plant"_a = "")
      .def(
          "step_detail",
          [](Smlc& b, double e) {
            const StepResult<double> r = b.step(e);
            return py::make_tuple(r.u, r.s, r.w, static_cast<int>(r.status));
          },
          "e"_a, "One sample: (u in A, s in um/s, w~ in A, status)")
      .def_property_readonly("coefficients",
                             [](const Smlc& b) {
                               const auto c = b.ctl.coefficients();
                               return std::vector<double>(c.begin(), c.end());
                             })
      .def_property_readonly("phase_fraction", [](const Smlc& b) { return b.ctl.phase_fraction(); })
      .def_property_readonly("dt", [](const Smlc& b) { return b.ctl.sample_time_s(); })
      .def(
          "change_period", [](Smlc& b, double period_s) { return b.ctl.change_period(period_s); },
          "period_s"_a, "A new learning period T (s); False (nothing changed) when refused");

  bind_block<Pid>(m, "PID",
                  "The PD / PID of Section 3: u = -K (de/dt + Lambda e + Gamma int e), through "
                  "the SMLC's own expression (bit-equal to the SMLC with learning and switching "
                  "off). PID(config, dt) with the keys K, Lambda, Gamma, u_limit_a (or keywords).")
      .def(py::init([](const py::object& config, double dt, const py::kwargs& kw) {
             return Pid(merged(config, kw), dt);
           }),
           "config"_a = py::none(), "dt"_a);
}

}  // namespace smlc::python
