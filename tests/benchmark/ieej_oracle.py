#!/usr/bin/python3
"""Independent SciPy evaluation of the IEEJ HDD benchmark plant (shared/docs/IEEJ.md) for
tests/benchmark/test_ieej_plant.cpp: the formula P(j w) of every case at the requested
frequencies, and the exact-delay ZOH at Tu by scipy.linalg.expm (x+ = Phi x + G0 u[k] +
G1 u[k-1]), its unit-pulse response and its frequency response.
Usage: ieej_oracle.py request.json answer.json"""
import json
import sys

import numpy as np
import scipy.linalg as sl

KF, MASS, TP = 0.9512, 1e-3, 2.54e-7
FN = np.array([90, 4100, 8200, 12300, 16400, 3000, 5000.0])
ZETA = np.array([0.5, 0.02, 0.02, 0.02, 0.02, 0.005, 0.001])
G = np.array([1, -1, 1, -1, 1, 0.01, 0.03])
DFN = np.array([[0, 0, 0, 0, 0, 0, 0], [0, 15, 15, 10, 10, 5, 5], [0, -15, -15, -10, -10, -5, -5],
                [0, 15, -15, -10, 10, 5, 5], [0, -15, 15, 10, -10, -5, -5]]) / 100.0
DG = np.array([[0, 0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, -200, -200]]) / 100.0
DK = [0.0, 0.10, -0.10]
TD = 10e-6


def case(c):
    j, m = (c - 1) // 10, (c - 1) % 10  # c = 10 j + m + 1, model m + 1 = (F, G) pairs
    return FN * (1 + DFN[m // 2]), G * (1 + DG[m % 2]), 1 + DK[j]


def formula(c, f):
    fn, g, k = case(c)
    s = 2j * np.pi * np.asarray(f)
    w = 2 * np.pi * fn
    tot = sum(g[i] / (s * s + 2 * ZETA[i] * w[i] * s + w[i] ** 2) for i in range(7))
    return k * KF / MASS / TP * tot * np.exp(-s * TD)


def discrete(c, dt):
    fn, g, k = case(c)
    n = 14
    a = np.zeros((n, n))
    b = np.zeros((n, 1))
    for i in range(7):
        w = 2 * np.pi * fn[i]
        a[2 * i, 2 * i + 1] = 1
        a[2 * i + 1, 2 * i] = -w * w
        a[2 * i + 1, 2 * i + 1] = -2 * ZETA[i] * w
        b[2 * i + 1, 0] = g[i] * KF / MASS / TP * k
    cm = np.zeros((1, n))
    cm[0, 0::2] = 1

    def zoh(t):
        m = np.zeros((n + 1, n + 1))
        m[:n, :n] = a * t
        m[:n, n:] = b * t
        e = sl.expm(m)
        return e[:n, :n], e[:n, n:]

    phi, gam = zoh(dt)
    _, g0 = zoh(dt - TD)  # u[k] acts for the last dt - Td of the interval
    g1 = gam - g0          # u[k-1] for the first Td: e^{A (dt-Td)} int_0^Td e^{A s} ds B
    # augmented: state [x; u[k-1]]
    aa = np.zeros((n + 1, n + 1))
    aa[:n, :n] = phi
    aa[:n, n:] = g1
    ba = np.zeros((n + 1, 1))
    ba[:n] = g0
    ba[n, 0] = 1
    ca = np.zeros((1, n + 1))
    ca[0, :n] = cm
    return aa, ba, ca


def main():
    req = json.load(open(sys.argv[1]))
    out = {"cases": []}
    dt = req["sample_time_s"]
    for c in req["cases"]:
        p = formula(c, req["freqs_hz"])
        aa, ba, ca = discrete(c, dt)
        x = ba.copy()
        pulse = [0.0]  # y[0] = D = 0
        for _ in range(req["pulse_samples"] - 1):
            pulse.append(float((ca @ x)[0, 0]))
            x = aa @ x
        fd = []
        for f in req["freqs_d_hz"]:
            z = np.exp(2j * np.pi * f * dt)
            fd.append(complex((ca @ np.linalg.solve(z * np.eye(15) - aa, ba))[0, 0]))
        out["cases"].append({"case": c, "re": list(p.real), "im": list(p.imag), "pulse": pulse,
                             "fd_re": [v.real for v in fd], "fd_im": [v.imag for v in fd]})
    json.dump(out, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
