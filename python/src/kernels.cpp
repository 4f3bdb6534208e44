// The real-time blocks as Python classes: each with step(e) -> (u, status), step_many(e) (the
// loop in C++ over a float64 array, read in place and written into a new or given array, the
// GIL released), reset(), save_state() -> dict and load_state(dict).
// This file: the SMLC and the PID; blocks.cpp: the LTI controller, RC and AFC; the shared
// reader and methods (and how to add a block): block_binding.hpp.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "block_binding.hpp"
#include "smlc/io/learned_state.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/smlc.hpp"

namespace smlc::python {

namespace {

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
                    "u_limit_a", "allow_undersampled_basis", "max_table_entries", "basis", "H"});
    SmlcConfig c;
    // basis = "hat" (N hats, the paper's law) or "fourier" (H harmonics, N = 2H + 1), as the
    // scenario key of the same name (docs/scenario.md).
    if (const auto basis = r.text("basis")) {
      if (*basis == "fourier") {
        c.basis = BasisKind::kFourier;
      } else if (*basis != "hat") {
        r.add(
            {"basis", "'" + *basis + "'", "must be 'hat' or 'fourier'", Problem::Severity::kError});
      }
    }
    if (c.basis == BasisKind::kFourier) {
      if (r.has("N")) {
        r.add({"N", "given",
               "is the hat basis' size; with basis = 'fourier' give H, the harmonics (N = 2H + 1)",
               Problem::Severity::kError});
      }
      int h = 0;  // absent: H = 0, which find_problems reports under H
      r.integer("H", h);
      // Clamped so that 2H + 1 fits an int; find_problems reports H out of its bounds.
      c.N = 2 * std::clamp(h, 0, kMaxFourierHarmonics + 1) + 1;
    } else if (r.has("H")) {
      r.add({"H", "given", "is the Fourier basis' size: give it with basis = 'fourier'",
             Problem::Severity::kError});
    }
    r.number("K", c.K);
    r.number("Lambda", c.Lambda);
    r.number("Gamma", c.Gamma);
    r.number("Q", c.Q);
    r.number("KL", c.KL);
    if (c.basis == BasisKind::kHat) r.integer("N", c.N);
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

}  // namespace

void bind_kernels(py::module_& m) {
  auto smlc_class = bind_block<Smlc>(
      m, "SMLC",
      "The sliding-mode based learning controller (include/smlc/kernel/smlc.hpp): "
      "u = w~ - K s - Q sgn(s), s = de/dt + Lambda e + Gamma int e, w~ = sum c_i z_i. "
      "SMLC(config, dt, plant='') with config a dict of the keys K, Lambda, Gamma, Q, KL, N, "
      "period_s, sp_s (or sp_over_h), kernel_normalization, lead_samples, boundary_layer, "
      "leakage_per_s, u_limit_a, allow_undersampled_basis, max_table_entries, basis ('hat' or "
      "'fourier') and H (the harmonics of the Fourier basis, N = 2H + 1), or keywords. "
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
