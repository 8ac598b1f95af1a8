#!/usr/bin/python3
"""Figures of a `bipedmc campaign` HDF5 file: metric distributions, rank sensitivities,
Lyapunov-design diagnostics and (optionally) the time history of the worst sample.

    /usr/bin/python3 analysis/plot_campaign.py CAMPAIGN.h5 [--report CAMPAIGN.report.json]
        [--worst SIMULATE.h5] [--outdir DIR] [--prefix NAME]

writes DIR/NAME_distributions.png, NAME_sensitivity.png, NAME_lyapunov.png,
NAME_worst_sample.png (only with --worst) and NAME_campaign_summary.json (DIR defaults
to the file's directory, NAME to its stem) and prints the headline numbers.

Layout read (SI units, src/campaign/campaign_file.hpp), one row per sample:
  root attrs           study_name, design, seed, samples
  /campaign attr       mu_limit (default 0.4)
  /samples/status      N      -1 pending, else an index into its attribute `codes`
                              (0 ok, ..., 4 contact_lost, 5 design_infeasible, 7 slip, ...);
                              attribute `classes`: the class of every code, "ok", "design" or
                              "closed_loop" (a file without it: derived from the names,
                              common.status_classes)
  /samples/perturbation N x 20 relative errors E (columns m1..m5, I1..I5, l1..l5, d1..d5)
  /metrics/max_abs_e   N x 3  max |e| of x_h [m], y_h [m], theta_3 [rad]
  /metrics/mu_required N      max |F_x|/F_y (+inf: contact lost)
  /metrics/min_normal_force N x 2  rear, front [N]
  /metrics/peak_tau    N x 6  max |tau_j| per actuator [N m]
  /metrics/nu_realized N x 3  realized nu of condition (20) (must be < 1)
  /metrics/alpha_margin N x 3 alpha / alpha_required (>= 1: the design holds)
  /requirements/pass   N x R  optional (a study with [requirements], once complete): its attributes
                              `columns`, `conditions`, `units`, `limits` (SI) give the limits drawn
                              on the distributions (common.read_requirements)

Which samples enter (src/campaign/README.md, "Failures (issue #27)"): every statistic is over
the samples with a controller, those that ended ok and the closed-loop failures (slip,
contact_lost, unreachable, singular, integration_failed, numerical).  A closed-loop failure
is a censored observation: whatever its metrics up to the failure, it ranks beyond every ok
value (+inf, -inf for the low-is-bad min normal force and alpha margin).  The figures show the
ok values and the failures as a separate mass "failed (N)" at the bad end; an ECDF of a
larger-is-worse metric reaches 1 - failed/n at the worst ok value; P(mu <= mu_limit) counts
every failure as an exceedance; a quantile that falls among the failures reads "> v" ("< v"),
v the worst ok value; the worst sample is then the first failed one.  Design failures
(design_infeasible, design_unreachable: "no controller", nothing simulated) and pending samples
are counted apart and enter no statistic.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import textwrap
import sys

sys.dont_write_bytecode = True  # keep analysis/__pycache__ out of the repository tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # find common.py from any cwd
import common  # selects the Agg backend before pyplot
from common import AnalysisError, fmt

import numpy as np
import matplotlib.pyplot as plt
from matplotlib.patches import Patch
from matplotlib.lines import Line2D

MU_DEFAULT = 0.4  # used when /campaign has no mu_limit
DEFAULT_CODES = common.STATUS_NAMES  # used when /samples/status has no `codes`
DEFAULT_PARAMS = tuple("%s%d" % (g, i) for g in ("m", "I", "l", "d") for i in range(1, 6))
TOP_PARAMS = 10
HEADROOM = 1.4  # histogram y axis >= HEADROOM x the tallest bar: room for the notes

OK_COLOR = "tab:blue"
FAILED_COLOR = "tab:purple"  # the closed-loop failures (censored), a mass at the bad end
FAILED_HATCH = "///"
WORST_COLOR = "tab:red"
LIMIT_COLOR = "tab:green"
REQ_COLOR = "darkorange"  # the study's requirement limits (/requirements/pass attribute `limits`)
REQ_LS = (0, (1.2, 1.2))  # dotted: apart from the worst (dashed) and mu_limit (dash-dot)
REQ_SPAN = 3.0  # a limit is drawn on the axis when within REQ_SPAN x the data's range of it


# --------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------

def _pretty_unit(unit: str) -> str:
    return {"N m": "N·m", "1": "–", "": "–"}.get(unit, unit)


def load(path: str) -> dict:
    """Status (with the class of every code), perturbations and the metrics of every sample
    (all N rows)."""
    with common.open_h5(path) as f:
        st = common.read_statuses(f, "/samples/status", DEFAULT_CODES)
        n = st.n
        if n == 0:
            raise AnalysisError("%s: /samples/status is empty (the campaign has no samples)" % path)
        mu_limit = MU_DEFAULT
        if "campaign" in f:
            mu_limit = float(common.read_attr(f["campaign"], "mu_limit", MU_DEFAULT))

        def metric(name, ncols):
            if ncols == 1:
                ds = common.read_dataset(f, "/metrics/" + name)
                if ds.data.size != n:
                    raise AnalysisError("%s: /metrics/%s has %d rows, expected %d (rows of /samples/status)"
                                        % (path, name, ds.data.size, n))
                ds.data = ds.data.reshape(-1, 1)
                return ds
            return common.read_dataset(f, "/metrics/" + name, ndim=2, ncols=ncols, nrows=n)

        pert = common.read_dataset(f, "/samples/perturbation", ndim=2, nrows=n)
        params = tuple(pert.columns) if len(pert.columns) == pert.data.shape[1] else \
            (DEFAULT_PARAMS if pert.data.shape[1] == 20 else tuple("p%d" % (j + 1) for j in range(pert.data.shape[1])))
        init = None
        if common.has_dataset(f, "/samples/initial_error"):
            init = common.read_dataset(f, "/samples/initial_error", ndim=2, nrows=n).data
        d = {
            "path": path,
            "study_name": common.study_name(f),
            "mode": common.read_attr(f, "mode"),
            "design": common.read_attr(f, "design"),
            "seed": common.read_attr(f, "seed"),
            "complete": common.read_attr(f, "complete"),
            "n": n,
            "st": st,
            "status": st.status,
            "codes": list(st.codes),
            "classes": list(st.classes),
            "mu_limit": mu_limit,
            "perturbation": pert.data,
            "params": params,
            "initial_error": init,
            "max_abs_e": metric("max_abs_e", 3),
            "mu_required": metric("mu_required", 1),
            "min_normal_force": metric("min_normal_force", 2),
            "peak_tau": metric("peak_tau", 6),
            "nu_realized": metric("nu_realized", 3),
            "alpha_margin": metric("alpha_margin", 3),
            "requirements": common.read_requirements(f),  # None: the study states none
        }
        req = d["requirements"]
        if req is not None and req.rows != n:
            raise AnalysisError("%s: /requirements/pass has %d rows, expected %d (rows of /samples/status)"
                                % (path, req.rows, n))
    return d


def status_name(d: dict, code: int) -> str:
    return d["st"].name(int(code))


def status_counts(d: dict) -> dict:
    """{name: count} in code order: every code of the attribute, then pending."""
    return d["st"].counts()


def sample_accounting(d: dict) -> dict:
    """The samples by class: ok, closed-loop failures (by status), design failures ("no
    controller", by status), pending; and the rates of the report (failure_rate over the done
    samples, design_failure_rate over the done ones, closed_loop_failure_rate over the ones
    with a controller)."""
    st = d["st"]
    c = st.class_counts()
    done, ctrl = c["done"], c["with_controller"]
    return dict(
        ok=c["ok"], closed_loop=c["closed_loop"], design=c["design"], pending=c["pending"],
        with_controller=ctrl, done=done,
        closed_loop_by_status=st.counts_of_class("closed_loop"),
        design_by_status=st.counts_of_class("design"),
        classes_source="file" if st.classes_stored else "derived from the names (no `classes` attribute)",
        failure_rate=(c["closed_loop"] + c["design"]) / done if done else None,
        design_failure_rate=c["design"] / done if done else None,
        closed_loop_failure_rate=c["closed_loop"] / ctrl if ctrl else None,
    )


def _by_status_text(counts: dict) -> str:
    return ", ".join("%s %d" % (k, v) for k, v in counts.items())


def headline_metrics(d: dict) -> list:
    """The seven scalar headline metrics: key, label, unit, values (all N, as stored),
    worst = 'max' | 'min', and `ranked`: the values as the statistics rank them
    (common.censored_values: ok as stored, closed-loop failures +-inf, the rest NaN)."""
    out = []
    e = d["max_abs_e"]
    sym = {"x_h": "x_h", "y_h": "y_h", "theta_3": r"\theta_3"}
    for i, name in enumerate(e.columns if len(e.columns) == 3 else common.COORD_NAMES):
        values, unit = common.milli(e, i)
        out.append(dict(key="max_abs_e_%s" % name, dataset="/metrics/max_abs_e[%s]" % name,
                        label=r"max $|e_{%s}|$" % sym.get(name, name), unit=unit, values=values, worst="max"))
    out.append(dict(key="mu_required", dataset="/metrics/mu_required", label=r"$\mu_{required}$",
                    unit=d["mu_required"].unit() or "1", values=d["mu_required"].data[:, 0], worst="max"))
    fn = d["min_normal_force"]
    for i, name in enumerate(fn.columns if len(fn.columns) == 2 else ("rear", "front")):
        out.append(dict(key="min_normal_force_%s" % name, dataset="/metrics/min_normal_force[%s]" % name,
                        label=r"min $F_y$ %s foot" % name, unit=fn.unit(i) or "N", values=fn.data[:, i],
                        worst="min"))
    tau = d["peak_tau"]
    with np.errstate(invalid="ignore"):
        tau_max = np.max(tau.data, axis=1)  # NaN stays NaN (failed samples)
    out.append(dict(key="peak_tau_max", dataset="max_j /metrics/peak_tau[j]", label=r"max$_j$ peak $|\tau_j|$",
                    unit=tau.unit() or "N m", values=tau_max, worst="max",
                    argmax_actuator=_argmax_rows(tau.data, tau.columns)))
    for m in out:
        m["ranked"] = common.censored_values(m["values"], d["st"], low_is_bad=m["worst"] == "min")
    if d.get("requirements") is not None:
        lines, _ = requirement_lines(d, out)
        for m in out:
            if lines.get(m["key"]):
                m["requirements"] = lines[m["key"]]
    return out


def _argmax_rows(data: np.ndarray, columns) -> list:
    names = list(columns) if len(columns) == data.shape[1] else list(common.ACTUATOR_NAMES)
    out = []
    for row in data:
        out.append(names[int(np.nanargmax(row))] if np.isfinite(row).any() else None)
    return out


# --------------------------------------------------------------------------
# Requirement limits (src/requirements/README.md): which panel shows which limit
# --------------------------------------------------------------------------

def _norm_unit(unit: str) -> str:
    u = str(unit).strip().replace("·", " ")
    return "1" if u in ("", "-", "–") else u


def _unit_factor(unit: str, panel_unit: str) -> float | None:
    """The factor that takes a value in `unit` (the requirement's, SI) to `panel_unit` (the
    panel's: mm / mrad for the tracking errors, common.milli); None when they do not match."""
    a, b = _norm_unit(unit), _norm_unit(panel_unit)
    if a == b:
        return 1.0
    if a in ("m", "rad") and b == "m" + a:
        return 1e3
    if b in ("m", "rad") and a == "m" + b:
        return 1e-3
    return None


def _actuator_text(names: list, all_names: list) -> str:
    """The actuators of a peak-torque limit: "every actuator", "all but rear_ankle" or the list."""
    missing = [a for a in all_names if a not in names]
    if not missing:
        return "every actuator"
    if len(names) > 2 and len(missing) <= 2 and all(a in all_names for a in names):
        return "all but " + ", ".join(missing)
    return ", ".join(names)


def requirement_lines(d: dict, metrics: list) -> tuple:
    """The requirement limits of the file (common.read_requirements) mapped to the panels of
    the distributions: ({panel key: [line]}, [one entry per requirement]).  A line holds the
    limit in the panel's units (`value`, `unit`), in SI (`limit`, `si_unit`), the `relation`
    ("<=", or ">=" for the normal force), the requirement names and for the peak torque its
    actuators (one line per distinct limit, on the panel of max_j peak |tau_j|).  max_abs_e_<i>
    goes to the panel of max |e_i| (m -> mm, rad -> mrad), mu_required to the mu panel,
    min_normal_force to both foot panels.  nu_below_one and alpha_margin (the line at 1 of the
    Lyapunov figure) and contact_kept (no limit) map to no distribution panel."""
    req = d.get("requirements")
    if req is None:
        return {}, []
    by_key = {m["key"]: m for m in metrics}
    tau_cols = d["peak_tau"].columns
    all_actuators = list(tau_cols) if len(tau_cols) == d["peak_tau"].data.shape[1] else list(common.ACTUATOR_NAMES)
    lines, entries = {}, []
    for e in req.entries():
        name, limit, si_unit = e["name"], e["limit"], e["unit"]
        relation = ">=" if name == "min_normal_force" else "<="
        actuator = None
        if name.startswith("max_abs_e_") or name == "mu_required":
            keys = [name]
        elif name == "min_normal_force":
            keys = [k for k in by_key if k.startswith("min_normal_force_")]
        elif name.startswith("peak_tau_"):
            keys, actuator = ["peak_tau_max"], name[len("peak_tau_"):]
        else:
            keys = []
        keys = [k for k in keys if k in by_key]
        entry = dict(e, relation=relation, panels=[], value=None, panel_unit=None, note="")
        entries.append(entry)
        if not np.isfinite(limit):
            entry["note"] = "no numeric limit"
            continue
        if not keys:
            entry["note"] = {"nu_below_one": "the line at 1 of the Lyapunov figure",
                             "alpha_margin": "the line at 1 of the Lyapunov figure"}.get(name, "no panel")
            continue
        for key in keys:
            panel_unit = by_key[key]["unit"]
            factor = _unit_factor(si_unit, panel_unit)
            if factor is None:
                entry["note"] = "unit %s does not match the panel's %s" % (si_unit or "-", panel_unit)
                continue
            value = limit * factor
            entry["panels"].append(key)
            entry["value"], entry["panel_unit"] = value, panel_unit
            group = lines.setdefault(key, [])
            same = next((ln for ln in group if ln["value"] == value and ln["relation"] == relation), None)
            if same is None:
                same = dict(value=value, unit=panel_unit, limit=limit, si_unit=si_unit, relation=relation,
                            requirements=[], actuators=[])
                group.append(same)
            same["requirements"].append(name)
            if actuator is not None:
                same["actuators"].append(actuator)
    for key, group in lines.items():
        for ln in group:
            sym = "≥" if ln["relation"] == ">=" else "≤"
            unit = _pretty_unit(ln["unit"])
            ln["label"] = "requirement %s %s%s" % (sym, fmt(ln["value"], 4), "" if unit == "–" else " " + unit)
            if ln["actuators"]:
                ln["detail"] = _actuator_text(ln["actuators"], all_actuators)
            elif key.startswith("min_normal_force_"):
                ln["detail"] = "both feet"
            else:
                ln["detail"] = ""
    return lines, entries


def _place_requirements(lines: list, ref: np.ndarray, log: bool) -> list:
    """Copies of a panel's requirement lines with `on_axis`: True when the limit lies within
    REQ_SPAN x the range of the values `ref` (in the axis' scale) of them, so that the bins still
    show the distribution; else `side` ("low" / "high") says where it lies off the axis."""
    ref = np.asarray(ref, dtype=float)
    ref = ref[np.isfinite(ref) & (ref > 0)] if log else ref[np.isfinite(ref)]
    out = []
    for ln in lines:
        ln = dict(ln)
        v = ln["value"]
        if ref.size == 0:
            ln["on_axis"], ln["side"] = True, None
        elif log and v <= 0:
            ln["on_axis"], ln["side"] = False, "low"
        else:
            t = np.log10(ref) if log else ref
            tv = float(np.log10(v) if log else v)
            a, b = float(t.min()), float(t.max())
            w = b - a
            if w <= 0:
                w = 0.3 if log else max(abs(b) * 0.1, 1e-12)
            ln["on_axis"] = a - REQ_SPAN * w <= tv <= b + REQ_SPAN * w
            ln["side"] = None if ln["on_axis"] else ("low" if tv < a else "high")
        out.append(ln)
    return out


def _axes_x(ax, x: float) -> float:
    """Where data x lies across the axes, 0 (left edge) ... 1 (right edge)."""
    return float(ax.transAxes.inverted().transform(ax.transData.transform((x, 0.0)))[0])


def _label_line(ax, x: float, text: str, color: str, right: bool, gap: float = 0.0) -> None:
    """A label running up beside the vertical line at x, to its right or left, `gap` points
    further out (for a second label beside the same line)."""
    ax.annotate(text, xy=(x, 0.5), xycoords=("data", "axes fraction"),
                xytext=((3 + gap) if right else -(3 + gap), 0), textcoords="offset points", rotation=90,
                ha="left" if right else "right", va="center", fontsize=7, color=color, fontweight="bold",
                zorder=6, annotation_clip=False,
                bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.75))


