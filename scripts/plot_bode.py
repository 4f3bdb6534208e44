#!/usr/bin/python3
"""Bode plot (magnitude and phase) of the CSV written by `smlc bode` (f_hz,re,im,mag_db,phase_deg).

Called by smlc through smlc::io::run_plot_script, which appends `--out TMP.png`.
Resonance peaks (local maxima of the magnitude standing above their surroundings) are marked
with their frequency.
"""
import argparse
import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    cols = ("f_hz", "mag_db", "phase_deg")
    return {c: np.array([float(r[c]) for r in rows]) for c in cols}


def resonance_peaks(f, mag_db, prominence_db=3.0):
    """Indices of local maxima that stand prominence_db above the minima on both sides."""
    peaks = []
    for i in range(1, len(f) - 1):
        if mag_db[i] >= mag_db[i - 1] and mag_db[i] > mag_db[i + 1]:
            left = mag_db[max(0, i - 200):i].min() if i > 0 else mag_db[i]
            right = mag_db[i + 1:i + 200].min()
            if mag_db[i] - max(left, right) >= prominence_db:
                peaks.append(i)
    return peaks


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--csv", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--title", default="")
    ap.add_argument("--nyquist-hz", type=float, default=None)
    ap.add_argument("--points", default=None, help="CSV of user-chosen points to mark")
    a = ap.parse_args()
    d = read_csv(a.csv)
    f, mag, ph = d["f_hz"], d["mag_db"], d["phase_deg"]
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6.5))
    ax1.semilogx(f, mag, lw=1.2)
    ax2.semilogx(f, ph, lw=1.2)
    for i in resonance_peaks(f, mag):
        ax1.plot(f[i], mag[i], "v", color="C3", ms=6)
        ax1.annotate(f"{f[i] / 1e3:.2f} kHz", (f[i], mag[i]), textcoords="offset points",
                     xytext=(4, 6), fontsize=8, color="C3")
    if a.points:
        p = read_csv(a.points)
        ax1.semilogx(p["f_hz"], p["mag_db"], "o", ms=4, color="C1", label="requested points")
        ax2.semilogx(p["f_hz"], p["phase_deg"], "o", ms=4, color="C1")
        ax1.legend(loc="best", fontsize=8)
    if a.nyquist_hz:
        for ax in (ax1, ax2):
            ax.axvline(a.nyquist_hz, color="0.5", ls="--", lw=0.8)
        ax1.text(a.nyquist_hz, ax1.get_ylim()[1], " Nyquist", va="top", ha="right", fontsize=8,
                 color="0.4")
    ax1.set_ylabel("magnitude (dB re 1 um/A)")
    ax2.set_ylabel("phase (deg)")
    ax2.set_xlabel("frequency (Hz)")
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
    if a.title:
        ax1.set_title(a.title, fontsize=10)
    fig.tight_layout()
    fig.savefig(a.out, dpi=120, format="png")


if __name__ == "__main__":
    main()
