#!/usr/bin/python3
"""Side-by-side comparison of smlc with the tools servo engineers use today (issue 6).

One workload for everyone, exported by smlc itself (smlc_bench --export-workload): the paper's
VCM discretised at 100 kHz (9 states: 6 + Pade(3)), the PD and SMLC gains of
scenarios/fig5.toml, Eq. (23)'s disturbance at 60 Hz (the sample sequence), the SMLC's z table,
and smlc's own error sequences from sim::simulate(). Each peer runs the same closed loop and
must reproduce smlc's error sequence to the tolerance stated beside it; then a table of
samples/s and the ratio of each to smlc (smlc's rate: the median of its Google Benchmark
BM_ClosedLoopPd / BM_ClosedLoopSmlc).

Peers: SciPy signal.dlsim on the closed-loop PD, SciPy sosfilt on the closed-loop transfer
function, a per-sample Python/numpy loop of the PD and of the SMLC, Octave lsim on the
closed-loop PD and a per-sample Octave loop of the SMLC (octave-cli, pkg load control).

Run by hand or by `cmake --build build --target bench`:
    /usr/bin/python3 bench/compare_peers.py --bench build/smlc_bench [--ticks 100000]
Exit status: 0 when every peer agrees with smlc, 1 otherwise, 2 for bad arguments.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np
from scipy import signal

HERE = os.path.dirname(os.path.abspath(__file__))

# Tolerances on max|e_peer - e_smlc| / max|e_smlc|, with their reasons.
# Same algorithm, different arithmetic order (numpy's matrix product, Octave's BLAS, dlsim's
# dense recursion): rounding of 1e-16 relative per operation, amplified by the lightly damped
# resonances (zeta = 0.01) over the run; 1e-9 leaves three orders of margin above what is
# measured and still catches any difference in the law or the timing convention, which shows
# at 1e-2 or more.
TOL_SAME_ALGORITHM = 1e-9
# sosfilt runs a different realisation: the closed-loop transfer function factored into poles
# and zeros by ss2zpk (roots of a degree-9 numerator that SciPy itself flags as badly
# conditioned, with clustered poles near z = 1); measured 2e-8, 1e-6 bounds it with margin.
TOL_SOSFILT = 1e-6


def run_smlc_bench(bench, args):
    out = subprocess.run([bench] + args, check=True, capture_output=True, text=True)
    return out.stdout


def smlc_rates(bench):
    """Median items/s of BM_ClosedLoopPd and BM_ClosedLoopSmlc over their 7 repetitions."""
    text = run_smlc_bench(bench, ["--benchmark_filter=^BM_ClosedLoop(Pd|Smlc)(/|$)",
                                  "--benchmark_format=json"])
    data = json.loads(text)
    rates = {}
    for b in data["benchmarks"]:
        if b.get("aggregate_name") == "median":
            rates[b["run_name"].split("/")[0]] = b["items_per_second"]
    return rates["BM_ClosedLoopPd"], rates["BM_ClosedLoopSmlc"]


def read_workload(path):
    """The workload smlc_bench --export-workload wrote, its matrices and signals as arrays."""
    with open(path) as f:
        w = json.load(f)
    for key in ("A", "B", "C", "D", "d", "e_pd", "e_smlc"):
        w[key] = np.asarray(w[key], dtype=float)
    return w


def closed_loop_pd(w):
    """State space from d to e of plant + PD: u[k] = -K((e[k] - e[k-1]) fs + Lambda e[k])."""
    a, b, c = w["A"], w["B"], w["C"]
    fs = w["sample_rate_hz"]
    k, lam = w["pd"]["K"], w["pd"]["Lambda"]
    n = a.shape[0]
    # state [x; e_prev]; e = C x; u = -K (fs + Lambda) C x + K fs e_prev
    acl = np.zeros((n + 1, n + 1))
    acl[:n, :n] = a - k * (fs + lam) * (b @ c)
    acl[:n, n] = (k * fs * b)[:, 0]
    acl[n, :n] = c[0]
    bcl = np.vstack([b, [[0.0]]])
    ccl = np.hstack([c, [[0.0]]])
    return acl, bcl, ccl


def timed(fn, min_time_s=0.5, max_reps=50):
    """Median CPU (process) time of fn() over repetitions filling about min_time_s.

    Returns (seconds, the last result). CPU time, as smlc's Google Benchmark rate."""
    times, result = [], None
    start = time.process_time()
    while len(times) < max_reps and (len(times) < 3 or time.process_time() - start < min_time_s):
        t0 = time.process_time()
        result = fn()
        times.append(time.process_time() - t0)
        if times[-1] > min_time_s:  # slow peers: one run is enough
            break
    return float(np.median(times)), result


