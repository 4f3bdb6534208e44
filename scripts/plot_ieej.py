#!/usr/bin/python3
"""The figure of `smlc benchmark ieej`: RPE per sector (nominal and worst case), NRPE spectrum,
the sensitivity of every case, and IEEJ.md's cancellation bound with each learning
controller's RPEpp / baseline's drawn on it.

  plot_ieej.py --data plot_data.json --out FILE
"""
import argparse
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

REV_HZ = 120.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    d = json.load(open(a.data))
    fig, ax = plt.subplots(2, 2, figsize=(12, 8))
    for which, style in (("nominal", "-"), ("worst", "--")):
        c = d[which]
        for name, rpe in c["rpe"].items():
            ax[0, 0].plot(range(len(rpe)), rpe, style, label="case %d %s" % (c["case"], name))
        for name, psd in c["nrpe_psd"].items():
            f = [k * REV_HZ for k in range(len(psd))]
            ax[0, 1].semilogy(f[1:], psd[1:], style, label="case %d %s" % (c["case"], name))
    ax[0, 0].set_xlabel("sector")
    ax[0, 0].set_ylabel("RPE (%TP)")
    ax[0, 0].set_title("repeatable PES per sector")
    ax[0, 0].legend(fontsize=8)
    ax[0, 1].set_xlabel("frequency (Hz)")
    ax[0, 1].set_ylabel("NRPE |DFT|^2 / 220 (%TP^2)")
    ax[0, 1].set_title("NRPE spectrum (mean over revolutions)")
    ax[0, 1].legend(fontsize=8)
    for c, s in zip(d["cases"], d["sensitivity_db"]):
        ax[1, 0].semilogx(d["sensitivity_hz"], s, lw=0.7, label=str(c) if c in (1, 15) else None)
    ax[1, 0].set_xlabel("frequency (Hz)")
    ax[1, 0].set_ylabel("|S| (dB)")
    ax[1, 0].set_title("baseline sensitivity, every case")
    ax[1, 0].legend(fontsize=8, title="case")
    for b in d["bound"]:
        ax[1, 1].plot(d["bound_hz"], b, color="0.6", lw=0.6)
    ax[1, 1].plot([], [], color="0.6", label="perfect cancellation below f (each case)")
    names = sorted({k for r in d["ratio"] for k in r})
    for name in names:
        ys = [r.get(name) for r in d["ratio"] if r.get(name) is not None]
        for y in ys:
            ax[1, 1].axhline(y, lw=0.4, color="C3")
        ax[1, 1].plot([], [], color="C3", label="%s RPEpp / baseline's (each case)" % name)
    ax[1, 1].set_xlim(0, 13200)
    ax[1, 1].set_ylim(0, 1.1)
    ax[1, 1].set_xlabel("cancelled below f (Hz)")
    ax[1, 1].set_ylabel("RPEpp / baseline RPEpp")
    ax[1, 1].set_title("what bounds a learning controller")
    ax[1, 1].legend(fontsize=8)
    for x in ax.flat:
        x.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.out, format="png", dpi=100)


if __name__ == "__main__":
    main()
