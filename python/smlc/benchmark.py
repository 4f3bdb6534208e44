"""The IEEJ HDD track-following benchmark (docs/benchmark.md) from Python, as `smlc benchmark
ieej`: every case for every controller, the same numbers and (with out=) the same files."""
import json
import os

import numpy as np

from . import _smlc


class BenchmarkResult:
    """smlc.benchmark's outcome: `summary` (summary.json's content as a dict: per case and
    controller the metrics in % of the track pitch, the predicted factor and the baseline loop's
    margins; per controller the mean and worst), `cases` (summary["cases"], a list of dicts),
    `table` (the table as `smlc benchmark` prints it) and `rro_table` (the 220 values used, in
    tracks, a numpy array)."""

    def __init__(self, summary, table, rro_table):
        self.summary = summary
        self.cases = summary["cases"]
        self.table = table
        self.rro_table = rro_table

    def __repr__(self):
        return (f"BenchmarkResult({self.summary['benchmark']}, {len(self.cases)} rows, "
                f"R = {self.summary['revolutions']})")


def benchmark(name="ieej", cases="1-30", controllers=("baseline", "smlc"), revolutions=1000,
              seed=1, rro_table=None, jobs=0, out=None, plots=False):
    """Runs a field benchmark (name "ieej": the IEEJ benchmark V1, 30 plant cases) as the CLI's
    `smlc benchmark ieej`: cases as text ("1-30", "1,5,15") or a list of ints; controllers from
    "baseline" and "smlc"; revolutions R per case; rro_table a file (.mat, .csv, .toml) or None
    for the built-in generator; jobs threads (0 = all cores). Files only with out (the folder
    the CLI writes; the PNG with plots=True). Raises ValueError naming a bad option."""
    if name != "ieej":
        raise ValueError(f"benchmark: {name!r}: unknown benchmark (known: 'ieej')")
    if not isinstance(cases, str):
        cases = ",".join(str(int(c)) for c in cases)
    if isinstance(controllers, str):
        controllers = [c for c in controllers.split(",") if c]
    summary, table, rro = _smlc._benchmark_ieej(
        ",".join(controllers), cases, int(revolutions),
        None if rro_table is None else os.fspath(rro_table), int(seed), int(jobs),
        None if out is None else os.fspath(out), bool(plots))
    return BenchmarkResult(json.loads(summary), table, np.array(rro))
