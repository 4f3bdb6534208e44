"""A repetitive controller plugged into a PI loop, stepped one sample at a time from Python.

The plant is a first-order lag (200 Hz) sampled at 10 kHz; a periodic disturbance of period
10 ms (harmonics 1, 2 and 5) adds to its output. The PI alone leaves most of it; the RC
(smlc.RC) learns it period by period and adds its correction w to the error the PI sees
(u = -C(e + w)). Run: PYTHONPATH=build/python /usr/bin/python3 examples/python/04_rc_on_a_pid_loop.py
"""
import math

import numpy as np

import smlc

dt, period = 1e-4, 0.01                      # 10 kHz, 100 samples per period
plant = smlc.c2d(smlc.ss(smlc.tf([2 * math.pi * 200], [1, 2 * math.pi * 200])), dt, "zoh")
A, B, C = plant.A, plant.B, plant.C
pi = smlc.c2d(smlc.design_pid(kp=2.0, ki=600.0), dt, "tustin")


def simulate(with_rc, periods=40):
    fb = smlc.LtiController(pi, dt=dt)
    rc = smlc.RC(period_s=period, kr=0.5, lead_samples=2, q_half_order=8, q_cutoff_hz=2500.0,
                 dt=dt) if with_rc else None
    x = np.zeros((A.shape[0], 1))
    n = int(round(periods * period / dt))
    e = np.empty(n)
    for k in range(n):
        t = k * dt
        d = (np.sin(2 * math.pi * t / period) + 0.5 * np.sin(4 * math.pi * t / period + 1.0)
             + 0.2 * np.sin(10 * math.pi * t / period))
        e[k] = (C @ x).item() + d               # reference 0: the error is the output
        w = rc.step(e[k])[0] if rc else 0.0     # the learned correction
        u, status = fb.step(e[k] + w)           # u = -C(z)(e + w)
        assert status == smlc.STATUS_OK
        x = A @ x + B * u
    return e.reshape(periods, -1)


pi_only = simulate(False)
with_rc = simulate(True)
rms = lambda p: float(np.sqrt(np.mean(p ** 2)))
print(f"error RMS, last period: PI alone {rms(pi_only[-1]):.4f}, PI + RC {rms(with_rc[-1]):.2e}")
print("PI + RC, RMS per period:", " ".join(f"{rms(p):.1e}" for p in with_rc[::5]))
# The Q-filter (17 taps, 2.5 kHz) keeps the learning stable at high frequency, and its gain a
# little below 1 at the harmonics leaves a residual (with Q = 1, q_half_order=0, the error falls
# further for a few periods, then grows: the high-frequency instability the Q-filter removes).
assert rms(with_rc[-1]) < 0.02 * rms(pi_only[-1])