def _place_clear(ax, ann, rects: list) -> None:
    """Move the label `ann` (va center, y in axes fraction) up or down to where it overlaps least
    with the rectangles `rects` (x0, y0, x1, y1 in axes fraction: the bars) and the other texts
    of the axes (notes, labels), near the middle when several places are free."""
    try:
        renderer = ax.figure.canvas.get_renderer()
    except (AttributeError, RuntimeError):  # a backend without a renderer: leave it
        return
    inv = ax.transAxes.inverted()

    def box(artist):
        bb = artist.get_window_extent(renderer)
        (x0, y0), (x1, y1) = inv.transform([[bb.x0, bb.y0], [bb.x1, bb.y1]])
        return x0, y0, x1, y1

    x0, y0, x1, y1 = box(ann)
    h = y1 - y0
    obstacles = list(rects) + [box(t) for t in ax.texts if t is not ann and t.get_visible() and t.get_text()]

    def cost(y):
        a0, a1, b0, b1 = x0 - 0.01, x1 + 0.01, y - 0.5 * h - 0.01, y + 0.5 * h + 0.01
        return sum(max(0.0, min(a1, o[2]) - max(a0, o[0])) * max(0.0, min(b1, o[3]) - max(b0, o[1]))
                   for o in obstacles)

    candidates = np.arange(0.5 * h + 0.02, 0.97 - 0.5 * h, 0.01)
    if candidates.size:
        best = min(candidates, key=lambda y: (round(cost(y), 6), abs(y - 0.5)))
        ann.xy = (ann.xy[0], float(best))


