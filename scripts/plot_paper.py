#!/usr/bin/python3
"""Plots of `smlc reproduce`, drawn like the paper's figures (matplotlib).

Usage: plot_paper.py DIR ID [ID ...]   (ID: fig2to4 fig5 fig6 fig7 fig8 fig12 fig13 sec4)
       plot_paper.py --serve DIR       (what smlc reproduce runs: one ID a line on stdin, as
                                        soon as DIR/<ID>/ is complete; answers "ok ID" or
                                        "error ID MESSAGE" a line on stdout)

Reads what smlc wrote into DIR/<ID>/ (summary.json, timeseries.csv, psd.csv, and the basis and
convergence tables; a run that reuses another's names its files in summary.json), never
recomputes a result, and writes DIR/<ID>/*.png. Each PNG goes to a temporary name first and is
renamed when complete. Long time series are drawn as their min/max envelope per pixel column
(every peak kept, the CSV untouched). Conventions of the paper: PD dotted, SMLC solid.
"""
import io
import json
import os
import sys
import traceback

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["axes.titley"] = 1.0  # a fixed title position: no tick-label measuring
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DPI = 90  # 8 in = 720 px: the report's width; text stays legible
PD_STYLE = dict(color="black", linestyle=":", linewidth=1.2)
COLORS = {"smlc": "tab:blue", "smlc_paper": "tab:red", "smlc_lead": "tab:green",
          "smlc_q0": "tab:cyan", "smlc_paper_q0": "tab:pink", "smlc_bl": "tab:purple"}
LABELS = {
    "pd": "PD",
    "smlc": "SMLC, working setting",
    "smlc_paper": "SMLC, paper's setting (N = 100)",
    "smlc_lead": "SMLC, N = 100 with phase lead, Q = 0",
    "smlc_q0": "SMLC, working setting, Q = 0",
    "smlc_paper_q0": "SMLC, N = 100, Q = 0",
    "smlc_bl": "SMLC, working setting, boundary layer",
}
# The learners drawn in the error panels (the *_q0 linear references and the sec4 grid are in
# the per-period and spectrum plots only).
ERROR_PANELS = ("smlc", "smlc_bl", "smlc_paper", "smlc_lead")


def figure(rows, cols, width, height, top=0.45, bottom=0.55, left=0.75, right=0.2, hgap=0.3,
           wgap=0.35, **kw):
    """A figure with fixed margins in inches (instead of tight_layout, which measures every
    tick label again and costs about half the drawing time): `top` leaves room for the
    (sup)title, `bottom` for the x label, `left` for the y label."""
    fig, axes = plt.subplots(rows, cols, figsize=(width, height), squeeze=False, **kw)
    axes_h = (height - top - bottom - (rows - 1) * hgap) / rows
    axes_w = (width - left - right - (cols - 1) * wgap) / cols
    fig.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height,
                        top=1 - top / height, hspace=hgap / axes_h, wspace=wgap / axes_w)
    return fig, axes


def save(fig, path):
    tmp = path + ".tmp.png"
    try:
        fig.savefig(tmp, dpi=DPI)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)


def load_summary(folder):
    with open(os.path.join(folder, "summary.json")) as f:
        return json.load(f)


def load_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
        text = f.read()
    try:  # the C parser; cells after a divergence are empty, which it refuses
        data = np.loadtxt(io.StringIO(text), delimiter=",", ndmin=2)
    except ValueError:
        data = np.genfromtxt(io.StringIO(text), delimiter=",", filling_values=np.nan)
    if data.ndim == 1:
        data = data.reshape(-1, len(header))
    return {name: data[:, i] for i, name in enumerate(header)}


def run_csv(folder, entry, kind, run=None):
    """DIR/<id>/[<run>/]<kind>.csv, or the reused run's file named in the summary entry."""
    ref = entry.get(kind + "_csv")
    if ref:
        return load_csv(os.path.normpath(os.path.join(folder, ref)))
    return load_csv(os.path.join(folder, *([run] if run else []), kind + ".csv"))


