"""The LTI names (ss, tf, c2d, pade, feedback, frequency_response, stability_margins,
forced_response) against SciPy on the same systems, and python-control's shapes."""
import math

import numpy as np
import pytest
from scipy import interpolate, linalg, optimize, signal

import smlc

# Tolerances (relative to each quantity's magnitude), with their reasons:
# ZOH: scipy's expm (scaling and squaring) and ours (Eigen's Pade on a balanced copy) both
# reach ~1e-15 relative on these well-scaled systems; 1e-11 leaves room for the conditioning
# of the resonance (zeta = 0.05) and catches any error in the method (1e-3 or more).
TOL_MATRIX = 1e-11
# Frequency responses of equal systems by different algorithms (scipy: zpk/polynomial
# evaluation; ours: a linear solve on the state space): the conditioning near the resonance
# peak (|G| ~ 1/(2 zeta) = 10) times rounding ~1e-16 per operation gives ~1e-13; 1e-9 as the
# C++ oracle test (tests/oracle/test_oracle_scipy.cpp) allows.
TOL_FRESP = 1e-9
# Margins: both sides refine the crossings by root finding to machine precision on smooth
# functions; a 1e-9 relative difference in where |L| = 1 is found moves the margin by as much.
TOL_MARGIN = 1e-7


def resonant(w=2 * math.pi * 100, z=0.05):
    a = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
    b = np.array([[0.0], [w * w]])
    c = np.array([[1.0, 0.0]])
    d = np.array([[0.0]])
    return a, b, c, d


def three_state():
    """A stable 3-state system with a direct term and a right-half-plane zero."""
    a = np.array([[-50.0, 20.0, 0.0], [-20.0, -50.0, 10.0], [0.0, 0.0, -300.0]])
    b = np.array([[1.0], [0.5], [2.0]])
    c = np.array([[1.0, -2.0, 0.3]])
    d = np.array([[0.1]])
    return a, b, c, d


def rel(x, y):
    x, y = np.asarray(x), np.asarray(y)
    return float(np.max(np.abs(x - y)) / max(np.max(np.abs(y)), 1e-300))


def test_ss_tf_shapes_and_conversions():
    sys = smlc.ss(*resonant())
    assert sys.A.shape == (2, 2) and sys.B.shape == (2, 1) and sys.C.shape == (1, 2)
    assert sys.dt == 0 and sys.isctime() and not sys.isdtime()
    g = smlc.tf(sys)
    num, den = signal.ss2tf(*resonant())
    assert rel(g.num, np.trim_zeros(num[0], "f")) < 1e-13
    assert rel(g.den, den) < 1e-13
    # Scalars and lists are accepted as python-control accepts them.
    s2 = smlc.ss([[-1.0]], [[1.0]], [[2.0]], 0)
    assert s2.D.shape == (1, 1) and s2.D[0, 0] == 0
    back = smlc.ss(smlc.tf([1.0, 2.0], [1.0, 3.0, 2.0]))
    fr = smlc.frequency_response(back, freq_hz=[0.1, 1.0, 10.0]).response
    _, h = signal.freqresp(signal.TransferFunction([1.0, 2.0], [1.0, 3.0, 2.0]),
                           w=2 * np.pi * np.array([0.1, 1.0, 10.0]))
    assert rel(fr, h) < TOL_FRESP
    with pytest.raises(ValueError):
        smlc.ss([[1.0, 2.0]], [[1.0]], [[1.0]], [[0.0]])  # A not square


@pytest.mark.parametrize("system", [resonant, three_state])
def test_c2d_zoh_against_cont2discrete(system):
    a, b, c, d = system()
    for ts in (1e-5, 1e-3):
        ours = smlc.c2d(smlc.ss(a, b, c, d), ts, "zoh")
        ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), ts, method="zoh")
        assert ours.dt == ts
        for x, y in ((ours.A, ad), (ours.B, bd), (ours.C, cd), (ours.D, dd)):
            assert rel(x, y) < TOL_MATRIX


def discrete_fresp(sys_tuple, ts, f):
    _, h = signal.dfreqresp(signal.StateSpace(*sys_tuple, dt=ts), w=2 * np.pi * f * ts)
    return h