def _draw_requirements(ax_h, ax_e, lines: list, low_is_bad: bool, mu_limit: float | None = None,
                       failure_span: tuple | None = None, n_failed: int = 0, n: int = 1,
                       bars: tuple | None = None) -> None:
    """The requirement limits of a panel: a dotted line with its label beside it (beyond the
    limit, or on the other side when the axis leaves no room there), or for a limit off the
    axis an arrow label at that edge (inside the band of the `n_failed` of `n` failures,
    `failure_span`, when there is one), clear of the histogram's `bars` (counts, edges).  On the mu panel
    (`mu_limit` given) the line of mu_limit is named too: the labels on the outer sides of the
    two lines, side by side when the lines coincide."""
    xlim = ax_h.get_xlim()
    used = {}  # label side -> points taken beside a line at x (coincident lines)

    def place(x, text, color, prefer_right):
        frac = _axes_x(ax_h, x)
        need = 0.05 * (text.count("\n") + 1)
        right = prefer_right
        if right and 1.0 - frac < need:
            right = False
        elif not right and frac < need:
            right = True
        key = (right, round(frac, 3))
        gap = used.get(key, 0.0)
        _label_line(ax_h, x, text, color, right, gap)
        used[key] = gap + 9.5 * (text.count("\n") + 1)

    on_axis = [ln for ln in lines if ln["on_axis"]]
    if mu_limit is not None and on_axis:
        place(mu_limit, r"$\mu$_limit = %g" % mu_limit, LIMIT_COLOR,
              prefer_right=mu_limit > max(ln["value"] for ln in on_axis))
    # the histogram's bars (and the failures' bar): where a label off the axis should not go
    rects = []
    if bars is not None:
        top = ax_h.get_ylim()[1]
        counts, edges = bars
        rects = [(_axes_x(ax_h, lo), 0.0, _axes_x(ax_h, hi), c / top)
                 for c, lo, hi in zip(counts, edges[:-1], edges[1:]) if c > 0]
        if failure_span is not None:
            a, b = sorted((_axes_x(ax_h, failure_span[0]), _axes_x(ax_h, failure_span[1])))
            rects.append((a, 0.0, b, n_failed / top))
    for ln in sorted(lines, key=lambda ln: not ln["on_axis"]):  # the lines' labels first, then the others
        text = ln["label"] + ("\n(%s)" % ln["detail"] if ln["detail"] else "")
        if ln["on_axis"]:
            for ax in (ax_h, ax_e):
                ax.axvline(ln["value"], color=REQ_COLOR, lw=2.0, ls=REQ_LS, zorder=4)
            right = ln["value"] >= mu_limit if mu_limit is not None else not low_is_bad
            place(ln["value"], text, REQ_COLOR, prefer_right=right)
        else:
            high = ln["side"] == "high"
            label = "%s\n%s" % (text, "off axis →" if high else "← off axis")
            # at the edge, or at the inner edge of the failures' band when it is on that side
            x = (1.0 if high else 0.0, "axes fraction")
            if failure_span is not None and high != low_is_bad:
                x = (failure_span[0] if high else failure_span[1], "data")
            # the free parts: beside the histogram's tail (below its notes); below the ECDF's curve
            # where it ends (above it where it starts), clear of the jump at the failures
            f = n_failed / n if high != low_is_bad else 0.0  # the failures' jump is at this end
            level = 1.0 - f if high else f
            y_e = (0.3 if level > 0.5 else 0.5 * (1.0 + level)) if high else \
                (0.75 if level < 0.6 else 0.5 * level)
            for ax, y in ((ax_h, 0.55), (ax_e, y_e)):
                ann = ax.annotate(label, xy=(x[0], y), xycoords=(x[1], "axes fraction"),
                                  xytext=(-4 if high else 4, 0), textcoords="offset points",
                                  ha="right" if high else "left", va="center", fontsize=7,
                                  color=REQ_COLOR, fontweight="bold", zorder=6, annotation_clip=False,
                                  bbox=dict(boxstyle="round,pad=0.2", fc="white", ec=REQ_COLOR, lw=0.8, alpha=0.9))
                if ax is ax_h:
                    _place_clear(ax_h, ann, rects)
    ax_h.set_xlim(xlim)
    ax_e.set_xlim(xlim)


# --------------------------------------------------------------------------
# Figure 1: distributions
# --------------------------------------------------------------------------

def _log_scale(values: np.ndarray, ref: float | None = None, span: float = 100.0) -> bool:
    """Log axis when the positive finite values (and `ref`) spread over more than `span`."""
    v = values[np.isfinite(values)]
    if v.size == 0 or np.any(v <= 0):
        return False
    lo, hi = float(v.min()), float(v.max())
    if ref is not None:
        lo, hi = min(lo, ref), max(hi, ref)
    return hi / lo > span


def _bins(values: np.ndarray, log: bool, max_bins: int = 40) -> np.ndarray:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return np.linspace(0.0, 1.0, 2)
    if log:
        lv = np.log10(v)
        edges = np.histogram_bin_edges(lv, bins="auto")
        if edges.size - 1 > max_bins:
            edges = np.linspace(lv.min(), lv.max(), max_bins + 1)
        if edges[-1] - edges[0] <= 0:
            edges = np.array([lv.min() - 0.05, lv.max() + 0.05])
        return 10.0 ** edges
    edges = np.histogram_bin_edges(v, bins="auto")
    if edges.size - 1 > max_bins:
        edges = np.linspace(v.min(), v.max(), max_bins + 1)
    if edges[-1] - edges[0] <= 0:
        half = max(abs(float(v[0])) * 0.01, 1e-12)
        edges = np.array([v[0] - half, v[0] + half])
    return edges


def _note(ax, text, color="black", loc="upper right"):
    x, ha = (0.98, "right") if "right" in loc else (0.02, "left")
    y, va = (0.96, "top") if "upper" in loc else (0.04, "bottom")
    ax.text(x, y, text, transform=ax.transAxes, ha=ha, va=va, fontsize=7.5, color=color,
            bbox=dict(boxstyle="round", fc="white", ec="0.8", alpha=0.9))


def _failure_span(edges: np.ndarray, log: bool, low_is_bad: bool) -> tuple:
    """(a, b): the x range of the failure mass, half a bar beyond the bad end of the ok bins
    (right for a larger-is-worse metric, left for a low-is-bad one); a bar of at least 1/10 of
    the bins' span, so that it shows whatever the number of bins."""
    e = np.log10(np.asarray(edges, dtype=float)) if log else np.asarray(edges, dtype=float)
    span = float(e[-1] - e[0])
    w = max(float(np.min(np.diff(e))) if e.size > 1 else 0.0, span / 10.0)
    if not np.isfinite(w) or w <= 0.0:
        w = max(abs(float(e[-1])) * 0.1, 1e-12)
    gap = 0.5 * w
    a, b = (e[0] - gap - w, e[0] - gap) if low_is_bad else (e[-1] + gap, e[-1] + gap + w)
    return (10.0 ** a, 10.0 ** b) if log else (a, b)


def _span_at(span: tuple, log: bool, frac: float) -> float:
    """The point a fraction `frac` into the span (in log space on a log axis)."""
    a, b = span
    if log:
        return float(10.0 ** (np.log10(a) + frac * (np.log10(b) - np.log10(a))))
    return a + frac * (b - a)


def _span_mid(span: tuple, log: bool) -> float:
    return _span_at(span, log, 0.5)


def _draw_failure_bar(ax, span: tuple, count: int, log: bool, low_is_bad: bool) -> None:
    """The closed-loop failures as one hatched bar at `span` in a band of their own, labelled
    "failed (N)" (upright above the bar, clear of the ok bins)."""
    a, b = span
    ax.axvspan(a, b, color=FAILED_COLOR, alpha=0.12, lw=0, zorder=0)
    ax.bar(a, count, width=b - a, align="edge", color=FAILED_COLOR, alpha=0.85, hatch=FAILED_HATCH,
           edgecolor="white", linewidth=0.5, zorder=3)
    ax.annotate("failed (%d)" % count, xy=(_span_mid(span, log), count), xytext=(0, 3), textcoords="offset points",
                ha="center", va="bottom", rotation=90, fontsize=7.5, color=FAILED_COLOR, fontweight="bold",
                zorder=5)


