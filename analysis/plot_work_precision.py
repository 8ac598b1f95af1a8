#!/usr/bin/python3
"""Work-precision diagram of the integrators from the CSV of `bipedmc_work_precision`.

    /usr/bin/python3 analysis/plot_work_precision.py results/work_precision.csv [--out PNG] [--dpi N]

CSV columns (one row per stepper and tolerance, tests/tools/work_precision.cpp):
  stepper            dopri5 | cash_karp | fehlberg78 | rosenbrock4 | rk4
  tol_or_dt          abs_tol = rel_tol of the adaptive steppers, dt_fixed [s] of rk4
  time_us            median wall time of one paper-case sample [us]
  rhs, steps         right-hand-side evaluations and accepted steps
  err_max_abs_e_rel  max over x_h, y_h, theta_3 of the relative error of max |e_i|
  err_mu_abs         absolute error of mu_required (max |F_x| / F_y)
  status             ok | contact_lost | integration_failed: ... (a failing point is kept)

Two panels (x: time per sample, y: error, both log): the tracking-error metric and mu, one
line per stepper, every marker labelled with its tolerance (dt for rk4).  Points whose error
is not finite (contact lost, failure) are drawn as crosses at the top edge; errors below the
floor are drawn on the floor.  The dashed lines are the acceptance limits (1e-3 relative on
max |e|, 1e-4 absolute on mu).  Writes PNG (default: the CSV's name with .png) and prints the
fastest point of every stepper that meets both limits.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys

sys.dont_write_bytecode = True  # keep analysis/__pycache__ out of the repository tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # find common.py from any cwd
import common  # selects the Agg backend before pyplot
from common import AnalysisError, fmt

import matplotlib.pyplot as plt

STEPPERS = ("dopri5", "cash_karp", "fehlberg78", "rosenbrock4", "rk4")
STYLE = {
    "dopri5": ("tab:blue", "o"),
    "cash_karp": ("tab:orange", "s"),
    "fehlberg78": ("tab:green", "^"),
    "rosenbrock4": ("tab:red", "D"),
    "rk4": ("tab:purple", "v"),
}
LIMITS = {"err_max_abs_e_rel": 1e-3, "err_mu_abs": 1e-4}
FLOOR = 1e-13  # errors below are drawn here (the reference agrees with dopri5 1e-12 to ~1e-11)
REFERENCE_NOISE = 1e-10  # below: indistinguishable from the reference's own error
OFFSETS = ((5, 3), (5, -9), (-24, 4), (5, 3), (6, -11))  # label offsets per stepper [pt]
REQUIRED = ("stepper", "tol_or_dt", "time_us", "rhs", "steps", "err_max_abs_e_rel", "err_mu_abs", "status")


def to_float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return float("nan")


def load(path: str) -> list:
    if not os.path.isfile(path):
        raise AnalysisError("no such file: %s" % path)
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        missing = [c for c in REQUIRED if c not in (reader.fieldnames or ())]
        if missing:
            raise AnalysisError("%s: missing columns %s" % (path, ", ".join(missing)))
        rows = []
        for r in reader:
            rows.append({
                "stepper": r["stepper"],
                "tol": to_float(r["tol_or_dt"]),
                "time_us": to_float(r["time_us"]),
                "rhs": to_float(r["rhs"]),
                "steps": to_float(r["steps"]),
                "err_max_abs_e_rel": to_float(r["err_max_abs_e_rel"]),
                "err_mu_abs": to_float(r["err_mu_abs"]),
                "status": r["status"],
            })
    if not rows:
        raise AnalysisError("%s: no data rows" % path)
    return rows


def label(row: dict) -> str:
    exponent = math.log10(row["tol"]) if row["tol"] > 0 else float("nan")
    if math.isfinite(exponent) and abs(exponent - round(exponent)) < 1e-9:
        text = "1e%d" % round(exponent)
    else:
        text = "%.0e" % row["tol"]
        mantissa, exp = text.split("e")
        text = "%se%d" % (mantissa, int(exp))
    return ("dt " + text) if row["stepper"] == "rk4" else text


def acceptable(row: dict) -> bool:
    return (row["status"] in ("ok", "contact_lost")
            and all(math.isfinite(row[k]) and row[k] < lim for k, lim in LIMITS.items()))


def panel(ax, rows: list, key: str, title: str, ylabel: str, top: float, bottom: float) -> None:
    steppers = [s for s in STEPPERS if any(r["stepper"] == s for r in rows)]
    steppers += sorted({r["stepper"] for r in rows} - set(steppers))
    for n, s in enumerate(steppers):
        color, marker = STYLE.get(s, ("tab:gray", "x"))
        pts = sorted((r for r in rows if r["stepper"] == s), key=lambda r: r["time_us"])
        xs, ys, used = [], [], []
        for r in pts:
            e = r[key]
            if not math.isfinite(e) or r["status"] not in ("ok", "contact_lost"):
                ax.plot(r["time_us"] / 1e3, top, marker="x", color=color, ms=8, mew=2, ls="none", zorder=4)
                ax.annotate("%s: %s" % (label(r), r["status"].split(":")[0]), (r["time_us"] / 1e3, top),
                            xytext=(4, -10), textcoords="offset points", fontsize=7, color=color)
                continue
            xs.append(r["time_us"] / 1e3)
            ys.append(max(e, FLOOR))
            used.append(r)
        ax.plot(xs, ys, marker=marker, color=color, label=s, lw=1.4, ms=5, zorder=3)
        offset = OFFSETS[n % len(OFFSETS)]
        for x, y, r in zip(xs, ys, used):
            text = label(r) if r["status"] == "ok" else "%s (%s)" % (label(r), r["status"])
            if r["status"] != "ok":  # complete but flagged (contact lost): hollow marker
                ax.plot(x, y, marker=marker, color="white", mec=color, ms=9, mew=1.5, ls="none", zorder=4)
            ax.annotate(text, (x, y), xytext=offset, textcoords="offset points", fontsize=6.5, color=color,
                        zorder=5)
    lim = LIMITS[key]
    ax.axhline(lim, color="black", ls="--", lw=1)
    ax.text(0.99, lim, "limit %s " % fmt(lim, 2), transform=ax.get_yaxis_transform(), ha="right",
            va="bottom", fontsize=8)
    ax.axhspan(bottom, REFERENCE_NOISE, color="0.85", zorder=0)
    ax.text(0.01, REFERENCE_NOISE / 1.6, "reference noise (< 1e-10)", transform=ax.get_yaxis_transform(),
            fontsize=7, color="0.35", va="top")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(bottom, top * 3)
    ax.set_xlabel("median wall time per sample [ms]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="major", alpha=0.35)
    ax.grid(True, which="minor", alpha=0.12)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Work-precision diagram from the CSV of bipedmc_work_precision.")
    ap.add_argument("csv", metavar="CSV", help="CSV written by bipedmc_work_precision")
    ap.add_argument("--out", metavar="PNG", help="output PNG (default: CSV with .png)")
    ap.add_argument("--dpi", type=int, default=150, help="PNG resolution (default: %(default)s)")
    args = ap.parse_args(argv)
    try:
        rows = load(args.csv)
    except AnalysisError as exc:
        print("error: %s" % exc, file=sys.stderr)
        return 2
    out = args.out or os.path.splitext(args.csv)[0] + ".png"
    if os.path.dirname(os.path.abspath(out)):
        os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)

    finite = [r[k] for r in rows for k in LIMITS if math.isfinite(r[k])]
    top = 10 ** math.ceil(math.log10(max(finite + [1.0]))) * 3
    positive = [max(e, FLOOR) for e in finite if e > 0] or [FLOOR]
    bottom = min(min(positive) / 3, REFERENCE_NOISE / 10)
    fig, axes = plt.subplots(1, 2, figsize=(16, 8.4))
    fig.subplots_adjust(left=0.06, right=0.985, top=0.9, bottom=0.15, wspace=0.14)
    panel(axes[0], rows, "err_max_abs_e_rel", "tracking error: max over x_h, y_h, θ_3 of rel. error of max |e_i|",
          "relative error of max |e| [-]", top, bottom)
    panel(axes[1], rows, "err_mu_abs", "required friction coefficient: abs. error of μ_required",
          "absolute error of μ [-]", top, bottom)
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="lower center", ncol=len(names), fontsize=9,
               title="stepper (marker labels: abs_tol = rel_tol; rk4: dt_fixed [s]); x at the top: no value",
               title_fontsize=8)
    fig.suptitle("Work-precision of the integrators on the paper's case (reference: fehlberg78, tol 1e-13)",
                 fontsize=12)
    common.save_figure(fig, out, dpi=args.dpi)
    print("wrote %s" % out)

    table = []
    for s in STEPPERS:
        ok = sorted((r for r in rows if r["stepper"] == s and acceptable(r)), key=lambda r: r["time_us"])
        if ok:
            r = ok[0]
            table.append([s, label(r), fmt(r["time_us"] / 1e3, 4), fmt(r["err_max_abs_e_rel"], 3),
                          fmt(r["err_mu_abs"], 3)])
        elif any(r["stepper"] == s for r in rows):
            table.append([s, "none", "-", "-", "-"])
    print("fastest point within the limits (max|e| rel < 1e-3, mu abs < 1e-4):")
    print(common.format_table(table, header=["stepper", "tol/dt", "ms", "err max|e| rel", "err mu abs"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