def solve_fresp(a, b, c, d, ts, f):
    """C (x I - A)^-1 B + D by scipy.linalg.solve: SciPy's linear algebra without the
    polynomial (zpk) route of dfreqresp."""
    x = 1j * 2 * np.pi * f if ts == 0 else np.exp(1j * 2 * np.pi * f * ts)
    n = a.shape[0]
    return np.array([(c @ linalg.solve(xi * np.eye(n) - a, b) + d)[0, 0] for xi in x])


def check_discrete_fresp(ours, sd, ts, f):
    """As tests/oracle/test_oracle_scipy.cpp: within 1e-9 of scipy.linalg.solve, and of
    dfreqresp within twice dfreqresp's own disagreement with solve plus 1e-9 (its zpk route
    loses digits on clustered poles near z = 1: measured 6e-9 on three_state at 10 kHz)."""
    m = (sd.A, sd.B, sd.C, sd.D)
    by_solve = solve_fresp(*m, ts, f)
    by_zpk = discrete_fresp(m, ts, f)
    assert rel(ours, by_solve) < TOL_FRESP
    assert rel(ours, by_zpk) < 2 * rel(by_zpk, by_solve) + TOL_FRESP


@pytest.mark.parametrize("system", [resonant, three_state])
def test_c2d_tustin_against_bilinear(system):
    a, b, c, d = system()
    ts = 1e-3
    f = np.logspace(-1, math.log10(0.49 / ts), 60)
    ours = smlc.c2d(smlc.ss(a, b, c, d), ts, "tustin")
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), ts, method="bilinear")
    assert rel(smlc.frequency_response(ours, freq_hz=f).response,
               discrete_fresp((ad, bd, cd, dd), ts, f)) < TOL_FRESP
    # "bilinear" is the same method.
    alias = smlc.c2d(smlc.ss(a, b, c, d), ts, "bilinear")
    assert np.array_equal(alias.A, ours.A)


def test_c2d_tustin_prewarp_against_scipy_bilinear():
    """s = w0 / tan(w0 T / 2) (z - 1)/(z + 1): scipy.signal.bilinear with fs = w0 / (2 tan(w0 T
    / 2)); the response matches the continuous one exactly at w0."""
    a, b, c, d = resonant()
    ts = 1e-3
    w0 = 2 * math.pi * 100.0
    num, den = signal.ss2tf(a, b, c, d)
    bz, az = signal.bilinear(num[0], den, fs=w0 / (2 * math.tan(w0 * ts / 2)))
    f = np.logspace(0, math.log10(0.49 / ts), 60)
    _, h = signal.freqz(bz, az, worN=2 * np.pi * f * ts)
    for ours in (smlc.c2d(smlc.ss(a, b, c, d), ts, "tustin", prewarp_frequency=w0),
                 smlc.c2d(smlc.ss(a, b, c, d), ts, "tustin", prewarp_hz=100.0)):
        assert rel(smlc.frequency_response(ours, freq_hz=f).response, h) < TOL_FRESP
    g = smlc.c2d(smlc.tf(num[0], den), ts, "tustin", prewarp_frequency=w0)
    assert isinstance(g, smlc.TransferFunction)
    assert rel(smlc.frequency_response(g, freq_hz=f).response, h) < TOL_FRESP


def test_c2d_matched_against_the_pole_zero_map():
    """SciPy has no matched method: the oracle is the map itself, in numpy: poles and finite
    zeros z = exp(s T), the zeros at infinity but one at z = -1, the gain matched at s = 0."""
    a, b, c, d = three_state()
    ts = 1e-3
    z, p, k = signal.ss2zpk(a, b, c, d)
    zd = np.exp(z * ts)
    pd = np.exp(p * ts)
    extra = len(p) - len(z) - 1
    zd = np.concatenate([zd, -np.ones(max(extra, 0))])
    dc = (c @ np.linalg.solve(-a, b) + d)[0, 0]
    kd = dc / (np.prod(1 - zd) / np.prod(1 - pd)).real
    f = np.logspace(-1, math.log10(0.49 / ts), 60)
    x = np.exp(1j * 2 * np.pi * f * ts)
    expected = kd * np.array([np.prod(xi - zd) / np.prod(xi - pd) for xi in x])
    ours = smlc.c2d(smlc.ss(a, b, c, d), ts, "matched")
    assert rel(smlc.frequency_response(ours, freq_hz=f).response, expected) < TOL_FRESP