def _draw_failure_step(ax, span: tuple, log: bool, low_is_bad: bool, n_failed: int, n: int,
                       x_ok: float | None) -> None:
    """The ECDF's jump at the failures: from 1 - f/n to 1 beyond the worst ok value (larger is
    worse), or from 0 to f/n before the smallest ok value (low is bad), in the failures' band;
    `x_ok` is the ok value the curve joins (None when no sample ended ok)."""
    a, b = span
    # the jump on the inner part of the band, its label on the outer part
    x = _span_at(span, log, 0.7 if low_is_bad else 0.3)
    x_label = _span_at(span, log, 0.28 if low_is_bad else 0.72)
    ax.axvspan(a, b, color=FAILED_COLOR, alpha=0.12, lw=0, zorder=0)
    lo, hi = (0.0, n_failed / n) if low_is_bad else (1.0 - n_failed / n, 1.0)
    if x_ok is not None:
        level = hi if low_is_bad else lo
        ax.plot([min(x, x_ok), max(x, x_ok)], [level, level], color="k", lw=1.0, ls=":")
    ax.plot([x, x], [lo, hi], color=FAILED_COLOR, lw=3.0, solid_capstyle="butt", zorder=4)
    ax.plot([x], [hi], "o", color=FAILED_COLOR, ms=3.5, zorder=4)
    # the label runs up the band, clear of the curve
    ax.text(x_label, 0.55 if low_is_bad else 0.45, "failed (%d): %.3g → %.3g" % (n_failed, lo, hi), rotation=90,
            ha="center", va="center", fontsize=7.5, color=FAILED_COLOR, fontweight="bold", zorder=5)


def _hist_ecdf(ax_h, ax_e, m: dict, d: dict) -> dict:
    """Histogram of the ok values and ECDF of one metric, the closed-loop failures a mass at the
    bad end of both (module docstring); returns its summary."""
    st = d["st"]
    ranked = m["ranked"]
    low_is_bad = m["worst"] == "min"
    has = ~np.isnan(ranked)  # the samples with a controller (and, when ok, a value)
    v = ranked[has]
    ok_sel = st.ok & has
    ok_vals = ranked[ok_sel]
    finite = ok_vals[np.isfinite(ok_vals)]
    n_inf = int(ok_vals.size - finite.size)  # ok samples with a non-finite value (not a failure)
    n_failed = int(np.count_nonzero(st.closed_loop))
    failed_by = st.counts_of_class("closed_loop")
    is_mu = m["key"] == "mu_required"
    mu_limit = d["mu_limit"]
    unit = m["unit"]
    unit_txt = "" if _pretty_unit(unit) == "–" else " " + _pretty_unit(unit)
    xlabel = "%s [%s]" % (m["label"], _pretty_unit(unit))
    w = common.worst_of(ranked, st, low_is_bad)
    k_ok = w["worst_completed_sample"]

    for ax in (ax_h, ax_e):
        ax.grid(True, alpha=0.3)
        ax.set_xlabel(xlabel, fontsize=9)
        ax.tick_params(labelsize=8)
    ax_h.set_ylabel("samples", fontsize=9)
    ax_e.set_ylabel("ECDF", fontsize=9)
    ax_h.set_title(m["label"], fontsize=10)
    ax_e.set_title(m["label"] + " — ECDF", fontsize=10)

    if v.size == 0:
        for ax in (ax_h, ax_e):
            _note(ax, "no sample with a controller", color="darkred", loc="upper left")
        return dict(key=m["key"], dataset=m["dataset"], unit=unit, n=0, n_ok=0, censored=0)

    log = _log_scale(finite, mu_limit if is_mu else None)
    # the study's requirement limits: on the axis (and in the bins, as mu_limit) when near the values
    reqs = _place_requirements(m.get("requirements") or [],
                               np.concatenate([finite, [mu_limit]]) if is_mu else finite, log)
    extra = ([mu_limit] if is_mu else []) + [ln["value"] for ln in reqs if ln["on_axis"]]
    edges = _bins(np.concatenate([finite, extra]) if extra and finite.size else finite, log)
    counts_h, _, _ = ax_h.hist(finite, bins=edges, color=OK_COLOR, edgecolor="white", linewidth=0.5)
    tallest = max(1.0, float(np.max(counts_h)) if np.size(counts_h) else 1.0, float(n_failed))
    span = _failure_span(edges, log, low_is_bad)
    if n_failed:
        _draw_failure_bar(ax_h, span, n_failed, log, low_is_bad)
    if log:
        ax_h.set_xscale("log")
        ax_e.set_xscale("log")

    xs, F = common.ecdf(v)  # +-inf counted in n: the curve over the ok values ends at 1 - f/n
    fin = np.isfinite(xs)
    if fin.any():
        ax_e.step(xs[fin], F[fin], where="post", color="k", lw=1.4)
        ax_e.plot(xs[fin], F[fin], ".", color="k", ms=2.5)
    if n_failed:
        x_join = None if not fin.any() else float(xs[fin][0] if low_is_bad else xs[fin][-1])
        _draw_failure_step(ax_e, span, log, low_is_bad, n_failed, v.size, x_join)
    ax_e.set_ylim(0.0, 1.04)
    ax_e.axhline(1.0, color="0.6", lw=0.8, zorder=0)

    notes = []
    if n_failed:
        first = w["worst_sample"]
        notes.append("worst: failed (%d; first #%d, %s)" % (n_failed, first, w["worst_status"]))
        notes.append("  %s" % _by_status_text(failed_by))
    if k_ok is not None:
        wv = float(ranked[k_ok])
        ties = int(np.count_nonzero(ok_vals == wv))
        notes.append("%s = %s%s (#%d%s%s)" % (
            "worst ok" if n_failed else "worst", fmt(wv, 4), "" if not np.isfinite(wv) else unit_txt, k_ok,
            ", %s" % m["argmax_actuator"][k_ok] if m.get("argmax_actuator") and m["argmax_actuator"][k_ok] else "",
            ", first of %d" % ties if ties > 1 else ""))
        if np.isfinite(wv):
            for ax in (ax_h, ax_e):
                ax.axvline(wv, color=WORST_COLOR, lw=1.4, ls="--")
    exceed = None
    if is_mu:
        for ax in (ax_h, ax_e):
            ax.axvline(mu_limit, color=LIMIT_COLOR, lw=1.6, ls="-.")
        k_over, n_all = common.exceedance(ranked, mu_limit)
        ok_over = int(np.count_nonzero(ok_vals > mu_limit))
        within = int(np.count_nonzero(ok_vals <= mu_limit))
        exceed = dict(limit=mu_limit, n=n_all, exceed=k_over, exceed_ok=ok_over, exceed_failed=k_over - ok_over,
                      ok_at_or_below=within, p_at_or_below=within / n_all, p_exceed=k_over / n_all)
        notes.append(r"$\mu$_limit = %g: %d of %d exceed" % (mu_limit, k_over, n_all))
        if n_failed:
            notes.append("  (%d ok above, %d failed)" % (ok_over, k_over - ok_over))
    if n_inf:
        notes.append("%d ok = inf, not in the histogram" % n_inf)
    if low_is_bad and finite.size and finite.min() <= 0:
        ax_h.axvline(0.0, color="0.3", lw=1.0)
        notes.append("%d ok with F_y ≤ 0" % int(np.count_nonzero(finite <= 0)))
    color = "darkred" if (n_failed or n_inf or (is_mu and exceed["exceed"])) else "black"
    # the note sits on the side away from the failure bar; the axis leaves it room
    _note(ax_h, "\n".join(notes), color=color, loc=("upper right" if low_is_bad else "upper left"))
    ax_h.set_ylim(0.0, max(HEADROOM, 1.12 + 0.09 * len(notes)) * tallest)
    if reqs:
        _draw_requirements(ax_h, ax_e, reqs, low_is_bad, mu_limit if is_mu else None,
                           span if n_failed else None, n_failed, v.size, (counts_h, edges))
    ecdf_note = "n = %d with a controller" % v.size
    if n_failed:
        ecdf_note += "\n(%d ok + %d failed)" % (ok_vals.size, n_failed)
        if low_is_bad:
            ecdf_note += "\nECDF starts at %.4g (failed)" % (n_failed / v.size)
        else:
            ecdf_note += "\nECDF = %.4g at the worst ok\nvalue, 1 only past the failed" % (1.0 - n_failed / v.size)
    if is_mu:
        ecdf_note += "\nP(μ ≤ %g) = %.4g" % (mu_limit, exceed["p_at_or_below"])
    # the empty corner: the curve rises from the lower left, the failures' band is at the bad end
    _note(ax_e, ecdf_note, loc=("upper left" if n_failed and not low_is_bad else "lower right"))
    ax_e.set_xlim(ax_h.get_xlim())

    q = {name: common.censored_quantile(v, p) for name, p in (("p05", 0.05), ("median", 0.5), ("p95", 0.95))}
    out = dict(
        key=m["key"], dataset=m["dataset"], unit=unit, low_is_bad=low_is_bad, n=int(v.size), n_ok=int(ok_vals.size),
        n_infinite=n_inf, censored=n_failed, failed_by_status=failed_by,
        worst=w["worst"], worst_kind=m["worst"], worst_sample=w["worst_sample"],
        worst_sample_status=w["worst_status"], worst_status=w["worst_status"],
        worst_completed=w["worst_completed"], worst_completed_sample=k_ok,
        worst_actuator=(m["argmax_actuator"][k_ok] if (k_ok is not None and m.get("argmax_actuator")) else None),
        n_at_worst=(n_failed if n_failed else
                    None if k_ok is None else int(np.count_nonzero(ok_vals == ranked[k_ok]))),
        median=q["median"].as_dict(), p05=q["p05"].as_dict(), p95=q["p95"].as_dict(),
        mean_ok=float(finite.mean()) if finite.size else None,
    )
    if exceed is not None:
        out["mu_limit"] = exceed
    if reqs:
        out["requirements"] = [{k: ln[k] for k in ("requirements", "relation", "value", "unit", "limit", "si_unit",
                                                   "actuators", "on_axis", "side")} for ln in reqs]
    return out


