#!/usr/bin/env python3
"""The paper's case at several control rates (results/implementation/run.sh).

Reads DIR/paper_<rate>hz.h5 (rate 0 = continuous time) written by `bipedmc simulate`, prints a
Markdown table (max |e_i|, the boundary-layer tracking bound 2 eps_i / (e Lambda_i), the
fraction of time s left its boundary layer, torque total variation, peak |tau|, mu required,
realized nu of (20) and alpha margin of (21)) and draws the tracking errors and two actuator
torques overlaid at every rate into PNG.  A run that failed (slip, contact_lost, ...) ends at its
failure: its numbers are those of the rows up to it (censored, src/campaign/README.md,
"Failures"), marked "up to the failure", and it never "holds"; in the figure its curves end with
an x at the failure time (the file's failure_time, the last row), the legend saying
"x = failed (status)".

Usage: plot_implementation.py DIR OUT.png
"""
import glob
import math
import os
import re
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MU_LIMIT = 0.4  # campaign.mu_limit of studies/paper.toml
FIGURE_RATES = (0, 500, 1000, 2000, 5000, 10000)


def load(path):
    with h5py.File(path, "r") as f:
        tr = f["trajectory"]
        d = {k: tr[k][()] for k in ("t", "e", "s", "tau", "mu_required", "grf_rear", "grf_front",
                                    "C_delta_D", "K_diag", "K_coupling", "switching_gain")}
        d["status"] = f.attrs["status"]
        d["message"] = f.attrs["message"]
        d["Lambda"] = f["controller/Lambda"][()]
        d["epsilon"] = f["controller/epsilon"][()]
        d["alpha"] = f["controller/alpha"][()]
        d["steps"] = int(f.attrs["steps"])
        # the time of the row that shows the failure (simulate stores it for a failed run only)
        d["failure_time"] = float(f.attrs["failure_time"]) if "failure_time" in f.attrs else math.nan
    if isinstance(d["status"], bytes):
        d["status"] = d["status"].decode()
    return d


FAILURE_MARKER = dict(marker="x", markersize=9, markeredgewidth=2.0, linestyle="none", zorder=5)


def failure_label(name, d):
    """The legend entry of a run: its name, and for a failed run 'x = failed (status)'."""
    return name if d["status"] == "ok" else f"{name}; x = failed ({d['status']})"


def mark_failure(ax, d, y, color):
    """An x at the end of a failed run's curve y (its failure row, at failure_time).  On an axis
    whose limits are set and leave the value out, the x sits on the nearest edge (clip_on off)
    so that the end of the run stays visible."""
    if d["status"] == "ok" or len(y) == 0:
        return
    t = d["failure_time"] if math.isfinite(d["failure_time"]) else float(d["t"][-1])
    v = float(y[-1])
    if not ax.get_autoscaley_on():
        lo, hi = ax.get_ylim()
        v = min(max(v, lo), hi)
    ax.plot([t], [v], color=color, clip_on=False, **FAILURE_MARKER)


def s_outside_fraction(s, eps):
    """After the first entry into |s_i| <= eps_i, the fraction of rows outside (metric s_outside_fraction)."""
    out = []
    for i in range(3):
        inside = np.abs(s[:, i]) <= eps[i]
        if not inside.any():
            out.append(1.0)
            continue
        entry = int(np.argmax(inside))
        out.append(float(np.mean(np.abs(s[entry:, i]) > eps[i])))
    return out


def nu_realized(d):
    push = np.abs(d["C_delta_D"]) + d["K_coupling"]
    return np.max(push / (d["K_diag"] * d["switching_gain"]), axis=0)