def test_pade_against_scipy():
    for delay in (88e-6, 1e-3):
        for n in (1, 3, 5):
            num, den = smlc.pade(delay, n)
            taylor = [(-delay) ** k / math.factorial(k) for k in range(2 * n + 1)]
            p, q = interpolate.pade(taylor, n)
            # scipy's poly1d in s, highest power first; normalise both to a monic denominator.
            assert rel(num / den[0], p.coeffs / q.coeffs[0]) < 1e-9
            assert rel(den / den[0], q.coeffs / q.coeffs[0]) < 1e-9


@pytest.mark.parametrize("system", [resonant, three_state])
def test_frequency_response_against_freqresp(system):
    a, b, c, d = system()
    f = np.logspace(-1, 4, 80)
    _, h = signal.freqresp(signal.StateSpace(a, b, c, d), w=2 * np.pi * f)
    fr = smlc.frequency_response(smlc.ss(a, b, c, d), 2 * np.pi * f)  # omega in rad/s
    assert rel(fr.response, h) < TOL_FRESP
    mag, phase, omega = fr  # python-control's unpacking
    assert rel(mag, np.abs(h)) < TOL_FRESP and rel(omega, 2 * np.pi * f) < 1e-15
    assert np.allclose(phase, np.angle(fr.response))
    ts = 1e-4
    sd = smlc.c2d(smlc.ss(a, b, c, d), ts)
    fd = np.logspace(-1, math.log10(0.49 / ts), 80)
    check_discrete_fresp(smlc.frequency_response(sd, freq_hz=fd).response, sd, ts, fd)


def test_frequency_response_mimo_shape():
    a = np.array([[-1.0, 0.0], [0.0, -2.0]])
    sys = smlc.ss(a, np.eye(2), np.eye(2), np.zeros((2, 2)))
    r = smlc.frequency_response(sys, freq_hz=[0.0, 1.0, 2.0, 3.0]).response
    assert r.shape == (2, 2, 4)  # (outputs, inputs, frequencies), python-control's layout
    assert abs(r[0, 0, 0] - 1.0) < 1e-15 and abs(r[1, 1, 0] - 0.5) < 1e-15


def scipy_margins(num, den, f_lo, f_hi, dt=0.0):
    """Margins from SciPy alone: freqresp on a dense grid, crossings refined by brentq."""
    if dt == 0:
        sys = signal.TransferFunction(num, den)
        L = lambda f: signal.freqresp(sys, w=[2 * np.pi * f])[1][0]  # noqa: E731
    else:
        sys = signal.TransferFunction(num, den, dt=dt)
        L = lambda f: signal.dfreqresp(sys, w=[2 * np.pi * f * dt])[1][0]  # noqa: E731
    grid = np.logspace(math.log10(f_lo), math.log10(f_hi), 4000)
    vals = np.array([L(f) for f in grid])
    pms, gms = [], []
    mag = np.log(np.abs(vals))
    for i in np.nonzero(np.sign(mag[:-1]) != np.sign(mag[1:]))[0]:
        fc = optimize.brentq(lambda f: math.log(abs(L(f))), grid[i], grid[i + 1], xtol=1e-14,
                             rtol=1e-15)
        ph = math.degrees(np.angle(L(fc)))
        pms.append(((ph + 180.0 + 180.0) % 360.0) - 180.0)
    im = vals.imag
    for i in np.nonzero((np.sign(im[:-1]) != np.sign(im[1:])) & (vals.real[:-1] < 0))[0]:
        fp = optimize.brentq(lambda f: L(f).imag, grid[i], grid[i + 1], xtol=1e-14, rtol=1e-15)
        gms.append(1.0 / abs(L(fp)))
    return min(gms), min(pms)


