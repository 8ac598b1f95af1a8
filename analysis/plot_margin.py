#!/usr/bin/python3
"""Figures of a `bipedmc margin` file (src/margin/README.md).

    /usr/bin/python3 analysis/plot_margin.py MARGIN.json [--outdir DIR] [--prefix NAME]
        [--study STUDY.toml] [--bin build/bipedmc] [--no-replay]

writes
  DIR/NAME_yield.png    (a) the yield P(every requirement met) against the box scale k, with the
                        Clopper-Pearson band of every level, the target and the margins k*;
                        one panel per axis (parameters, initial state) that has levels
  DIR/NAME_tornado.png  (b) one-at-a-time margins: how far each parameter (and each group) may
                        move alone, down and up, before a requirement breaks (the one named)
  DIR/NAME_worst.png    (c) the worst point of the deterministic margin (the first failure just
                        above k*_det) replayed by `bipedmc simulate`: normal forces, friction
                        ratio, tracking errors against their requirements
DIR defaults to the file's directory, NAME to its stem.  The replay writes a study beside the
figures (NAME_worst.toml: the margin's study with [perturbation] and [initial] set to the worst
point; relative errors as magnitudes with one direction per group) and its HDF5 file
(NAME_worst.h5); --study gives the study when the margin file's path does not resolve.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # selects the Agg backend before pyplot
from common import AnalysisError

import numpy as np
import matplotlib.pyplot as plt

VERDICT_COLOR = {"pass": "tab:green", "inconclusive": "tab:orange", "fail": "tab:red"}
GROUPS = ["m", "I", "l", "d"]


def load(path: str) -> dict:
    if not os.path.isfile(path):
        raise AnalysisError("no such file: %s" % path)
    with open(path) as f:
        return json.load(f)


# --------------------------------------------------------------------------
# (a) yield against k
# --------------------------------------------------------------------------

def fig_yield(m: dict, out: str, dpi: int) -> str | None:
    axes_data = [(name, m.get(name)) for name in ("parameters", "initial_state")]
    axes_data = [(n, a) for n, a in axes_data if a and a.get("probabilistic") and a["probabilistic"]["levels"]]
    if not axes_data:
        return None
    fig, axes = plt.subplots(1, len(axes_data), figsize=(6.2 * len(axes_data), 4.4), squeeze=False)
    target = m.get("yield_target")
    for ax, (name, a) in zip(axes[0], axes_data):
        levels = sorted(a["probabilistic"]["levels"], key=lambda L: L["k"])
        k = np.array([L["k"] for L in levels])
        y = np.array([L["yield"] for L in levels])
        lo = np.array([L["interval"][0] for L in levels])
        hi = np.array([L["interval"][1] for L in levels])
        ax.fill_between(k, lo, hi, color="tab:blue", alpha=0.18, step=None,
                        label="%g %% Clopper-Pearson band" % (100 * m.get("confidence", 0)))
        ax.plot(k, y, "-", color="tab:blue", lw=1.0)
        for v in ("pass", "inconclusive", "fail"):
            sel = [i for i, L in enumerate(levels) if L["verdict"] == v]
            if sel:
                ax.plot(k[sel], y[sel], "o", ms=4, color=VERDICT_COLOR[v], label=v, zorder=3)
        if target is not None:
            ax.axhline(target, color="k", ls="--", lw=0.9, label="target %g" % target)
        kp = a["probabilistic"]["k_star"]
        ax.axvline(kp, color="tab:green", ls=":", lw=1.2, label="k*_prob = %.3g" % kp)
        det = a.get("deterministic", {})
        if det.get("k_star") is not None and det.get("bracket", {}).get("steps"):
            kd = det["k_star"]
            ax.axvline(kd, color="tab:purple", ls="-.", lw=1.2, label="k*_det = %.3g" % kd)
        ax.set_xscale("log" if name == "initial_state" else "linear")
        ax.set_xlabel("box scale k" + (" (k = 1: study's p_error, p_dot_error)" if m.get("initial_state_from_study")
                                        else " (k = 1: 1 mm, 1 mrad, 1 cm/s, 10 mrad/s)" if name == "initial_state"
                                        else " (k = 1: the study's box)"))
        ax.set_ylabel("yield P(every requirement met)")
        n = levels[0]["n"]
        ax.set_title("%s: %s axis, N = %d per level (paired)" % (m.get("name", ""), name.replace("_", " "), n))
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7.5, loc="lower left")
    fig.tight_layout()
    return common.save_figure(fig, out, dpi)


# --------------------------------------------------------------------------
# (b) tornado
# --------------------------------------------------------------------------

WORDS = {"m": "mass", "I": "inertia", "l": "length", "d": "CoM offset"}


def item_label(item: str) -> str:
    """'I3 (inertia)', 'l (length, all links)': I and l look alike in the figure's font."""
    g = item[0]
    if item.endswith("(all links)"):
        return "%s (%s, all links)" % (g, WORDS.get(g, g))
    return "%s (%s)" % (item, WORDS.get(g, g))


