#!/usr/bin/python3
"""Per-sample stepping (what python-control cannot do): the SMLC in a closed loop written in
Python around a plant stepped by hand, then the same controller over an array with step_many,
and its learned state saved and restored."""
import math

import numpy as np

import smlc

dt = 1e-4                              # 10 kHz
plant = smlc.ss(smlc.c2d(smlc.tf([1.0e6], [1.0, 20.0, 0.0]), dt, "zoh"))   # a damped double integrator
A, B, C = plant.A, plant.B[:, 0], plant.C[0]
f0 = 50.0                              # the repetitive disturbance, Hz
config = {"K": 1e-3, "Lambda": 300.0, "KL": 1.0, "N": 20, "period_s": 1 / f0,
          "sp_over_h": 1.5}
ctl = smlc.SMLC(config, dt)
x = np.zeros(2)
errors = []
for k in range(int(40 / f0 / dt)):     # 40 periods
    e = float(C @ x)                   # track following: the reference is 0
    u, status = ctl.step(e)
    d = 0.02 * math.sin(2 * math.pi * f0 * k * dt) + 0.01 * math.sin(4 * math.pi * f0 * k * dt)
    x = A @ x + B * (u + d)
    errors.append(e)
e = np.array(errors)
per = int(round(1 / f0 / dt))
first, last = np.sqrt(np.mean(e[:per] ** 2)), np.sqrt(np.mean(e[-per:] ** 2))
print(f"RMS error: period 1 {first:.4g} um, period 40 {last:.4g} um")
assert last < 0.1 * first             # learning removed the repetitive error

state = ctl.save_state()               # a dict: pickle it, or json.dump it
fresh = smlc.SMLC(config, dt)
fresh.load_state(state)
probe = np.linspace(-1, 1, 1000)
assert np.array_equal(fresh.step_many(probe)[0], ctl.step_many(probe)[0])
print("saved and restored: the same outputs")
