"""smlc.run against the CLI on the same file: the arrays equal the CLI's .mat (full precision)
and timeseries.csv to the last bit, the summary equals summary.json; a dict scenario; files
only with out=; ConfigError carries every problem the CLI prints."""
import json
import os
import tomllib

import numpy as np
import pytest
from conftest import EXAMPLE, read_csv_columns, run_cli
from scipy.io import loadmat

import smlc

SHORT = {"duration_periods": 6}


def test_run_equals_the_cli_to_the_last_bit(example_run, tmp_path, monkeypatch):
    out, summary, mat = example_run
    monkeypatch.chdir(tmp_path)
    r = smlc.run(EXAMPLE, set=SHORT)
    assert os.listdir(tmp_path) == []  # nothing written without out=
    assert r.summary == summary
    cols = read_csv_columns(out / "timeseries.csv")
    assert list(r.timeseries) == list(cols)  # the same names, in the same order
    for name, values in r.timeseries.items():
        assert values.dtype == np.float64 and not values.flags.writeable
        assert np.array_equal(values, mat[name].ravel()), name  # .mat: full precision
        assert np.array_equal(values, np.array(cols[name])), name  # CSV: shortest round trip
    assert r.timeseries_csv() == (out / "timeseries.csv").read_text()


def test_run_from_a_dict_and_with_out(example_run, tmp_path):
    _, summary, mat = example_run
    with open(EXAMPLE, "rb") as f:
        scenario = tomllib.load(f)
    scenario.update(SHORT)
    r = smlc.run(scenario, out=tmp_path / "res")
    assert r.summary["controllers"] == summary["controllers"]
    assert r.summary["config"] == summary["config"]
    for name in ("e_smlc_um", "u_smlc_a", "w_smlc_a", "e_pd_um", "u_pd_a"):
        assert np.array_equal(r.timeseries[name], mat[name].ravel())
    written = sorted(os.listdir(tmp_path / "res"))
    assert written == ["psd.csv", "summary.json", "timeseries.csv", "vcm_60hz_pd_vs_smlc.mat"]
    with open(tmp_path / "res" / "summary.json") as f:
        assert json.load(f) == r.summary
    # The set= overrides as a dict or as --set strings are the same run.
    r2 = smlc.run(EXAMPLE, set=["duration_periods=6", "controllers.smlc.N=20"])
    r3 = smlc.run(EXAMPLE, set={"duration_periods": 6, "controllers.smlc.N": 20})
    assert r2.summary == r3.summary and r2.summary["controllers"]["smlc"]["gains"]["N"] == 20


def test_runs_scenario_equals_the_cli(cli, tmp_path):
    text = open(EXAMPLE).read() + (
        '\n[[runs]]\nname = "n20"\nset = ["controllers.smlc.N=20"]\n'
        '\n[[runs]]\nname = "n25"\nset = []\n')
    path = tmp_path / "two.toml"
    path.write_text(text)
    cli_out = tmp_path / "cli"
    p = run_cli(cli, "run", str(path), "--out", str(cli_out), "--no-plots", "--set",
                "duration_periods=4")
    assert p.returncode == 0, p.stderr
    r = smlc.run(path, set={"duration_periods": 4})
    with open(cli_out / "summary.json") as f:
        assert r.summary == json.load(f)
    assert r.timeseries is None and list(r.runs) == ["n20", "n25"]
    for name, run in r.runs.items():
        mat = loadmat(str(cli_out / name / "vcm_60hz_pd_vs_smlc.mat"))
        for col, values in run.timeseries.items():
            assert np.array_equal(values, mat[col].ravel()), (name, col)


def cli_problem_lines(stderr):
    """The problem lines the CLI prints after its 'N problems in FILE' line."""
    lines = stderr.strip().splitlines()
    start = next(i for i, line in enumerate(lines) if "problem" in line and "nothing written"
                 in line)
    return lines[start + 1:]


def test_config_error_carries_every_problem_the_cli_prints(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(open(EXAMPLE).read()
                   .replace("N = 25", "N = 1")
                   .replace("KL = 0.0960930", "KL = -0.5")
                   .replace("sample_rate_hz = 100000.0", "sample_rate_hz = -5.0\nsampel = 3"))
    p = run_cli(cli, "run", str(bad), "--out", str(tmp_path / "o"), "--no-plots")
    assert p.returncode == 2
    expected = cli_problem_lines(p.stderr)
    assert len(expected) >= 3
    with pytest.raises(smlc.ConfigError) as info:
        smlc.run(bad, out=tmp_path / "py")
    err = info.value
    assert isinstance(err, ValueError)
    assert [str(x) for x in err.problems] == expected
    keys = {x.key for x in err.problems}
    assert {"sample_rate_hz", "sampel"} <= keys
    for x in err.problems:
        assert x.file == str(bad) and x.rule and x.line > 0
    assert not (tmp_path / "o").exists() and not (tmp_path / "py").exists()
    with pytest.raises(smlc.ConfigError) as info:
        smlc.run({"sample_rate_hz": -1.0, "controllers": {"pd": {"K": 1.0}}})
    assert any(x.key == "sample_rate_hz" for x in info.value.problems)


def test_validate_and_sweep(tmp_path):
    cfg = smlc.validate(EXAMPLE)
    assert len(cfg) == 1 and cfg[0]["controllers"]["smlc"]["N"] == 25
    s = smlc.sweep(EXAMPLE, ["controllers.smlc.N=20:25:2"], set=SHORT, jobs=1)
    assert "controllers.smlc.N" in s.header
    assert list(s.columns["controllers.smlc.N"]) == [20, 25]
    assert s.columns["smlc.steady_rms_um"].dtype == np.float64
    seeds = [int(line.split(",")[1]) for line in s.csv.splitlines()[1:3]]
    assert list(s.columns["seed"]) == seeds  # 64-bit seeds exactly


def test_analyze_equals_the_cli(cli):
    p = run_cli(cli, "analyze", EXAMPLE, "--json")
    assert p.returncode == 0, p.stderr
    got = smlc.analyze(EXAMPLE)
    assert {name: {k: v for k, v in entry.items() if k != "report"}
            for name, entry in got.items()} == json.loads(p.stdout)
    text = run_cli(cli, "analyze", EXAMPLE).stdout
    assert "controller smlc:\n" + got["smlc"]["report"] in text


def test_reproduce_equals_the_cli(cli, tmp_path):
    """fig2to4 (the basis figures: no simulation, quick): the same claims, report and files."""
    p = run_cli(cli, "reproduce", "--only", "fig2to4", "--no-plots", "--out",
                str(tmp_path / "cli"))
    assert p.returncode == 0, p.stderr
    r = smlc.reproduce(only=["fig2to4"], out=tmp_path / "py")
    assert r.claims == json.load(open(tmp_path / "cli" / "claims.json"))
    assert r.report == (tmp_path / "cli" / "report.md").read_text()
    for root, _, files in os.walk(tmp_path / "cli"):
        for f in files:
            rel = os.path.relpath(os.path.join(root, f), tmp_path / "cli")
            assert (tmp_path / "py" / rel).read_bytes() == (tmp_path / "cli" / rel).read_bytes()
    assert "fig5" in smlc.PAPER_SCENARIOS