def fig_tornado(m: dict, out: str, dpi: int) -> str | None:
    rows = m.get("one_at_a_time") or []
    if not rows:
        return None
    items = []
    for r in rows:
        if r["item"] not in items:
            items.append(r["item"])
    by = {(r["item"], r["direction"]): r for r in rows}
    # Order: the tightest item (smallest of its two margins) on top.
    def tight(item):
        return min(abs(by[(item, 1)]["margin"]), abs(by[(item, -1)]["margin"]))
    items.sort(key=tight, reverse=True)
    cap_up = max(r["cap"] for r in rows if r["direction"] > 0)
    fig, ax = plt.subplots(figsize=(9.5, 0.32 * len(items) + 1.6))
    reqs = sorted({r["breaks"] for r in rows if r["breaks"]})
    palette = plt.get_cmap("tab10")
    color = {q: palette(i % 10) for i, q in enumerate(reqs)}
    for yi, item in enumerate(items):
        for d in (-1, 1):
            r = by[(item, d)]
            v = 100.0 * r["margin"]
            c = color.get(r["breaks"], "0.75")
            ax.barh(yi, v, color=c, edgecolor="k", lw=0.4, hatch="//" if r["capped"] else None)
            label = ("%+.0f %%" % v) + ("" if not r["capped"] else " (cap)")
            if r["capped"] and d < 0:  # inside the bar: outside it would run into the tick labels
                ax.text(v / 2, yi, label, va="center", ha="center", fontsize=7,
                        bbox=dict(facecolor="white", edgecolor="none", pad=0.5))
            else:
                ax.text(v + (4 if d > 0 else -4), yi, label, va="center", ha="left" if d > 0 else "right",
                        fontsize=7)
    ax.set_yticks(range(len(items)))
    ax.set_yticklabels([item_label(i) for i in items], fontsize=8)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlim(-100 * 1.35, 100 * cap_up * 1.18)
    ax.set_xlabel("relative error of the parameter alone before a requirement breaks [%] (others nominal)")
    handles = [plt.Rectangle((0, 0), 1, 1, color=color[q]) for q in reqs]
    handles.append(plt.Rectangle((0, 0), 1, 1, facecolor="0.75", edgecolor="k", hatch="//"))
    ax.legend(handles, ["breaks: " + q for q in reqs] + ["no failure up to the cap"], fontsize=7.5,
              loc="upper right")
    ax.set_title("%s: one-at-a-time margins (tornado), cap -%g %% / +%g %%"
                 % (m.get("name", ""), 100 * min(r["cap"] for r in rows if r["direction"] < 0), 100 * cap_up))
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    return common.save_figure(fig, out, dpi)


# --------------------------------------------------------------------------
# (c) the worst point replayed
# --------------------------------------------------------------------------

def strip_sections(text: str, names: set) -> str:
    """The TOML text without the tables `names` (top-level [name] headers only)."""
    out, skip = [], False
    for line in text.splitlines():
        h = re.match(r"^\s*\[([A-Za-z_]+)\]\s*(#.*)?$", line)
        if h:
            skip = h.group(1) in names
        if not skip:
            out.append(line)
    return "\n".join(out) + "\n"


def replay_study(study_text: str, point: dict, mode: str) -> str:
    """[perturbation] and [initial] of the worst point (signed errors per link, direction +1)."""
    lines = ["", "# The worst point of bipedmc margin (analysis/plot_margin.py).", "[perturbation]",
             'mode = "%s"' % mode]
    for g in GROUPS:
        v = [point["%s%d" % (g, j)] for j in range(1, 6)]
        if max(abs(x) for x in v) >= 1.0:
            raise AnalysisError("group %s has a relative error of magnitude >= 1: [perturbation] takes "
                                "errors in (-1, 1)" % g)
        lines.append("%s = [%s]" % (g, ", ".join(repr(float(x)) for x in v)))
    lines += ["[initial]",
              "p_error = [%s]" % ", ".join(repr(point[n]) for n in ("e_x_h", "e_y_h", "e_theta_3")),
              "p_dot_error = [%s]" % ", ".join(repr(point[n]) for n in ("e_x_h_dot", "e_y_h_dot", "e_theta_3_dot"))]
    return strip_sections(study_text, {"perturbation", "initial"}) + "\n".join(lines) + "\n"