def fig_distributions(d: dict, metrics: list, out: str, dpi: int) -> tuple:
    fig, axes = plt.subplots(4, 4, figsize=(16.0, 14.0), layout="constrained")
    summaries = []
    for i, m in enumerate(metrics):
        r, c = divmod(i, 2)
        summaries.append(_hist_ecdf(axes[r, 2 * c], axes[r, 2 * c + 1], m, d))

    # last slot: the sample accounting and the legend, in one panel
    gs = axes[0, 0].get_gridspec()
    for ax in axes[3, 2:]:
        ax.remove()
    ax = fig.add_subplot(gs[3, 2:])
    ax.axis("off")
    acc = sample_accounting(d)
    n = d["n"]

    def row(name, count, indent=2, note=""):
        return "%s%-*s %6d  %5.1f %%%s" % (" " * indent, 26 - indent, name, count, 100.0 * count / n, note)

    lines = ["N = %d samples; statistics over the %d with a controller" % (n, acc["with_controller"]), "",
             row("ok", acc["ok"]),
             row("closed-loop failures", acc["closed_loop"], note="  censored: beyond every ok value")]
    lines += [row(k, c, indent=4) for k, c in acc["closed_loop_by_status"].items()]
    lines.append(row("no controller (design)", acc["design"], note="  in no statistic"))
    lines += [row(k, c, indent=4) for k, c in acc["design_by_status"].items()]
    if acc["pending"]:
        lines.append(row("pending", acc["pending"], note="  in no statistic"))
    lines += ["", "design %s, seed %s, mode %s" % (d["design"], d["seed"], d["mode"]),
              "μ_limit = %g (/campaign attribute)" % d["mu_limit"]]
    if not d["st"].classes_stored:
        lines.append("status classes derived from the names (no `classes`)")
    if d.get("complete") in (0, False):
        lines.append("campaign file is NOT complete")
    req = d.get("requirements")
    if req is not None:
        verdict = common.read_attr(req, "verdict")
        lines.append("requirements: %d in /requirements%s" % (len(req), ", verdict %s" % verdict if verdict else ""))
    ax.text(0.0, 1.0, "\n".join(lines), transform=ax.transAxes, ha="left", va="top", fontsize=9.5,
            family="monospace")
    handles = [Patch(color=OK_COLOR, label="ok"),
               Patch(facecolor=FAILED_COLOR, edgecolor="white", hatch=FAILED_HATCH, alpha=0.85,
                     label="failed (%d), closed loop" % acc["closed_loop"]),
               Line2D([], [], color=WORST_COLOR, ls="--", label="worst ok sample"),
               Line2D([], [], color=LIMIT_COLOR, ls="-.", label=r"$\mu$_limit"),
               Line2D([], [], color="k", marker=".", label="ECDF (failures counted in n)")]
    if any(m.get("requirements") for m in metrics):
        handles.insert(4, Line2D([], [], color=REQ_COLOR, ls=REQ_LS, lw=2.0, label="requirement (limit)"))
    ax.legend(handles=handles, loc="lower right", fontsize=10, frameon=False)
    fig.suptitle("%s — campaign: distributions of the headline metrics (%d of %d samples with a controller: "
                 "%d ok, %d failed; %d without)"
                 % (d["study_name"], acc["with_controller"], n, acc["ok"], acc["closed_loop"], acc["design"]),
                 fontsize=13)
    return common.save_figure(fig, out, dpi), summaries


# --------------------------------------------------------------------------
# Figure 2: sensitivities
# --------------------------------------------------------------------------

