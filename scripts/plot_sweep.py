#!/usr/bin/python3
"""Plot of an `smlc sweep` table: a metric against one varied key (a line) or two (a map).

  plot_sweep.py --csv sweep.csv --metric smlc.steady_rms_um --axis KEY [--axis KEY2] --out FILE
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
    ap.add_argument("--metric", required=True)
    ap.add_argument("--axis", action="append", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    with open(a.csv, newline="") as f:
        rows = [r for r in csv.DictReader(line for line in f if not line.startswith("#"))]
    if a.metric not in rows[0]:
        raise SystemExit("plot_sweep.py: no column %r (columns: %s)" % (a.metric, ", ".join(rows[0])))

    def val(r, k):
        return float(r[k]) if r[k] != "" else math.nan

    fig, ax = plt.subplots(figsize=(7, 4.5))
    if len(a.axis) == 1:
        pts = sorted((val(r, a.axis[0]), val(r, a.metric)) for r in rows)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o")
        ax.set_xlabel(a.axis[0])
        ax.set_ylabel(a.metric)
        if all(p[1] > 0 for p in pts if not math.isnan(p[1])):
            ax.set_yscale("log")
    else:
        xs = sorted({val(r, a.axis[0]) for r in rows})
        ys = sorted({val(r, a.axis[1]) for r in rows})
        z = [[math.nan] * len(xs) for _ in ys]
        for r in rows:
            z[ys.index(val(r, a.axis[1]))][xs.index(val(r, a.axis[0]))] = val(r, a.metric)
        m = ax.pcolormesh(range(len(xs)), range(len(ys)), z, shading="nearest")
        ax.set_xticks(range(len(xs)), ["%g" % x for x in xs])
        ax.set_yticks(range(len(ys)), ["%g" % y for y in ys])
        ax.set_xlabel(a.axis[0])
        ax.set_ylabel(a.axis[1])
        fig.colorbar(m, ax=ax, label=a.metric)
    ax.set_title("sweep: " + a.metric)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.out, format="png", dpi=110)


if __name__ == "__main__":
    main()