def pd_loop(w):
    a, b, c, d = w["A"], w["B"], w["C"], w["d"]
    fs = w["sample_rate_hz"]
    k, lam = w["pd"]["K"], w["pd"]["Lambda"]
    x = np.zeros((a.shape[0], 1))
    e_prev = 0.0
    out = np.empty(len(d))
    for i in range(len(d)):
        e = float(c @ x)
        s = (e - e_prev) * fs + lam * e
        u = -k * s
        x = a @ x + b * (u + d[i])
        e_prev = e
        out[i] = e
    return out


def smlc_loop(w):
    a, b, c, d = w["A"], w["B"], w["C"], w["d"]
    fs = w["sample_rate_hz"]
    dt = 1.0 / fs
    g = w["smlc"]
    k, lam, kl_dt, n_basis = g["K"], g["Lambda"], g["KL"] * dt, g["N"]
    ph = w["phase"]
    p, q, active = ph["P"], ph["Q"], ph["active"]
    first = np.asarray(ph["first"])
    z = np.asarray(ph["z"]).reshape(p, active)
    coeff = np.zeros(n_basis)
    x = np.zeros((a.shape[0], 1))
    e_prev = 0.0
    r = 0
    out = np.empty(len(d))
    for i in range(len(d)):
        e = float(c @ x)
        idx = (first[r] + np.arange(active)) % n_basis
        zr = z[r]
        wff = float(coeff[idx] @ zr)
        s = (e - e_prev) * fs + lam * e
        u = wff - k * s
        coeff[idx] -= kl_dt * zr * s
        x = a @ x + b * (u + d[i])
        e_prev = e
        r = (r + q) % p
        out[i] = e
    return out


