#!/usr/bin/python3
"""How smlc scales (issue 15): the single loop, the batched engine per core and on all cores,
and a 64-run Monte Carlo sweep (`smlc sweep --vary seed=1:64`) on one process and on 1 and 2
MPI ranks, each with its ratio to the single loop, measured in this one run.

Two tables:
1. Google Benchmark medians (the 7 repetitions the benchmarks set): BM_ClosedLoopSmlc (the single loop, samples/s),
   BM_BatchedSmlc/1 and /2 (the batched engine on 1 and 2 threads, simulation-samples/s: the
   same workload per lane). The ratio is to BM_ClosedLoopSmlc, in CPU time for the one-thread
   rows (BM_ClosedLoopSmlc's own rate is CPU time), in wall time for /2. BM_BatchedSmlc/1 is
   run once more for each lower version of the batched loop the machine can run
   (SMLC_BATCH_ISA=avx2, =x86-64): on an AVX-512 machine, the AVX2 row is the AVX2 version's
   speed on this core, the nearest this machine gives to "on AVX2".
2. The 64-run sweep, runs/s of the whole command's wall time and runs per CPU-second (user +
   system, the MPI ranks included), medians of 3 repetitions (process start, loading,
   convergence analysis, runs, table; mpirun's start included for the MPI rows): one process
   on the single simulator (--no-batch --jobs 1), batched on 1 thread and on every core, and
   `mpirun -np 1` / `-np 2` (--jobs 1 per rank). The ratios are to the single-simulator row.
   Every row's sweep.csv must have the bytes of the first.

Run by hand or by `cmake --build build --target bench`:
    /usr/bin/python3 bench/bench_scale.py --bench build/smlc_bench --smlc build/smlc
        [--mpiexec mpirun] [--scenario scenarios/examples/vcm_60hz_pd_vs_smlc.toml]
Exit status: 0, 1 when a row's table differs from the first's, 2 for bad arguments.
"""
import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def medians(bench, pattern="^(BM_ClosedLoopSmlc|BM_BatchedSmlc)(/|$)", isa_env=None):
    """Median rates by benchmark name: (items/s as reported, items per CPU second), and the
    label (the batched loop's version)."""
    env = dict(os.environ)
    if isa_env:
        env["SMLC_BATCH_ISA"] = isa_env
    out = subprocess.run([bench, "--benchmark_filter=" + pattern, "--benchmark_format=json"],
                         check=True, capture_output=True, text=True, env=env).stdout
    rates, isa = {}, ""
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            # the benchmarks set their own repetitions (7): "BM_BatchedSmlc/1/repeats:7/..."
            name = "/".join(p for p in b["run_name"].split("/") if not p.startswith("repeats:"))
            reported = b["items_per_second"]
            # UseRealTime benchmarks report items per wall second; per CPU second from the times
            cpu = reported * b["real_time"] / b["cpu_time"] if "real_time" in name else reported
            rates[name] = (reported, cpu)
            isa = b.get("label", isa) or isa
    return rates, isa