def main():
    import argparse

    parser = argparse.ArgumentParser(
        description="The paper's case at several control rates: a Markdown table on stdout and a figure.",
        epilog="Reads DIR/paper_<rate>hz.h5 (rate 0 = continuous time) written by `bipedmc simulate` "
        "(results/implementation/run.sh).")
    parser.add_argument("directory", help="folder holding paper_<rate>hz.h5")
    parser.add_argument("png", help="the figure to write")
    args = parser.parse_args()
    directory, png = args.directory, args.png
    runs = []
    for path in glob.glob(os.path.join(directory, "paper_*hz.h5")):
        rate = int(re.search(r"paper_(\d+)hz", path).group(1))
        runs.append((rate, load(path)))
    # continuous last, rates ascending
    runs.sort(key=lambda r: (r[0] == 0, r[0]))

    print("| control rate | status | max abs e x_h, y_h [mm], theta_3 [mrad] | bound 2 eps/(e Lambda) held |"
          " s outside layer [%] | torque TV sum [N m] | peak abs tau [N m] | mu required | nu realized (20) |"
          " alpha margin (21) | paper's tracking and contact hold |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for rate, d in runs:
        e_max = np.max(np.abs(d["e"]), axis=0)
        bound = 2.0 * d["epsilon"] / (math.e * d["Lambda"])
        outside = s_outside_fraction(d["s"], d["epsilon"])
        tv = float(np.sum(np.abs(np.diff(d["tau"], axis=0))))
        peak = float(np.max(np.abs(d["tau"])))
        mu = float(np.max(d["mu_required"]))
        nu = nu_realized(d)
        alpha_req = np.where(nu < 1.0, np.arctanh(np.minimum(nu, 1 - 1e-16)) / d["epsilon"], np.inf)
        margin = d["alpha"] / alpha_req
        bound_ok = bool(np.all(e_max <= bound))
        contact_ok = d["status"] == "ok" and mu <= MU_LIMIT
        holds = bound_ok and max(outside) == 0.0 and contact_ok
        name = "continuous" if rate == 0 else f"{rate} Hz"
        status = d["status"] if d["status"] == "ok" else f"{d['status']} ({d['message']})"
        # a failed run's values stop at its failure: a bound that held so far is not a bound that held
        bound_txt = ("yes" if bound_ok else "no") + ("" if d["status"] == "ok" else " (up to the failure)")
        print(f"| {name} | {status} | {1e3 * e_max[0]:.3g}, {1e3 * e_max[1]:.3g}, {1e3 * e_max[2]:.3g} |"
              f" {bound_txt} | {', '.join(f'{100 * o:.3g}' for o in outside)} | {tv:.4g} |"
              f" {peak:.4g} | {mu:.3g} | {', '.join(f'{v:.3g}' for v in nu)} |"
              f" {', '.join(f'{m:.3g}' for m in margin)} | {'yes' if holds else 'no'} |")

    # The figure overlays the rates; the table has every rate run.
    shown = [(rate, d) for rate, d in runs if rate in FIGURE_RATES]
    fig, axes = plt.subplots(3, 2, figsize=(12, 9), sharex=True)
    labels = ["e x_h [mm]", "e y_h [mm]", "e theta_3 [mrad]"]
    cmap = plt.get_cmap("viridis")
    for n, (rate, d) in enumerate(shown):
        name = "continuous" if rate == 0 else f"{rate / 1000:g} kHz"
        color = "k" if rate == 0 else cmap(n / max(1, len(shown) - 1))
        lw = 1.6 if rate == 0 else 0.9
        label = failure_label(name, d)
        for i in range(3):
            axes[i, 0].plot(d["t"], 1e3 * d["e"][:, i], color=color, lw=lw, label=label)
        for i, j in enumerate((1, 2, 5)):
            axes[i, 1].step(d["t"], d["tau"][:, j], where="post", color=color, lw=lw, label=label)
    # Torque axes: the continuous range with room; 500 Hz and 1 kHz leave it (clipped, see the table).
    cont = dict(runs).get(0)
    for i, j in enumerate((1, 2, 5)):
        if cont is not None:
            lo, hi = cont["tau"][:, j].min(), cont["tau"][:, j].max()
            pad = max(20.0, 0.5 * (hi - lo))
            axes[i, 1].set_ylim(lo - pad, hi + pad)
    # A failed run's curves end with an x at its failure time (after the limits, to clamp to them).
    for n, (rate, d) in enumerate(shown):
        color = "k" if rate == 0 else cmap(n / max(1, len(shown) - 1))
        for i in range(3):
            mark_failure(axes[i, 0], d, 1e3 * d["e"][:, i], color)
        for i, j in enumerate((1, 2, 5)):
            mark_failure(axes[i, 1], d, d["tau"][:, j], color)
    for i in range(3):
        axes[i, 0].set_ylabel(labels[i])
        axes[i, 0].grid(alpha=0.3)
        axes[i, 1].grid(alpha=0.3)
    for i, name in enumerate(("tau rear knee [N m]", "tau rear hip [N m]", "tau front ankle [N m]")):
        axes[i, 1].set_ylabel(name)
    axes[2, 0].set_xlabel("t [s]")
    axes[2, 1].set_xlabel("t [s]")
    axes[0, 1].legend(fontsize=7, ncol=2)
    fig.suptitle("Paper case under zero-order hold: tracking errors and actuator torques by control rate\n"
                 "x = failed (status): the run ends at the output row that shows its failure"
                 " (on the axis edge where that value is off the torque scale)")
    fig.tight_layout()
    fig.savefig(png, dpi=110)


if __name__ == "__main__":
    main()
