"""The linear-systems toolkit with python-control's names and shapes.

ss, tf, c2d(sys, Ts, method), pade, feedback, series, parallel, frequency_response,
stability_margins, forced_response, step_response, impulse_response. dt == 0 is continuous
time, dt > 0 the sample period in s. Systems are SISO unless stated (StateSpace may be MIMO).
The numbers are smlc's C++ toolkit's (include/smlc/lti/lti.hpp), checked against SciPy.
"""
import math

import numpy as np

from . import _smlc
from ._smlc import StateSpace, TransferFunction

__all__ = ["StateSpace", "TransferFunction", "ss", "tf", "c2d", "sample_system", "pade",
           "pade_ss", "c2d_with_input_delay", "feedback", "series", "parallel",
           "frequency_response", "FrequencyResponse", "stability_margins", "StabilityMargins",
           "forced_response", "step_response", "impulse_response", "TimeResponse", "poles",
           "zeros", "dcgain"]


def _matrix(x):
    return np.atleast_2d(np.asarray(x, dtype=float))


def _poly(x):
    return np.atleast_1d(np.asarray(x, dtype=float)).ravel()


def ss(*args, dt=None):
    """ss(A, B, C, D[, dt]) or ss(sys) (a TransferFunction, or a StateSpace: a copy).
    Matrices may be scalars or nested lists, as in python-control."""
    if len(args) == 1:
        sys = args[0]
        if isinstance(sys, TransferFunction):
            return _smlc._ss_of_tf(sys)
        if isinstance(sys, StateSpace):
            return StateSpace(sys.A, sys.B, sys.C, sys.D, sys.dt)
        raise TypeError("ss(sys): sys must be a TransferFunction or a StateSpace")
    if len(args) not in (4, 5):
        raise TypeError("ss(A, B, C, D[, dt]) or ss(sys)")
    a, b, c, d = (_matrix(x) for x in args[:4])
    if len(args) == 5:
        if dt is not None:
            raise TypeError("ss: dt given twice")
        dt = args[4]
    if a.size == 0:  # a static gain: no states
        a = np.zeros((0, 0))
        b = np.zeros((0, d.shape[1]))
        c = np.zeros((d.shape[0], 0))
    return StateSpace(a, b, c, d, _dt(dt))


def _dt(dt):
    if dt is None or dt is False:
        return 0.0
    if dt is True:
        raise ValueError("dt = True (unspecified sample time) is not supported: give dt in s")
    return float(dt)


def tf(*args, dt=None):
    """tf(num, den[, dt]) (coefficients highest power first) or tf(sys) (a StateSpace, input 0
    to output 0; tf(sys, input, output) for another channel)."""
    if len(args) >= 1 and isinstance(args[0], StateSpace):
        sys = args[0]
        i = args[1] if len(args) > 1 else 0
        o = args[2] if len(args) > 2 else 0
        return _smlc._tf_of_ss(sys, int(i), int(o))
    if len(args) == 1 and isinstance(args[0], TransferFunction):
        t = args[0]
        return TransferFunction(t.num, t.den, t.dt)
    if len(args) not in (2, 3):
        raise TypeError("tf(num, den[, dt]) or tf(sys)")
    if len(args) == 3:
        if dt is not None:
            raise TypeError("tf: dt given twice")
        dt = args[2]
    return TransferFunction(_poly(args[0]), _poly(args[1]), _dt(dt))


def _as_ss(sys):
    if isinstance(sys, StateSpace):
        return sys
    if isinstance(sys, TransferFunction):
        return _smlc._ss_of_tf(sys)
    raise TypeError(f"expected a StateSpace or a TransferFunction, got {type(sys).__name__}")


def _gain_like(k, like):
    return ss([], [], [], [[float(k)]], like.dt)


def c2d(sys, Ts, method="zoh", prewarp_frequency=None, *, prewarp_hz=None):
    """Discretises a continuous system with sample time Ts (s): method "zoh" (exact, by the
    matrix exponential), "tustin" (alias "bilinear"; prewarp_frequency in rad/s as
    python-control, or prewarp_hz in Hz), or "matched" (pole-zero map, SISO). Returns the same
    type as sys."""
    if prewarp_frequency is not None and prewarp_hz is not None:
        raise ValueError("c2d: give prewarp_frequency (rad/s) or prewarp_hz, not both")
    hz = 0.0
    if prewarp_frequency is not None:
        hz = float(prewarp_frequency) / (2 * math.pi)
    elif prewarp_hz is not None:
        hz = float(prewarp_hz)
    if isinstance(sys, TransferFunction):
        return _smlc._c2d_tf(sys, float(Ts), str(method), hz)
    return _smlc._c2d_ss(_as_ss(sys), float(Ts), str(method), hz)


