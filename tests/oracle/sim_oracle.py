#!/usr/bin/python3
"""Independent numpy/SciPy computations for the simulator's oracle tests
(tests/oracle/test_oracle_sim.cpp): the exact-delay ZOH of a plant at the fast rate, a
per-sample multirate loop, the repeatable / non-repeatable split, and the expected Welch
estimate of shaped (flutter) noise. Usage: sim_oracle.py request.json answer.json"""
import json
import sys

import numpy as np
from scipy import linalg, signal


def mat(m):
    """A matrix as oracle_common.hpp's mat_json writes it: rows, cols, row-major data."""
    return np.array(m["data"], dtype=float).reshape(m["rows"], m["cols"])


def zoh_exact_delay(a, b, h, tau):
    """x+ = Phi x + G0 u[k] + G1 u[k-1] over a step h with an input delay tau < h (expm of the
    augmented matrix [[A, B], [0, 0]] t, van Loan)."""
    n = a.shape[0]

    def blocks(t):
        m = np.zeros((n + 1, n + 1))
        m[:n, :n] = a * t
        m[:n, n:] = b * t
        e = linalg.expm(m)
        return e[:n, :n], e[:n, n:]

    phi, _ = blocks(h)
    phi_rest, g_rest = blocks(h - tau)  # the current input acts over the last h - tau
    _, g_tau = blocks(tau)              # the previous input over the first tau ...
    g1 = phi_rest @ g_tau               # ... propagated over the rest of the step
    return phi, g_rest, g1


def loop(req):
    a, b, c = mat(req["A"]), mat(req["B"]), mat(req["C"])
    fs, m, tau = req["fs"], req["M"], req["delay_s"]
    phi, g0, g1 = zoh_exact_delay(a, b, 1.0 / (fs * m), tau)
    k_gain, lam, gam = req["K"], req["Lambda"], req["Gamma"]
    meas, dist, fast = req["meas"], req["d"], req["fast"]
    x = np.zeros((a.shape[0], 1))
    v_prev = 0.0
    e_prev = 0.0
    integral = 0.0
    dt = 1.0 / fs
    pes = []
    for k in range(req["ticks"]):
        q = float((c @ x)[0, 0])
        e = q + meas[k]                 # the measurement (reference 0)
        pes.append(e)
        integral += dt * e
        s = (e - e_prev) * fs + lam * e + gam * integral
        e_prev = e
        u = -k_gain * s
        for i in range(m):             # the plant input at the fast rate, held over a substep
            v = u + dist[k] + fast[k * m + i]
            x = phi @ x + g0 * v + g1 * v_prev
            v_prev = v
    return pes


def repeatable(req):
    pes = np.array(req["pes"])[req["discard"]:]
    n = req["sectors"]
    r = len(pes) // n
    x = pes[: r * n].reshape(r, n)
    rpe = x.mean(axis=0)
    return {"rpe": rpe.tolist(), "rpe_pp": float(rpe.max() - rpe.min()),
            "nrpe_3sigma": float(3 * np.sqrt(np.mean(x.var(axis=0, ddof=1)))),
            "pes_3sigma": float(3 * np.std(x, ddof=1)), "revolutions": r}


def flutter_expected_welch(req):
    """E[Welch estimate] of the sum of independent ZOH-discretised resonances driven by white
    noise of standard deviation gain_i per sample: the window-weighted autocorrelation
    (exact for a stationary process; segment means removed by the estimator are not modelled,
    the caller skips the lowest bins)."""
    fs, L = req["fs"], req["nperseg"]
    nh = req["impulse_samples"]
    r = np.zeros(L)
    for f, z, g in zip(req["frequencies_hz"], req["damping"], req["gains"]):
        w = 2 * np.pi * f
        num, den = [2 * z * w * w], [1.0, 2 * z * w, w * w]
        nd, dd, _ = signal.cont2discrete((num, den), 1.0 / fs, method="zoh")
        imp = np.zeros(nh)
        imp[0] = 1.0
        h = signal.lfilter(np.ravel(nd), dd, imp)
        spec = np.fft.rfft(h, 2 * nh)
        acf = np.fft.irfft(np.abs(spec) ** 2, 2 * nh)[:L]
        r += g * g * acf
    win = signal.get_window("hann", L)
    rw = np.correlate(win, win, mode="full")[L - 1:]  # r_w(m), m = 0 .. L-1
    gm = rw * r
    # sum over m = -(L-1) .. L-1 of g(m) e^{-j 2 pi b m / L}, g even: the L-point DFT of
    # c[m] = g(m) + g(L - m) (c[0] = g(0)), since e^{+j 2 pi b m / L} = e^{-j 2 pi b (L-m) / L}.
    c = gm.copy()
    c[1:] += gm[1:][::-1]
    expected = np.fft.rfft(c).real
    scale = 2.0 / (fs * np.sum(win ** 2))
    return (expected * scale).tolist()


def main():
    req = json.load(open(sys.argv[1]))
    ans = {}
    if "plant" in req:
        p = req["plant"]
        phi, g0, g1 = zoh_exact_delay(mat(p["A"]), mat(p["B"]), p["h"], p["delay_s"])
        ans["plant"] = {"phi": phi.tolist(), "g0": g0.ravel().tolist(), "g1": g1.ravel().tolist()}
    if "loop" in req:
        ans["loop"] = loop(req["loop"])
    if "repeatable" in req:
        ans["repeatable"] = repeatable(req["repeatable"])
    if "flutter" in req:
        ans["flutter"] = flutter_expected_welch(req["flutter"])
    json.dump(ans, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