def envelope(x, y, columns):
    """The min and max of y per pixel column, in time order (actual samples: peaks are kept);
    all-NaN columns (after a divergence) stay NaN, so the line breaks there."""
    n = y.size
    if n <= 2 * columns:
        return x, y
    k = -(-n // columns)
    m = -(-n // k)
    pad = m * k - n
    Y = np.concatenate([y, np.full(pad, np.nan)]).reshape(m, k)
    X = np.concatenate([x, np.full(pad, x[-1])]).reshape(m, k)
    nan = np.isnan(Y)
    ilo = np.argmin(np.where(nan, np.inf, Y), axis=1)
    ihi = np.argmax(np.where(nan, -np.inf, Y), axis=1)
    r = np.arange(m)
    first, second = np.minimum(ilo, ihi), np.maximum(ilo, ihi)
    xs = np.column_stack([X[r, first], X[r, second]]).ravel()
    ys = np.column_stack([Y[r, first], Y[r, second]]).ravel()
    return xs, ys


def trace(ax, x, y, columns, **kw):
    """A long time series, drawn as its envelope at `columns` pixel columns."""
    xs, ys = envelope(np.asarray(x, dtype=float), np.asarray(y, dtype=float), columns)
    ax.plot(xs, ys, **kw)


def label(name, ctl=None):
    text = LABELS.get(name, name)
    if ctl is not None and ctl.get("kind") == "learning":
        gains = ctl.get("gains", {})
        extra = f"N = {gains.get('N')}"
        if gains.get("lead_samples"):
            extra += f", lead {gains.get('lead_samples')}"
        if gains.get("Q"):
            extra += f", Q = {1e3 * gains.get('Q'):g} mA"
        if name not in ("smlc_paper", "smlc_lead", "smlc_paper_q0"):
            text += f" ({extra})"
        if ctl.get("status") == "diverged":
            text += ", diverged"
    return text


def style(name):
    if name.startswith("pd"):
        return dict(PD_STYLE)
    return dict(color=COLORS.get(name, None), linestyle="-", linewidth=1.0)


def decorate(ax, xlabel=None, ylabel=None, title=None, legend=True, log=False, title_size=None,
             **legend_kw):
    """Labels, grid and legend as every plot here has them."""
    if xlabel:
        ax.set_xlabel(xlabel)
    if ylabel:
        ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, **({"fontsize": title_size} if title_size else {}))
    ax.grid(True, which="both" if log else "major", alpha=0.3)
    if legend:
        ax.legend(fontsize=8, **legend_kw)


def period_rms_axes(ax, controllers, normalise=None):
    for name, ctl in controllers.items():
        rms = np.array(ctl["metrics"]["period_rms_um"], dtype=float)
        if rms.size == 0:
            continue
        y = rms / normalise if normalise else rms
        ax.semilogy(np.arange(1, rms.size + 1), y, marker="o", markersize=2.5,
                    label=label(name, ctl), **style(name))
    ax.set_xlabel("learning period")
    ax.grid(True, which="both", alpha=0.3)


def ratio_to_pd(run, name):
    """Per-period RMS of controller `name` over PD's steady RMS, period 1 first."""
    pd = run["controllers"]["pd"]["metrics"]["steady_rms_um"]
    rms = np.array(run["controllers"][name]["metrics"]["period_rms_um"], dtype=float)
    return np.arange(1, rms.size + 1), rms / pd


def trace_panels(panels, title, xlabel, height_per=2.3):
    """Stacked error panels sharing x: each a dict(x, pd, lines=[(y, label, style)], ylim
    (optional), title (optional)); PD dotted in every panel."""
    width = 8
    has_titles = any(p.get("title") for p in panels)
    fig, axes = figure(len(panels), 1, width, height_per * len(panels) + 0.6,
                       top=0.4 + 0.2 * title.count("\n") + (0.25 if has_titles else 0),
                       hgap=0.4 if has_titles else 0.15, sharex=True)
    columns = int((width - 0.95) * DPI)
    for ax, p in zip(axes[:, 0], panels):
        trace(ax, p["x"], p["pd"], columns, label="PD", **PD_STYLE)
        for y, lab, st in p["lines"]:
            trace(ax, p["x"], y, columns, label=lab, **st)
        if p.get("ylim"):
            ax.set_ylim(-p["ylim"], p["ylim"])
        if p.get("title"):
            ax.set_title(p["title"], fontsize=9)
        decorate(ax, ylabel="error (um)", loc="upper right")
    axes[-1, 0].set_xlabel(xlabel)
    fig.suptitle(title, fontsize=10)
    return fig


# ------------------------------------------------------------------------- Figs. 2-4
def plot_fig2to4(d):
    folder = os.path.join(d, "fig2to4")
    summary = load_summary(folder)
    smlc = summary["config"]["controllers"]["smlc"]
    n = int(smlc["N"])
    shapes = load_csv(os.path.join(folder, "shape_functions.csv"))
    t = shapes["t_s"]
    T = t[-1]
    fig, axes = figure(1, 1, 7, 3, top=0.35, bottom=1.0)
    ax = axes[0, 0]
    for i in range(n + 1):
        ax.plot(t / T, shapes[f"phi_{i}"], label=f"$\\Phi_{{{i}}}$")
    ax.set_xlabel("t / T")
    ax.set_ylabel("$\\Phi_i(t)$")
    ax.set_title(f"Fig. 2: periodic piecewise-linear shape functions, N = {n}, d = 2T/N")
    ax.legend(ncol=n + 1, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.25))
    save(fig, os.path.join(folder, "shape_functions.png"))

    ap = load_csv(os.path.join(folder, "approximation.csv"))
    fig, axes = figure(1, 1, 7, 3.2, top=0.35)
    ax = axes[0, 0]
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
    save(fig, os.path.join(folder, "approximation.png"))

    k = load_csv(os.path.join(folder, "kernels.csv"))
    z = load_csv(os.path.join(folder, "regressors.csv"))
    fig, axes = figure(2, 3, 10, 5.2, top=0.6, left=0.85, hgap=0.45, wgap=0.5, sharex=True)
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
    save(fig, os.path.join(folder, "kernels.png"))


