// The linear-systems toolkit (include/smlc/lti/lti.hpp) with python-control's names. The
// argument normalisation python-control users expect (scalars and lists for matrices, omega in
// rad/s, unpacking of results) is in python/smlc/lti.py; this file binds the C++ functions as
// they are. std::invalid_argument (bad input) arrives in Python as ValueError.
#include "smlc/lti/lti.hpp"

#include <pybind11/complex.h>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <sstream>

#include "bindings.hpp"
#include "smlc/io/results.hpp"
#include "smlc/lti/design.hpp"

namespace smlc::python {

namespace {

using namespace pybind11::literals;

std::string repr(const StateSpace& s) {
  std::ostringstream o;
  o << "StateSpace(nstates=" << s.nstates() << ", ninputs=" << s.ninputs()
    << ", noutputs=" << s.noutputs() << ", dt=" << io::shortest(s.dt()) << ")";
  return o.str();
}

std::string poly_text(const Vector& p) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < p.size(); ++i) out += (i ? ", " : "") + io::shortest(p[i]);
  return out + "]";
}

std::string repr(const TransferFunction& t) {
  return "TransferFunction(num=" + poly_text(t.num()) + ", den=" + poly_text(t.den()) +
         ", dt=" + io::shortest(t.dt()) + ")";
}

py::dict margins_dict(const StabilityMargins& s) {
  py::dict d;
  d["gain_margin"] = s.gain_margin;
  d["gain_margin_db"] = s.gain_margin_db;
  d["gm_freq_hz"] = s.gm_freq_hz;
  d["phase_margin_deg"] = s.phase_margin_deg;
  d["pm_freq_hz"] = s.pm_freq_hz;
  d["crossover_hz"] = s.crossover_hz;
  d["crossings_hz"] = s.crossings_hz;
  d["peak_sensitivity"] = s.peak_sensitivity;
  d["peak_sensitivity_hz"] = s.peak_sensitivity_hz;
  return d;
}

py::tuple time_response_tuple(const TimeResponse& r) {
  return py::make_tuple(r.time, r.outputs, r.states, r.inputs);
}

}  // namespace