def _norm_key(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", str(name).lower()).strip("_")


def _flatten_sensitivity(node, prefix="", out=None) -> dict:
    """{normalized metric path: entry dict with 'spearman' and/or 'prcc'} from the report."""
    if out is None:
        out = {}
    if isinstance(node, dict):
        if any(k in node for k in ("spearman", "prcc")):
            out[_norm_key(prefix)] = node
        for key, value in node.items():
            if key in ("spearman", "prcc"):
                continue
            _flatten_sensitivity(value, (prefix + "_" + str(key)) if prefix else str(key), out)
    elif isinstance(node, list):
        for item in node:
            if isinstance(item, dict):
                name = item.get("metric", item.get("name"))
                if name is not None:
                    _flatten_sensitivity({k: v for k, v in item.items() if k not in ("metric", "name")},
                                         (prefix + "_" + str(name)) if prefix else str(name), out)
    return out


def _to_float(x):
    try:
        return float(x)  # "nan", "inf" strings included
    except (TypeError, ValueError):
        return float("nan")


def _param_values(raw, params) -> dict | None:
    """Report values as {param: float}; accepts a dict, a list aligned with the parameters,
    or a list of {param/name: , value/rho: } entries."""
    if raw is None:
        return None
    if isinstance(raw, dict):
        return {str(k): _to_float(v) for k, v in raw.items()}
    if isinstance(raw, list):
        if all(isinstance(x, dict) for x in raw):
            out = {}
            for x in raw:
                name = x.get("param", x.get("parameter", x.get("name")))
                val = x.get("value", x.get("rho", x.get("spearman", x.get("prcc"))))
                if name is not None:
                    out[str(name)] = _to_float(val)
            return out or None
        if len(raw) == len(params):
            return {p: _to_float(v) for p, v in zip(params, raw)}
    return None


def _report_candidates(key: str) -> list:
    """Normalized keys under which a report may list a headline metric."""
    c = [key]
    if key == "peak_tau_max":
        c += ["max_peak_tau", "peak_tau", "peak_tau_max_j", "max_peak_abs_tau"]
    if key == "mu_required":
        c += ["mu", "mu_required_max", "max_mu_required"]
    return [_norm_key(x) for x in c]


def sensitivities(d: dict, metrics: list, report: dict | None) -> list:
    """Spearman and PRCC of every headline metric with every varying parameter, over the samples
    with a controller: the ok values, and the closed-loop failures tied at the bad end (their
    `ranked` +-inf), so that a parameter that drives samples into failure ranks as influential
    (the report's rule).  The report's values are used when it has them."""
    used = d["st"].with_controller
    X = d["perturbation"]
    params = list(d["params"])
    Xu = X[used]
    varying = [j for j in range(X.shape[1]) if Xu.shape[0] > 1 and np.ptp(Xu[:, j]) > 0]
    # constant over the used samples (e.g. a zero bound); meaningless without 2 samples
    skipped = [params[j] for j in range(X.shape[1]) if j not in varying] if Xu.shape[0] > 1 else []
    flat = _flatten_sensitivity(report.get("sensitivity")) if isinstance(report, dict) else {}

    out = []
    for m in metrics:
        y = m["ranked"][used]
        keep = ~np.isnan(y)
        n = int(np.count_nonzero(keep))
        rho_local = {params[j]: common.spearman(Xu[keep, j], y[keep]) for j in varying}
        prcc_vals = common.prcc(Xu[keep][:, varying], y[keep]) if varying else np.zeros(0)
        prcc_local = {params[j]: float(v) for j, v in zip(varying, prcc_vals)}
        entry = None
        for cand in _report_candidates(m["key"]):
            if cand in flat:
                entry = flat[cand]
                break
        rho_rep = _param_values(entry.get("spearman"), params) if entry else None
        prcc_rep = _param_values(entry.get("prcc"), params) if entry else None
        # an entry without a single finite value is treated as absent
        rho_rep = rho_rep if rho_rep and any(np.isfinite(v) for v in rho_rep.values()) else None
        prcc_rep = prcc_rep if prcc_rep and any(np.isfinite(v) for v in prcc_rep.values()) else None
        rho = {p: v for p, v in (rho_rep or rho_local).items() if p not in skipped}
        prc = {p: v for p, v in (prcc_rep or prcc_local).items() if p not in skipped}
        diff = None
        if rho_rep:
            common_keys = [p for p in rho_rep if p in rho_local and np.isfinite(rho_rep[p])
                           and np.isfinite(rho_local[p])]
            if common_keys:
                diff = max(abs(rho_rep[p] - rho_local[p]) for p in common_keys)
        # ranked as the report ranks (src/report/robustness_report.cpp): by |PRCC|, by |rho| where
        # the PRCC is not finite, so that the figure and the report's table agree
        def strength(p):
            v = prc.get(p, float("nan"))
            return abs(v) if np.isfinite(v) else abs(rho[p])
        ranked = sorted((p for p in rho if np.isfinite(rho[p])), key=lambda p: -strength(p))
        out.append(dict(
            key=m["key"], label=m["label"], n=n, censored=int(np.count_nonzero(np.isinf(y[keep]))),
            spearman_source="report" if rho_rep else "computed",
            prcc_source="report" if prcc_rep else "computed",
            skipped_constant=skipped, spearman=rho, prcc=prc,
            max_abs_diff_report_vs_computed=diff,
            top=[dict(param=p, spearman=rho[p], prcc=prc.get(p)) for p in ranked[:TOP_PARAMS]],
        ))
    return out


def fig_sensitivity(d: dict, sens: list, out: str, dpi: int) -> str:
    fig, axes = plt.subplots(2, 4, figsize=(17.0, 9.5), layout="constrained")
    axes = axes.reshape(-1)
    for ax, s in zip(axes, sens):
        top = s["top"]
        ax.set_xlim(-1.05, 1.05)
        ax.axvline(0.0, color="0.3", lw=0.8)
        ax.grid(True, axis="x", alpha=0.3)
        ax.tick_params(labelsize=8)
        src = "ρ %s, PRCC %s" % (s["spearman_source"], s["prcc_source"])
        ax.set_title("%s\n(n = %d%s; %s)" % (s["label"], s["n"], ", %d failed tied" % s["censored"]
                                             if s.get("censored") else "", src), fontsize=9.5)
        if not top:
            _note(ax, "too few samples or no varying parameter", color="darkred", loc="upper left")
            ax.set_yticks([])
            continue
        if s["n"] > 3:  # approximate 95 % band of |rho| under independence
            band = 1.96 / np.sqrt(s["n"] - 1)
            ax.axvspan(-band, band, color="0.85", zorder=0, lw=0)
        y = np.arange(len(top))[::-1]
        rho = np.array([t["spearman"] for t in top])
        ax.barh(y, rho, color=np.where(rho >= 0, "tab:red", "tab:blue"), height=0.65, alpha=0.85)
        pr = np.array([np.nan if t["prcc"] is None else t["prcc"] for t in top], dtype=float)
        if np.isfinite(pr).any():
            ax.plot(pr, y, "D", color="k", ms=4.5, mfc="white", mew=1.2)
        ax.set_yticks(y)
        ax.set_yticklabels([t["param"] for t in top], fontsize=9.5, family="monospace")  # I vs l
        ax.set_ylim(-0.7, TOP_PARAMS - 0.3)
        # the values as a column on the right (never collide with bars or markers)
        right = ax.twinx()
        right.set_ylim(ax.get_ylim())
        right.set_yticks(y)
        right.set_yticklabels(["%+.2f  %s" % (r, "  –  " if not np.isfinite(p) else "%+.2f" % p)
                               for r, p in zip(rho, pr)], fontsize=7.5, family="monospace")
        right.tick_params(length=0)
        ax.annotate("  ρ     PRCC", xy=(1.0, 1.0), xycoords="axes fraction", xytext=(2, 2),
                    textcoords="offset points", ha="left", va="bottom", fontsize=7.5, family="monospace")
    # legend / explanation panel
    for ax in axes[len(sens):]:
        ax.axis("off")
    ax = axes[-1]
    skipped = sens[0]["skipped_constant"] if sens else []
    handles = [Patch(color="tab:red", alpha=0.85, label="Spearman ρ > 0"),
               Patch(color="tab:blue", alpha=0.85, label="Spearman ρ < 0"),
               Line2D([], [], color="k", marker="D", mfc="white", ls="none", label="PRCC"),
               Patch(color="0.85", label="|ρ| < 1.96/√(n−1) (noise level)")]
    ax.legend(handles=handles, loc="upper left", fontsize=10, frameon=False)
    text = ["Top %d parameters by |PRCC| (the" % TOP_PARAMS,
            "report's ranking): the",
            "relative errors E, φ → (1 + E) φ, of",
            "  m mass     I inertia",
            "  l length   d CoM offset",
            "of link 1 rear shank, 2 rear thigh,",
            "3 torso, 4 front thigh, 5 front shank.",
            "Samples with a controller: ok, and",
            "the closed-loop failures tied at the",
            "bad end (censored: beyond every ok)."]
    if skipped:
        text += textwrap.wrap("Constant, skipped: %s" % ", ".join(skipped), width=38)
    ax.text(0.0, 0.5, "\n".join(text), transform=ax.transAxes, ha="left", va="top", fontsize=9,
            family="monospace")
    fig.suptitle("%s — campaign: rank sensitivity of the headline metrics to the %d parameters"
                 % (d["study_name"], len(d["params"])), fontsize=13)
    return common.save_figure(fig, out, dpi)


# --------------------------------------------------------------------------
# Figure 3: Lyapunov design
# --------------------------------------------------------------------------

def _ratio_panel(ax, values: np.ndarray, st: common.Statuses, label: str, bad_if: str,
                 zero_meaning: str | None = None) -> dict:
    """Histogram of a ratio's ok values with a line at 1 and the closed-loop failures as a mass
    at the bad end.  bad_if = 'ge1' (nu: larger is worse) or 'lt1' (alpha margin: low is bad);
    the failures count as violations."""
    low_is_bad = bad_if == "lt1"
    ranked = common.censored_values(values, st, low_is_bad)
    has = ~np.isnan(ranked)
    v = ranked[has]
    ok_vals = ranked[st.ok & has]
    n_failed = int(np.count_nonzero(st.closed_loop))
    ax.grid(True, alpha=0.3)
    ax.tick_params(labelsize=8)
    ax.set_xlabel(label, fontsize=9)
    ax.set_ylabel("samples", fontsize=9)
    if v.size == 0:
        _note(ax, "no sample with a controller", color="darkred", loc="upper left")
        return dict(n=0, n_ok=0, censored=0)
    fin = ok_vals[np.isfinite(ok_vals)]
    pos = fin[fin > 0]
    n_inf = int(ok_vals.size - fin.size)
    n_zero = int(np.count_nonzero(fin == 0))
    log = pos.size > 0 and np.all(fin >= 0) and max(pos.max(), 1.0) / min(pos.min(), 1.0) > 10.0
    shown = pos if log else fin
    edges = _bins(np.concatenate([shown, [1.0]]) if shown.size else np.array([1.0]), log)
    counts_h, _, _ = ax.hist(shown, bins=edges, color=OK_COLOR, edgecolor="white", linewidth=0.5)
    tallest = max(1.0, float(np.max(counts_h)) if np.size(counts_h) else 1.0, float(n_failed))
    if n_failed:
        _draw_failure_bar(ax, _failure_span(edges, log, low_is_bad), n_failed, log, low_is_bad)
    if log:
        ax.set_xscale("log")
    ax.axvline(1.0, color=WORST_COLOR, lw=1.6, ls="-.")
    lo, hi = ax.get_xlim()
    bad_side = (min(lo, 1.0), 1.0) if low_is_bad else (1.0, max(hi, 1.0))
    ax.axvspan(*bad_side, color=WORST_COLOR, alpha=0.07, lw=0, zorder=0)  # the violating side
    ax.set_xlim(lo, hi)
    n_bad = int(np.count_nonzero(v < 1.0) if low_is_bad else np.count_nonzero(v >= 1.0))  # failures included
    w = common.worst_of(ranked, st, low_is_bad)
    notes = []
    if n_failed:
        notes.append("worst: failed (%d; first #%d, %s)" % (n_failed, w["worst_sample"], w["worst_status"]))
    k_ok = w["worst_completed_sample"]
    if k_ok is not None:
        wv = w["worst_completed"]
        ties = int(np.count_nonzero(ok_vals == wv))
        notes.append("%s = %s (#%d%s)" % ("worst ok" if n_failed else "worst", fmt(wv, 4), k_ok,
                                          ", first of %d" % ties if ties > 1 else ""))
    notes.append("%s 1: %d of %d%s" % ("<" if low_is_bad else "≥", n_bad, v.size,
                                       " (%d failed)" % n_failed if n_failed else ""))
    if n_inf:
        notes.append("%d ok = inf, not in the histogram" % n_inf)
    if n_zero and log:
        notes.append("%d = 0%s, not in the histogram" % (n_zero, (" (%s)" % zero_meaning) if zero_meaning else ""))
    _note(ax, "\n".join(notes), color=("darkred" if n_bad else "black"),
          loc=("upper right" if low_is_bad else "upper left"))
    ax.set_ylim(0.0, max(HEADROOM, 1.12 + 0.09 * len(notes)) * tallest)
    return dict(n=int(v.size), n_ok=int(ok_vals.size), censored=n_failed, worst=w["worst"],
                worst_sample=w["worst_sample"], worst_status=w["worst_status"],
                worst_completed=w["worst_completed"], worst_completed_sample=k_ok, n_violating=n_bad,
                n_infinite=n_inf, n_zero=n_zero, median=common.censored_quantile(v, 0.5).as_dict())


def fig_lyapunov(d: dict, out: str, dpi: int) -> tuple:
    fig, axes = plt.subplots(2, 3, figsize=(15.0, 8.5), layout="constrained")
    sym = {"x_h": "x_h", "y_h": "y_h", "theta_3": r"\theta_3"}
    st = d["st"]
    nu, am = d["nu_realized"], d["alpha_margin"]
    names = nu.columns if len(nu.columns) == 3 else common.COORD_NAMES
    summary = {"nu_realized": {}, "alpha_margin": {}}
    for i, name in enumerate(names):
        s = sym.get(name, name)
        ax = axes[0, i]
        summary["nu_realized"][name] = _ratio_panel(
            ax, nu.data[:, i], st, r"realized $\nu_{%s}$ of (20) [–]" % s, "ge1")
        ax.set_title(r"$\nu_{%s}$ (must be < 1)" % s, fontsize=10)
        ax = axes[1, i]
        summary["alpha_margin"][name] = _ratio_panel(
            ax, am.data[:, i], st, r"$\alpha_{%s} / \alpha_{required}$ [–]" % s, "lt1",
            zero_meaning="ν ≥ 1")
        ax.set_title(r"$\alpha$ margin of %s ($\geq$ 1: the design holds)" % ("$%s$" % s), fontsize=10)
    c = st.class_counts()
    handles = [Patch(color=OK_COLOR, label="ok"),
               Patch(facecolor=FAILED_COLOR, edgecolor="white", hatch=FAILED_HATCH, alpha=0.85,
                     label="failed (%d), counted as violating" % c["closed_loop"]),
               Line2D([], [], color=WORST_COLOR, ls="-.", label="1")]
    axes[0, 0].legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.9)
    fig.suptitle("%s — campaign: Lyapunov design, sliding condition (20) and α of (21) "
                 "(%d samples with a controller: %d ok, %d failed; %d without)"
                 % (d["study_name"], c["with_controller"], c["ok"], c["closed_loop"], c["design"]), fontsize=12)
    return common.save_figure(fig, out, dpi), summary