# ------------------------------------------------------------------------- Fig. 5 / 7
def error_figure(summary, ts, learners, title):
    """PD against each learning controller over the whole run, y range from PD's error."""
    ctls = summary["controllers"]
    lim = 1.3 * np.nanmax(np.abs(ts["e_pd_um"]))
    panels = [dict(x=ts["t_s"], pd=ts["e_pd_um"], ylim=lim,
                   lines=[(ts[f"e_{name}_um"], label(name, ctls[name]), style(name))])
              for name in learners]
    return trace_panels(panels, title, "time (s)")


def period_rms_figure(controllers, title, extra=None):
    """Per-period RMS of every controller on a log scale; `extra(ax)` adds lines."""
    fig, axes = figure(1, 1, 8, 4, top=0.35)
    ax = axes[0, 0]
    period_rms_axes(ax, controllers)
    if extra:
        extra(ax)
    decorate(ax, ylabel="RMS error per period (um)", title=title, log=True)
    return fig


def plot_fig5(d):
    folder = os.path.join(d, "fig5")
    summary = load_summary(folder)
    ts = load_csv(os.path.join(folder, "timeseries.csv"))
    learners = [n for n in summary["controllers"] if n in ERROR_PANELS]
    fs = summary["config"]["sample_rate_hz"]
    f0 = summary["config"]["disturbance"]["f0_hz"]
    fig = error_figure(summary, ts, learners,
                       f"Fig. 5: tracking error, PD (dotted) vs SMLC (solid), {fs/1e3:g} kHz, "
                       f"d1 of Eq. (23) at {f0:g} Hz")
    save(fig, os.path.join(folder, "error.png"))
    fig = period_rms_figure(summary["controllers"], "Fig. 5: per-period RMS error (log scale)")
    save(fig, os.path.join(folder, "period_rms.png"))


