"""The LTI feedback controller, RC and AFC as Python classes, and the Fourier-basis SMLC: each
against the C++ simulator's controller on its recorded error (to the bit) or against an
independent numpy/SciPy implementation of its law; save/load round-trips continue with the
bits of an uninterrupted run; bad configurations raise ConfigError with every problem."""
import json
import math
import os
import tomllib

import numpy as np
import pytest
import scipy.signal
from conftest import EXAMPLE, SOURCE_DIR

import smlc

PLUGIN = os.path.join(SOURCE_DIR, "scenarios", "examples", "vcm_pid_notch_plugin.toml")


def noise(n, seed=3):
    return np.random.default_rng(seed).standard_normal(n)


def continues_with_the_same_bits(make, e, split):
    """make() twice: one block steps e whole; another steps e[:split], its state goes through
    JSON (plain values) into a third, which steps the rest: the outputs are the same bits.
    Returns the third block and the outputs of the rest."""
    whole, _ = make().step_many(e)
    a = make()
    first, _ = a.step_many(e[:split])
    state = json.loads(json.dumps(a.save_state()))
    b = make()
    b.load_state(state)
    rest, _ = b.step_many(e[split:])
    assert np.array_equal(np.concatenate([first, rest]), whole)
    return b, rest, state


# --- the LTI controller -----------------------------------------------------------------------

@pytest.fixture(scope="module")
def pid_notch_run():
    """vcm_pid_notch_plugin.toml (PID at 50 kHz, two notches at 100 kHz, plant.substeps = 2)
    over 3 periods, every sample recorded."""
    return smlc.run(PLUGIN, set={"duration_periods": 3, "record.decimation": 1}, analyze=False,
                    psd=False)


def pid_notch_blocks():
    """The same blocks as the scenario's, designed and discretised as the loader does (tustin;
    a notch prewarped at its own frequency by default: docs/scenario.md)."""
    pid = smlc.c2d(smlc.design_pid(0.0496, 15.0, 3.383e-5, 8e-6), 1 / 50000, "tustin")
    n1 = smlc.c2d(smlc.design_notch(5200.0, 0.02, 0.3), 1 / 100000, "tustin", prewarp_hz=5200.0)
    n2 = smlc.c2d(smlc.design_notch(6100.0, 0.01, 0.3), 1 / 100000, "tustin", prewarp_hz=6100.0)
    return [pid, n1, n2]


def test_lti_controller_gives_the_simulators_bits(pid_notch_run):
    ts = pid_notch_run.timeseries
    e, u = ts["e_pid_um"], ts["u_pid_a"]
    assert pid_notch_run.summary["config"]["sensor"]["noise_std_um"] == 0.0
    ctl = smlc.LtiController(pid_notch_blocks(), dt=1 / 50000, substeps=2)
    assert ctl.substeps == 2 and ctl.rate_divisors == [1, 2, 2]
    got, status = ctl.step_many(e)
    assert got.shape == (len(e), 2) and not status.any()
    # The simulator records u of substep 0 (the command the measurement gave: closed_loop.hpp's
    # tick): bit for bit.
    assert np.array_equal(got[:, 0], u)
    assert np.max(np.abs(u)) > 1e-4  # the loop is doing something
    # step / step_substep in a Python loop: the same bits.
    ctl.reset()
    loop = []
    for ek in e:
        loop.append(ctl.step(float(ek))[0])
        ctl.step_substep(1)
    assert np.array_equal(np.array(loop), u)


def test_lti_controller_against_scipy():
    """One block at Ts: u = -C(z) e against scipy.signal.lfilter of the same num/den. The two
    evaluate different realisations (state space vs direct form II transposed), so they agree
    to rounding: 1e-12 of the output's scale (the PID's poles at 1 and near 0 keep it well
    conditioned)."""
    dt = 1 / 50000
    c = smlc.c2d(smlc.design_pid(0.05, 15.0, 3.4e-5, 8e-6), dt, "tustin")
    e = noise(5000)
    got, _ = smlc.LtiController(c, dt=dt).step_many(e)
    want = -scipy.signal.lfilter(c.num, c.den, e)
    assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(want))


def test_multirate_chain_against_numpy():
    """A block at Ts then one at Ts/2 (substeps 2): the first steps once per sample, its output
    held over both substeps of the second, which steps at each: the oracle is lfilter at Ts,
    np.repeat (the hold), lfilter at Ts/2. Same tolerance and reason as above."""
    dt = 1 / 50000
    c = smlc.c2d(smlc.design_lead_lag(800.0, 4000.0, 0.05), dt, "tustin")
    n = smlc.c2d(smlc.design_notch(6100.0, 0.01, 0.3), dt / 2, "tustin")
    e = noise(3000)
    got, _ = smlc.LtiController([c, n], dt=dt, substeps=2).step_many(e)
    slow = -scipy.signal.lfilter(c.num, c.den, e)
    want = scipy.signal.lfilter(n.num, n.den, np.repeat(slow, 2)).reshape(-1, 2)
    assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(want))


