#!/usr/bin/python3
"""SciPy oracle for tests/oracle/test_oracle_scipy.cpp.

Reads a JSON request (systems given by their continuous or discrete state-space matrices, the
sample time, frequencies, and what to compute), computes every quantity with SciPy's own
functions, writes a JSON answer. Nothing here is a re-implementation: discretisation is
scipy.signal.cont2discrete, responses are scipy.signal.freqresp / dfreqresp / dlsim, Pade is
scipy.interpolate.pade.

usage: scipy_oracle.py REQUEST.json ANSWER.json
"""
import json
import math
import sys
import warnings
from fractions import Fraction

import numpy as np
import scipy
from scipy import linalg, signal
from scipy.interpolate import pade


def mat(m):
    return np.array(m["data"], dtype=float).reshape(m["rows"], m["cols"])


def flat(a):
    return [float(x) for x in np.asarray(a).ravel()]


def siso_freqresp(a, b, c, d, dt, f_hz, i, j):
    """Response of input j -> output i with SciPy's lti machinery."""
    bj = b[:, j:j + 1]
    ci = c[i:i + 1, :]
    dij = d[i:i + 1, j:j + 1]
    if dt == 0:
        sys_ = signal.StateSpace(a, bj, ci, dij)
        _, h = signal.freqresp(sys_, w=2 * np.pi * np.asarray(f_hz))
    else:
        sys_ = signal.StateSpace(a, bj, ci, dij, dt=dt)
        _, h = signal.dfreqresp(sys_, w=2 * np.pi * np.asarray(f_hz) * dt)
    return h


def solve_all(a, b, c, d, dt, f_hz):
    """Array [nf][p][m]: C (x I - A)^-1 B + D by scipy.linalg.solve (LU with partial pivoting)
    on the same matrices: SciPy's linear algebra without the polynomial (zpk) route that
    signal.freqresp takes for a StateSpace."""
    n = a.shape[0]
    out = np.zeros((len(f_hz), d.shape[0], d.shape[1]), dtype=complex)
    for k, f in enumerate(f_hz):
        x = 1j * 2 * np.pi * f if dt == 0 else np.exp(1j * 2 * np.pi * f * dt)
        out[k] = c @ linalg.solve(x * np.eye(n) - a, b) + d
    return out


def freqresp_all(a, b, c, d, dt, f_hz):
    """Array [nf][p][m] of the response by signal.freqresp / dfreqresp (SISO, per channel)."""
    p, m = d.shape
    out = np.zeros((len(f_hz), p, m), dtype=complex)
    for i in range(p):
        for j in range(m):
            out[:, i, j] = siso_freqresp(a, b, c, d, dt, f_hz, i, j)
    return out


def time_all(a, b, c, d, dt, n, kind):
    """Array [m][p][n]: step ("step") or unit-pulse ("pulse") response on each input (dlsim)."""
    p, m = d.shape
    out = np.zeros((m, p, n))
    for j in range(m):
        u = np.zeros((n, m))
        if kind == "step":
            u[:, j] = 1.0
        else:
            u[0, j] = 1.0
        _, y, _ = signal.dlsim((a, b, c, d, dt), u)
        out[j] = np.asarray(y).reshape(n, p).T
    return out


def put_complex(ans, key, h):
    ans[key + "_re"] = flat(h.real)
    ans[key + "_im"] = flat(h.imag)


def exact_pade(td, n):
    """[n/n] Pade coefficients of e^{-td s} in exact rational arithmetic (Fraction), monic
    denominator, highest power first, rounded once to double at the end: the reference for
    the rounding error of SciPy's (and smlc's) floating-point coefficients."""
    t = Fraction(td)
    c = [Fraction(math.factorial(2 * n - k) * math.factorial(n),
                  math.factorial(2 * n) * math.factorial(k) * math.factorial(n - k))
         for k in range(n + 1)]
    lead = c[n] * t ** n
    den = [float(c[k] * t ** k / lead) for k in range(n, -1, -1)]
    num = [float((-1) ** k * c[k] * t ** k / lead) for k in range(n, -1, -1)]
    return num, den


def main():
    req = json.load(open(sys.argv[1]))
    answer = {"scipy_version": scipy.__version__, "systems": {}, "pade": []}
    for s in req["systems"]:
        a, b, c, d = mat(s["A"]), mat(s["B"]), mat(s["C"]), mat(s["D"])
        dt = s["dt"]
        f = s["freqs_hz"]
        n = s["nsteps"]
        ans = {}
        if dt == 0:
            put_complex(ans, "fr_c", freqresp_all(a, b, c, d, 0.0, f))
            put_complex(ans, "fr_c_solve", solve_all(a, b, c, d, 0.0, f))
            t = s["sample_time_s"]
            for method in s["methods"]:
                name = {"zoh": "zoh", "tustin": "bilinear"}[method]
                ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), t, method=name)
                put_complex(ans, "fr_" + method, freqresp_all(ad, bd, cd, dd, t, s["freqs_d_hz"]))
                put_complex(ans, "fr_" + method + "_solve",
                            solve_all(ad, bd, cd, dd, t, s["freqs_d_hz"]))
                if method == "zoh":
                    ans["step_zoh"] = flat(time_all(ad, bd, cd, dd, t, n, "step"))
                    ans["pulse_zoh"] = flat(time_all(ad, bd, cd, dd, t, n, "pulse"))
        else:
            put_complex(ans, "fr_d", freqresp_all(a, b, c, d, dt, f))
            put_complex(ans, "fr_d_solve", solve_all(a, b, c, d, dt, f))
            ans["step_d"] = flat(time_all(a, b, c, d, dt, n, "step"))
            ans["pulse_d"] = flat(time_all(a, b, c, d, dt, n, "pulse"))
        answer["systems"][s["name"]] = ans
    for p in req.get("pade", []):
        # Taylor coefficients of e^{-T s} in s, then the [n/n] approximant; normalise to a
        # monic denominator (highest power first) to compare with smlc::pade.
        td, order = p["delay_s"], p["order"]
        an = [(-td) ** k / math.factorial(k) for k in range(2 * order + 1)]
        with warnings.catch_warnings():
            # scipy warns that its Toeplitz system is ill-conditioned at high orders; the
            # size of its error is measured below against exact rationals instead.
            warnings.simplefilter("ignore", linalg.LinAlgWarning)
            num, den = pade(an, order)
        lead = den.coeffs[0]
        answer["pade"].append({"delay_s": td, "order": order,
                               "num": flat(num.coeffs / lead), "den": flat(den.coeffs / lead),
                               "exact_num": exact_pade(td, order)[0],
                               "exact_den": exact_pade(td, order)[1]})
    json.dump(answer, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