def cpu_flags():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def mpi_env():
    env = dict(os.environ)
    # Loopback in a container: shared memory and self transports, more ranks than cores allowed.
    env.setdefault("OMPI_MCA_btl", "self,vader")
    env.setdefault("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
    env.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")
    return env


def sweep_rate(cmd, tmp, reps, env=None):
    """Median runs/s of wall time and runs per CPU second (user + system of the command and
    every process it waited for: the MPI ranks too) over reps runs; the table of the last."""
    walls, cpus = [], []
    for _ in range(reps):
        shutil.rmtree(os.path.join(tmp, "out"), ignore_errors=True)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, cwd=tmp, env=env, capture_output=True)
        walls.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    with open(os.path.join(tmp, "out", "sweep.csv"), "rb") as f:
        table = f.read()
    return 64 / statistics.median(walls), 64 / statistics.median(cpus), table


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bench", default=os.path.join("build", "smlc_bench"))
    ap.add_argument("--smlc", default=os.path.join("build", "smlc"))
    ap.add_argument("--mpiexec", default=shutil.which("mpirun") or "")
    ap.add_argument("--scenario",
                    default=os.path.join(ROOT, "scenarios", "examples", "vcm_60hz_pd_vs_smlc.toml"))
    ap.add_argument("--reps", type=int, default=3, help="sweep repetitions (default 3)")
    args = ap.parse_args()
    for p in (args.bench, args.smlc):
        if not (os.path.isfile(p) and os.access(p, os.X_OK)):
            print("bench_scale.py: %s: not an executable file" % p, file=sys.stderr)
            return 2
    bench = os.path.abspath(args.bench)
    smlc = os.path.abspath(args.smlc)
    scenario = os.path.abspath(args.scenario)
    cores = os.cpu_count() or 1

    rates, isa = medians(bench)
    single = rates["BM_ClosedLoopSmlc"][1]
    flags = cpu_flags()
    print("instruction set of the batched loop: %s (chosen at run time; the rest of the build "
          "is generic x86-64); %d cores; the CPU has %s" %
          (isa, cores, ", ".join(f for f in ("avx512f", "avx2", "fma") if f in flags) or
           "none of avx512f, avx2"))
    print()
    print("| engine | samples/s (median of 7) | per CPU-second | ratio to the single loop |")
    print("|---|---:|---:|---:|")
    print("| single loop (BM_ClosedLoopSmlc) | %.3g | %.3g | 1 |" % (single, single))
    one = "BM_BatchedSmlc/1/real_time"
    rows = [(one, "batched, 1 thread (per core), %s" % isa, rates, True),
            ("BM_BatchedSmlc/2/real_time", "batched, 2 threads (all cores), %s" % isa, rates,
             False)]
    # The lower versions of the loop on this core (SMLC_BATCH_ISA), after the default's run.
    for lower, flag in (("avx2", "avx2"), ("x86-64", None)):
        if lower != isa and (flag is None or flag in flags) and one in rates:
            r, _ = medians(bench, "^BM_BatchedSmlc/1(/|$)", lower)
            rows.insert(len(rows) - 1, (one, "batched, 1 thread, %s version (SMLC_BATCH_ISA=%s)"
                                        % (lower, lower), r, True))
    for name, label, r, per_cpu in rows:
        if name in r:
            reported, cpu = r[name]
            ratio = (cpu if per_cpu else reported) / single
            print("| %s (%s) | %.3g | %s | %.2f |" % (label, name, reported,
                                                     "%.3g" % cpu if per_cpu else "-", ratio))
    print()
    print("ratio: per CPU-second for the one-thread rows (as BM_ClosedLoopSmlc's rate), wall "
          "time for the two-thread row (its CPU time counts the main thread only)")

    base = [smlc, "sweep", scenario, "--vary", "seed=1:64", "--set", "sensor.noise_std_um=0.05",
            "--no-plot", "--out", "out"]
    rows = [("one process, single simulator (--no-batch --jobs 1)", base + ["--no-batch",
                                                                         "--jobs", "1"], None),
            ("one process, batched, 1 thread (--jobs 1)", base + ["--jobs", "1"], None),
            ("one process, batched, all cores (--jobs %d)" % cores, base + ["--jobs", str(cores)],
             None)]
    if args.mpiexec:
        root = ["--allow-run-as-root"] if os.getuid() == 0 else []
        for np_ in (1, 2):
            rows.append(("mpirun -np %d, batched, --jobs 1 per rank" % np_,
                         [args.mpiexec] + root + ["--oversubscribe", "-np", str(np_)] + base +
                         ["--jobs", "1"], mpi_env()))
    print()
    print("64-run sweep (smlc sweep --vary seed=1:64, 20 periods of 60 Hz at 100 kHz, PD + SMLC "
          "per run), wall time of the whole command, median of %d:" % args.reps)
    print()
    print("| sweep | runs/s (wall) | ratio | runs per CPU-second | ratio | same sweep.csv |")
    print("|---|---:|---:|---:|---:|---|")
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        first, first_table = None, None
        for label, cmd, env in rows:
            wall, cpu, table = sweep_rate(cmd, tmp, args.reps, env)
            if first is None:
                first, first_table = (wall, cpu), table
            same = table == first_table
            ok = ok and same
            print("| %s | %.3g | %.2f | %.3g | %.2f | %s |" %
                  (label, wall, wall / first[0], cpu, cpu / first[1], "yes" if same else "NO"))
    print()
    print("ratio: to the first row (one process on the single simulator), measured in this run. "
          "runs per CPU-second: 64 / (user + system time of the command and its ranks): the "
          "cost per run whatever else the machine runs; runs/s (wall): what a user waits")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