def test_stability_margins_closed_form_and_scipy():
    """L(s) = 4/(s + 1)^3: gain margin 2 at omega = sqrt(3) (closed form), phase margin
    180 - 3 atan(w_c) deg at w_c = sqrt(4^(2/3) - 1)."""
    num, den = [4.0], [1.0, 3.0, 3.0, 1.0]
    m = smlc.stability_margins(smlc.tf(num, den))
    gm, pm, sm, wpc, wgc, wms = m  # python-control's tuple
    wc = math.sqrt(4 ** (2 / 3) - 1)
    assert abs(gm - 2.0) < TOL_MARGIN * 2
    assert abs(wpc - math.sqrt(3)) < TOL_MARGIN * math.sqrt(3)
    assert abs(pm - (180 - 3 * math.degrees(math.atan(wc)))) < TOL_MARGIN * 30
    assert abs(wgc - wc) < TOL_MARGIN
    assert m.gm_freq_hz == pytest.approx(math.sqrt(3) / (2 * math.pi), rel=TOL_MARGIN)
    sgm, spm = scipy_margins(num, den, 1e-3, 10.0)
    assert abs(gm - sgm) < TOL_MARGIN * sgm and abs(pm - spm) < TOL_MARGIN * abs(spm)
    # sm = min |1 + L| on the frequency axis; the oracle minimises |1 + L(j w)| with SciPy.
    res = optimize.minimize_scalar(lambda w: abs(1 + 4 / (1j * w + 1) ** 3), bounds=(0.5, 3),
                                   method="bounded", options={"xatol": 1e-10})
    # smlc takes max |S| on its 20000-point log grid (not refined): at a smooth minimum the
    # grid's relative spacing 3e-4 gives an error of O(spacing^2) relative: 1e-6 bounds it.
    assert abs(sm - res.fun) < 1e-6


def test_stability_margins_discrete_against_scipy():
    ts = 0.01
    g = smlc.c2d(smlc.tf([4.0], [1.0, 3.0, 3.0, 1.0]), ts, "zoh")
    m = smlc.stability_margins(g)
    sgm, spm = scipy_margins(g.num, g.den, 1e-3, 0.499 / ts, dt=ts)
    assert abs(m.gm - sgm) < TOL_MARGIN * sgm and abs(m.pm - spm) < TOL_MARGIN * abs(spm)


def test_feedback_series_against_scipy():
    a, b, c, d = three_state()
    plant = smlc.ss(a, b, c, d)
    k = smlc.tf([2.0, 1.0], [0.01, 1.0])
    f = np.logspace(-1, 3, 50)
    _, hp = signal.freqresp(signal.StateSpace(a, b, c, d), w=2 * np.pi * f)
    _, hk = signal.freqresp(signal.TransferFunction([2.0, 1.0], [0.01, 1.0]), w=2 * np.pi * f)
    loop = smlc.series(k, plant)
    closed = smlc.feedback(loop)
    assert rel(smlc.frequency_response(loop, freq_hz=f).response, hk * hp) < TOL_FRESP
    assert rel(smlc.frequency_response(closed, freq_hz=f).response,
               hk * hp / (1 + hk * hp)) < TOL_FRESP
    pos = smlc.feedback(plant, 0.5, sign=1)
    assert rel(smlc.frequency_response(pos, freq_hz=f).response, hp / (1 - 0.5 * hp)) < TOL_FRESP


def test_forced_response_against_dlsim():
    a, b, c, d = three_state()
    ts = 1e-3
    sd = smlc.c2d(smlc.ss(a, b, c, d), ts)
    n = 500
    t = np.arange(n) * ts
    u = np.sin(2 * np.pi * 7 * t) + 0.3
    x0 = np.array([0.1, -0.2, 0.05])
    r = smlc.forced_response(sd, T=t, U=u, X0=x0)
    assert r.time.shape == (n,) and r.outputs.shape == (1, n)
    assert r.states.shape == (3, n) and r.inputs.shape == (1, n)
    tt, yy, xx = signal.dlsim((sd.A, sd.B, sd.C, sd.D, ts), u, t=t, x0=x0)
    # The same recursion on the same matrices: agreement to rounding (1e-12 of the peak).
    assert rel(r.outputs[0], yy[:, 0]) < 1e-12
    assert rel(r.states, xx.T) < 1e-12
    time, outputs = r  # python-control's unpacking
    assert np.array_equal(time, t)
    with pytest.raises(ValueError):
        smlc.forced_response(smlc.ss(a, b, c, d), T=t, U=u)  # continuous: c2d first