def plot_fig6(d):
    folder = os.path.join(d, "fig6")
    summary = load_summary(folder)
    psd = run_csv(folder, summary, "psd")
    f = psd["f_hz"]
    f0 = summary["config"]["disturbance"]["f0_hz"]
    orders = summary["config"]["disturbance"]["harmonic_orders"]
    fig, axes = figure(1, 1, 8, 4.5, top=0.35, left=0.85)
    ax = axes[0, 0]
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
    decorate(ax, "frequency (Hz)", "PSD of the error (dB re 1 um$^2$/Hz)",
             "Fig. 6: error power spectra after convergence (Welch, last half of the run)",
             log=True)
    save(fig, os.path.join(folder, "spectrum.png"))


def plot_fig7(d):
    folder = os.path.join(d, "fig7")
    summary = load_summary(folder)
    run = next(r for r in summary["runs"] if r["name"] == "noise")
    ts = run_csv(folder, run, "timeseries", "noise")
    dist = run["config"]["disturbance"]
    sensor = run["config"]["sensor"]
    fig = error_figure(run, ts, ["smlc"],
                       f"Fig. 7: tracking error with white noise (sigma_u = "
                       f"{1e3 * dist['input_noise_std_a']:g} mA, sigma_y = "
                       f"{sensor['noise_std_um']:g} um), PD dotted, SMLC solid")
    save(fig, os.path.join(folder, "error.png"))
    rp = load_csv(os.path.join(folder, "repetitive.csv"))
    fig, axes = figure(1, 1, 8, 4, top=0.35)
    ax = axes[0, 0]
    ax.semilogy(rp["period"], 100 * rp["repetitive_noise_over_pd"], color="tab:blue",
                marker="o", markersize=4, label="SMLC with noise: (noise run) - (noise alone)")
    ax.semilogy(rp["period"], 100 * rp["repetitive_no_noise_over_pd"], color="tab:orange",
                linestyle="--", marker="x", markersize=4, label="SMLC without noise")
    if "repetitive_noise_q0_over_pd" in rp:
        ax.semilogy(rp["period"], 100 * rp["repetitive_noise_q0_over_pd"], color="tab:cyan",
                    marker="o", markersize=3, label="SMLC Q = 0 with noise (exact split)")
    ax.axhline(100, label="PD", **PD_STYLE)
    ax.axhline(1, color="gray", linewidth=0.6, linestyle="--", label="1 % of PD")
    decorate(ax, "learning period", "repetitive error, % of PD's RMS",
             "Fig. 7: the error the disturbance adds, with and without noise (every sample)",
             log=True)
    save(fig, os.path.join(folder, "repetitive.png"))
    clean = next(r for r in summary["runs"] if r["name"] == "no_noise")
    rms = np.array(clean["controllers"]["smlc"]["metrics"]["period_rms_um"], dtype=float)

    def without_noise(ax):
        ax.semilogy(np.arange(1, rms.size + 1), rms, color="tab:blue", linestyle="--",
                    linewidth=0.8, label="SMLC without noise")

    shown = {k: v for k, v in run["controllers"].items() if k in ("pd", "smlc", "smlc_q0")}
    fig = period_rms_figure(shown,
                            "Fig. 7: per-period RMS error with noise (the noise floor dominates)",
                            without_noise)
    save(fig, os.path.join(folder, "period_rms.png"))


