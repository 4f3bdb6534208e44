#!/usr/bin/python3
"""Independent numpy/SciPy frequency response and margins of a multirate loop for
tests/oracle/test_oracle_multirate.cpp: a controller C(z) at Ts, filters F at Ts/M after it, the
plant input held at Ts/M with an exact input delay, the sensor at Ts. Not by lifting (smlc's
method, analysis::lifted_loop) but in the frequency domain: the controller's output is held
over Ts (upsampling by M then the hold sum_{i<M} z_f^-i), the fast path F P runs at Ts/M, and
the sensor keeps every M-th fast sample (downsampling by M), so the open loop at Ts is
    L(e^{jw Ts}) = C(e^{jw Ts}) (1/M) sum_{m<M} [F P H](z_m),  z_m = e^{j (w Ts + 2 pi m)/M},
with H(z) = sum_{i<M} z^-i: the fast path's aliases folded to Ts. The plant at Ts/M is SciPy's
expm of the augmented matrix with the fractional delay (sim_oracle.zoh_exact_delay).
Margins as smlc's stability_margins defines them (docs/lti.md): crossover = lowest 0 dB
crossing, PM = min over 0 dB crossings of 180 + arg L wrapped to (-180, 180], GM = min over
phase crossings (Im L = 0, Re L < 0) of 1/|L|, on 0.1 Hz .. 0.999 Nyquist; here from a linear
0.05 Hz grid, each crossing refined by brentq on the exact response.
Usage: multirate_oracle.py request.json answer.json"""
import json
import os
import sys

import numpy as np
from scipy import optimize

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sim_oracle import mat, zoh_exact_delay  # noqa: E402


def ss_response(a, b, c, z):
    """C (z I - A)^-1 B(z) for each z (SISO), by one batched linear solve; B(z) of shape
    (len(z), n, 1) or (n, 1)."""
    n = a.shape[0]
    lhs = z[:, None, None] * np.eye(n)[None, :, :] - a[None, :, :]
    rhs = np.broadcast_to(b, (len(z), n, 1)) if b.ndim == 2 else b
    return (c[None, :, :] @ np.linalg.solve(lhs, rhs))[:, 0, 0]


class Loop:
    def __init__(self, req):
        self.ts = req["ts"]
        self.m = req["M"]
        h = self.ts / self.m
        phi, g0, g1 = zoh_exact_delay(mat(req["A"]), mat(req["B"]), h, req["delay_s"])
        self.phi, self.g0, self.g1 = phi, g0, g1
        self.c = mat(req["C"])
        self.num = np.array(req["num"], dtype=float)  # C(z), descending powers of z
        self.den = np.array(req["den"], dtype=float)
        self.filters = [(mat(f["A"]), mat(f["B"]), mat(f["C"]), mat(f["D"])[0, 0])
                        for f in req["filters"]]

    def fast_path(self, z):
        """F(z) P(z) H(z) at the fast rate; P(z) = C (z I - Phi)^-1 (G0 + G1 z^-1)."""
        b = self.g0[None, :, :] + self.g1[None, :, :] / z[:, None, None]
        out = ss_response(self.phi, b, self.c, z)
        for a, bf, c, d in self.filters:
            out = out * (ss_response(a, bf, c, z) + d)
        hold = sum(z ** -i for i in range(self.m))
        return out * hold

    def modal(self):
        """The same fast path from eigendecompositions, O(n) per point: for the margins' dense
        grid only (the crossings are refined on the linear solves above)."""
        lam, v = np.linalg.eig(self.phi)
        cv = (self.c @ v)[0]
        r0 = cv * np.linalg.solve(v, self.g0)[:, 0]
        r1 = cv * np.linalg.solve(v, self.g1)[:, 0]
        parts = []
        for a, b, c, d in self.filters:
            lf, vf = np.linalg.eig(a)
            parts.append((lf, (c @ vf)[0] * np.linalg.solve(vf, b)[:, 0], d))

        def path(z):
            zz = 1.0 / (z[:, None] - lam[None, :])
            out = zz @ r0 + (zz @ r1) / z
            for lf, rf, d in parts:
                out = out * ((1.0 / (z[:, None] - lf[None, :])) @ rf + d)
            return out * sum(z ** -i for i in range(self.m))
        return path

    def response(self, f_hz, path=None):
        path = path or self.fast_path
        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        wts = 2 * np.pi * f * self.ts
        z = np.exp(1j * wts)
        ctl = np.polyval(self.num, z) / np.polyval(self.den, z)
        folded = np.zeros(len(f), dtype=complex)
        for m in range(self.m):
            folded += path(np.exp(1j * (wts + 2 * np.pi * m) / self.m))
        return ctl * folded / self.m


def margins(loop):
    nyq = 0.5 / loop.ts
    f = np.arange(0.1, 0.999 * nyq, 0.05)
    f = np.append(f, 0.999 * nyq)
    ell = loop.response(f, loop.modal())
    mag = np.abs(ell)
    one = lambda x: abs(loop.response(x)[0]) - 1.0  # noqa: E731
    imag = lambda x: loop.response(x)[0].imag  # noqa: E731
    crossings = []
    for i in np.nonzero(np.diff(np.sign(mag - 1.0)))[0]:
        crossings.append(optimize.brentq(one, f[i], f[i + 1], xtol=1e-12, rtol=1e-15))
    pm, pm_hz = np.inf, np.nan
    for fc in crossings:
        p = np.degrees(np.angle(loop.response(fc)[0]))  # (-180, 180]
        margin = (p + 180.0) % 360.0
        margin = margin - 360.0 if margin > 180.0 else margin
        if margin < pm:
            pm, pm_hz = margin, fc
    gm, gm_hz = np.inf, np.nan
    for i in np.nonzero(np.diff(np.sign(ell.imag)))[0]:
        if ell.real[i] >= 0 and ell.real[i + 1] >= 0:
            continue
        fp = optimize.brentq(imag, f[i], f[i + 1], xtol=1e-12, rtol=1e-15)
        lp = loop.response(fp)[0]
        if lp.real < 0 and 1.0 / abs(lp) < gm:
            gm, gm_hz = 1.0 / abs(lp), fp
    return {"crossings_hz": crossings,
            "crossover_hz": crossings[0] if crossings else None,
            "phase_margin_deg": pm if np.isfinite(pm) else None, "pm_freq_hz": pm_hz,
            "gain_margin_db": 20 * np.log10(gm) if np.isfinite(gm) else None,
            "gm_freq_hz": gm_hz}


def main():
    req = json.load(open(sys.argv[1]))
    loop = Loop(req)
    ell = loop.response(req["freqs_hz"])
    ans = {"re": ell.real.tolist(), "im": ell.imag.tolist()}
    if req.get("margins", False):
        ans["margins"] = margins(loop)
    json.dump(ans, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