def test_lti_controller_save_load_continues_with_the_same_bits():
    dt = 1 / 50000
    blocks = pid_notch_blocks()
    b, rest, state = continues_with_the_same_bits(
        lambda: smlc.LtiController(blocks, dt=dt, substeps=2), noise(4000), 1500)
    # A non-finite sample holds the output of the last substep.
    u, status = b.step(float("nan"))
    assert status == smlc.STATUS_NON_FINITE_INPUT and u == rest[-1, -1]
    with pytest.raises(ValueError):
        smlc.LtiController(blocks[:1], dt=dt).load_state(state)


def test_lti_controller_problems():
    dt = 1 / 50000
    cont = smlc.design_notch(6100.0, 0.01, 0.3)
    wrong_rate = smlc.c2d(cont, dt / 3, "tustin")
    with pytest.raises(smlc.ConfigError) as err:
        smlc.LtiController([cont, wrong_rate], dt=dt, substeps=2)
    keys = [p.key for p in err.value.problems]
    assert keys == ["blocks[0].dt", "blocks[1].dt"], err.value


# --- the repetitive controller ----------------------------------------------------------------

def rc_oracle(e, n_period, kr, lead, taps):
    """The RC law of kernel/repetitive.hpp, written out: w[k] = sum_j q_j v[k - N + j],
    v[k] = w[k], then v[k - lead] += kr e[k] (memory before the start is 0)."""
    m = (len(taps) - 1) // 2
    v = np.zeros(len(e))
    w = np.zeros(len(e))
    for k in range(len(e)):
        acc = 0.0
        for j in range(-m, m + 1):
            i = k - n_period + j
            if i >= 0:
                acc += taps[j + m] * v[i]
        w[k] = acc
        v[k] = acc
        if k >= lead:
            v[k - lead] += kr * e[k]
    return w


def rc_taps_oracle(m, fc, dt):
    """A Hamming-windowed sinc of 2m + 1 taps (the inner 2m + 1 points of scipy's Hamming window
    of 2m + 3), scaled to a DC gain of 1."""
    j = np.arange(-m, m + 1)
    h = 2 * fc * dt * np.sinc(2 * fc * dt * j) * scipy.signal.get_window("hamming", 2 * m + 3,
                                                                         fftbins=False)[1:-1]
    return h / h.sum()


def test_rc_against_the_law():
    dt, period = 1e-4, 0.01  # N = 100
    cfg = {"period_s": period, "kr": 0.6, "lead_samples": 2, "q_half_order": 3,
           "q_cutoff_hz": 1500.0}
    rc = smlc.RC(cfg, dt)
    assert rc.period_samples == 100
    # Taps: the formula against the window and sinc of numpy/SciPy, to rounding (1e-15: the
    # same products summed in another order).
    assert np.max(np.abs(np.array(rc.taps) - rc_taps_oracle(3, 1500.0, dt))) <= 1e-15
    e = noise(700)
    w, status = rc.step_many(e)
    want = rc_oracle(e, 100, 0.6, 2, np.array(rc.taps))
    # The same sums in the same order: bit for bit.
    assert np.array_equal(w, want) and not status.any()
    assert rc.memory_bytes == 8 * (100 + 3 + 1)


def test_rc_save_load_continues_with_the_same_bits():
    cfg = {"period_s": 0.01, "kr": 0.5, "q_half_order": 2, "q_cutoff_hz": 2000.0}
    _, _, state = continues_with_the_same_bits(lambda: smlc.RC(cfg, 1e-4), noise(900), 333)
    with pytest.raises(ValueError):  # another period: refused
        smlc.RC(dict(cfg, period_s=0.02), 1e-4).load_state(state)


def test_rc_problems():
    with pytest.raises(smlc.ConfigError) as err:
        smlc.RC({"period_s": 0.01, "kr": -1.0, "q_half_order": 3, "q_cutoff_hz": 9000.0,
                 "gain": 1.0}, 1e-4)
    keys = sorted(p.key for p in err.value.problems)
    assert keys == ["gain", "kr", "q_cutoff_hz"], err.value
    with pytest.raises(smlc.ConfigError) as err:
        smlc.RC(period_s=4e-4, kr=0.5, lead_samples=3, q_half_order=2, q_cutoff_hz=100.0, dt=1e-4)
    assert [p.key for p in err.value.problems] == ["period_s"]  # N = 4 < m + k + 1 = 6