def sample_system(sysc, Ts, method="zoh", prewarp_frequency=None):
    """python-control's other name of c2d."""
    return c2d(sysc, Ts, method, prewarp_frequency)


def pade(T, n=1):
    """Pade approximant of exp(-T s) of order n (1..10): (num, den) coefficient arrays,
    highest power first, den monic-normalised (as python-control / scipy.interpolate.pade)."""
    t = _smlc._pade(float(T), int(n))
    return t.num, t.den


pade_ss = _smlc.pade_ss
c2d_with_input_delay = _smlc.c2d_with_input_delay


def _pair(a, b):
    """Both as TransferFunction when both are (or one is a number), else both StateSpace."""
    if isinstance(a, TransferFunction) and isinstance(b, (TransferFunction, int, float)):
        if not isinstance(b, TransferFunction):
            b = TransferFunction([float(b)], [1.0], a.dt)
        return a, b, True
    a = _as_ss(a)
    b = _gain_like(b, a) if isinstance(b, (int, float)) else _as_ss(b)
    return a, b, False


def feedback(sys1, sys2=1, sign=-1):
    """Closed loop of sys1 with sys2 in the feedback path: sys1 / (1 - sign sys1 sys2)
    (sign = -1, negative feedback, the default)."""
    a, b, is_tf = _pair(sys1, sys2)
    return (_smlc._feedback_tf if is_tf else _smlc._feedback_ss)(a, b, int(sign))


def _chain(systems, tf_fn, ss_fn):
    out = systems[0]
    for nxt in systems[1:]:
        a, b, is_tf = _pair(out, nxt)
        out = (tf_fn if is_tf else ss_fn)(a, b)
    return out


def series(*systems):
    """series(sys1, sys2, ...) = ... sys2 sys1 (sys1 first), as python-control."""
    return _chain(systems, _smlc._series_tf, _smlc._series_ss)


def parallel(*systems):
    """parallel(sys1, sys2, ...) = sys1 + sys2 + ..."""
    return _chain(systems, _smlc._parallel_tf, _smlc._parallel_ss)


def poles(sys):
    return _as_ss(sys).poles()


def zeros(sys):
    return _as_ss(sys).zeros()


def dcgain(sys):
    """Steady-state gain (a float for SISO, else noutputs x ninputs); inf for a pole at s = 0
    (z = 1)."""
    g = _as_ss(sys).dcgain()
    return float(g[0, 0]) if g.shape == (1, 1) else g


class FrequencyResponse:
    """python-control's FrequencyResponseData fields: omega (rad/s), response (complex; SISO
    1-D, MIMO (outputs, inputs, frequencies)), magnitude, phase (rad, np.angle, wrapped), and
    frequency_hz. Unpacks as `mag, phase, omega = frequency_response(sys, omega)`."""

    def __init__(self, response, frequency_hz):
        self.response = response
        self.frequency_hz = frequency_hz
        self.omega = 2 * np.pi * frequency_hz

    @property
    def magnitude(self):
        return np.abs(self.response)

    @property
    def phase(self):
        return np.angle(self.response)

    fresp = property(lambda self: self.response)

    def __iter__(self):
        return iter((self.magnitude, self.phase, self.omega))


def frequency_response(sys, omega=None, *, freq_hz=None):
    """G(j omega) (continuous) or G(exp(j omega dt)) (discrete). omega in rad/s as
    python-control, or freq_hz in Hz; neither: 200 log-spaced points from 1 Hz to 50 kHz
    (continuous) or to Nyquist (discrete), the grid of `smlc bode`."""
    if omega is not None and freq_hz is not None:
        raise ValueError("frequency_response: give omega (rad/s) or freq_hz, not both")
    if freq_hz is None and omega is None:
        hi = 0.5 / sys.dt if sys.dt > 0 else 50e3
        f = _smlc._logspace_hz(1.0, hi, 200)
    elif freq_hz is not None:
        f = np.atleast_1d(np.asarray(freq_hz, dtype=float))
    else:
        f = np.atleast_1d(np.asarray(omega, dtype=float)) / (2 * np.pi)
    if isinstance(sys, TransferFunction):
        return FrequencyResponse(_smlc._freqresp_tf(sys, f), f)
    s = _as_ss(sys)
    if s.ninputs == 1 and s.noutputs == 1:
        return FrequencyResponse(_smlc._freqresp_ss(s, f), f)
    return FrequencyResponse(_smlc._freqresp_mimo(s, f), f)