void bind_lti(py::module_& m) {
  py::class_<StateSpace>(m, "StateSpace",
                         "x' = A x + B u, y = C x + D u (dt == 0: continuous) or "
                         "x[k+1] = A x[k] + B u[k] (dt > 0: discrete, sample time dt in s). "
                         "Make one with smlc.ss().")
      .def(py::init<Matrix, Matrix, Matrix, Matrix, double>(), "A"_a, "B"_a, "C"_a, "D"_a,
           "dt"_a = 0.0)
      .def_property_readonly("A", [](const StateSpace& s) { return Matrix(s.A()); })
      .def_property_readonly("B", [](const StateSpace& s) { return Matrix(s.B()); })
      .def_property_readonly("C", [](const StateSpace& s) { return Matrix(s.C()); })
      .def_property_readonly("D", [](const StateSpace& s) { return Matrix(s.D()); })
      .def_property_readonly("dt", &StateSpace::dt)
      .def_property_readonly("nstates", &StateSpace::nstates)
      .def_property_readonly("ninputs", &StateSpace::ninputs)
      .def_property_readonly("noutputs", &StateSpace::noutputs)
      .def("isdtime", &StateSpace::is_discrete, "True for a discrete system (dt > 0)")
      .def("isctime", [](const StateSpace& s) { return !s.is_discrete(); })
      .def("poles", [](const StateSpace& s) { return ComplexVector(poles(s)); })
      .def("zeros", [](const StateSpace& s) { return ComplexVector(zeros(s)); })
      .def("dcgain", [](const StateSpace& s) { return Matrix(dcgain(s)); })
      .def("is_stable", [](const StateSpace& s) { return is_stable(s); })
      .def("__repr__", [](const StateSpace& s) { return repr(s); })
      .def(py::pickle(
          [](const StateSpace& s) {
            return py::make_tuple(Matrix(s.A()), Matrix(s.B()), Matrix(s.C()), Matrix(s.D()),
                                  s.dt());
          },
          [](const py::tuple& t) {
            return StateSpace(t[0].cast<Matrix>(), t[1].cast<Matrix>(), t[2].cast<Matrix>(),
                              t[3].cast<Matrix>(), t[4].cast<double>());
          }));

  py::class_<TransferFunction>(m, "TransferFunction",
                               "SISO num(s)/den(s) (or in z for dt > 0), coefficients highest "
                               "power first. Make one with smlc.tf().")
      .def(py::init<Vector, Vector, double>(), "num"_a, "den"_a, "dt"_a = 0.0)
      .def_property_readonly("num", [](const TransferFunction& t) { return Vector(t.num()); })
      .def_property_readonly("den", [](const TransferFunction& t) { return Vector(t.den()); })
      .def_property_readonly("dt", &TransferFunction::dt)
      .def("isdtime", &TransferFunction::is_discrete)
      .def("isctime", [](const TransferFunction& t) { return !t.is_discrete(); })
      .def("is_proper", &TransferFunction::is_proper)
      .def("__call__", [](const TransferFunction& t, std::complex<double> x) { return t(x); })
      .def("__repr__", [](const TransferFunction& t) { return repr(t); })
      .def(py::pickle(
          [](const TransferFunction& t) {
            return py::make_tuple(Vector(t.num()), Vector(t.den()), t.dt());
          },
          [](const py::tuple& t) {
            return TransferFunction(t[0].cast<Vector>(), t[1].cast<Vector>(), t[2].cast<double>());
          }));

  m.def("_ss_of_tf", [](const TransferFunction& t) { return ss(t); });
  m.def(
      "_tf_of_ss", [](const StateSpace& s, int input, int output) { return tf(s, input, output); },
      "sys"_a, "input"_a = 0, "output"_a = 0);
  m.def("_series_ss", py::overload_cast<const StateSpace&, const StateSpace&>(&series));
  m.def("_parallel_ss", py::overload_cast<const StateSpace&, const StateSpace&>(&parallel));
  m.def("_feedback_ss", py::overload_cast<const StateSpace&, const StateSpace&, int>(&feedback));
  m.def("_series_tf", py::overload_cast<const TransferFunction&, const TransferFunction&>(&series));
  m.def("_parallel_tf",
        py::overload_cast<const TransferFunction&, const TransferFunction&>(&parallel));
  m.def("_feedback_tf",
        py::overload_cast<const TransferFunction&, const TransferFunction&, int>(&feedback));
  m.def(
      "_c2d_ss",
      [](const StateSpace& s, double ts, const std::string& method, double prewarp_hz) {
        return c2d(s, ts, parse_c2d_method(method), prewarp_hz);
      },
      "sys"_a, "Ts"_a, "method"_a, "prewarp_hz"_a);
  m.def(
      "_c2d_tf",
      [](const TransferFunction& s, double ts, const std::string& method, double prewarp_hz) {
        return c2d(s, ts, parse_c2d_method(method), prewarp_hz);
      },
      "sys"_a, "Ts"_a, "method"_a, "prewarp_hz"_a);
  m.def("_pade", &pade, "delay_s"_a, "order"_a);
  m.def("pade_ss", &pade_ss, "delay_s"_a, "order"_a,
        "Pade approximant of exp(-delay_s s) as a well-scaled state space (C++ pade_ss)");
  m.def("c2d_with_input_delay", &c2d_with_input_delay, "sys"_a, "Ts"_a, "delay_s"_a,
        "Exact ZOH discretisation with an input delay (whole samples plus a fractional split)");
  m.def("_freqresp_ss", [](const StateSpace& s, const Vector& f_hz) {
    return ComplexVector(frequency_response(s, f_hz));
  });
  m.def("_freqresp_tf", [](const TransferFunction& s, const Vector& f_hz) {
    return ComplexVector(frequency_response(s, f_hz));
  });
  m.def("_freqresp_mimo", [](const StateSpace& s, const Vector& f_hz) {
    // (outputs, inputs, frequencies), python-control's layout.
    const std::vector<ComplexMatrix> r = frequency_response_mimo(s, f_hz);
    py::array_t<std::complex<double>> out({static_cast<py::ssize_t>(s.noutputs()),
                                           static_cast<py::ssize_t>(s.ninputs()),
                                           static_cast<py::ssize_t>(r.size())});
    auto v = out.mutable_unchecked<3>();
    for (py::ssize_t k = 0; k < static_cast<py::ssize_t>(r.size()); ++k) {
      for (py::ssize_t i = 0; i < v.shape(0); ++i) {
        for (py::ssize_t j = 0; j < v.shape(1); ++j)
          v(i, j, k) = r[static_cast<std::size_t>(k)](i, j);
      }
    }
    return out;
  });
  m.def("_unwrapped_phase_deg", [](const StateSpace& s, const Vector& f_hz) {
    return Vector(unwrapped_phase_deg(s, f_hz));
  });
  m.def("_logspace_hz", &logspace_hz);
  m.def(
      "_stability_margins",
      [](const StateSpace& loop, double f_min_hz, double f_max_hz, int grid_points) {
        return margins_dict(stability_margins(loop, f_min_hz, f_max_hz, grid_points));
      },
      "loop"_a, "f_min_hz"_a = 0.0, "f_max_hz"_a = 0.0, "grid_points"_a = 20000);
  m.def(
      "_forced_response",
      [](const StateSpace& s, const Matrix& u, const Vector& x0) {
        return time_response_tuple(forced_response(s, u, x0));
      },
      "sys"_a, "U"_a, "X0"_a);
  m.def("_step_response", [](const StateSpace& s, int samples, int input) {
    return time_response_tuple(step_response(s, samples, input));
  });
  m.def("_impulse_response", [](const StateSpace& s, int samples, int input) {
    return time_response_tuple(impulse_response(s, samples, input));
  });
  m.def("_dcgain", [](const StateSpace& s) { return Matrix(dcgain(s)); });

  // The designers of feedback blocks (lti/design.hpp): continuous prototypes, frequencies in
  // Hz; discretise with c2d (zoh, tustin with prewarp, matched). ValueError names a bad argument.
  m.def("design_pid", &design::pid, "kp"_a, "ki"_a = 0.0, "kd"_a = 0.0, "tf_s"_a = 0.0,
        "PID with a filtered derivative: C(s) = kp + ki/s + kd s/(tf_s s + 1) (continuous "
        "TransferFunction; ki = 0 gives the PD)");
  m.def("design_notch", &design::notch, "frequency_hz"_a, "zeta_num"_a, "zeta_den"_a,
        "Second-order notch (s^2 + 2 zeta_num w s + w^2)/(s^2 + 2 zeta_den w s + w^2), "
        "w = 2 pi frequency_hz: |N| = zeta_num/zeta_den at w, 1 far from it");
  m.def("design_peak", &design::peak, "frequency_hz"_a, "zeta"_a, "gain"_a,
        "Peak filter: the notch with zeta_num = gain zeta, zeta_den = zeta (gain at w)");
  m.def("design_lead_lag", &design::lead_lag, "zero_hz"_a, "pole_hz"_a, "gain"_a = 1.0,
        "Lead-lag gain (s/wz + 1)/(s/wp + 1) (lead when zero_hz < pole_hz)");
  m.def("design_lowpass", &design::lowpass, "cutoff_hz"_a, "order"_a = 1, "zeta"_a = M_SQRT1_2,
        "Low-pass w/(s + w) (order 1) or w^2/(s^2 + 2 zeta w s + w^2) (order 2)");
}

}  // namespace smlc::python