# --- adaptive feedforward cancellation --------------------------------------------------------

def afc_oracle(e, dt, period, harmonics):
    """The AFC law of kernel/afc.hpp, written out with the phase k dt / T in floating point."""
    w = np.zeros(len(e))
    a = np.zeros(len(harmonics))
    b = np.zeros(len(harmonics))
    for k in range(len(e)):
        f = math.fmod(k * dt / period, 1.0)
        for i, (order, mu, phi) in enumerate(harmonics):
            th = 2 * math.pi * math.fmod(order * f, 1.0)
            w[k] += a[i] * math.cos(th) + b[i] * math.sin(th)
            a[i] -= mu * e[k] * math.cos(th + phi)
            if order != 0:
                b[i] -= mu * e[k] * math.sin(th + phi)
    return w


def test_afc_against_the_law():
    dt, period = 1e-4, 1 / 60  # T/dt = 500/3: the rational phase clock
    hs = [(1, 0.02, 0.3), (2, 0.01, -1.1), (5, 0.005, 2.0)]
    afc = smlc.AFC({"period_s": period,
                    "harmonics": [{"order": o, "mu": mu, "phase_rad": p} for o, mu, p in hs]}, dt)
    e = noise(2000)
    w, status = afc.step_many(e)
    want = afc_oracle(e, dt, period, hs)
    # The kernel's phase is the exact residue (k Q mod P)/P, the oracle's k dt / T in floating
    # point, and cos(th + phi) against the kernel's cos th cos phi - sin th sin phi: they differ
    # by rounding, growing with the coefficients' sums: 1e-12 of the output's scale.
    assert np.max(np.abs(w - want)) <= 1e-12 * np.max(np.abs(want)) and not status.any()
    assert len(afc.cos_coefficients) == 3 and afc.memory_bytes == 2 * 3 * 8


def test_afc_save_load_continues_with_the_same_bits():
    cfg = {"period_s": 1 / 60, "harmonics": [{"order": 1, "mu": 0.02}, {"order": 3, "mu": 0.01}]}
    _, _, state = continues_with_the_same_bits(lambda: smlc.AFC(cfg, 1e-4), noise(1500), 777)
    with pytest.raises(ValueError):  # another period: refused
        smlc.AFC(dict(cfg, period_s=1 / 50), 1e-4).load_state(state)


def test_afc_problems():
    with pytest.raises(smlc.ConfigError) as err:
        smlc.AFC({"period_s": 0.01, "harmonics": [{"order": 1, "mu": -1.0},
                                                  {"order": 1, "mu": 0.1},
                                                  {"order": 60, "mu": 0.1, "phase": 0.0}]}, 1e-3)
    keys = sorted(p.key for p in err.value.problems)
    assert keys == ["harmonics[0].mu", "harmonics[1].order", "harmonics[2].order",
                    "harmonics[2].phase"], err.value
    with pytest.raises(smlc.ConfigError) as err:
        smlc.AFC({"period_s": 0.01}, 1e-3)
    assert [p.key for p in err.value.problems] == ["harmonics"]


# --- the Fourier-basis SMLC -------------------------------------------------------------------

def test_fourier_smlc_gives_the_simulators_bits():
    with open(EXAMPLE, "rb") as f:
        scenario = tomllib.load(f)
    scenario["duration_periods"] = 4
    c = scenario["controllers"]["smlc"]
    del c["N"]
    # KL = 0.02 A/um: the example's 0.096 diverges on this basis (its analysis says so: the
    # Fourier basis' gain per harmonic is the hats' without the kernel's roll-off).
    c.update({"basis": "fourier", "H": 4, "KL": 0.02})
    run = smlc.run(scenario, analyze=False, psd=False)
    assert run.summary["controllers"]["smlc"]["status"] == "ok"
    gains = run.summary["controllers"]["smlc"]["gains"]
    assert gains["basis"] == "fourier" and gains["H"] == 4
    dt = 1.0 / run.summary["config"]["sample_rate_hz"]
    ctl = smlc.SMLC({k: v for k, v in gains.items() if k not in ("N",)}, dt)
    e, u = run.timeseries["e_smlc_um"], run.timeseries["u_smlc_a"]
    assert np.array_equal(ctl.step_many(e)[0], u)
    assert np.max(np.abs(run.timeseries["w_smlc_a"])) > 1e-3  # it learned
    with pytest.raises(smlc.ConfigError) as err:
        smlc.SMLC({"K": 1.0, "KL": 1.0, "N": 9, "basis": "fourier", "period_s": 0.01}, 1e-4)
    assert sorted(p.key for p in err.value.problems) == ["H", "N"]
