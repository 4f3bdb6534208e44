"""smlc.benchmark("ieej") against the CLI's `smlc benchmark ieej` on the same options: the same
summary.json content and table; files only with out=; a bad option raises ValueError."""
import json
import os

import numpy as np
import pytest
from conftest import run_cli

import smlc

ARGS = {"cases": [1, 17], "revolutions": 30, "seed": 2, "jobs": 1}


def test_benchmark_equals_the_cli(cli, tmp_path, monkeypatch):
    out = tmp_path / "cli"
    p = run_cli(cli, "benchmark", "ieej", "--cases", "1,17", "--revolutions", "30", "--seed", "2",
                "--jobs", "1", "--out", str(out), "--no-plots", "--quiet")
    assert p.returncode == 0, p.stderr
    with open(out / "summary.json") as f:
        want = json.load(f)
    monkeypatch.chdir(tmp_path)
    r = smlc.benchmark("ieej", **ARGS)
    assert sorted(os.listdir(tmp_path)) == ["cli"]  # nothing written without out=
    assert r.summary == want
    assert [(c["case"], c["controller"]) for c in r.cases] == [
        (1, "baseline"), (1, "smlc"), (17, "baseline"), (17, "smlc")]
    assert r.table in p.stdout  # the table as the CLI prints it
    # The RRO table used: rro_table.csv's values (17 significant digits: the same doubles).
    csv = np.loadtxt(out / "rro_table.csv", comments="#")
    assert r.rro_table.shape == (220,) and np.array_equal(r.rro_table, csv)
    # The learning controller lowers the repeatable error on both cases (docs/benchmark.md).
    for case in (1, 17):
        rows = {c["controller"]: c for c in r.cases if c["case"] == case}
        assert rows["smlc"]["rpe_pp_pct_tp"] < rows["baseline"]["rpe_pp_pct_tp"]


def test_benchmark_writes_the_cli_folder(tmp_path):
    r = smlc.benchmark("ieej", out=tmp_path / "b", **ARGS)
    assert sorted(os.listdir(tmp_path / "b")) == ["report.md", "rro_table.csv", "summary.json"]
    with open(tmp_path / "b" / "summary.json") as f:
        assert json.load(f) == r.summary


def test_benchmark_bad_options():
    with pytest.raises(ValueError, match="cases"):
        smlc.benchmark("ieej", cases="0-40", revolutions=30)
    with pytest.raises(ValueError, match="unknown benchmark"):
        smlc.benchmark("nope")