# --------------------------------------------------------------------------
# Figure 4: worst sample
# --------------------------------------------------------------------------

def load_worst(path: str) -> dict:
    """The simulate file read as plot_simulation.py does, plus its relative errors."""
    import plot_simulation

    w = plot_simulation.load(path)
    with common.open_h5(path) as f:
        rel = []
        for group in ("m", "I", "l", "d"):
            p = "/params/relative_error/" + group
            if not common.has_dataset(f, p):
                rel = None
                break
            rel.append(common.read_dataset(f, p).data.reshape(-1))
        w["relative_error"] = None if rel is None else np.concatenate(rel)
        init = []
        for name in ("p_error", "p_dot_error"):
            p = "/initial/" + name
            init.append(common.read_dataset(f, p).data.reshape(-1) if common.has_dataset(f, p) else np.zeros(3))
        w["initial_error"] = np.concatenate(init)
        w["mode"] = common.read_attr(f, "mode")
        # A replay (`bipedmc simulate --from F --sample i | --worst NAME`) says what it replays.
        w["replay_point"] = common.read_attr(f, "replay_point", "")
        w["replay_of"] = common.read_attr(f, "replay_of", "")
    return w


def match_sample(d: dict, w: dict) -> dict:
    """Campaign sample whose perturbation (and initial error) the simulate run used."""
    E = w.get("relative_error")
    if E is None or E.size != d["perturbation"].shape[1]:
        return dict(sample=None, note="simulate file has no /params/relative_error: not matched to a sample")
    dist = np.max(np.abs(d["perturbation"] - E[None, :]), axis=1)
    if d["initial_error"] is not None and d["initial_error"].shape[1] == w["initial_error"].size:
        dist = np.maximum(dist, np.max(np.abs(d["initial_error"] - w["initial_error"][None, :]), axis=1))
    k = int(np.argmin(dist))
    replay = str(w.get("replay_point") or "")
    if replay.startswith("worst "):
        objective = replay[len("worst "):]
        return dict(sample=None, worst=objective, distance=float(dist[k]),
                    note="the stored worst point of objective %s (bipedmc simulate --from %s --worst %s)"
                         % (objective, os.path.basename(str(w.get("replay_of") or "FILE")), objective))
    same_mode = d["mode"] is None or w["mode"] is None or d["mode"] == w["mode"]
    if dist[k] <= 1e-6 and same_mode:
        return dict(sample=k, distance=float(dist[k]),
                    note="= campaign sample #%d (status %s)" % (k, status_name(d, int(d["status"][k]))))
    return dict(sample=None, nearest=k, distance=float(dist[k]),
                note="not a campaign sample (nearest #%d, max |ΔE| = %.3g%s)"
                     % (k, dist[k], "" if same_mode else ", other mode"))


def fig_worst(d: dict, w: dict, dist_summaries: list, match: dict, out: str, dpi: int) -> str:
    t_ms = w["t"] * 1e3
    e = w["e"]
    labels = (r"$e_{x_h}$", r"$e_{y_h}$", r"$e_{\theta_3}$")
    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(7.5, 9.5), layout="constrained",
                             gridspec_kw=dict(height_ratios=(1, 1, 1, 1.2)))
    by_key = {s["key"]: s for s in dist_summaries}
    for i, ax in enumerate(axes[:3]):
        values, unit = common.milli(e, i)
        ax.plot(t_ms, values, color="k", lw=1.5)
        ax.axhline(0.0, color="0.6", lw=0.8, zorder=0)
        ax.set_ylabel("%s [%s]" % (labels[i], unit))
        ax.grid(True, alpha=0.3)
        k = common.argmax_abs(values)
        notes = []
        if k is not None:
            ax.plot(t_ms[k], values[k], "o", color="tab:orange", ms=5)
            notes.append("max |e| = %s %s at t = %.1f ms" % (fmt(abs(values[k]), 3), unit, t_ms[k]))
        s = by_key.get("max_abs_e_%s" % common.COORD_NAMES[i])
        wc = s.get("worst_completed") if s else None
        if wc is not None and np.isfinite(wc):
            for sign in (1, -1):
                ax.axhline(sign * wc, color=WORST_COLOR, lw=1.0, ls="--")
            notes.append("campaign worst %s±%s %s (sample #%d, dashed)"
                         % ("ok " if s.get("censored") else "", fmt(wc, 3), unit, s["worst_completed_sample"]))
        if s and s.get("censored"):
            notes.append("%d failed" % s["censored"])
        ax.set_title(";  ".join(notes), fontsize=8.5, loc="left")

    ax = axes[3]
    mu = np.asarray(w["mu_required"], dtype=float)
    # a run that failed at once has a row or two: markers, or nothing would show
    ax.plot(t_ms, common.mask_nonfinite(mu), color="k", lw=1.8, marker="o" if t_ms.size < 3 else None,
            label=r"$\mu_{required}$")
    ax.axhline(d["mu_limit"], color=LIMIT_COLOR, lw=1.4, ls="-.", label=r"$\mu$_limit = %g" % d["mu_limit"])
    s = by_key.get("mu_required")
    bad = ~np.isfinite(mu)
    notes = []
    wc = s.get("worst_completed") if s else None
    if wc is not None and np.isfinite(wc):
        ax.axhline(wc, color=WORST_COLOR, lw=1.0, ls="--",
                   label="campaign worst %s(#%d)" % ("ok " if s.get("censored") else "", s["worst_completed_sample"]))
    if s and s.get("censored"):
        notes.append("campaign: %d failed (first #%d, %s)" % (s["censored"], s["worst_sample"], s["worst_status"]))
    if bad.any():
        dt = np.median(np.diff(t_ms)) if t_ms.size > 1 else 0.0
        for j, (a, b) in enumerate(common.true_runs(bad)):
            for axx in axes:
                axx.axvspan(t_ms[a] - dt / 2, t_ms[b] + dt / 2, color="0.5", alpha=0.2, lw=0,
                            label=("contact lost (inf)" if (j == 0 and axx is ax) else None))
        notes.append("contact lost at %d output time(s)" % int(bad.sum()))
    mu_max = common.finite_max(mu)
    ref = wc if (wc is not None and np.isfinite(wc)) else 0.0
    top = max(1.25 * d["mu_limit"], 1.15 * (mu_max or 0.0), 1.15 * ref)
    if top > 2.0:
        top = 2.0
        notes.append("axis clipped at 2")
    if mu_max is not None:
        notes.insert(0, "max finite μ_required = %s" % fmt(mu_max, 3))
    ax.set_ylim(0.0, top)
    ax.set_ylabel("friction ratio [–]")
    ax.set_xlabel("t [ms]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best", framealpha=0.9)
    ax.set_title("; ".join(notes), fontsize=8.5, loc="left",
                 color=("darkred" if bad.any() or (mu_max or 0.0) > d["mu_limit"] else "black"))
    status = w.get("status")
    st = "" if status in (None, 0, "0", "ok") else " [status: %s]" % status
    fig.suptitle("%s — worst sample: tracking errors and required friction%s\n%s %s"
                 % (d["study_name"], st, os.path.basename(w["path"]), match["note"]), fontsize=11)
    return common.save_figure(fig, out, dpi)


# --------------------------------------------------------------------------
# Summary
# --------------------------------------------------------------------------

def _q_text(q: dict | None) -> str:
    """A quantile of the summary: its number, or "> v" / "< v" when it falls among the failures."""
    if not q:
        return "-"
    return q.get("text", "-")


def mu_limit_line(m: dict) -> str:
    """The printed P(mu_required <= mu_limit): the ok samples at or below the limit over every
    sample with a controller (each closed-loop failure an exceedance)."""
    e = m["mu_limit"]
    return ("P(mu_required <= %g) = %.4g  (%d ok at or below, of %d with a controller; %d exceed: "
            "%d ok above, %d closed-loop failures)"
            % (e["limit"], e["p_at_or_below"], e["ok_at_or_below"], e["n"], e["exceed"], e["exceed_ok"],
               e["exceed_failed"]))


