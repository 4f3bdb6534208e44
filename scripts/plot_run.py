#!/usr/bin/python3
"""Plots of one `smlc run` folder (summary.json, timeseries.csv, psd.csv), with matplotlib.

  plot_run.py --dir DIR --kind error|period_rms|spectrum --out FILE.png

error: tracking error against time, one line per controller; period_rms: per-period RMS on a
log scale; spectrum: Welch PSD of the error after convergence, disturbance harmonics marked.
"""
import argparse
import csv
import json
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    cols = {h: [] for h in header}
    for r in body:
        for h, v in zip(header, r):
            cols[h].append(float(v) if v != "" else math.nan)
    return cols


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", required=True)
    ap.add_argument("--kind", required=True, choices=["error", "period_rms", "spectrum"])
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    with open(os.path.join(a.dir, "summary.json")) as f:
        summary = json.load(f)
    names = list(summary["controllers"].keys())
    fig, ax = plt.subplots(figsize=(8, 4.5))
    title = summary["scenario"]
    if a.kind == "error":
        ts = read_csv(os.path.join(a.dir, "timeseries.csv"))
        for n in names:
            key = "e_%s_um" % n
            if key in ts:
                ax.plot(ts["t_s"], ts[key], lw=0.8, label=n)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("tracking error e (um)")
        ax.set_title(title + ": tracking error")
    elif a.kind == "period_rms":
        for n in names:
            rms = summary["controllers"][n]["metrics"]["period_rms_um"]
            ax.semilogy(range(1, len(rms) + 1), [r if r and r > 0 else math.nan for r in rms],
                        marker="o", ms=3, label=n)
        ax.set_xlabel("learning period")
        ax.set_ylabel("RMS error per period (um)")
        ax.set_title(title + ": per-period RMS")
    else:
        ps = read_csv(os.path.join(a.dir, "psd.csv"))
        for n in names:
            key = "psd_%s_um2_per_hz" % n
            if key in ps:
                ax.loglog(ps["f_hz"][1:], ps[key][1:], lw=0.8, label=n)
        dist = summary["config"]["disturbance"]
        for h in dist["harmonic_orders"]:
            ax.axvline(h * dist["f0_hz"], color="grey", ls=":", lw=0.8)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("PSD of e (um^2/Hz)")
        ax.set_title(title + ": error spectrum after convergence (dotted: disturbance harmonics)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.out, format="png", dpi=110)


if __name__ == "__main__":
    main()