class StabilityMargins:
    """python-control's result (gm, pm, sm, wpc, wgc, wms), unpackable and indexable: gain
    margin (absolute), phase margin (deg), stability margin min |1 + L|, and the frequencies
    (rad/s) where they are taken. Also, in Hz and with smlc's definitions (DESIGN.md section
    7): gain_margin_db, gm_freq_hz, pm_freq_hz, crossover_hz (lowest 0 dB crossing),
    crossings_hz, peak_sensitivity (max |S|), peak_sensitivity_hz."""
    _fields = ("gm", "pm", "sm", "wpc", "wgc", "wms")

    def __init__(self, d):
        two_pi = 2 * math.pi
        ps = d["peak_sensitivity"]
        self.gm = d["gain_margin"]
        self.pm = d["phase_margin_deg"]
        self.sm = 1.0 / ps if ps > 0 else math.inf
        self.wpc = two_pi * d["gm_freq_hz"]
        self.wgc = two_pi * d["pm_freq_hz"]
        self.wms = two_pi * d["peak_sensitivity_hz"]
        for k, v in d.items():
            setattr(self, k, v)

    def _tuple(self):
        return tuple(getattr(self, f) for f in self._fields)

    def __iter__(self):
        return iter(self._tuple())

    def __getitem__(self, i):
        return self._tuple()[i]

    def __len__(self):
        return len(self._fields)

    def __repr__(self):
        return "StabilityMargins(" + ", ".join(f"{f}={getattr(self, f)!r}"
                                               for f in self._fields) + ")"


def stability_margins(sysdata, f_min_hz=0.0, f_max_hz=0.0, grid_points=20000):
    """Margins of the loop L (SISO open loop, negative unity feedback): python-control's
    (gm, pm, sm, wpc, wgc, wms), minimum over every crossing, refined by root finding."""
    d = _smlc._stability_margins(_as_ss(sysdata), float(f_min_hz), float(f_max_hz),
                                 int(grid_points))
    return StabilityMargins(d)


class TimeResponse:
    """python-control's TimeResponseData fields: time (samples,), outputs (outputs, samples),
    states (states, samples), inputs (inputs, samples). Unpacks as `t, y = response`."""

    def __init__(self, time, outputs, states, inputs):
        self.time = time
        self.outputs = outputs
        self.states = states
        self.inputs = inputs

    t = property(lambda self: self.time)
    y = property(lambda self: self.outputs)
    x = property(lambda self: self.states)
    u = property(lambda self: self.inputs)

    def __iter__(self):
        return iter((self.time, self.outputs))


def forced_response(sysdata, T=None, U=0.0, X0=0.0):
    """Response of a discrete system to the input U (inputs, samples) (1-D for one input;
    a scalar is held over T), from the state X0. T, when given, must be 0, dt, 2 dt, ...
    Continuous systems: discretise first with c2d (ValueError otherwise)."""
    s = _as_ss(sysdata)
    if s.dt == 0:
        raise ValueError("forced_response: the system is continuous (dt = 0): discretise it "
                         "first, e.g. smlc.c2d(sys, Ts, 'zoh')")
    u = np.asarray(U, dtype=float)
    if T is not None:
        t = np.asarray(T, dtype=float).ravel()
        n = t.size
        expected = np.arange(n) * s.dt
        if not np.allclose(t, expected, rtol=1e-9, atol=1e-12 * s.dt):
            raise ValueError("forced_response: T must be the sample times 0, dt, 2 dt, ... of "
                             f"the system (dt = {s.dt!r})")
    elif u.ndim == 0:
        raise ValueError("forced_response: give T or an input array U")
    else:
        n = u.shape[-1]
    if u.ndim == 0:
        u = np.full((s.ninputs, n), float(u))
    elif u.ndim == 1:
        u = u.reshape(1, -1)
    if u.shape != (s.ninputs, n):
        raise ValueError(f"forced_response: U must be ({s.ninputs}, {n}) (inputs, samples), "
                         f"got {u.shape}")
    x0 = np.asarray(X0, dtype=float).ravel()
    if x0.size == 1 and s.nstates != 1:
        x0 = np.full(s.nstates, float(x0[0]))
    return TimeResponse(*_smlc._forced_response(s, u, x0))


def step_response(sys, samples, input=0):
    """Unit step on one input of a discrete system, `samples` samples."""
    return TimeResponse(*_smlc._step_response(_as_ss(sys), int(samples), int(input)))


def impulse_response(sys, samples, input=0):
    """Unit impulse (1 at k = 0) on one input of a discrete system."""
    return TimeResponse(*_smlc._impulse_response(_as_ss(sys), int(samples), int(input)))
