#!/usr/bin/python3
"""The Python package's speed (issue 16): a Python loop calling SMLC.step() per sample,
SMLC.step_many() over an array, and smlc.run() on a scenario, against the per-sample
Python/numpy SMLC loop of bench/compare_peers.py and the C++ simulator's own rates
(smlc_bench's BM_ClosedLoopSmlc and BM_SmlcStep medians). A benchmark, not a test: it prints a
table (docs/performance.md quotes it) and checks only that the loops agree with smlc.

Workload: the one of compare_peers.py (smlc_bench --export-workload): the paper's VCM at 100 kHz
(9 states), the SMLC gains of scenarios/fig5.toml, Eq. (23) at 60 Hz.

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_python.py --bench build/smlc_bench

Exit status: 0 when every loop agrees with smlc, 1 otherwise, 2 for bad arguments.
"""
import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import compare_peers  # noqa: E402  (the workload, timed(), the numpy SMLC loop)

import smlc  # noqa: E402


def bench_rates(bench, n_basis):
    """Median items/s of BM_ClosedLoopSmlc and of BM_SmlcStep/<N>/1.5 (the kernel alone)."""
    text = compare_peers.run_smlc_bench(bench, [
        f"--benchmark_filter=^(BM_ClosedLoopSmlc|BM_SmlcStep/{n_basis}/1.5)(/|$)",
        "--benchmark_format=json"])
    rates = {}
    for b in json.loads(text)["benchmarks"]:
        if b.get("aggregate_name", "median") == "median" and "items_per_second" in b:
            rates[b["run_name"].split("/")[0]] = b["items_per_second"]
    return rates


def python_closed_loop(w, ctl):
    """The compare_peers.py closed loop with the controller replaced by smlc.SMLC.step()."""
    a, b, c, d = w["A"], w["B"], w["C"], w["d"]
    x = np.zeros((a.shape[0], 1))
    out = np.empty(len(d))
    for i in range(len(d)):
        e = float(c @ x)
        u, _ = ctl.step(e)
        x = a @ x + b * (u + d[i])
        out[i] = e
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bench", default=os.path.join("build", "smlc_bench"))
    ap.add_argument("--ticks", type=int, default=100000)
    ap.add_argument("--scenario", default=os.path.join(HERE, "..", "scenarios", "fig5.toml"))
    args = ap.parse_args()
    if not (os.path.isfile(args.bench) and os.access(args.bench, os.X_OK)):
        print(f"bench_python.py: --bench {args.bench}: not an executable file", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "workload.json")
        compare_peers.run_smlc_bench(args.bench, ["--export-workload=" + path,
                                                  f"--export-ticks={args.ticks}"])
        w = compare_peers.read_workload(path)
    e_ref = w["e_smlc"]
    n = len(w["d"])
    g = w["smlc"]
    dt = 1.0 / w["sample_rate_hz"]
    cfg = {k: g[k] for k in ("K", "Lambda", "KL", "N", "period_s", "sp_s") if k in g}
    rates = bench_rates(args.bench, g["N"])
    closed_rate = rates.get("BM_ClosedLoopSmlc", float("nan"))
    kernel_rate = rates.get("BM_SmlcStep", float("nan"))
    print(f"workload: VCM {w['A'].shape[0]} states at {w['sample_rate_hz']:.0f} Hz, {n} samples, "
          f"SMLC N={g['N']} KL={g['KL']}")
    rows = []  # (what, samples/s, reference name, reference rate, agreement)

    def fresh():
        return smlc.SMLC(cfg, dt)

    t, y = compare_peers.timed(lambda: compare_peers.smlc_loop(w), min_time_s=0.2)
    rows.append(("Python/numpy per-sample loop (compare_peers.py), closed loop", n / t,
                 "BM_ClosedLoopSmlc", closed_rate, compare_peers.relative_difference(y, e_ref)))
    t, y = compare_peers.timed(lambda: python_closed_loop(w, fresh()), min_time_s=0.2)
    rows.append(("Python loop, SMLC.step() per sample + numpy plant, closed loop", n / t,
                 "BM_ClosedLoopSmlc", closed_rate, compare_peers.relative_difference(y, e_ref)))

    def step_loop():
        ctl = fresh()
        step = ctl.step
        return np.array([step(e)[0] for e in e_ref.tolist()])

    t, u_loop = compare_peers.timed(step_loop, min_time_s=0.2)
    t_many, u_many = compare_peers.timed(lambda: fresh().step_many(e_ref)[0])
    same = 0.0 if np.array_equal(u_loop, u_many) else float("inf")
    rows.append(("Python loop of SMLC.step() on the recorded error, controller only", n / t,
                 "BM_SmlcStep", kernel_rate, same))
    rows.append(("SMLC.step_many() on the recorded error, controller only", n / t_many,
                 "BM_SmlcStep", kernel_rate, same))
    u_out = np.empty(n)
    s_out = np.empty(n, dtype=np.uint8)
    t_into, _ = compare_peers.timed(lambda: fresh().step_many(e_ref, u_out=u_out,
                                                                status_out=s_out))
    rows.append(("SMLC.step_many(e, u_out=, status_out=) (no allocation)", n / t_into,
                 "BM_SmlcStep", kernel_rate, 0.0 if np.array_equal(u_out, u_many) else
                 float("inf")))

    def run_once():
        t0 = time.process_time()
        r = smlc.run(args.scenario, set={"duration_periods": 60}, analyze=False, psd=False)
        return time.process_time() - t0, r

    total, r = run_once()
    samples = r.summary["ticks"] * len(r.summary["controllers"])
    rows.append((f"smlc.run({os.path.basename(args.scenario)}, 60 periods), the whole call",
                 samples / total, "BM_ClosedLoopSmlc", closed_rate, 0.0))
    rows.append(("smlc.run(...): the simulation alone (RunResult.wall_s, wall clock)",
                 samples / r.wall_s, "BM_ClosedLoopSmlc", closed_rate, 0.0))

    print()
    print("| loop | samples/s | reference (C++, median) | ratio to it | max rel. diff. |")
    print("|---|---:|---|---:|---:|")
    ok = True
    for what, rate, ref, ref_rate, diff in rows:
        ok = ok and diff <= compare_peers.TOL_SAME_ALGORITHM
        print(f"| {what} | {rate:.3g} | {ref} {ref_rate:.3g} | {rate / ref_rate:.3g} | "
              f"{diff:.2g} |")
    print()
    print("max rel. diff.: of e against smlc's own closed loop (same algorithm, numpy's "
          "rounding: tolerance 1e-9), or 0 / inf for bit equality of u (step vs step_many)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