# ------------------------------------------------------------------------- Fig. 8
def plot_fig8(d):
    folder = os.path.join(d, "fig8")
    summary = load_summary(folder)
    runs = sorted(summary["runs"], key=lambda r: r["config"]["disturbance"]["f0_hz"])
    cmap = plt.get_cmap("viridis")
    fig, axes = figure(1, 2, 11, 4.2, top=0.6, wgap=0.2, sharey=True)
    for ax, name, title in [(axes[0, 0], "smlc_paper", "one fixed KL, N = 100 (or T/dt)"),
                            (axes[0, 1], "smlc", "a setting per frequency (lead 2)")]:
        for i, r in enumerate(runs):
            f0 = r["config"]["disturbance"]["f0_hz"]
            n = r["controllers"][name]["gains"]["N"]
            ax.semilogy(*ratio_to_pd(r, name), color=cmap(i / max(1, len(runs) - 1)),
                        label=f"{f0:g} Hz (N = {n})")
        ax.axhline(1.0, **PD_STYLE, label="PD")
        ax.axhline(0.1, color="gray", linewidth=0.6, linestyle="--")
        decorate(ax, "learning period", title=title, log=True, title_size=10)
    axes[0, 0].set_ylabel("per-period RMS / PD's steady RMS")
    fig.suptitle("Fig. 8: SMLC error convergence at 1 kHz for several disturbance frequencies",
                 fontsize=10)
    save(fig, os.path.join(folder, "convergence.png"))

    conv = load_csv(os.path.join(folder, "convergence.csv"))
    fig, axes = figure(1, 2, 11, 3.8, top=0.4, wgap=0.8)
    f = conv["f0_hz"]
    for key, col, lab in [("paper", "tab:red", "fixed KL (smlc_paper)"),
                          ("working", "tab:blue", "per-frequency setting (smlc)")]:
        p = conv[f"{key}_periods_to_10pct"]
        never = np.isnan(p)
        top = 65
        axes[0, 0].semilogx(f[~never], p[~never], marker="o", color=col, label=lab)
        if never.any():
            axes[0, 0].semilogx(f[never], np.full(never.sum(), top), marker="x",
                                linestyle="none", color=col, markersize=9,
                                label=f"{lab}: never (plotted at {top})")
        axes[0, 1].semilogx(f, conv[f"{key}_factor"], marker="o", color=col, label=lab)
    axes[0, 1].axhline(1.0, color="black", linewidth=0.8)
    decorate(axes[0, 0], "disturbance fundamental f0 (Hz)", "periods to stay below 10 % of PD",
             log=True)
    decorate(axes[0, 1], "disturbance fundamental f0 (Hz)",
             "predicted convergence factor / period", log=True)
    fig.suptitle("Fig. 8: convergence against disturbance frequency (factor > 1: diverges)",
                 fontsize=10)
    save(fig, os.path.join(folder, "periods_vs_frequency.png"))


# ------------------------------------------------------------------------- Figs. 12-13
def experiment_panels(folder, runs, x_of, label_of, title_of=None):
    """One panel per run: PD against smlc_paper (the emulated experiment's controller)."""
    panels = []
    for r in runs:
        ts = run_csv(folder, r, "timeseries", r["name"])
        panels.append(dict(x=x_of(r, ts), pd=ts["e_pd_um"],
                           title=title_of(r) if title_of else None,
                           lines=[(ts["e_smlc_paper_um"], label_of(r),
                                   dict(color="tab:red", linewidth=1.0))]))
    return panels


def plot_fig12(d):
    folder = os.path.join(d, "fig12")
    summary = load_summary(folder)

    def delay_title(r):
        delay = r["config"]["sensor"]["delay_samples"]
        return f"I/O delay {delay} sample(s) ({delay} ms) + Table 1's 88 us"

    panels = experiment_panels(folder, summary["runs"], lambda r, ts: ts["t_s"],
                               lambda r: label("smlc_paper", r["controllers"]["smlc_paper"]),
                               delay_title)
    fig = trace_panels(panels, "Fig. 12: emulated experiment, 1 kHz, 0.1 um encoder, 1 Hz "
                       "disturbance,\nN = 100, fixed KL (PD dotted, SMLC solid)", "time (s)",
                       height_per=2.6)
    save(fig, os.path.join(folder, "error.png"))


