#!/usr/bin/python3
"""Trade-off (Pareto) figure of a `bipedmc tune` HDF5 file.

    /usr/bin/python3 analysis/plot_tune.py TUNE.h5 [--x OBJ] [--y OBJ] [--color OBJ]
        [--outdir DIR] [--prefix NAME] [--dpi N]

writes DIR/NAME_pareto.png and NAME_tune_summary.json (DIR defaults to the file's directory,
NAME to its stem) and prints the Pareto set and the recommended gain set.

Panel (a): the first two Pareto objectives of the file (root dataset /pareto, attribute
`objectives`; --x / --y override), coloured by the third one (else tau_peak; --color
overrides).  Panel (b): worst-case tracking error against worst-case required mu, coloured by
the peak torque, with the mu_max constraint -- or, when panel (a) already shows that,
e_worst against nu_worst (the realized Lyapunov condition (20), which must stay below 1).
In both: every gain set (dot), the Pareto set of the file (ringed), the 2-D non-dominated
front of the panel's two axes (line), the study's own gains (square, "base"), the recommended
set (star), constraint lines, and a note counting the gain sets left out because an
objective is +inf (a failed sample).

Layout read (src/tune/README.md, "Sweep file"):
  root attrs        study_name, gain_sets, samples, recommended, recommendation, complete
  /tune attrs       mu_max, tau_max, require_lyapunov, objective, pareto
  /gain_sets/scale  G x 5 scale factors (columns lambda_scale ... alpha_scale)
  /gain_sets/base   G     1 for the study's own gains
  /objectives/<o>   G     e_worst, e_q99, mu_worst, tau_peak, chattering, nu_worst, nu_design_worst,
                          lyapunov_violations, failures
  /objectives/feasible  G  1 when the gain set meets every constraint
  /pareto           P     indices of the Pareto set, attribute objectives
"""

from __future__ import annotations

import argparse
import os
import sys

sys.dont_write_bytecode = True  # keep analysis/__pycache__ out of the repository tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # find common.py from any cwd
import common  # selects the Agg backend before pyplot
from common import AnalysisError, fmt

import numpy as np
import matplotlib.pyplot as plt
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

OBJECTIVES = ("e_worst", "e_q99", "mu_worst", "tau_peak", "chattering", "nu_worst", "nu_design_worst",
              "lyapunov_violations", "failures")
LABELS = {
    "e_worst": "worst-case tracking error  max_j max_i |e_i| / scale_i",
    "e_q99": "99 % tracking error",
    "mu_worst": "worst-case required friction coefficient μ",
    "tau_peak": "peak actuator torque [N·m]",
    "chattering": "worst-case torque total variation [N·m]",
    "nu_worst": "worst-case realized ν of (20)",
    "nu_design_worst": "worst-case design ν of (20) (α from (21))",
    "lyapunov_violations": "samples with realized ν ≥ 1",
    "failures": "failed samples",
}
SHORT = {"e_worst": "e_worst", "e_q99": "e_q99", "mu_worst": "μ_worst", "tau_peak": "τ_peak [N·m]",
         "chattering": "chattering [N·m]", "nu_worst": "ν_worst", "nu_design_worst": "ν_design", "lyapunov_violations": "ν ≥ 1 samples",
         "failures": "failures"}


def load(path: str) -> dict:
    with common.open_h5(path) as f:
        if common.read_attr(f, "kind") != "tune":
            raise AnalysisError("%s is not a `bipedmc tune` file (root attribute kind != 'tune')" % path)
        if not common.read_attr(f, "complete", 0):
            raise AnalysisError("%s is an interrupted sweep (complete = 0): finish it with "
                                "`bipedmc tune STUDY --out %s --resume`" % (path, path))
        d = {"path": path, "name": common.study_name(f)}
        d["objectives"] = {o: np.asarray(f["objectives/" + o][()], dtype=float) for o in OBJECTIVES}
        d["feasible"] = np.asarray(f["objectives/feasible"][()], dtype=int).astype(bool)
        d["scale"] = common.read_dataset(f, "gain_sets/scale", ndim=2)
        d["base"] = np.asarray(f["gain_sets/base"][()], dtype=int).astype(bool)
        d["pareto"] = np.asarray(f["pareto"][()], dtype=int).reshape(-1)
        d["pareto_objectives"] = list(common.read_attr(f["pareto"], "objectives", ["e_worst", "mu_worst"]))
        tune = f["tune"]
        d["mu_max"] = float(common.read_attr(tune, "mu_max", 0.4))
        d["tau_max"] = float(common.read_attr(tune, "tau_max", float("inf")))
        d["require_lyapunov"] = bool(common.read_attr(tune, "require_lyapunov", 0))
        d["nu_design_max"] = float(common.read_attr(tune, "nu_design_max", 1.0))
        d["tracking_scale"] = list(common.read_attr(tune, "tracking_scale", [1e-3, 1e-3, 1e-3]))
        d["recommended"] = int(common.read_attr(f, "recommended", -1))
        d["closest"] = int(common.read_attr(f, "closest", -1))
        d["reason"] = str(common.read_attr(f, "recommendation", ""))
        d["samples"] = int(common.read_attr(f, "samples", 0))
    d["G"] = d["objectives"]["e_worst"].size
    return d


