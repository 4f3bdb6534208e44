"""Shared fixtures of the smlc Python tests (run by ctest: python/tests/test_*.py, one ctest each,
with PYTHONPATH at the build tree's python/ folder and SMLC_CLI the built tool)."""
import json
import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.environ.get("SMLC_SOURCE_DIR", os.path.abspath(os.path.join(HERE, "..", "..")))
EXAMPLE = os.path.join(SOURCE_DIR, "scenarios", "examples", "vcm_60hz_pd_vs_smlc.toml")


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("SMLC_CLI")
    if not path or not os.path.exists(path):
        pytest.fail("SMLC_CLI must name the built smlc tool (ctest sets it)")
    return path


@pytest.fixture(scope="session")
def source_dir():
    return SOURCE_DIR


def run_cli(cli, *args, cwd=None):
    return subprocess.run([cli, *args], capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="session")
def example_run(cli, tmp_path_factory):
    """The CLI's run of the example scenario, shortened to 6 periods (10 000 samples): its
    folder, summary and .mat."""
    from scipy.io import loadmat
    out = tmp_path_factory.mktemp("cli_example")
    r = run_cli(cli, "run", EXAMPLE, "--out", str(out), "--no-plots", "--set",
                "duration_periods=6")
    assert r.returncode == 0, r.stderr
    with open(out / "summary.json") as f:
        summary = json.load(f)
    mat = loadmat(str(out / "vcm_60hz_pd_vs_smlc.mat"))
    return out, summary, mat


def read_csv_columns(path):
    """timeseries.csv as {column: list of floats} (the shortest round-trip text smlc writes
    reads back to the same double; an empty cell is None)."""
    with open(path) as f:
        header = f.readline().strip().split(",")
        cols = {h: [] for h in header}
        for line in f:
            for h, cell in zip(header, line.rstrip("\n").split(",")):
                cols[h].append(float(cell) if cell else None)
    return cols


sys.path.insert(0, HERE)
