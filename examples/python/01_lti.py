#!/usr/bin/python3
"""python-control's names on smlc's C++ toolkit: the paper's plant (Eq. 22 with Table 1, Pade(3)
delay) built from its transfer functions, discretised at 100 kHz, the PD loop's margins and a
step response."""
import math

import numpy as np

import smlc

k = 1.3e8
f1, f2, z1, z2, g1, g2 = 5200.0, 6100.0, 0.02, 0.01, -1.2, -0.2
w1, w2 = 2 * math.pi * f1, 2 * math.pi * f2
rigid = smlc.tf([k], [1.0, 0.0, 0.0])
mode1 = smlc.tf([k * g1], [1.0, 2 * z1 * w1, w1 * w1])
mode2 = smlc.tf([k * g2], [1.0, 2 * z2 * w2, w2 * w2])
num, den = smlc.pade(88e-6, 3)
plant = smlc.series(smlc.parallel(rigid, mode1, mode2), smlc.tf(num, den))
dt = 1e-5
plant_d = smlc.c2d(smlc.ss(plant), dt, "zoh")
print("plant:", plant_d)

# The PD of scenarios/examples/vcm_60hz_pd_vs_smlc.toml in z: u = -K ((1 - z^-1)/dt + Lambda) e
K, Lam = 3.2031e-5, 1466.08
pd = smlc.tf([K * (1 / dt + Lam), -K / dt], [1.0, 0.0], dt)
loop = smlc.series(pd, smlc.tf(plant_d))
m = smlc.stability_margins(loop)
gm, pm, sm, wpc, wgc, wms = m          # python-control's tuple: minimum over every crossing
print(f"PD loop: crossover {m.crossover_hz:.1f} Hz; 0 dB crossings at "
      f"{', '.join(f'{f:.0f}' for f in m.crossings_hz)} Hz (the resonances cross too); "
      f"phase margin {pm:.1f} deg at {wgc / (2 * math.pi):.1f} Hz, gain margin "
      f"{20 * math.log10(gm):.1f} dB, peak |S| {1 / sm:.2f}")

closed = smlc.feedback(smlc.ss(loop))
r = smlc.step_response(closed, 2000)
print(f"closed loop stable: {closed.is_stable()}; step: {r.outputs.shape} outputs, overshoot "
      f"{100 * (np.max(r.outputs) - 1):.1f} %")
assert closed.is_stable() and r.outputs.shape == (1, 2000) and 500 < m.crossover_hz < 900
