#!/usr/bin/python3
"""SciPy oracle for the feedback-block designers (smlc/lti/design.hpp) and their discretisation.

Request (JSON): {"cases": [{"name", "design", "params": {...}, "sample_time_s", "method",
"prewarp_hz", "freqs_hz", "nimpulse"}]}. For each case the continuous prototype is formed here
from its textbook formula (independently of smlc), discretised with SciPy (zoh:
signal.cont2discrete; tustin: signal.bilinear, prewarped by choosing fs = w0 / (2 tan(w0 T/2));
matched: the matched pole-zero map written out with numpy, its gain matched as Octave does),
and answered with the discrete frequency response (signal.freqz) and the unit-pulse response
(signal.dlsim of a unit pulse). Usage: design_oracle.py request.json answer.json
"""
import json
import sys

import numpy as np
from scipy import signal


def prototype(design, p):
    w = lambda f: 2 * np.pi * f
    if design == "pid":
        kp, ki, kd, tf = p["kp"], p["ki"], p["kd"], p["tf_s"]
        # kp + ki/s + kd s/(tf s + 1), summed as rational functions with numpy's polynomials.
        num = np.polyadd(np.polyadd(np.polymul([kp], np.polymul([1, 0], [tf, 1])),
                                    np.polymul([ki], [tf, 1])), np.polymul([kd], [1, 0, 0]))
        den = np.polymul([1, 0], [tf, 1])
        return num, den
    if design == "notch":
        wn = w(p["frequency_hz"])
        return [1, 2 * p["zeta_num"] * wn, wn ** 2], [1, 2 * p["zeta_den"] * wn, wn ** 2]
    if design == "peak":
        wn = w(p["frequency_hz"])
        return [1, 2 * p["gain"] * p["zeta"] * wn, wn ** 2], [1, 2 * p["zeta"] * wn, wn ** 2]
    if design == "lead_lag":
        wz, wp = w(p["zero_hz"]), w(p["pole_hz"])
        return [p["gain"] / wz, p["gain"]], [1 / wp, 1]
    if design == "lowpass":
        wc = w(p["cutoff_hz"])
        if p["order"] == 1:
            return [wc], [1, wc]
        return [wc ** 2], [1, 2 * p["zeta"] * wc, wc ** 2]
    raise ValueError(design)


def matched(num, den, t):
    z, pl, _ = signal.tf2zpk(num, den)
    zd = list(np.exp(z * t)) + [-1.0] * max(len(pl) - len(z) - 1, 0)
    pd = np.exp(pl * t)
    # Gain matched at the real point s = wc (0, stepped by 0.1/T past poles or zeros near it).
    wc = 0.0
    near = lambda x: any(abs(r - x) < max(np.sqrt(np.finfo(float).eps), 1e-6 / t)
                         for r in list(pl) + list(z))
    while near(wc):
        wc += 0.1 / t
    hc = np.polyval(num, wc) / np.polyval(den, wc)
    bd, ad = np.real(np.poly(zd)), np.real(np.poly(pd))
    x = np.exp(wc * t)
    k = hc / (np.polyval(bd, x) / np.polyval(ad, x))
    return k * bd, ad


def discretise(num, den, t, method, prewarp_hz):
    if method == "zoh":
        bd, ad, _ = signal.cont2discrete((num, den), t, method="zoh")
        return np.ravel(bd), np.ravel(ad)
    if method == "tustin":
        fs = 1.0 / t
        if prewarp_hz > 0:
            w0 = 2 * np.pi * prewarp_hz
            fs = w0 / (2 * np.tan(w0 * t / 2))
        return signal.bilinear(num, den, fs=fs)
    if method == "matched":
        return matched(np.asarray(num, float), np.asarray(den, float), t)
    raise ValueError(method)


def main():
    req = json.load(open(sys.argv[1]))
    out = {}
    for c in req["cases"]:
        num, den = prototype(c["design"], c["params"])
        t = c["sample_time_s"]
        bd, ad = discretise(num, den, t, c["method"], c["prewarp_hz"])
        # b padded to the length of a (highest power of z first): then the polynomials in z
        # (dlsim) and in z^-1 (freqz) are the same H.
        bd = np.trim_zeros(np.asarray(bd, float), "f")
        ad = np.asarray(ad, float)
        bd = np.concatenate([np.zeros(len(ad) - len(bd)), bd])
        _, h = signal.freqz(bd, ad, worN=np.asarray(c["freqs_hz"]), fs=1.0 / t)
        pulse = np.zeros(c["nimpulse"])
        pulse[0] = 1.0
        _, y = signal.dlsim((bd, ad, t), pulse)
        out[c["name"]] = {"h_re": list(np.real(h)), "h_im": list(np.imag(h)),
                          "impulse": list(np.ravel(y))}
    json.dump(out, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
