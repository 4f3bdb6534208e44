"""The kernels as Python classes: SMLC.step in a Python loop and step_many give the bits of the
C++ simulator's controller on its recorded error sequence; save/load round-trips; invalid
configurations raise ConfigError with every problem."""
import json
import math
import pickle

import numpy as np
import pytest

import smlc
from conftest import EXAMPLE


@pytest.fixture(scope="module")
def simulated():
    """The example scenario run by the C++ simulator (smlc.run; test_run.py shows its arrays are
    the CLI's to the bit), shortened to 6 periods (10 000 samples)."""
    return smlc.run(EXAMPLE, set={"duration_periods": 6})


def recorded(run, name):
    """(gains, dt, e, u, w or None) of controller `name`. The example has no sensor noise,
    quantisation or delay: the controller's input is the recorded true error."""
    gains = run.summary["controllers"][name]["gains"]
    dt = 1.0 / run.summary["config"]["sample_rate_hz"]
    assert run.summary["config"]["sensor"] == {"noise_std_um": 0.0, "quantization_um": 0.0,
                                               "delay_samples": 0}
    ts = run.timeseries
    return gains, dt, ts[f"e_{name}_um"], ts[f"u_{name}_a"], ts.get(f"w_{name}_a")


def test_smlc_step_loop_gives_the_simulators_bits(simulated):
    gains, dt, e, u, w = recorded(simulated, "smlc")
    ctl = smlc.SMLC(gains, dt)
    got_u = np.empty_like(e)
    got_w = np.empty_like(e)
    for k, ek in enumerate(e):
        uk, sk, wk, status = ctl.step_detail(float(ek))
        got_u[k], got_w[k] = uk, wk
        assert status == smlc.STATUS_OK
    assert np.array_equal(got_u, u)  # bit for bit (array_equal on doubles: exact)
    assert np.array_equal(got_w, w)
    ctl.reset()
    us = [ctl.step(float(ek))[0] for ek in e]
    assert np.array_equal(np.array(us), u)
    # Learning happened: the run is not trivially zero.
    assert np.max(np.abs(w)) > 1e-4


def test_step_many_gives_the_same_bits(simulated):
    gains, dt, e, u, _ = recorded(simulated, "smlc")
    ctl = smlc.SMLC(gains, dt)
    got, status = ctl.step_many(e)
    assert got.dtype == np.float64 and status.dtype == np.uint8
    assert np.array_equal(got, u) and not status.any()
    # Into given arrays (no allocation): the same bits, the arrays filled in place.
    ctl.reset()
    u_out = np.full_like(e, np.nan)
    s_out = np.full(e.shape, 7, dtype=np.uint8)
    r_u, r_s = ctl.step_many(e, u_out=u_out, status_out=s_out)
    assert r_u is u_out and r_s is s_out
    assert np.array_equal(u_out, u) and not s_out.any()
    # Non-contiguous or list input is converted, same result.
    ctl.reset()
    twice = np.repeat(e, 2)[::2]
    assert np.array_equal(ctl.step_many(twice)[0], u)
    with pytest.raises(ValueError):
        ctl.step_many(np.zeros((2, 3)))
    with pytest.raises(ValueError):
        ctl.step_many(e, u_out=np.zeros(3))


def test_pid_gives_the_simulators_bits(simulated):
    gains, dt, e, u, _ = recorded(simulated, "pd")
    ctl = smlc.PID(gains, dt)
    assert np.array_equal(np.array([ctl.step(float(x))[0] for x in e]), u)
    ctl.reset()
    assert np.array_equal(ctl.step_many(e)[0], u)


def test_smlc_with_learning_and_switching_off_equals_pid():
    cfg = {"K": 3e-5, "Lambda": 1500.0, "KL": 0.0, "N": 25, "period_s": 1 / 60}
    a = smlc.SMLC(cfg, 1e-5)
    b = smlc.PID(K=3e-5, Lambda=1500.0, dt=1e-5)
    e = np.sin(np.arange(3000) * 0.01) * 0.3
    assert np.array_equal(a.step_many(e)[0], b.step_many(e)[0])


