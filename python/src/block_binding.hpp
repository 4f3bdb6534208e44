// The Python side of a real-time block: the configuration dict reader (every unknown key and
// wrong type a problem, raised as ConfigError with the block's own validation) and the methods
// every block class has (step, step_many, reset, save_state, load_state). Used by kernels.cpp
// (SMLC, PID) and blocks.cpp (the LTI controller, RC, AFC).
//
// Adding a block: a wrapper struct with
//   static constexpr const char* kKind;        // the "kind" of its saved state
//   Wrapper(const py::dict& config, double dt) // validates, raises ConfigError with every problem
//   StepResult<double> step(double e) noexcept;  void reset() noexcept;
//   py::dict save_state() const;  void load_state(const py::dict&);
// and one bind_block<Wrapper>(m, "Name", doc) call.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "smlc/control/validate.hpp"
#include "smlc/kernel/status.hpp"

namespace smlc::python {

using namespace pybind11::literals;

/// Raises ConfigError with every error of `problems`, after `what`.
[[noreturn]] inline void raise_problems(const std::vector<Problem>& problems,
                                        const std::string& what) {
  std::vector<ProblemRecord> records;
  for (const Problem& p : errors_of(problems)) records.push_back(record_of(p));
  throw ConfigErrorEx(what + " (" + std::to_string(records.size()) +
                          (records.size() == 1 ? " problem" : " problems") + "):\n" +
                          join_problems(errors_of(problems)),
                      records);
}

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
  /// The value of `key` as given (for lists and tables the reader does not type), if any.
  [[nodiscard]] std::optional<py::object> raw(const std::string& key) const {
    const auto it = values_.find(key);
    if (it == values_.end()) return std::nullopt;
    return it->second;
  }
  void add(Problem p) { problems_.push_back(std::move(p)); }
  /// The reader's own problems so far (for a nested table's reader).
  [[nodiscard]] const std::vector<Problem>& problems() const noexcept { return problems_; }
  /// Raises ConfigError with every error (the reader's and `more`); warns the warnings.
  void finish(const std::vector<Problem>& more, const std::string& what) {
    std::vector<Problem> all = problems_;
    all.insert(all.end(), more.begin(), more.end());
    if (has_errors(all)) raise_problems(all, what);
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

inline py::dict merged(const py::object& config, const py::kwargs& kwargs) {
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

inline double get_float(const py::dict& d, const char* key) { return d[key].cast<double>(); }

inline void check_kind(const py::dict& state, const char* kind) {
  if (!state.contains("kind") || state["kind"].cast<std::string>() != kind) {
    throw py::value_error(std::string("load_state: not a saved state of a ") + kind +
                          " block (its 'kind' differs)");
  }
}

using InArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// Plant substeps per controller sample of a block: its substeps() when it has one (the LTI
/// controller with blocks at Ts/M), else 1.
template <typename Block>
int substeps_of(const Block& b) {
  if constexpr (requires { b.substeps(); }) {
    return b.substeps();
  } else {
    return 1;
  }
}

/// The methods every block has (the header comment's contract). `step_doc` says what u is.
template <typename Block>
void def_block_methods(py::class_<Block>& c, const char* step_doc) {
  c.def(
      "step",
      [](Block& b, double e) {
        const StepResult<double> r = b.step(e);
        return py::make_tuple(r.u, static_cast<int>(r.status));
      },
      "e"_a, step_doc);
  c.def(
      "step_many",
      [](Block& b, const InArray& e, const py::object& u_out, const py::object& status_out) {
        if (e.ndim() != 1) throw py::value_error("step_many: e must be a 1-D array of samples");
        const py::ssize_t n = e.shape(0);
        const int substeps = substeps_of(b);
        // A given output array is written in place: it must be exactly what it will hold.
        auto output = [n](const py::object& given, auto type_tag, const char* name, int cols) {
          using T = decltype(type_tag);
          if (given.is_none()) {
            return cols == 1 ? py::array(py::array_t<T>(n))
                             : py::array(py::array_t<T>({n, py::ssize_t{cols}}));
          }
          if (!py::isinstance<py::array_t<T>>(given)) {  // dtype T exactly (no conversion)
            throw py::value_error(std::string("step_many: ") + name + " must be a numpy array " +
                                  "of dtype " + std::string(py::str(py::dtype::of<T>())));
          }
          py::array a = py::reinterpret_borrow<py::array>(given);
          const bool shape_ok = cols == 1 ? a.ndim() == 1 && a.shape(0) == n
                                          : a.ndim() == 2 && a.shape(0) == n && a.shape(1) == cols;
          if (!shape_ok || !(a.flags() & py::array::c_style) || !a.writeable()) {
            throw py::value_error(
                std::string("step_many: ") + name + " must be a writeable " +
                (cols == 1 ? std::string("contiguous 1-D array of len(e)")
                           : "contiguous array of shape (len(e), " + std::to_string(cols) + ")"));
          }
          return a;
        };
        py::array u = output(u_out, double{}, "u_out", substeps);
        py::array st = output(status_out, std::uint8_t{}, "status_out", 1);
        const double* in = e.data();
        auto* uo = static_cast<double*>(u.mutable_data());
        auto* so = static_cast<std::uint8_t*>(st.mutable_data());
        {
          py::gil_scoped_release unlocked;
          for (py::ssize_t k = 0; k < n; ++k) {
            const StepResult<double> r = b.step(in[k]);
            so[k] = static_cast<std::uint8_t>(r.status);
            if constexpr (requires { b.step_substep(1); }) {
              uo[k * substeps] = r.u;
              for (int j = 1; j < substeps; ++j) uo[k * substeps + j] = b.step_substep(j);
            } else {
              uo[k] = r.u;
            }
          }
        }
        return py::make_tuple(u, st);
      },
      "e"_a, "u_out"_a = py::none(), "status_out"_a = py::none(),
      "step() over a 1-D array in one C++ loop: returns (u, status) arrays (float64, uint8); u "
      "has shape (len(e), substeps) for a multirate block (every substep's u), else (len(e),). "
      "A contiguous float64 e is read in place; u_out / status_out, when given, are written in "
      "place (no allocation).");
  c.def("reset", &Block::reset, "Back to the initial state (learned state, memories, phase)");
  c.def("save_state", &Block::save_state,
        "The block's state as a dict of plain values (picklable, JSON-able)");
  c.def("load_state", &Block::load_state, "state"_a,
        "Restores a save_state() dict; raises ValueError for another block's state");
}

/// step()'s text for a feedback controller (u is the actuator's current).
inline constexpr const char* kFeedbackStepDoc =
    "One sample: e (um) -> (u in A, status: 0 ok, 1 non-finite input, 2 saturated). "
    "Real-time kernel call; in Python about a microsecond per call: use step_many for arrays.";

template <typename Block>
py::class_<Block> bind_block(py::module_& m, const char* name, const char* doc,
                             const char* step_doc = kFeedbackStepDoc) {
  py::class_<Block> c(m, name, doc);
  def_block_methods(c, step_doc);
  return c;
}

}  // namespace smlc::python
