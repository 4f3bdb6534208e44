#!/usr/bin/python3
"""Plots of `smlc reproduce`, drawn like the paper's figures (matplotlib).

Usage: plot_paper.py DIR ID [ID ...]   (ID: fig2to4 fig5 fig6 fig7 fig8 fig12 fig13 sec4)

Reads what smlc wrote into DIR/<ID>/ (summary.json, timeseries.csv, psd.csv, and the basis and
convergence tables), never recomputes a result, and writes DIR/<ID>/*.png. Each PNG goes to a
temporary name first and is renamed when complete. Conventions of the paper: PD dotted, SMLC
solid.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PD_STYLE = dict(color="black", linestyle=":", linewidth=1.2)
COLORS = {"smlc": "tab:blue", "smlc_paper": "tab:red", "smlc_lead": "tab:green"}
LABELS = {
    "pd": "PD",
    "smlc": "SMLC, working setting",
    "smlc_paper": "SMLC, paper's setting (N = 100)",
    "smlc_lead": "SMLC, N = 100 with phase lead",
}


def save(fig, path):
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)


def load_summary(folder):
    with open(os.path.join(folder, "summary.json")) as f:
        return json.load(f)


def load_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.genfromtxt(path, delimiter=",", skip_header=1, filling_values=np.nan)
    if data.ndim == 1:
        data = data.reshape(-1, len(header))
    return {name: data[:, i] for i, name in enumerate(header)}


def label(name, ctl=None):
    text = LABELS.get(name, name)
    if ctl is not None and ctl.get("kind") == "learning":
        gains = ctl.get("gains", {})
        extra = f"N = {gains.get('N')}"
        if gains.get("lead_samples"):
            extra += f", lead {gains.get('lead_samples')}"
        if name not in ("smlc_paper", "smlc_lead"):
            text += f" ({extra})"
        if ctl.get("status") == "diverged":
            text += ", diverged"
    return text


def style(name):
    if name.startswith("pd"):
        return dict(PD_STYLE)
    return dict(color=COLORS.get(name, None), linestyle="-", linewidth=1.0)


def period_rms_axes(ax, controllers, period_s=None, normalise=None):
    for name, ctl in controllers.items():
        rms = np.array(ctl["metrics"]["period_rms_um"], dtype=float)
        if rms.size == 0:
            continue
        y = rms / normalise if normalise else rms
        ax.semilogy(np.arange(1, rms.size + 1), y, marker="o", markersize=2.5,
                    label=label(name, ctl), **style(name))
    ax.set_xlabel("learning period")
    ax.grid(True, which="both", alpha=0.3)


def run_title(run):
    return run["name"]


# ------------------------------------------------------------------------- Figs. 2-4
def plot_fig2to4(d):
    folder = os.path.join(d, "fig2to4")
    summary = load_summary(folder)
    smlc = summary["config"]["controllers"]["smlc"]
    n = int(smlc["N"])
    shapes = load_csv(os.path.join(folder, "shape_functions.csv"))
    t = shapes["t_s"]
    T = t[-1]
    fig, ax = plt.subplots(figsize=(7, 3))
    for i in range(n + 1):
        ax.plot(t / T, shapes[f"phi_{i}"], label=f"$\\Phi_{{{i}}}$")
    ax.set_xlabel("t / T")
    ax.set_ylabel("$\\Phi_i(t)$")
    ax.set_title(f"Fig. 2: periodic piecewise-linear shape functions, N = {n}, d = 2T/N")
    ax.legend(ncol=n + 1, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.25))
    fig.tight_layout()
    save(fig, os.path.join(folder, "shape_functions.png"))

    ap = load_csv(os.path.join(folder, "approximation.csv"))
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(ap["t_s"] / T, ap["influence"], color="black", label="influence function I(t)")
    ax.plot(ap["t_s"] / T, ap["approximation"], color="tab:red", linestyle="--",
            label=f"$\\sum_i C_i \\Phi_i(t)$, N = {n}")
    knots = np.arange(n + 1) / n
    h = 1.0 / n
    for i, k in enumerate(knots):
        ci = np.interp(k, ap["t_s"] / T, ap["influence"])
        x = np.array([k - h, k, k + h])
        ax.plot(x, ci * np.array([0, 1, 0]), color="tab:gray", linewidth=0.7,
                label="$C_i \\Phi_i(t)$" if i == 0 else None)
    ax.set_xlim(0, 1)
    ax.set_xlabel("t / T")
    ax.set_ylabel("influence (normalised)")
    ax.set_title("Fig. 3: an influence function approximated by N = 5 shape functions")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, os.path.join(folder, "approximation.png"))

    k = load_csv(os.path.join(folder, "kernels.csv"))
    z = load_csv(os.path.join(folder, "regressors.csv"))
    fig, axes = plt.subplots(2, 3, figsize=(10, 5.2), sharex=True)
    titles = ["(a) $0 < t_1 < sp/2$", "(b) $sp/2 < t_2 < T - sp/2$", "(c) $T - sp/2 < t_3 < T$"]
    for j, key in enumerate(["ker_t1", "ker_t2", "ker_t3"]):
        ax = axes[0, j]
        ax.plot(k["tau_s"] / T, k[key] * T, color="tab:purple", label="Ker(t, $\\tau$)")
        for i in range(n + 1):
            ax.plot(t / T, shapes[f"phi_{i}"] * np.max(k[key] * T), color="tab:gray",
                    linewidth=0.5)
        ax.set_title(titles[j], fontsize=10)
        ax.set_ylabel("Ker x T (unit area)" if j == 0 else "")
    for j in range(3):
        ax = axes[1, j]
        for i in range(n):
            ax.plot(z["t_s"] / T, z[f"z_{i}"], label=f"$z_{{{i}}}(t)$")
        ax.set_xlabel("t / T")
        if j == 0:
            ax.set_ylabel("$z_i(t) = \\int Ker\\, \\Phi_i\\, d\\tau$")
    axes[1, 2].legend(fontsize=7, ncol=2)
    sp_over_h = smlc.get("sp_over_h", None)
    fig.suptitle("Fig. 4: triangular kernel at three positions (top) and the regressors z_i(t) "
                 f"from the kernel's regressor() (bottom), N = {n}"
                 + (f", sp = {sp_over_h} h" if sp_over_h else ""), fontsize=10)
    fig.tight_layout()
    save(fig, os.path.join(folder, "kernels.png"))


# ------------------------------------------------------------------------- Fig. 5 / 7
def error_panels(folder, summary, ts, learners, title, tmax=None, xunit="s"):
    ctls = summary["controllers"]
    fig, axes = plt.subplots(len(learners), 1, figsize=(8, 2.3 * len(learners) + 0.6),
                             sharex=True, squeeze=False)
    t = ts["t_s"]
    sel = slice(None) if tmax is None else (t <= tmax)
    for ax, name in zip(axes[:, 0], learners):
        ax.plot(t[sel], ts["e_pd_um"][sel], label="PD", **PD_STYLE)
        ax.plot(t[sel], ts[f"e_{name}_um"][sel], label=label(name, ctls[name]), **style(name))
        ax.set_ylabel("error (um)")
        ax.legend(fontsize=8, loc="upper right")
        ax.grid(True, alpha=0.3)
        finite = ts["e_pd_um"][sel]
        lim = 1.3 * np.nanmax(np.abs(finite))
        ax.set_ylim(-lim, lim)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def plot_fig5(d):
    folder = os.path.join(d, "fig5")
    summary = load_summary(folder)
    ts = load_csv(os.path.join(folder, "timeseries.csv"))
    learners = [n for n in summary["controllers"] if n.startswith("smlc")]
    fs = summary["config"]["sample_rate_hz"]
    f0 = summary["config"]["disturbance"]["f0_hz"]
    fig = error_panels(folder, summary, ts, learners,
                       f"Fig. 5: tracking error, PD (dotted) vs SMLC (solid), {fs/1e3:g} kHz, "
                       f"d1 of Eq. (23) at {f0:g} Hz")
    save(fig, os.path.join(folder, "error.png"))
    fig, ax = plt.subplots(figsize=(8, 4))
    period_rms_axes(ax, summary["controllers"])
    ax.set_ylabel("RMS error per period (um)")
    ax.set_title("Fig. 5: per-period RMS error (log scale)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, os.path.join(folder, "period_rms.png"))


def plot_fig6(d):
    folder = os.path.join(d, "fig6")
    summary = load_summary(folder)
    psd = load_csv(os.path.join(folder, "psd.csv"))
    f = psd["f_hz"]
    f0 = summary["config"]["disturbance"]["f0_hz"]
    orders = summary["config"]["disturbance"]["harmonic_orders"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for name, ctl in summary["controllers"].items():
        key = f"psd_{name}_um2_per_hz"
        if key not in psd:
            continue
        ax.semilogx(f[1:], 10 * np.log10(psd[key][1:] + 1e-300), label=label(name, ctl),
                    **style(name))
    for h in orders:
        ax.axvline(h * f0, color="tab:orange", linewidth=1.8 if h == 1 else 0.8,
                   linestyle="-" if h == 1 else "--", alpha=0.8,
                   label=f"{f0:g} Hz (paper's claim)" if h == 1 else
                   ("disturbance harmonics" if h == orders[1] else None))
    ax.set_xlim(10, min(f[-1], 10e3))
    lo, hi = ax.get_ylim()
    ax.set_ylim(max(lo, -260), hi)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD of the error (dB re 1 um$^2$/Hz)")
    ax.set_title("Fig. 6: error power spectra after convergence (Welch, last half of the run)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, os.path.join(folder, "spectrum.png"))


def plot_fig7(d):
    folder = os.path.join(d, "fig7")
    summary = load_summary(folder)
    run = next(r for r in summary["runs"] if r["name"] == "noise")
    ts = load_csv(os.path.join(folder, "noise", "timeseries.csv"))
    dist = run["config"]["disturbance"]
    sensor = run["config"]["sensor"]
    fig = error_panels(folder, run, ts, ["smlc"],
                       f"Fig. 7: tracking error with white noise (sigma_u = "
                       f"{1e3 * dist['input_noise_std_a']:g} mA, sigma_y = "
                       f"{sensor['noise_std_um']:g} um), PD dotted, SMLC solid")
    save(fig, os.path.join(folder, "error.png"))
    rp = load_csv(os.path.join(folder, "repetitive.csv"))
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.semilogy(rp["period"], 100 * rp["repetitive_noise_over_pd"], color="tab:blue",
                marker="o", markersize=4, label="SMLC with noise: (noise run) - (noise alone)")
    ax.semilogy(rp["period"], 100 * rp["repetitive_no_noise_over_pd"], color="tab:orange",
                linestyle="--", marker="x", markersize=4, label="SMLC without noise")
    ax.axhline(100, label="PD", **PD_STYLE)
    ax.axhline(1, color="gray", linewidth=0.6, linestyle="--", label="1 % of PD")
    ax.set_xlabel("learning period")
    ax.set_ylabel("repetitive error, % of PD's RMS")
    ax.set_title("Fig. 7: the repetitive convergence with noise is that without noise")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, os.path.join(folder, "repetitive.png"))
    fig, ax = plt.subplots(figsize=(8, 4))
    period_rms_axes(ax, run["controllers"])
    clean = next(r for r in summary["runs"] if r["name"] == "no_noise")
    rms = np.array(clean["controllers"]["smlc"]["metrics"]["period_rms_um"], dtype=float)
    ax.semilogy(np.arange(1, rms.size + 1), rms, color="tab:blue", linestyle="--",
                linewidth=0.8, label="SMLC without noise")
    ax.set_ylabel("RMS error per period (um)")
    ax.set_title("Fig. 7: per-period RMS error with noise (the noise floor dominates)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, os.path.join(folder, "period_rms.png"))


# ------------------------------------------------------------------------- Fig. 8
def plot_fig8(d):
    folder = os.path.join(d, "fig8")
    summary = load_summary(folder)
    runs = sorted(summary["runs"], key=lambda r: r["config"]["disturbance"]["f0_hz"])
    cmap = plt.get_cmap("viridis")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, name, title in [(axes[0], "smlc_paper", "one fixed KL, N = 100 (or T/dt)"),
                            (axes[1], "smlc", "a setting per frequency (lead 2)")]:
        for i, r in enumerate(runs):
            f0 = r["config"]["disturbance"]["f0_hz"]
            pd = r["controllers"]["pd"]["metrics"]["steady_rms_um"]
            c = r["controllers"][name]
            rms = np.array(c["metrics"]["period_rms_um"], dtype=float)
            ax.semilogy(np.arange(1, rms.size + 1), rms / pd, color=cmap(i / max(1, len(runs) - 1)),
                        label=f"{f0:g} Hz (N = {c['gains']['N']})")
        ax.axhline(1.0, **PD_STYLE, label="PD")
        ax.axhline(0.1, color="gray", linewidth=0.6, linestyle="--")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("learning period")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("per-period RMS / PD's steady RMS")
    fig.suptitle("Fig. 8: SMLC error convergence at 1 kHz for several disturbance frequencies",
                 fontsize=10)
    fig.tight_layout()
    save(fig, os.path.join(folder, "convergence.png"))

    conv = load_csv(os.path.join(folder, "convergence.csv"))
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    f = conv["f0_hz"]
    for key, col, lab in [("paper", "tab:red", "fixed KL (smlc_paper)"),
                          ("working", "tab:blue", "per-frequency setting (smlc)")]:
        p = conv[f"{key}_periods_to_10pct"]
        never = np.isnan(p)
        top = 65
        axes[0].semilogx(f[~never], p[~never], marker="o", color=col, label=lab)
        if never.any():
            axes[0].semilogx(f[never], np.full(never.sum(), top), marker="x", linestyle="none",
                             color=col, markersize=9, label=f"{lab}: never (plotted at {top})")
        axes[1].semilogx(f, conv[f"{key}_factor"], marker="o", color=col, label=lab)
    axes[0].set_xlabel("disturbance fundamental f0 (Hz)")
    axes[0].set_ylabel("periods to stay below 10 % of PD")
    axes[0].grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[1].axhline(1.0, color="black", linewidth=0.8)
    axes[1].set_xlabel("disturbance fundamental f0 (Hz)")
    axes[1].set_ylabel("predicted convergence factor / period")
    axes[1].grid(True, which="both", alpha=0.3)
    axes[1].legend(fontsize=8)
    fig.suptitle("Fig. 8: convergence against disturbance frequency (factor > 1: diverges)",
                 fontsize=10)
    fig.tight_layout()
    save(fig, os.path.join(folder, "periods_vs_frequency.png"))


# ------------------------------------------------------------------------- Figs. 12-13
def plot_fig12(d):
    folder = os.path.join(d, "fig12")
    summary = load_summary(folder)
    runs = summary["runs"]
    fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.6 * len(runs) + 0.5), sharex=True,
                             squeeze=False)
    for ax, r in zip(axes[:, 0], runs):
        ts = load_csv(os.path.join(folder, r["name"], "timeseries.csv"))
        ax.plot(ts["t_s"], ts["e_pd_um"], label="PD", **PD_STYLE)
        ax.plot(ts["t_s"], ts["e_smlc_paper_um"], color="tab:red", linewidth=1.0,
                label=label("smlc_paper", r["controllers"]["smlc_paper"]))
        delay = r["config"]["sensor"]["delay_samples"]
        ax.set_title(f"I/O delay {delay} sample(s) ({delay} ms) + Table 1's 88 us", fontsize=9)
        ax.set_ylabel("error (um)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle("Fig. 12: emulated experiment, 1 kHz, 0.1 um encoder, 1 Hz disturbance, "
                 "N = 100, fixed KL (PD dotted, SMLC solid)", fontsize=10)
    fig.tight_layout()
    save(fig, os.path.join(folder, "error.png"))


def plot_fig13(d):
    folder = os.path.join(d, "fig13")
    summary = load_summary(folder)
    runs = [r for r in summary["runs"] if r["config"]["sensor"]["delay_samples"] == 0]
    runs.sort(key=lambda r: r["config"]["disturbance"]["f0_hz"])
    fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.3 * len(runs) + 0.5), sharex=True,
                             squeeze=False)
    for ax, r in zip(axes[:, 0], runs):
        ts = load_csv(os.path.join(folder, r["name"], "timeseries.csv"))
        f0 = r["config"]["disturbance"]["f0_hz"]
        x = ts["t_s"] * f0
        ax.plot(x, ts["e_pd_um"], label="PD", **PD_STYLE)
        ax.plot(x, ts["e_smlc_paper_um"], color="tab:red", linewidth=1.0,
                label=f"SMLC at {f0:g} Hz")
        ax.set_ylabel("error (um)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[-1, 0].set_xlabel("time in disturbance periods, t f0")
    fig.suptitle("Fig. 13: emulated experiment at 1, 5 and 10 Hz, N = 100, fixed KL, "
                 "no I/O delay", fontsize=10)
    fig.tight_layout()
    save(fig, os.path.join(folder, "error.png"))

    fig, ax = plt.subplots(figsize=(8, 4))
    cmap = {1: "tab:blue", 5: "tab:orange", 10: "tab:red"}
    for r in sorted(summary["runs"], key=lambda r: (r["config"]["sensor"]["delay_samples"],
                                                    r["config"]["disturbance"]["f0_hz"])):
        f0 = r["config"]["disturbance"]["f0_hz"]
        delay = r["config"]["sensor"]["delay_samples"]
        pd = r["controllers"]["pd"]["metrics"]["steady_rms_um"]
        rms = np.array(r["controllers"]["smlc_paper"]["metrics"]["period_rms_um"], dtype=float)
        ax.semilogy(np.arange(1, rms.size + 1), rms / pd, color=cmap.get(int(f0), None),
                    linestyle="-" if delay == 0 else "--",
                    label=f"{f0:g} Hz, I/O delay {delay} ms")
    ax.axhline(1.0, label="PD", **PD_STYLE)
    ax.set_xlabel("learning period")
    ax.set_ylabel("per-period RMS / PD's steady RMS")
    ax.set_title("Fig. 13: per-period error relative to PD (fixed KL, N = 100)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, os.path.join(folder, "period_rms.png"))


# ------------------------------------------------------------------------- Section 4
def plot_sec4(d):
    folder = os.path.join(d, "sec4")
    summary = load_summary(folder)
    runs = summary["runs"]
    fig, axes = plt.subplots(1, len(runs), figsize=(11, 4), sharey=True, squeeze=False)
    for ax, r in zip(axes[0], runs):
        period_rms_axes(ax, r["controllers"])
        fs = r["config"]["sample_rate_hz"]
        ax.set_title(f"{fs/1e3:g} kHz ({r['name']})", fontsize=10)
        ax.legend(fontsize=8)
    axes[0, 0].set_ylabel("RMS error per period (um)")
    fig.suptitle("Section 4: 200 Hz disturbance, N = 100 (d = 0.1 ms) vs N = 10 with phase lead",
                 fontsize=10)
    fig.tight_layout()
    save(fig, os.path.join(folder, "period_rms.png"))


PLOTS = {
    "fig2to4": plot_fig2to4,
    "fig5": plot_fig5,
    "fig6": plot_fig6,
    "fig7": plot_fig7,
    "fig8": plot_fig8,
    "fig12": plot_fig12,
    "fig13": plot_fig13,
    "sec4": plot_sec4,
}


def main(argv):
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    d = argv[1]
    for ident in argv[2:]:
        if ident not in PLOTS:
            print(f"plot_paper.py: unknown figure {ident!r} (one of {', '.join(PLOTS)})",
                  file=sys.stderr)
            return 2
        PLOTS[ident](d)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