def plot_fig13(d):
    folder = os.path.join(d, "fig13")
    summary = load_summary(folder)
    runs = [r for r in summary["runs"] if r["config"]["sensor"]["delay_samples"] == 0]
    runs.sort(key=lambda r: r["config"]["disturbance"]["f0_hz"])
    f0_of = lambda r: r["config"]["disturbance"]["f0_hz"]  # noqa: E731
    panels = experiment_panels(folder, runs, lambda r, ts: ts["t_s"] * f0_of(r),
                               lambda r: f"SMLC at {f0_of(r):g} Hz")
    fig = trace_panels(panels, "Fig. 13: emulated experiment at 1, 5 and 10 Hz, N = 100, "
                       "fixed KL, no I/O delay", "time in disturbance periods, t f0")
    save(fig, os.path.join(folder, "error.png"))

    fig, axes = figure(1, 1, 8, 4, top=0.35)
    ax = axes[0, 0]
    cmap = {1: "tab:blue", 5: "tab:orange", 10: "tab:red"}
    for r in sorted(summary["runs"], key=lambda r: (r["config"]["sensor"]["delay_samples"],
                                                    f0_of(r))):
        delay = r["config"]["sensor"]["delay_samples"]
        ax.semilogy(*ratio_to_pd(r, "smlc_paper"), color=cmap.get(int(f0_of(r)), None),
                    linestyle="-" if delay == 0 else "--",
                    label=f"{f0_of(r):g} Hz, I/O delay {delay} ms")
    ax.axhline(1.0, label="PD", **PD_STYLE)
    decorate(ax, "learning period", "per-period RMS / PD's steady RMS",
             "Fig. 13: per-period error relative to PD (fixed KL, N = 100)", log=True)
    save(fig, os.path.join(folder, "period_rms.png"))


# ------------------------------------------------------------------------- Section 4
def plot_sec4(d):
    folder = os.path.join(d, "sec4")
    summary = load_summary(folder)
    runs = summary["runs"]
    fig, axes = figure(1, len(runs), 11, 4, top=0.6, wgap=0.2, sharey=True)
    for ax, r in zip(axes[0], runs):
        # The N = 100 grid (smlc_n100_*) as thin grey lines, the named controllers in colour.
        for name, ctl in r["controllers"].items():
            if name.startswith("smlc_n100_"):
                rms = np.array(ctl["metrics"]["period_rms_um"], dtype=float)
                ax.semilogy(np.arange(1, rms.size + 1), rms, color="gray", linewidth=0.5,
                            alpha=0.6)
        period_rms_axes(ax, {k: v for k, v in r["controllers"].items()
                             if not k.startswith("smlc_n100_")})
        fs = r["config"]["sample_rate_hz"]
        decorate(ax, title=f"{fs/1e3:g} kHz ({r['name']})", log=True, title_size=10)
    axes[0, 0].set_ylabel("RMS error per period (um)")
    fig.suptitle("Section 4: 200 Hz disturbance, N = 100 (d = 0.1 ms; grey: the sp, KL grid) vs "
                 "N = 10 with phase lead", fontsize=10)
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


def serve(d):
    """One figure id a line on stdin, an answer a line on stdout; what the figure code prints
    is kept and sent with the error only when it fails."""
    out = sys.stdout
    while True:
        line = sys.stdin.readline()
        if not line:
            return 0
        ident = line.strip()
        if not ident:
            continue
        captured = io.StringIO()
        sys.stdout = sys.stderr = captured
        try:
            if ident not in PLOTS:
                raise ValueError(f"unknown figure {ident!r} (one of {', '.join(PLOTS)})")
            PLOTS[ident](d)
            answer = f"ok {ident}"
        except Exception:  # reported to smlc, which names the figure
            text = captured.getvalue() + traceback.format_exc()
            answer = f"error {ident} " + " | ".join(text.strip().splitlines())
        finally:
            sys.stdout, sys.stderr = out, sys.__stderr__
        out.write(answer + "\n")
        out.flush()


def main(argv):
    if len(argv) == 3 and argv[1] == "--serve":
        return serve(argv[2])
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    d = argv[1]
    for ident in argv[2:]:
        if ident not in PLOTS:
            print(f"plot_paper.py: unknown figure {ident!r} (one of {', '.join(PLOTS)})",
                  file=sys.stderr)
            return 2
    for ident in argv[2:]:
        PLOTS[ident](d)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