def fig_worst(m: dict, base: str, study_path: str, binary: str, dpi: int) -> str | None:
    det = (m.get("parameters") or {}).get("deterministic") or {}
    fail = det.get("failure")
    if not fail:
        return None
    if not os.path.isfile(study_path):
        raise AnalysisError("the margin's study %s is not found: give --study" % study_path)
    with open(study_path) as f:
        text = f.read()
    mode = "model_error"
    mm = re.search(r'^\[uncertainty\][^\[]*?^mode\s*=\s*"(\w+)"', text, re.M | re.S)
    if mm:
        mode = mm.group(1)
    toml = base + "_worst.toml"
    h5 = base + "_worst.h5"
    with open(toml, "w") as f:
        f.write(replay_study(text, fail["point"], mode))
    run = subprocess.run([binary, "simulate", toml, "-o", h5], capture_output=True, text=True)
    if run.returncode not in (0, 1):
        raise AnalysisError("bipedmc simulate %s failed (%d): %s" % (toml, run.returncode, run.stderr.strip()))
    with common.open_h5(h5) as f:
        t = common.read_dataset(f, "/trajectory/t").data.reshape(-1)
        e = common.read_dataset(f, "/trajectory/e", ndim=2, ncols=3).data
        rear = common.read_dataset(f, "/trajectory/grf_rear", ndim=2, ncols=2).data
        front = common.read_dataset(f, "/trajectory/grf_front", ndim=2, ncols=2).data
        mu = common.read_dataset(f, "/trajectory/mu_required").data.reshape(-1)
    limits = {q["name"]: q["limit"] for q in m["requirements"]}
    k_fail = det["bracket"]["k_fail"]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    ax = axes[0]
    ax.plot(t, rear[:, 1], color="tab:blue", label="rear F_y")
    ax.plot(t, front[:, 1], color="tab:red", label="front F_y")
    if "min_normal_force" in limits:
        ax.axhline(limits["min_normal_force"], color="k", ls="--", lw=0.9, label="required min F_y")
    ax.set_xlabel("t [s]"), ax.set_ylabel("normal force [N]"), ax.legend(fontsize=8), ax.grid(alpha=0.3)
    ax = axes[1]
    ax.plot(t, np.minimum(mu, 2.0), color="tab:purple", label="max |F_x|/F_y of the feet")
    if "mu_required" in limits:
        ax.axhline(limits["mu_required"], color="k", ls="--", lw=0.9, label="mu_available")
    ax.set_xlabel("t [s]"), ax.set_ylabel("friction ratio"), ax.legend(fontsize=8), ax.grid(alpha=0.3)
    ax = axes[2]
    for i, (name, c) in enumerate(zip(("x_h", "y_h", "theta_3"), ("tab:blue", "tab:red", "tab:green"))):
        ax.plot(t, 1e3 * e[:, i], color=c, label="e_%s [mm%s]" % (name, ", mrad" if i == 2 else ""))
        lim = limits.get("max_abs_e_" + name)
        if lim:
            ax.axhline(1e3 * lim, color=c, ls=":", lw=0.8)
            ax.axhline(-1e3 * lim, color=c, ls=":", lw=0.8)
    ax.set_xlabel("t [s]"), ax.set_ylabel("tracking error [mm, mrad]"), ax.legend(fontsize=8), ax.grid(alpha=0.3)
    fig.suptitle("%s: worst point at k = %.4g (just above k*_det = %.4g), %s\n%s"
                 % (m.get("name", ""), k_fail, det["k_star"], det.get("found_by", ""), fail["failure_mode"]),
                 fontsize=9.5)
    fig.tight_layout()
    out = base + "_worst.png"
    return common.save_figure(fig, out, dpi)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("margin")
    p.add_argument("--outdir")
    p.add_argument("--prefix")
    p.add_argument("--study", help="the margin's study (default: the path stored in the margin file)")
    p.add_argument("--bin", default="build/bipedmc", help="bipedmc executable for the replay")
    p.add_argument("--no-replay", action="store_true")
    p.add_argument("--dpi", type=int, default=140)
    a = p.parse_args(argv)
    try:
        m = load(a.margin)
        base = common.output_base(a.margin, a.outdir, a.prefix)
        written = [fig_yield(m, base + "_yield.png", a.dpi), fig_tornado(m, base + "_tornado.png", a.dpi)]
        if not a.no_replay:
            written.append(fig_worst(m, base, a.study or m["study"], a.bin, a.dpi))
        for w in written:
            if w:
                print("wrote", w)
        print(m.get("headline", ""))
    except AnalysisError as exc:
        print("plot_margin.py: %s" % exc, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