def requirements_summary(d: dict, metrics: list, dist_summaries: list) -> dict | None:
    """The study's requirement limits as read from /requirements (None when the file has none):
    one entry per requirement (name, condition, SI limit and unit, the panels it is drawn on with
    the limit in their units and those where it lies off the axis, the stored count of samples
    meeting it) and the group's verdict."""
    req = d.get("requirements")
    if req is None:
        return None
    _, entries = requirement_lines(d, metrics)
    drawn = {s["key"]: s.get("requirements") or [] for s in dist_summaries}
    for e in entries:
        e["off_axis"] = [k for k in e["panels"]
                         if any(e["name"] in ln["requirements"] and not ln["on_axis"] for ln in drawn.get(k, []))]
    done = req.attrs.get("done")
    return dict(source="/requirements/pass attributes columns, conditions, units, limits",
                n=len(req), done=done, all_met=req.attrs.get("all_met"),
                **{k: common.read_attr(req, k) for k in ("verdict", "yield", "yield_target", "confidence", "yield_interval",
                                            "more_samples") if k in req.attrs},
                entries=entries)


def print_requirements(r: dict) -> None:
    """The requirement limits of the file and where the figure draws them."""
    head = "requirements (%d, %s)" % (r["n"], r["source"])
    if r.get("verdict"):
        head += ": verdict %s" % r["verdict"]
        if r.get("yield") is not None and r.get("yield_target") is not None:
            head += " (yield %.4g, target %g at confidence %g)" % (r["yield"], r["yield_target"], r["confidence"])
    print(head)
    rows = []
    for e in r["entries"]:
        drawn = "-"
        if e["panels"]:
            unit = "" if _pretty_unit(e["panel_unit"]) == "–" else " " + e["panel_unit"]
            drawn = "%s %s%s on %s" % ("<=" if e["relation"] == "<=" else ">=", fmt(e["value"], 6), unit,
                                       ", ".join(k + (" (off axis)" if k in e.get("off_axis", ()) else "")
                                                 for k in e["panels"]))
        elif e["note"]:
            drawn = "not drawn: " + e["note"]
        met = "-" if e["met"] is None or r.get("done") is None else "%d/%d" % (e["met"], r["done"])
        rows.append((e["name"], e["condition"], fmt(e["limit"], 6), e["unit"] or "-", met, drawn))
    print(common.format_table(rows, header=("requirement", "condition", "limit", "unit", "met", "figure")))


def print_summary(s: dict) -> None:
    acc = s["samples"]
    print("%s  (%s): %d samples, statistics over the %d with a controller, mu_limit = %g"
          % (s["study_name"], os.path.basename(s["file"]), s["n_samples"], acc["with_controller"], s["mu_limit"]))
    parts = ["ok %d" % acc["ok"],
             "closed-loop failures %d%s" % (acc["closed_loop"], " (%s)" % _by_status_text(acc["closed_loop_by_status"])
                                            if acc["closed_loop"] else ""),
             "no controller %d%s" % (acc["design"], " (%s)" % _by_status_text(acc["design_by_status"])
                                     if acc["design"] else "")]
    if acc["pending"]:
        parts.append("pending %d" % acc["pending"])
    print("samples: " + ", ".join(parts))
    rate = lambda r: "-" if r is None else "%.4g" % r  # noqa: E731
    print("failure rate %s (%d of %d done): design %s (no controller, of the done), closed loop %s "
          "(of the %d with a controller)"
          % (rate(acc["failure_rate"]), acc["closed_loop"] + acc["design"], acc["done"],
             rate(acc["design_failure_rate"]), rate(acc["closed_loop_failure_rate"]), acc["with_controller"]))
    if acc["classes_source"] != "file":
        print("note: status classes %s" % acc["classes_source"])
    rows = []
    for m in s["metrics"]:
        if not m.get("n"):
            rows.append((m["key"], 0, 0, "-", m["unit"], "-", "", "-", "-", "-", "-"))
            continue
        worst_ok = "-" if m["worst_completed"] is None else \
            "%s (#%d)" % (fmt(m["worst_completed"]), m["worst_completed_sample"])
        rows.append((m["key"], m["n"], m["censored"], "failed" if m["censored"] else fmt(m["worst"]), m["unit"],
                     m["worst_sample"], m["worst_status"], worst_ok,
                     _q_text(m["p05"]), _q_text(m["median"]), _q_text(m["p95"])))
    for group, per in s["lyapunov"].items():
        for name, v in per.items():
            if v.get("n"):
                worst_ok = "-" if v["worst_completed"] is None else \
                    "%s (#%d)" % (fmt(v["worst_completed"]), v["worst_completed_sample"])
                rows.append(("%s_%s" % (group, name), v["n"], v["censored"],
                             "failed" if v["censored"] else fmt(v["worst"]), "-", v["worst_sample"],
                             "%d %s 1" % (v["n_violating"], ">=" if group == "nu_realized" else "<"),
                             worst_ok, "", _q_text(v["median"]), ""))
    print(common.format_table(rows, header=("metric", "n", "failed", "worst", "unit", "sample", "status/note",
                                            "worst ok", "p05", "median", "p95")))
    for m in s["metrics"]:
        if m.get("mu_limit"):
            print(mu_limit_line(m))
    if s.get("requirements"):
        print_requirements(s["requirements"])
    for sens in s["sensitivity"]:
        if sens["top"]:
            t = sens["top"][0]
            print("sensitivity %-24s top: %-4s rho = %+.3f (%s)"
                  % (sens["key"], t["param"], t["spearman"], sens["spearman_source"]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description="Distributions, rank sensitivities and Lyapunov diagnostics of a `bipedmc campaign` "
                    "HDF5 file, and the time history of its worst sample.")
    ap.add_argument("file", metavar="CAMPAIGN.h5", help="HDF5 file written by `bipedmc campaign`")
    ap.add_argument("--report", metavar="REPORT.json",
                    help="report JSON; its `sensitivity` values are used instead of computing Spearman/PRCC")
    ap.add_argument("--worst", metavar="SIMULATE.h5",
                    help="`bipedmc simulate` file of the worst sample: also draw NAME_worst_sample.png")
    ap.add_argument("--outdir", metavar="DIR", help="output directory (default: the file's directory)")
    ap.add_argument("--prefix", metavar="NAME", help="output name prefix (default: the file's stem)")
    ap.add_argument("--dpi", type=int, default=150, help="PNG resolution (default: %(default)s)")
    args = ap.parse_args(argv)

    try:
        d = load(args.file)
        report = None
        if args.report:
            try:
                with open(args.report, encoding="utf-8") as fh:
                    report = json.load(fh)
            except (OSError, ValueError) as exc:
                raise AnalysisError("cannot read the report %s: %s" % (args.report, exc)) from exc
        w = load_worst(args.worst) if args.worst else None
    except AnalysisError as exc:
        print("error: %s" % exc, file=sys.stderr)
        return 2

    counts = status_counts(d)
    acc = sample_accounting(d)
    metrics = headline_metrics(d)
    base = common.output_base(args.file, args.outdir, args.prefix)

    fig1, dist_summaries = fig_distributions(d, metrics, base + "_distributions.png", args.dpi)
    sens = sensitivities(d, metrics, report)
    fig2 = fig_sensitivity(d, sens, base + "_sensitivity.png", args.dpi)
    fig3, lyap = fig_lyapunov(d, base + "_lyapunov.png", args.dpi)
    figures = [fig1, fig2, fig3]
    worst_info = None
    if w is not None:
        match = match_sample(d, w)
        figures.append(fig_worst(d, w, dist_summaries, match, base + "_worst_sample.png", args.dpi))
        worst_info = dict(file=os.path.abspath(args.worst), **match)

    summary = {
        "file": os.path.abspath(args.file),
        "study_name": d["study_name"],
        "design": d["design"],
        "seed": d["seed"],
        "n_samples": d["n"],
        "n_used": acc["with_controller"],  # ok + closed-loop failures: every statistic is over them
        "samples": acc,
        "status_classes": dict(zip(d["codes"], d["classes"])),
        "status_counts": counts,
        "failure_rate": acc["failure_rate"],
        "design_failure_rate": acc["design_failure_rate"],
        "closed_loop_failure_rate": acc["closed_loop_failure_rate"],
        "mu_limit": d["mu_limit"],
        "metrics": dist_summaries,
        "lyapunov": lyap,
        "sensitivity": [{k: v for k, v in s.items() if k != "label"} for s in sens],
        "report": os.path.abspath(args.report) if args.report else None,
        "worst_file": worst_info,
        "figures": figures,
    }
    req_summary = requirements_summary(d, metrics, dist_summaries)
    if req_summary is not None:  # a file without /requirements: the summary as before
        summary["requirements"] = req_summary
    if report is not None and not any(s["spearman_source"] == "report" for s in sens):
        print("note: %s has no usable `sensitivity` entries; Spearman/PRCC computed here" % args.report)
    for s in sens:
        if s["max_abs_diff_report_vs_computed"] is not None and s["max_abs_diff_report_vs_computed"] > 1e-6:
            print("note: report Spearman of %s differs from the one computed here (ok samples and closed-loop failures "
                  "tied at the bad end) "
                  "by up to %.3g" % (s["key"], s["max_abs_diff_report_vs_computed"]))
    json_path = common.write_json(base + "_campaign_summary.json", summary)

    print_summary(summary)
    if worst_info is not None:
        print("worst file: %s %s" % (os.path.basename(args.worst), worst_info["note"]))
    print()
    for p in figures + [json_path]:
        print("wrote %s" % p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