def octave_peers(workload_path, ticks):
    """Octave lsim on the closed-loop PD and a per-sample Octave SMLC loop (compare_peers.m)."""
    octave = shutil.which("octave-cli")
    if octave is None:
        return None, "octave-cli not found (apt-get install octave octave-control)"
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [octave, "--no-gui", "--quiet", "--eval",
               "addpath('%s'); compare_peers('%s', '%s');" % (HERE, workload_path, tmp)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            return None, "octave failed: " + proc.stderr.strip()[-400:]
        res = {}
        for name in ("lsim_pd", "loop_smlc"):
            with open(os.path.join(tmp, name + ".txt")) as f:
                seconds = float(f.readline())
            e = np.fromfile(os.path.join(tmp, name + ".bin"), dtype="<f8")
            res[name] = (seconds, e[:ticks])
        return res, None


def relative_difference(e, ref):
    e = np.asarray(e, dtype=float).ravel()
    if e.shape != ref.shape or not np.all(np.isfinite(e)):
        return float("inf")
    return float(np.max(np.abs(e - ref)) / np.max(np.abs(ref)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bench", default=os.path.join("build", "smlc_bench"),
                    help="path of the smlc_bench binary (default build/smlc_bench)")
    ap.add_argument("--ticks", type=int, default=100000,
                    help="samples of the workload (default 100000 = 1 s at 100 kHz)")
    args = ap.parse_args()
    if not (os.path.isfile(args.bench) and os.access(args.bench, os.X_OK)):
        print("compare_peers.py: --bench %s: not an executable file (build the smlc_bench "
              "target first)" % args.bench, file=sys.stderr)
        return 2
    if args.ticks < 1000:
        print("compare_peers.py: --ticks %d: must be >= 1000 samples" % args.ticks,
              file=sys.stderr)
        return 2

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "workload.json")
        run_smlc_bench(args.bench, ["--export-workload=" + path, "--export-ticks=%d" % args.ticks])
        w = read_workload(path)
        e_pd = w["e_pd"]
        e_smlc = w["e_smlc"]
        n = len(w["d"])
        print("workload: VCM %d states at %.0f Hz, %d samples, PD K=%g Lambda=%g, "
              "SMLC N=%d KL=%g" % (w["A"].shape[0], w["sample_rate_hz"], n, w["pd"]["K"],
                                   w["pd"]["Lambda"], w["smlc"]["N"], w["smlc"]["KL"]))
        rate_pd, rate_smlc = smlc_rates(args.bench)
        rows = [("smlc (BM_ClosedLoopPd, median)", "PD", rate_pd, 0.0, 0.0),
                ("smlc (BM_ClosedLoopSmlc, median)", "SMLC", rate_smlc, 0.0, 0.0)]

        acl, bcl, ccl = closed_loop_pd(w)
        dt = 1.0 / w["sample_rate_hz"]
        sys_cl = (acl, bcl, ccl, np.zeros((1, 1)), dt)
        t, (_, y, _) = timed(lambda: signal.dlsim(sys_cl, w["d"]))
        rows.append(("SciPy signal.dlsim", "PD", n / t, relative_difference(y, e_pd),
                     TOL_SAME_ALGORITHM))
        with warnings.catch_warnings():  # SciPy warns of the badly conditioned numerator
            warnings.simplefilter("ignore")
            zz, pp, kk = signal.ss2zpk(acl, bcl, ccl, np.zeros((1, 1)))
            sos = signal.zpk2sos(zz, pp, kk)
        t, y = timed(lambda: signal.sosfilt(sos, w["d"]))
        # zpk2sos pads the 9 zeros with one at the origin (as many zeros as poles), which
        # drops the loop's one-sample delay (e[k] depends on d[k-1]): put it back.
        y = np.concatenate([[0.0], y[:-1]])
        rows.append(("SciPy signal.sosfilt", "PD (linear only)", n / t,
                     relative_difference(y, e_pd), TOL_SOSFILT))
        t, y = timed(lambda: pd_loop(w), min_time_s=0.2)
        rows.append(("Python/numpy per-sample loop", "PD", n / t, relative_difference(y, e_pd),
                     TOL_SAME_ALGORITHM))
        t, y = timed(lambda: smlc_loop(w), min_time_s=0.2)
        rows.append(("Python/numpy per-sample loop", "SMLC", n / t,
                     relative_difference(y, e_smlc), TOL_SAME_ALGORITHM))
        oct_res, oct_err = octave_peers(path, n)
        if oct_res is None:
            print("Octave peers skipped: " + oct_err, file=sys.stderr)
        else:
            t, y = oct_res["lsim_pd"]
            rows.append(("Octave lsim (control)", "PD", n / t, relative_difference(y, e_pd),
                         TOL_SAME_ALGORITHM))
            t, y = oct_res["loop_smlc"]
            rows.append(("Octave per-sample loop", "SMLC", n / t,
                         relative_difference(y, e_smlc), TOL_SAME_ALGORITHM))

    print()
    print("| tool | controller | samples/s | ratio to smlc | max rel. diff. of e | tolerance | agrees |")
    print("|---|---|---:|---:|---:|---:|---|")
    ok = True
    for name, ctrl, rate, diff, tol in rows:
        ref = rate_smlc if ctrl == "SMLC" else rate_pd
        agrees = diff <= tol
        ok = ok and agrees
        print("| %s | %s | %.3g | %.3g | %.1e | %s | %s |" %
              (name, ctrl, rate, rate / ref, diff, "%.0e" % tol if tol else "reference",
               "yes" if agrees else "NO"))
    print()
    print("ratio = samples/s of the tool / samples/s of smlc on the same controller; "
          "samples/s of the peers: median CPU time (process time; Octave cputime) of whole "
          "runs of %d samples, as smlc's Google Benchmark rate is CPU time" % n)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
