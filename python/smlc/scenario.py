"""Scenarios from Python: smlc.run, smlc.validate, smlc.sweep (the CLI's subcommands, results in
memory; files only with out=)."""
import json
import math
import os

import numpy as np

from . import _smlc

__all__ = ["run", "validate", "sweep", "analyze", "reproduce", "RunResult", "SweepResult",
           "ReproduceResult", "PAPER_SCENARIOS"]


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v)) if math.isfinite(v) else ("nan" if v != v else
                                                         ("inf" if v > 0 else "-inf"))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"set: cannot write {v!r} as a scenario value")


def _overrides(set):
    """--set overrides from a list of "key=value" strings or a dict {key: value}."""
    if set is None:
        return []
    if isinstance(set, dict):
        return [f"{k}={_toml_value(v)}" for k, v in set.items()]
    if isinstance(set, str):
        return [set]
    return [str(x) for x in set]


def _source(scenario):
    """(path, json text, label) of a scenario given as a path or a dict of its keys."""
    if isinstance(scenario, dict):
        return "", json.dumps(scenario, allow_nan=True), "<dict>"
    if isinstance(scenario, (str, os.PathLike)):
        return os.fspath(scenario), "", os.fspath(scenario)
    raise TypeError("scenario must be a file path or a dict of the scenario's keys")


class RunResult:
    """The outcome of smlc.run: `summary` (the summary.json content as a dict), `timeseries`
    (a dict of read-only numpy arrays named as timeseries.csv's columns: t_s, then per
    controller e_<name>_um, u_<name>_a, w_<name>_a, ...; a controller that diverged has NaN
    after it, as in the .mat). A scenario with [[runs]]: `summary` lists them, `runs` maps each
    run's name to its own RunResult, and `timeseries` is None."""

    def __init__(self, summary, timeseries=None, runs=None, warnings=(), wall_s=0.0, name="",
                 native=None):
        self.summary = summary
        self.timeseries = timeseries
        self.runs = runs if runs is not None else {}
        self.warnings = list(warnings)
        self.wall_s = wall_s
        self.name = name
        self._native = native

    def timeseries_csv(self):
        """timeseries.csv's text, as `smlc run` writes it."""
        if self._native is None:
            raise ValueError("a scenario with [[runs]]: use .runs[name].timeseries_csv()")
        return self._native.timeseries_csv()

    def __repr__(self):
        return f"RunResult({self.name!r}, runs={list(self.runs)})" if self.runs else \
            f"RunResult({self.name!r}, columns={list(self.timeseries)})"


def _one(native):
    return RunResult(json.loads(native.summary_json()), dict(native.columns()),
                     warnings=native.warnings, wall_s=native.wall_s, name=native.name,
                     native=native)


def run(scenario, out=None, set=None, analyze=True, psd=True, plots=False):
    """Runs a scenario (a file path, or a dict of its keys as in the TOML file) as `smlc run`
    does: the same simulation, the same summary. `set`: overrides (["key=value", ...] or
    {key: value}, as --set). Writes files only when `out` (a folder) is given: summary.json,
    timeseries.csv, psd.csv, the .mat, and with plots=True the PNGs. `analyze`: the convergence
    prediction of the learning controllers; `psd`: the spectra. Raises smlc.ConfigError with
    every problem of an invalid scenario (nothing written); warnings go to warnings.warn."""
    path, text, label = _source(scenario)
    runs, combined = _smlc._run(path, text, label, _overrides(set), bool(analyze), bool(psd),
                                None if out is None else os.fspath(out), bool(plots))
    if combined is None:
        return _one(runs[0])
    each = {r.name: _one(r) for r in runs}
    summary = json.loads(combined)
    return RunResult(summary, None, each, [w for r in each.values() for w in r.warnings],
                     sum(r.wall_s for r in each.values()), summary.get("scenario", ""))


def validate(scenario, set=None):
    """Loads and validates a scenario as `smlc validate`: returns the resolved configuration of
    each run (a list of dicts, the `config` of summary.json); raises smlc.ConfigError."""
    path, text, label = _source(scenario)
    return [json.loads(c) for c in _smlc._validate(path, text, label, _overrides(set))]


class SweepResult:
    """smlc.sweep's table: `header` (index, seed, the varied keys, the metric columns),
    `columns` (a dict of numpy arrays by header name; NaN for an empty cell), `csv` (the text
    `smlc sweep` prints), `wall_s`."""

    def __init__(self, header, csv, wall_s):
        self.header = list(header)
        self.csv = csv
        self.wall_s = wall_s
        rows = [line.split(",") for line in csv.splitlines()[1:] if line and line[0] != "#"]
        self.rows = rows
        self.columns = {}
        for i, name in enumerate(self.header):
            self.columns[name] = _column([r[i] if i < len(r) else "" for r in rows])


def _column(cells):
    """Integers (the index, the 64-bit seeds) exactly, numbers as float64 (NaN for an empty
    cell), text as objects."""
    try:
        ints = [int(c) for c in cells]
        return np.array(ints, dtype=np.int64 if max(ints, default=0) < 2 ** 63 else np.uint64)
    except ValueError:
        pass
    try:
        return np.array([float(c) if c else math.nan for c in cells])
    except ValueError:
        return np.array(cells, dtype=object)


def sweep(scenario, vary, set=None, jobs=0):
    """A grid of runs of a scenario file as `smlc sweep`: vary = ["key=start:stop:count[:log]",
    ...] (the first varies slowest), jobs threads (0 = all cores)."""
    path, text, _ = _source(scenario)
    if text:
        raise TypeError("sweep: give the scenario as a file path")
    if isinstance(vary, str):
        vary = [vary]
    header, _, csv, wall_s = _smlc._sweep(path, _overrides(set), list(vary), int(jobs))
    return SweepResult(header, csv, wall_s)


def analyze(scenario, set=None, run=""):
    """The convergence prediction of each learning controller, as `smlc analyze FILE --json`:
    {name: {"verdict", "convergence_factor" (per period, of the Q = 0 unquantised
    linearisation), "phase_limit_hz", "rational_approximation", "hints", "notes", "report"
    (the text `smlc analyze` prints)}}. `run`: one of the file's [[runs]]."""
    path, text, label = _source(scenario)
    out = {}
    for name, report_json, report_text in _smlc._analyze(path, text, label, _overrides(set),
                                                         str(run)):
        entry = json.loads(report_json)
        entry["report"] = report_text
        out[name] = entry
    return out


class ReproduceResult:
    """smlc.reproduce's outcome: `claims` (claims.json as a list of dicts: claim, scenario,
    measured, verdict, why) and `report` (report.md's text)."""

    def __init__(self, claims, report):
        self.claims = claims
        self.report = report


def reproduce(out=None, only=None, jobs=0, plots=False):
    """The paper's study as `smlc reproduce`: every paper scenario (or `only`, a list of ids
    from smlc.PAPER_SCENARIOS) run on `jobs` threads (0 = all cores), the claims evaluated.
    Files only with `out` (DIR/<scenario>/, claims.json, report.md; the PNGs with plots=True)."""
    if isinstance(only, str):
        only = [x for x in only.split(",") if x]
    claims, report = _smlc._reproduce(list(only or []), int(jobs),
                                      None if out is None else os.fspath(out), bool(plots))
    return ReproduceResult(json.loads(claims), report)


PAPER_SCENARIOS = tuple(_smlc._paper_scenario_ids())