def front_2d(x: np.ndarray, y: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Indices (of idx) non-dominated in (x, y), sorted by x."""
    keep = []
    for i in idx:
        dominated = np.any((x[idx] <= x[i]) & (y[idx] <= y[i]) & ((x[idx] < x[i]) | (y[idx] < y[i])))
        if not dominated:
            keep.append(i)
    keep = np.array(sorted(keep, key=lambda i: (x[i], y[i])), dtype=int)
    return keep


def nearly_constant(v: np.ndarray) -> bool:
    """All values equal to 4 significant digits (colour bars and axes would show only noise)."""
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return False
    return bool(np.ptp(v) <= 5e-5 * max(np.max(np.abs(v)), 1e-300))


def constraint_line(ax, d: dict, name: str, axis: str) -> None:
    value = {"mu_worst": d["mu_max"], "tau_peak": d["tau_max"], "nu_worst": 1.0,
             "nu_design_worst": d["nu_design_max"]}.get(name)
    if value is None or not np.isfinite(value):
        return
    label = {"mu_worst": "μ_max = %s" % fmt(value), "tau_peak": "τ_max = %s N·m" % fmt(value),
             "nu_worst": "ν = 1: (20) violated", "nu_design_worst": "ν_design,max = %s" % fmt(value)}[name]
    lo, hi = ax.get_ylim() if axis == "y" else ax.get_xlim()
    if not (lo <= value <= hi):
        # keep the limit visible only when it is near the data (within a factor 1.5 of the range)
        if value > hi and value < hi + 0.5 * (hi - lo):
            (ax.set_ylim if axis == "y" else ax.set_xlim)(lo, value * 1.02)
        else:
            ax.text(0.99, 0.955 if axis == "y" else 0.92,
                    "%s: off the axis, every gain set shown meets it" % label if value > hi else label,
                    transform=ax.transAxes, ha="right", va="top", fontsize=7, color="tab:red")
            return
    (ax.axhline if axis == "y" else ax.axvline)(value, color="tab:red", lw=1.0, ls="--")
    if axis == "y":
        ax.annotate(label, (1.0, value), xycoords=("axes fraction", "data"), ha="right", va="bottom",
                    fontsize=7, color="tab:red")
    else:
        ax.annotate(label, (value, 1.0), xycoords=("data", "axes fraction"), ha="left", va="top",
                    fontsize=7, color="tab:red", rotation=90)


def panel(ax, fig, d: dict, xname: str, yname: str, cname: str, title: str) -> None:
    o = d["objectives"]
    x, y, c = o[xname], o[yname], o[cname]
    finite = np.isfinite(x) & np.isfinite(y)
    shown = np.flatnonzero(finite)
    left_out = d["G"] - shown.size
    cfin = np.isfinite(c[shown])
    vmin = np.min(c[shown][cfin]) if cfin.any() else 0.0
    vmax = np.max(c[shown][cfin]) if cfin.any() else 1.0
    if vmax <= vmin:
        vmax = vmin + max(abs(vmin) * 1e-6, 1e-12)
    constant_colour = not cfin.any() or nearly_constant(c[shown][cfin])
    if constant_colour:  # a colour bar would show rounding noise only
        ax.scatter(x[shown], y[shown], color="tab:green", s=28, zorder=3, edgecolors="none")
    else:
        sc = ax.scatter(x[shown], y[shown], c=np.where(np.isfinite(c[shown]), c[shown], vmax), cmap="viridis",
                        vmin=vmin, vmax=vmax, s=28, zorder=3, edgecolors="none")
        cb = fig.colorbar(sc, ax=ax, pad=0.01, format="%.4g")
        limit = {"nu_design_worst": d["nu_design_max"], "mu_worst": d["mu_max"], "tau_peak": d["tau_max"]}.get(cname)
        cb.set_label("colour: " + SHORT[cname] + ("  (limit %s)" % fmt(limit) if limit is not None and np.isfinite(limit)
                                                  and limit < 1e300 and not (cname == "nu_design_worst" and limit >= 1)
                                                  else ""), fontsize=8)
        if limit is not None and np.isfinite(limit) and vmin <= limit <= vmax:
            cb.ax.axhline(limit, color="tab:red", lw=1.2)
        cb.ax.tick_params(labelsize=7)
    infeasible = shown[~d["feasible"][shown]]
    ax.scatter(x[infeasible], y[infeasible], marker="x", s=22, color="0.45", lw=0.8, zorder=4)
    par = np.array([i for i in d["pareto"] if finite[i]], dtype=int)
    ax.scatter(x[par], y[par], s=90, facecolors="none", edgecolors="black", lw=1.1, zorder=5)
    fr = front_2d(x, y, shown)
    if fr.size:
        ax.plot(x[fr], y[fr], color="black", lw=0.8, ls="-", zorder=2, alpha=0.7)
    base = [i for i in np.flatnonzero(d["base"]) if finite[i]]
    for i in base:
        ax.scatter([x[i]], [y[i]], marker="s", s=70, facecolors="none", edgecolors="tab:blue", lw=1.5, zorder=6)
        ax.annotate("base (%d)" % i, (x[i], y[i]), textcoords="offset points", xytext=(30, -22), fontsize=8,
                    color="tab:blue", zorder=8, bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="tab:blue", lw=0.6),
                    arrowprops=dict(arrowstyle="-", color="tab:blue", lw=0.8))
    r = d["recommended"]
    if r >= 0 and finite[r]:
        ax.scatter([x[r]], [y[r]], marker="*", s=220, color="tab:red", edgecolors="black", lw=0.6, zorder=7)
        ax.annotate("recommended (%d)" % r, (x[r], y[r]), textcoords="offset points", xytext=(40, 28),
                    fontsize=8, color="tab:red", zorder=8,
                    bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="tab:red", lw=0.6),
                    arrowprops=dict(arrowstyle="-", color="tab:red", lw=0.8))
    ax.set_xlabel(LABELS[xname], fontsize=8)
    ax.set_ylabel(LABELS[yname], fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(True, lw=0.3, alpha=0.5)
    if np.ptp(x[shown]) > 0 and np.min(x[shown]) > 0 and np.max(x[shown]) / np.min(x[shown]) > 5:
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 3.0, 5.0)))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: "%g" % v))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(LABELS[xname] + "  (log scale)", fontsize=8)
    constraint_line(ax, d, yname, "y")
    constraint_line(ax, d, xname, "x")
    if shown.size and nearly_constant(y[shown]):
        ax.text(0.5, 0.62, "%s is the same for every gain set shown: %s\n(to 4 digits; the gains do not move it)"
                % (SHORT[yname], fmt(float(np.median(y[shown])))), transform=ax.transAxes, ha="center",
                fontsize=8, color="0.25", bbox=dict(boxstyle="round", fc="white", ec="0.7"))
        ax.ticklabel_format(axis="y", useOffset=False)
    note = "%d gain sets shown" % shown.size
    if constant_colour and cfin.any():
        note += "; %s = %s for all (to 4 digits)" % (SHORT[cname], fmt(vmin))
    if left_out:
        note += "; %d left out (an objective is +inf: a failed sample)" % left_out
    ax.text(0.01, 0.99, note, transform=ax.transAxes, ha="left", va="top", fontsize=7, color="0.3")
    ax.set_title(title, fontsize=9)


def summary(d: dict) -> dict:
    o = d["objectives"]
    rows = []
    for i in d["pareto"]:
        rows.append({"index": int(i), "scale": [float(v) for v in d["scale"].data[i]],
                     "objectives": {k: float(o[k][i]) for k in OBJECTIVES},
                     "feasible": bool(d["feasible"][i])})
    out = {"file": d["path"], "study": d["name"], "gain_sets": d["G"], "samples": d["samples"],
           "scale_columns": list(d["scale"].columns), "pareto_objectives": d["pareto_objectives"],
           "pareto": rows, "recommended": d["recommended"], "closest": d["closest"], "reason": d["reason"],
           "feasible": int(np.count_nonzero(d["feasible"]))}
    if d["recommended"] >= 0:
        r = d["recommended"]
        out["recommended_scale"] = dict(zip(d["scale"].columns, [float(v) for v in d["scale"].data[r]]))
        out["recommended_objectives"] = {k: float(o[k][r]) for k in OBJECTIVES}
    base = np.flatnonzero(d["base"])
    if base.size:
        out["base_objectives"] = {k: float(o[k][base[0]]) for k in OBJECTIVES}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file", help="HDF5 file of `bipedmc tune`")
    ap.add_argument("--x", choices=OBJECTIVES, help="x objective of panel (a) (default: the file's 1st Pareto objective)")
    ap.add_argument("--y", choices=OBJECTIVES, help="y objective of panel (a) (default: the 2nd)")
    ap.add_argument("--color", choices=OBJECTIVES, help="colour of panel (a) (default: the 3rd, else tau_peak)")
    ap.add_argument("--outdir")
    ap.add_argument("--prefix")
    ap.add_argument("--dpi", type=int, default=150)
    args = ap.parse_args(argv)
    try:
        d = load(args.file)
    except AnalysisError as exc:
        print("error: %s" % exc, file=sys.stderr)
        return 2
    po = [p for p in d["pareto_objectives"] if p in OBJECTIVES]
    xa = args.x or (po[0] if po else "e_worst")
    ya = args.y or (po[1] if len(po) > 1 else "mu_worst")
    ca = args.color or (po[2] if len(po) > 2 and po[2] not in (xa, ya) else "tau_peak")
    xb, yb, cb = "e_worst", "mu_worst", "tau_peak"
    if {xa, ya} == {xb, yb}:
        yb, cb = "nu_worst", "chattering"
    fig, axes = plt.subplots(1, 2, figsize=(13.0, 6.0))
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.17, top=0.86, wspace=0.18)
    panel(axes[0], fig, d, xa, ya, ca, "(a) Pareto objectives: %s vs %s" % (SHORT[xa], SHORT[ya]))
    panel(axes[1], fig, d, xb, yb, cb, "(b) %s vs %s" % (SHORT[xb], SHORT[yb]))
    handles = [
        Line2D([], [], marker="o", ls="", color="tab:green", label="gain set (colour: see bar or note)"),
        Line2D([], [], marker="o", ls="", markerfacecolor="none", markeredgecolor="black", markersize=9,
               label="Pareto set over (%s)" % ", ".join(d["pareto_objectives"])),
        Line2D([], [], color="black", lw=0.8, label="2-D front of the panel"),
        Line2D([], [], marker="x", ls="", color="0.45", label="misses a constraint"),
        Line2D([], [], marker="s", ls="", markerfacecolor="none", markeredgecolor="tab:blue", label="study's own gains"),
        Line2D([], [], marker="*", ls="", color="tab:red", markersize=12, label="recommended"),
    ]
    fig.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 0.0), ncol=6, fontsize=8, frameon=False)
    rec = d["reason"] if len(d["reason"]) < 220 else d["reason"][:217] + "..."
    fig.suptitle("%s: %d gain sets x %d common samples\n%s" % (d["name"], d["G"], d["samples"], rec),
                 fontsize=10)
    base = common.output_base(args.file, args.outdir, args.prefix)
    png = common.save_figure(fig, base + "_pareto.png", dpi=args.dpi)
    js = common.write_json(base + "_tune_summary.json", summary(d))
    rows = []
    o = d["objectives"]
    for i in d["pareto"]:
        rows.append([str(i) + (" (recommended)" if i == d["recommended"] else "")] +
                    [fmt(v) for v in d["scale"].data[i]] + [fmt(o[k][i]) for k in OBJECTIVES[:7]])
    print(common.format_table(rows, header=["pareto set"] + list(d["scale"].columns) + list(OBJECTIVES[:7])))
    print("recommended: %s" % d["reason"])
    print("wrote %s, %s" % (png, js))
    return 0


if __name__ == "__main__":
    sys.exit(main())
