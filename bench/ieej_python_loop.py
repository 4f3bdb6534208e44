#!/usr/bin/python3
"""The IEEJ benchmark's baseline loop of one case written as a per-sample Python loop (the
way the benchmark is usually re-implemented outside Simulink), for docs/performance.md's
comparison with smlc's dedicated loop (BM_IeejCase). Same structure: PID at Ts, four notches
and the 7-mode plant at Tu with the exact delay (modal 2x2 blocks, scipy expm ZOH), flutter,
noise, runout. Prints PES samples per second.

usage: ieej_python_loop.py [revolutions]"""
import math
import random
import sys
import time

import numpy as np
import scipy.linalg as sl

TS = 60 / 7200 / 220
TU = TS / 2
TD = 10e-6
K = 0.9512 / 1e-3 / 2.54e-7
FN = [90, 4100, 8200, 12300, 16400, 3000, 5000]
ZETA = [0.5, 0.02, 0.02, 0.02, 0.02, 0.005, 0.001]
G = [1, -1, 1, -1, 1, 0.01, 0.03]


def zoh(a, b, t):
    n = a.shape[0]
    m = np.zeros((n + 1, n + 1))
    m[:n, :n] = a * t
    m[:n, n:] = b * t
    e = sl.expm(m)
    return e[:n, :n], e[:n, n:]


def mode(f, z, g):
    w = 2 * math.pi * f
    a = np.array([[0, 1], [-w * w, -2 * z * w]])
    b = np.array([[0], [g * K]])
    phi, gam = zoh(a, b, TU)
    _, g0 = zoh(a, b, TU - TD)
    g1 = gam - g0
    return [phi[0, 0], phi[0, 1], phi[1, 0], phi[1, 1], g0[0, 0], g0[1, 0], g1[0, 0], g1[1, 0]]


def main():
    revs = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    modes = [mode(FN[i], ZETA[i], G[i]) for i in range(7)]
    notches = [(1.606, -0.8177, 0.935, -0.1059, 0.1206, 0.935),
               (1.533, -0.8506, 0.9308, -0.1097, 0.1333, 0.9308),
               (0.8627, -0.4936, 0.7434, -0.2204, 0.4382, 0.7434),
               (0.2247, -0.4117, 0.6945, 0.01887, 0.5033, 0.6945)]
    fl = []
    for f, z, a in zip([750, 780, 900, 1020, 1080, 1230, 1800, 3000, 5000],
                       [.01, .01, .01, .01, .005, .01, .005, .002, .002],
                       [.09, .17, .20, .17, .06, .09, .06, .06, .12]):
        w = 2 * math.pi * f
        phi, gam = zoh(np.array([[0, 1], [-w * w, -2 * z * w]]), np.array([[0], [2 * z * w * w]]), TS)
        fl.append((phi[0, 0], phi[0, 1], phi[1, 0], phi[1, 1], gam[0, 0], gam[1, 0], a))
    rro = [0.15 * math.sin(2 * math.pi * k / 220) for k in range(220)]
    b0, b1, b2 = 72 / 1665, -141.95 / 1665, 70 / 1665
    x = [[0.0, 0.0] for _ in range(7)]
    xf = [[0.0, 0.0] for _ in range(9)]
    xn = [[0.0, 0.0] for _ in range(4)]
    up = s1 = s2 = 0.0
    rnd = random.Random(1)
    n = revs * 220
    t0 = time.perf_counter()
    c0 = time.process_time()
    for k in range(n):
        y = sum(m[0] for m in x)
        fsum = 0.0
        for q, s in zip(fl, xf):
            fsum += s[0]
            u = q[6] * rnd.gauss(0, 1)
            a = q[0] * s[0] + q[1] * s[1] + q[4] * u
            s[1] = q[2] * s[0] + q[3] * s[1] + q[5] * u
            s[0] = a
        pes = y + fsum + 0.015 * rnd.gauss(0, 1) + rro[k % 220]
        e = -pes
        u_pid = b0 * e + s1
        s1 = b1 * e + u_pid + s2
        s2 = b2 * e
        for _ in range(2):
            v = u_pid
            for (a00, a01, bb, c0, c1, d), s in zip(notches, xn):
                out = c0 * s[0] + c1 * s[1] + d * v
                s[0], s[1] = a00 * s[0] + a01 * s[1] + bb * v, s[0]
                v = out
            u = v + 1.414e-4 * rnd.gauss(0, 1)
            for q, s in zip(modes, x):
                a = q[0] * s[0] + q[1] * s[1] + q[4] * u + q[6] * up
                s[1] = q[2] * s[0] + q[3] * s[1] + q[5] * u + q[7] * up
                s[0] = a
            up = u
    dt = time.perf_counter() - t0
    cpu = time.process_time() - c0
    print("python per-sample loop: %d PES samples in %.3f s wall, %.3f s CPU: %.0f samples/s (CPU)"
          % (n, dt, cpu, n / cpu))


if __name__ == "__main__":
    main()