def split_run(make, e, cut):
    """u over e in one go, and with the state saved at `cut`, restored into a fresh block
    (through pickle and JSON, as a user would store it) and continued."""
    whole = make().step_many(e)[0]
    first = make()
    head = first.step_many(e[:cut])[0]
    state = first.save_state()
    state = json.loads(json.dumps(pickle.loads(pickle.dumps(state))))
    second = make()
    second.load_state(state)
    tail = second.step_many(e[cut:])[0]
    return whole, np.concatenate([head, tail])


def test_save_load_round_trip():
    e = np.sin(np.arange(8000) * 2 * np.pi / 1666.6666) * 0.5 + 0.01 * np.cos(np.arange(8000))
    cfg = {"K": 3.2031e-5, "Lambda": 1466.08, "KL": 0.096093, "N": 25, "period_s": 1 / 60,
           "sp_over_h": 1.5, "Gamma": 1e4}
    whole, resumed = split_run(lambda: smlc.SMLC(cfg, 1e-5), e, 3001)
    assert np.array_equal(whole, resumed)
    e_nan = e.copy()
    e_nan[2999] = np.nan  # the derivative restarts after the cut: that memory is saved too
    whole, resumed = split_run(lambda: smlc.PID(K=3e-5, Lambda=1500.0, Gamma=1e5, dt=1e-5),
                               e_nan, 3000)
    assert np.array_equal(whole, resumed)


def test_load_state_refuses_another_controller():
    cfg = {"K": 3e-5, "Lambda": 1500.0, "KL": 0.09, "N": 25, "period_s": 1 / 60}
    a = smlc.SMLC(cfg, 1e-5)
    a.step_many(np.ones(100))
    state = a.save_state()
    other = smlc.SMLC(dict(cfg, N=20), 1e-5)
    with pytest.raises(ValueError, match="N"):
        other.load_state(state)
    with pytest.raises(ValueError):
        smlc.PID(K=1.0, Lambda=1.0, dt=1e-5).load_state(state)
    t = state["text"]
    i = len(t) // 2
    tampered = dict(state, text=t[:i] + ("0" if t[i] != "0" else "1") + t[i + 1:])
    with pytest.raises(ValueError):
        smlc.SMLC(cfg, 1e-5).load_state(tampered)


def test_status_codes():
    ctl = smlc.SMLC({"K": 1e-3, "Lambda": 100.0, "KL": 0.01, "N": 10, "period_s": 0.01,
                     "u_limit_a": 0.5}, 1e-4)
    u, st = ctl.step(float("nan"))
    assert st == smlc.STATUS_NON_FINITE_INPUT and math.isfinite(u)
    u, st = ctl.step(1e6)
    assert st == smlc.STATUS_SATURATED and u == -0.5
    ctl.reset()
    _, status = ctl.step_many(np.array([0.0, np.nan, 1e6]))
    assert list(status) == [0, 1, 2]


def test_config_error_lists_every_problem():
    with pytest.raises(smlc.ConfigError) as info:
        smlc.SMLC({"K": -1.0, "Lambda": 1500.0, "KL": 0.1, "N": 1, "period_s": 1 / 60,
                   "KLL": 2.0, "sp_s": "wide"}, 1e-5)
    err = info.value
    assert isinstance(err, ValueError)
    keys = sorted(p.key for p in err.problems)
    assert keys == ["K", "KLL", "N", "sp_s"]
    by_key = {p.key: p for p in err.problems}
    assert by_key["K"].value == "-1" and "must be a finite number >= 0" in by_key["K"].rule
    assert by_key["KLL"].rule.startswith("unknown key")
    assert all(str(p) in str(err) for p in err.problems)
    with pytest.raises(smlc.ConfigError) as info:
        smlc.PID(K=1.0, Lambda=-2.0, dt=0.0)
    assert sorted(p.key for p in info.value.problems) == ["Lambda", "sample_time_s"]


def test_undersampled_basis_warns_when_allowed():
    cfg = {"K": 1e-3, "Lambda": 100.0, "KL": 0.01, "N": 100, "period_s": 0.05}
    with pytest.raises(smlc.ConfigError):
        smlc.SMLC(cfg, 1e-3)  # h = T/N = 0.5 ms < dt
    with pytest.warns(UserWarning, match="allow_undersampled_basis"):
        smlc.SMLC(dict(cfg, allow_undersampled_basis=True), 1e-3)
