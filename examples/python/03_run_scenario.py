#!/usr/bin/python3
"""A scenario run by the C++ simulator, from a file and from a dict: summary and traces in
memory, files only with out=; an invalid scenario raises ConfigError with every problem."""
import os

import numpy as np

import smlc

here = os.path.dirname(os.path.abspath(__file__))
scenario = os.path.join(here, "..", "..", "scenarios", "examples", "vcm_60hz_pd_vs_smlc.toml")
r = smlc.run(scenario, set={"duration_periods": 10})
for name, c in r.summary["controllers"].items():
    m = c["metrics"]
    print(f"{name:5s} steady RMS {m['steady_rms_um']:.4g} um, periods to 1 % "
          f"{m['periods_to_1pct']}, u RMS {m['u_rms_a']:.3g} A")
t, e = r.timeseries["t_s"], r.timeseries["e_smlc_um"]
print(f"{t.size} samples, last period's peak |e| {np.max(np.abs(e[-1667:])):.3g} um")

bad = {"sample_rate_hz": -100.0,
       "controllers": {"smlc": {"K": 1e-5, "Lambda": 1000.0, "KL": -1.0, "N": 1}}}
try:
    smlc.run(bad)
except smlc.ConfigError as err:
    print(f"{len(err.problems)} problems:")
    for p in err.problems:
        print(f"  {p.key} = {p.value}: {p.rule}")
    assert len(err.problems) >= 3
