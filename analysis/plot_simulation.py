#!/usr/bin/python3
"""Figures 2-5 of the paper from one `bipedmc simulate` HDF5 file.

    /usr/bin/python3 analysis/plot_simulation.py FILE.h5 [--outdir DIR] [--prefix NAME]

writes DIR/NAME_fig2_tracking.png, NAME_fig3_torques.png, NAME_fig4_grf.png,
NAME_fig5_stick.png and NAME_summary.json (DIR defaults to the file's
directory, NAME to its stem) and prints the headline numbers.

Layout read (SI units, src/sim/simulation_result.hpp):
  root attrs  study_name, L [m] (front foot tip at (L, 0))
  /params/true/l          5      link lengths [m]
  /trajectory/t           N      [s]
  /trajectory/theta       N x 5  absolute angles from the upward vertical towards +x [rad]
  /trajectory/e           N x 3  e = p - p_ref, p = (x_h [m], y_h [m], theta_3 [rad])
  /trajectory/tau         N x 6  rear_ankle (passive, 0) ... front_ankle [N m]
  /trajectory/grf_rear    N x 2  ground force on the rear foot tip (x forward, y up) [N]
  /trajectory/grf_front   N x 2  ground force on the front foot tip [N]
  /trajectory/mu_required N      max over both feet of |F_x|/F_y, +inf where F_y <= 0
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

MU_PAPER = 0.4  # friction coefficient quoted in section IV
RATIO_AXIS_CAP = 2.0  # friction-ratio axis is clipped here (ratios blow up as F_y -> 0+)

REAR_COLOR = "tab:blue"
FRONT_COLOR = "tab:red"
TORSO_COLOR = "tab:green"


# --------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------

def load(path: str) -> dict:
    """Everything the figures need, as numpy arrays in SI units."""
    with common.open_h5(path) as f:
        t = common.read_dataset(f, "/trajectory/t").data.reshape(-1)
        n = t.size
        if n == 0:
            raise AnalysisError("%s: /trajectory/t is empty (the run produced no output times)" % path)
        d = {
            "path": path,
            "study_name": common.study_name(f),
            "status": common.read_attr(f, "status"),
            "message": common.read_attr(f, "message"),
            # The ground the run was checked against ([implementation] ground_mu; 0 or absent: unlimited).
            "ground_mu": float(common.read_attr(f["/implementation"], "ground_mu", 0.0))
            if "/implementation" in f else 0.0,
            "L": common.read_attr(f, "L"),
            "t": t,
            "theta": common.read_dataset(f, "/trajectory/theta", ndim=2, ncols=5, nrows=n),
            "e": common.read_dataset(f, "/trajectory/e", ndim=2, ncols=3, nrows=n),
            "tau": common.read_dataset(f, "/trajectory/tau", ndim=2, ncols=6, nrows=n),
            "grf_rear": common.read_dataset(f, "/trajectory/grf_rear", ndim=2, ncols=2, nrows=n),
            "grf_front": common.read_dataset(f, "/trajectory/grf_front", ndim=2, ncols=2, nrows=n),
            "l": common.read_dataset(f, "/params/true/l").data.reshape(-1),
        }
        if common.has_dataset(f, "/trajectory/mu_required"):
            mu = common.read_dataset(f, "/trajectory/mu_required").data.reshape(-1)
            if mu.size != n:
                raise AnalysisError("%s: /trajectory/mu_required has %d rows, expected %d" % (path, mu.size, n))
            d["mu_required"], d["mu_source"] = mu, "/trajectory/mu_required"
        else:
            d["mu_required"] = np.maximum(common.friction_ratio(d["grf_rear"].data),
                                          common.friction_ratio(d["grf_front"].data))
            d["mu_source"] = "computed from grf_rear/grf_front (dataset missing)"
    if d["l"].size != 5:
        raise AnalysisError("%s: /params/true/l has %d entries, expected 5" % (path, d["l"].size))
    if d["L"] is None:
        d["L"] = None
    else:
        d["L"] = float(d["L"])
    return d


def status_note(d: dict) -> str:
    """'' for a successful run, else ' [status: ...]' for the titles."""
    status = d.get("status")
    if status in (None, 0, "0", "ok", "kOk", "OK"):
        return ""
    return " [status: %s]" % status


def title(d: dict, what: str) -> str:
    return "%s — %s%s" % (d["study_name"], what, status_note(d))


# --------------------------------------------------------------------------
# Kinematics for the stick diagram
# --------------------------------------------------------------------------

def joint_chain(theta: np.ndarray, l: np.ndarray) -> dict:
    """Points of every sample (N x 2 each): rear foot, rear knee, hip, torso tip, front knee, front foot."""
    u = np.stack([np.sin(theta), np.cos(theta)], axis=-1)  # N x 5 x 2
    rear_foot = np.zeros((theta.shape[0], 2))
    rear_knee = rear_foot + l[0] * u[:, 0]
    hip = rear_knee + l[1] * u[:, 1]
    torso_tip = hip + l[2] * u[:, 2]
    front_knee = hip + l[3] * u[:, 3]
    front_foot = front_knee + l[4] * u[:, 4]
    return {"rear_foot": rear_foot, "rear_knee": rear_knee, "hip": hip, "torso_tip": torso_tip,
            "front_knee": front_knee, "front_foot": front_foot}


def stick_indices(n: int, every: int | None) -> np.ndarray:
    """Samples drawn in Figure 5: every `every`-th (auto: about 11 frames), always the last."""
    if every is None or every <= 0:
        every = max(1, int(round((n - 1) / 10.0)))
    idx = list(range(0, n, every))
    if idx[-1] != n - 1:
        idx.append(n - 1)
    return np.asarray(idx, dtype=int)


# --------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------

def fig2_tracking(d: dict, out: str, dpi: int) -> str:
    t_ms = d["t"] * 1e3
    e = d["e"]
    labels = (r"$e_{x_h}$", r"$e_{y_h}$", r"$e_{\theta_3}$")
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7.0, 7.5), layout="constrained")
    for i, ax in enumerate(axes):
        values, unit = common.milli(e, i)
        ax.plot(t_ms, values, color="k", lw=1.5)
        ax.axhline(0.0, color="0.6", lw=0.8, zorder=0)
        ax.set_ylabel("%s [%s]" % (labels[i], unit))
        ax.grid(True, alpha=0.3)
        k = common.argmax_abs(values)
        if k is not None:
            ax.plot(t_ms[k], values[k], "o", color="tab:orange", ms=5)
            ax.text(0.99, 0.95, "max |e| = %s %s at t = %.1f ms" % (fmt(abs(values[k]), 3), unit, t_ms[k]),
                    transform=ax.transAxes, ha="right", va="top", fontsize=9,
                    bbox=dict(boxstyle="round", fc="white", ec="0.8", alpha=0.9))
    axes[-1].set_xlabel("t [ms]")
    axes[0].set_title("Tracking errors of the hip and trunk (e = p − p_ref)", fontsize=10)
    fig.suptitle(title(d, "Fig. 2"), fontsize=12)
    return common.save_figure(fig, out, dpi)


def fig3_torques(d: dict, out: str, dpi: int) -> str:
    t_ms = d["t"] * 1e3
    tau = d["tau"].data
    unit = d["tau"].unit() or "N m"
    unit = unit.replace("N m", "N·m")
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7.0, 6.5), layout="constrained")
    groups = (
        ("Rear (supporting) leg", REAR_COLOR, ((0, "rear ankle (passive)"), (1, "rear knee"), (2, "rear hip"))),
        ("Front leg", FRONT_COLOR, ((3, "front hip"), (4, "front knee"), (5, "front ankle"))),
    )
    styles = ("-", "--", "-.")
    for ax, (name, _color, members) in zip(axes, groups):
        for (j, label) in members:
            if j == 0:
                ax.plot(t_ms, tau[:, j], ls=":", color="0.4", lw=2.0,
                        label="%s, max |τ| = %s" % (label, fmt(np.nanmax(np.abs(tau[:, j])), 3)))
                continue
            color = {1: "tab:blue", 2: "tab:cyan", 3: "tab:red", 4: "tab:orange", 5: "tab:purple"}[j]
            ax.plot(t_ms, tau[:, j], color=color, lw=1.6, ls=styles[(j - 1) % 3 if j < 3 else (j - 3) % 3],
                    label=label)
        ax.axhline(0.0, color="0.6", lw=0.8, zorder=0)
        ax.set_ylabel("τ [%s]" % unit)
        ax.set_title(name, fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best", framealpha=0.9)
    axes[-1].set_xlabel("t [ms]")
    fig.suptitle(title(d, "Fig. 3: actuator joint torques"), fontsize=12)
    return common.save_figure(fig, out, dpi)


def fig4_grf(d: dict, out: str, dpi: int, mu_line: float, mu_label: str = "paper") -> str:
    t_ms = d["t"] * 1e3
    rear, front = d["grf_rear"].data, d["grf_front"].data
    unit = d["grf_rear"].unit() or "N"
    ratio_rear = common.friction_ratio(rear)
    ratio_front = common.friction_ratio(front)
    mu = np.asarray(d["mu_required"], dtype=float)
    bad = ~np.isfinite(mu) | ~np.isfinite(ratio_rear) | ~np.isfinite(ratio_front)

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7.0, 8.5), layout="constrained",
                             gridspec_kw=dict(height_ratios=(1, 1, 1.1)))
    ax_x, ax_y, ax_mu = axes
    ax_x.plot(t_ms, rear[:, 0], color=REAR_COLOR, lw=1.6, label="rear foot")
    ax_x.plot(t_ms, front[:, 0], color=FRONT_COLOR, lw=1.6, ls="--", label="front foot")
    ax_x.set_ylabel("$F_x$ (tangential) [%s]" % unit)
    ax_y.plot(t_ms, rear[:, 1], color=REAR_COLOR, lw=1.6, label="rear foot")
    ax_y.plot(t_ms, front[:, 1], color=FRONT_COLOR, lw=1.6, ls="--", label="front foot")
    ax_y.set_ylabel("$F_y$ (normal) [%s]" % unit)
    for ax in (ax_x, ax_y):
        ax.axhline(0.0, color="0.6", lw=0.8, zorder=0)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best", framealpha=0.9)
    ax_x.set_title("Constraint (ground reaction) forces at the foot tips", fontsize=10)

    ax_mu.plot(t_ms, common.mask_nonfinite(ratio_rear), color=REAR_COLOR, lw=1.2,
               label=r"rear $|F_x|/F_y$")
    ax_mu.plot(t_ms, common.mask_nonfinite(ratio_front), color=FRONT_COLOR, lw=1.2, ls="--",
               label=r"front $|F_x|/F_y$")
    ax_mu.plot(t_ms, common.mask_nonfinite(mu), color="k", lw=2.2, alpha=0.55,
               label=r"$\mu_{required}$")
    ax_mu.axhline(mu_line, color="tab:green", lw=1.4, ls="-.", label=r"$\mu$ = %g (%s)" % (mu_line, mu_label))
    ax_mu.set_ylabel("friction ratio [–]")
    ax_mu.set_xlabel("t [ms]")
    ax_mu.grid(True, alpha=0.3)

    finite = np.concatenate([v[np.isfinite(v)] for v in (ratio_rear, ratio_front, mu)] + [np.zeros(1)])
    top = max(1.25 * mu_line, 1.15 * float(finite.max()))
    notes = []
    if top > RATIO_AXIS_CAP:
        top = RATIO_AXIS_CAP
        notes.append("ratio axis clipped at %g" % RATIO_AXIS_CAP)
    ax_mu.set_ylim(0.0, top)

    if bad.any():
        dt = np.median(np.diff(t_ms)) if t_ms.size > 1 else 0.0
        for k, (a, b) in enumerate(common.true_runs(bad)):
            for ax in axes:
                ax.axvspan(t_ms[a] - dt / 2, t_ms[b] + dt / 2, color="0.5", alpha=0.2, lw=0,
                           label=("$F_y \\leq 0$: ratio undefined (masked)" if (k == 0 and ax is ax_mu) else None))
        n_rear = int(np.count_nonzero(rear[:, 1] <= 0))
        n_front = int(np.count_nonzero(front[:, 1] <= 0))
        notes.append("F_y ≤ 0 at %d sample(s) (rear %d, front %d): contact lost, ratio = inf masked"
                     % (int(bad.sum()), n_rear, n_front))
    mu_max = common.finite_max(mu)
    if mu_max is not None:
        notes.insert(0, "max μ_required = %s (finite samples)" % fmt(mu_max, 3))
    # notes above the panel, legend inside: they never overlap each other
    ax_mu.set_title("\n".join(notes), fontsize=8, loc="left",
                    color=("darkred" if bad.any() or (mu_max or 0.0) > mu_line else "black"))
    ax_mu.legend(fontsize=8, loc="upper right", ncol=2, framealpha=0.9)
    fig.suptitle(title(d, "Fig. 4: ground reaction forces"), fontsize=12)
    return common.save_figure(fig, out, dpi)


def fig5_stick(d: dict, out: str, dpi: int, every: int | None) -> tuple:
    theta = d["theta"].data
    l = d["l"]
    pts = joint_chain(theta, l)
    L = d["L"]
    idx = stick_indices(theta.shape[0], every)

    fig, ax = plt.subplots(figsize=(7.5, 7.0), layout="constrained")
    n = len(idx)
    for k, i in enumerate(idx):
        alpha = 0.2 + 0.8 * (k / (n - 1) if n > 1 else 1.0)
        rear = np.array([pts["rear_foot"][i], pts["rear_knee"][i], pts["hip"][i]])
        front = np.array([pts["hip"][i], pts["front_knee"][i], pts["front_foot"][i]])
        torso = np.array([pts["hip"][i], pts["torso_tip"][i]])
        ax.plot(rear[:, 0], rear[:, 1], "-o", color=REAR_COLOR, alpha=alpha, lw=2.0, ms=3)
        ax.plot(front[:, 0], front[:, 1], "-o", color=FRONT_COLOR, alpha=alpha, lw=2.0, ms=3)
        ax.plot(torso[:, 0], torso[:, 1], "-", color=TORSO_COLOR, alpha=alpha, lw=2.5)
        ax.plot(*pts["hip"][i], "o", color="k", alpha=alpha, ms=4)
    ax.plot(pts["hip"][:, 0], pts["hip"][:, 1], ":", color="k", lw=1.3)
    ax.plot(pts["torso_tip"][:, 0], pts["torso_tip"][:, 1], ":", color=TORSO_COLOR, lw=1.0)

    # ground and foot tips
    xs = np.concatenate([v[:, 0] for v in pts.values()])
    x_lo = min(0.0, float(xs.min())) - 0.08
    x_hi = max(L if L is not None else 0.0, float(xs.max())) + 0.08
    ax.axhline(0.0, color="0.3", lw=1.2, zorder=0)
    ax.fill_between([x_lo, x_hi], -0.03, 0.0, color="0.85", zorder=-1, hatch="///", edgecolor="0.6", lw=0)
    ax.plot(0.0, 0.0, "^", color=REAR_COLOR, ms=9, zorder=5)
    closure = None
    if L is not None:
        ax.plot(L, 0.0, "^", color=FRONT_COLOR, ms=9, zorder=5)
        closure = float(np.max(np.hypot(pts["front_foot"][:, 0] - L, pts["front_foot"][:, 1])))
        if closure > 1e-3:
            ax.text(0.5, 0.02, "front foot tip misses (L, 0) by up to %.1f mm" % (closure * 1e3),
                    transform=ax.transAxes, ha="center", color="darkred", fontsize=9,
                    bbox=dict(boxstyle="round", fc="white", ec="darkred"))
    ax.set_xlim(x_lo, x_hi)
    ys = np.concatenate([v[:, 1] for v in pts.values()])
    ax.set_ylim(-0.04, float(ys.max()) + 0.05)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.25)

    t_ms = d["t"] * 1e3
    handles = [
        Line2D([], [], color=REAR_COLOR, lw=2, marker="o", ms=3, label="rear leg (links 1–2)"),
        Line2D([], [], color=FRONT_COLOR, lw=2, marker="o", ms=3, label="front leg (links 4–5)"),
        Line2D([], [], color=TORSO_COLOR, lw=2.5, label="torso (link 3)"),
        Line2D([], [], color="k", ls=":", lw=1.3, label="hip path"),
        Line2D([], [], color="0.5", lw=2, alpha=0.3, label="faint = earlier"),
    ]
    ax.legend(handles=handles, fontsize=8, loc="upper right", framealpha=0.9)
    ax.set_title("Stick diagram of the DSP: %d frames, t = %.1f … %.1f ms (every %d samples)"
                 % (n, t_ms[idx[0]], t_ms[idx[-1]], (idx[1] - idx[0]) if n > 1 else 1), fontsize=9)
    fig.suptitle(title(d, "Fig. 5"), fontsize=12)
    return common.save_figure(fig, out, dpi), closure


# --------------------------------------------------------------------------
# Summary
# --------------------------------------------------------------------------

def summarize(d: dict, closure: float | None) -> dict:
    t = d["t"]
    t_ms = t * 1e3

    def at(k):
        return None if k is None else float(t_ms[k])

    e_summary = {}
    for i, name in enumerate(common.COORD_NAMES):
        values, unit = common.milli(d["e"], i)
        k = common.argmax_abs(values)
        e_summary[name] = {"value": None if k is None else float(abs(values[k])), "unit": unit, "t_ms": at(k)}

    tau_summary = {}
    tau = d["tau"].data
    for j, name in enumerate(common.ACTUATOR_NAMES):
        k = common.argmax_abs(tau[:, j])
        tau_summary[name] = {"value": None if k is None else float(abs(tau[k, j])), "unit": "N m", "t_ms": at(k)}

    mu = np.asarray(d["mu_required"], dtype=float)
    finite = np.isfinite(mu)
    k_mu = int(np.argmax(np.where(finite, mu, -np.inf))) if finite.any() else None
    mu_summary = {
        "max_finite": None if k_mu is None else float(mu[k_mu]),
        "t_ms": at(k_mu),
        "n_infinite": int(np.count_nonzero(~finite)),
        "max": (float("inf") if (~finite).any() else (None if k_mu is None else float(mu[k_mu]))),
        "source": d["mu_source"],
    }

    fn = {}
    for foot in ("rear", "front"):
        fy = d["grf_" + foot].data[:, 1]
        k = int(np.nanargmin(fy)) if np.isfinite(fy).any() else None
        fn[foot] = {"value": None if k is None else float(fy[k]), "unit": "N", "t_ms": at(k),
                    "n_nonpositive": int(np.count_nonzero(fy <= 0))}

    return {
        "file": os.path.abspath(d["path"]),
        "study_name": d["study_name"],
        "status": d["status"],
        "message": d["message"],
        "n_samples": int(t.size),
        "t_start_ms": float(t_ms[0]),
        "t_end_ms": float(t_ms[-1]),
        "max_abs_e": e_summary,
        "peak_abs_tau": tau_summary,
        "mu_required": mu_summary,
        "min_normal_force": fn,
        "front_foot_closure_error_max_mm": None if closure is None else closure * 1e3,
    }


def print_summary(s: dict) -> None:
    rows = []
    for name, v in s["max_abs_e"].items():
        rows.append(("max |e_%s|" % name, fmt(v["value"]), v["unit"], fmt(v["t_ms"], 4)))
    for name, v in s["peak_abs_tau"].items():
        rows.append(("peak |tau_%s|" % name, fmt(v["value"]), "N m", fmt(v["t_ms"], 4)))
    mu = s["mu_required"]
    rows.append(("max mu_required (finite)", fmt(mu["max_finite"]), "-", fmt(mu["t_ms"], 4)))
    if mu["n_infinite"]:
        rows.append(("mu_required = inf samples", str(mu["n_infinite"]), "-", ""))
    for foot, v in s["min_normal_force"].items():
        rows.append(("min F_y %s" % foot, fmt(v["value"]), "N", fmt(v["t_ms"], 4)))
    if s["front_foot_closure_error_max_mm"] is not None:
        rows.append(("front foot closure error", fmt(s["front_foot_closure_error_max_mm"], 3), "mm", ""))
    head = "%s  (%s, %d samples, t = %s … %s ms)" % (
        s["study_name"], os.path.basename(s["file"]), s["n_samples"], fmt(s["t_start_ms"]), fmt(s["t_end_ms"]))
    if s["status"] not in (None, 0, "0", "ok", "kOk", "OK"):
        head += "  status: %s %s" % (s["status"], s["message"] or "")
    print(head)
    print(common.format_table(rows, header=("quantity", "value", "unit", "at t [ms]")))


# --------------------------------------------------------------------------

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description="Figures 2-5 (tracking errors, torques, ground forces, stick diagram) "
                    "and a headline summary from one `bipedmc simulate` HDF5 file.")
    ap.add_argument("file", metavar="FILE.h5", help="HDF5 file written by `bipedmc simulate`")
    ap.add_argument("--outdir", metavar="DIR", help="output directory (default: the file's directory)")
    ap.add_argument("--prefix", metavar="NAME", help="output name prefix (default: the file's stem)")
    ap.add_argument("--every", type=int, default=None, metavar="K",
                    help="stick diagram: draw every K-th sample (default: about 11 frames)")
    ap.add_argument("--mu", type=float, default=None,
                    help="friction coefficient drawn in Fig. 4 (default: the file's [implementation] ground_mu "
                    "when it has one, else %g, the paper's)" % MU_PAPER)
    ap.add_argument("--dpi", type=int, default=150, help="PNG resolution (default: %(default)s)")
    args = ap.parse_args(argv)

    try:
        d = load(args.file)
    except AnalysisError as exc:
        print("error: %s" % exc, file=sys.stderr)
        return 2

    base = common.output_base(args.file, args.outdir, args.prefix)
    if args.mu is not None:
        mu_line, mu_label = args.mu, "--mu"
    elif d["ground_mu"] > 0.0:
        mu_line, mu_label = d["ground_mu"], "ground_mu"
    else:
        mu_line, mu_label = MU_PAPER, "paper"
    figures = [
        fig2_tracking(d, base + "_fig2_tracking.png", args.dpi),
        fig3_torques(d, base + "_fig3_torques.png", args.dpi),
        fig4_grf(d, base + "_fig4_grf.png", args.dpi, mu_line, mu_label),
    ]
    fig5, closure = fig5_stick(d, base + "_fig5_stick.png", args.dpi, args.every)
    figures.append(fig5)

    summary = summarize(d, closure)
    summary["mu_line"] = mu_line
    summary["figures"] = figures
    json_path = common.write_json(base + "_summary.json", summary)

    print_summary(summary)
    print()
    for p in figures + [json_path]:
        print("wrote %s" % p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
