#!/usr/bin/python3
"""Plot of an `smlc compare` run: each controller's per-period RMS of the PES (the noise-free run)
relative to its first period, on a log scale.

  plot_compare.py --csv compare_periods.csv --out FILE
"""
import argparse
import csv
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--csv", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    with open(a.csv, newline="") as f:
        rows = list(csv.DictReader(f))
    names = [k for k in rows[0] if k != "period"]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for n in names:
        pts = [(int(r["period"]), float(r[n])) for r in rows if r[n] != ""]
        if not pts or not pts[0][1] > 0:
            continue
        first = pts[0][1]
        ax.plot([p[0] for p in pts], [max(p[1] / first, 1e-17) for p in pts], marker=".", label=n)
    ax.set_yscale("log")
    ax.set_xlabel("period")
    ax.set_ylabel("PES period RMS / period 1 (noise-free run)")
    ax.axhline(0.1, color="grey", lw=0.6, ls="--")
    ax.axhline(0.01, color="grey", lw=0.6, ls=":")
    ax.set_title("smlc compare: convergence")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.out, format="png", dpi=110)


if __name__ == "__main__":
    main()
