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
                              (0 ok, ..., 4 contact_lost, ...)
  /samples/perturbation N x 20 relative errors E (columns m1..m5, I1..I5, l1..l5, d1..d5)
  /metrics/max_abs_e   N x 3  max |e| of x_h [m], y_h [m], theta_3 [rad]
  /metrics/mu_required N      max |F_x|/F_y (+inf: contact lost)
  /metrics/min_normal_force N x 2  rear, front [N]
  /metrics/peak_tau    N x 6  max |tau_j| per actuator [N m]
  /metrics/nu_realized N x 3  realized nu of condition (20) (must be < 1)
  /metrics/alpha_margin N x 3 alpha / alpha_required (>= 1: the alpha design holds)
Only samples with status ok (0) or contact_lost (4) enter the figures.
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
USED_STATUS = (0, 4)  # ok, contact_lost
DEFAULT_CODES = (
    "ok", "unreachable", "singular", "integration_failed", "contact_lost", "design_infeasible", "numerical", "slip"
)
DEFAULT_PARAMS = tuple("%s%d" % (g, i) for g in ("m", "I", "l", "d") for i in range(1, 6))
TOP_PARAMS = 10
HEADROOM = 1.4  # histogram y axis = HEADROOM x the tallest bar: room for the notes

OK_COLOR = "tab:blue"
LOST_COLOR = "tab:orange"
WORST_COLOR = "tab:red"
LIMIT_COLOR = "tab:green"


# --------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------

def _pretty_unit(unit: str) -> str:
    return {"N m": "N·m", "1": "–", "": "–"}.get(unit, unit)


def load(path: str) -> dict:
    """Status, perturbations and the metrics of every sample (all N rows)."""
    with common.open_h5(path) as f:
        if not common.has_dataset(f, "/samples/status"):
            raise AnalysisError("%s: dataset /samples/status is missing (not a `bipedmc campaign` file?)" % path)
        status = np.asarray(f["/samples/status"][()], dtype=int).reshape(-1)
        n = status.size
        if n == 0:
            raise AnalysisError("%s: /samples/status is empty (the campaign has no samples)" % path)
        codes = common.read_attr(f["/samples/status"], "codes", list(DEFAULT_CODES))
        if isinstance(codes, str):
            codes = [c.strip() for c in codes.split(",")]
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
            "status": status,
            "codes": [str(c) for c in codes],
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
        }
    return d


def status_name(d: dict, code: int) -> str:
    if code == -1:
        return "pending"
    if 0 <= code < len(d["codes"]):
        return d["codes"][code]
    return "code %d" % code


def status_counts(d: dict) -> dict:
    """{name: count} in code order: every code of the attribute, then pending/unknown ones."""
    counts = {name: 0 for name in d["codes"]}
    for code in np.unique(d["status"]):
        counts[status_name(d, int(code))] = int(np.count_nonzero(d["status"] == code))
    return counts


def headline_metrics(d: dict) -> list:
    """The seven scalar headline metrics: key, label, unit, values (all N), worst = 'max' | 'min'."""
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
    return out


def _argmax_rows(data: np.ndarray, columns) -> list:
    names = list(columns) if len(columns) == data.shape[1] else list(common.ACTUATOR_NAMES)
    out = []
    for row in data:
        out.append(names[int(np.nanargmax(row))] if np.isfinite(row).any() else None)
    return out


def order_quantile(values: np.ndarray, p: float):
    """Empirical p-quantile X_(r), r = ceil(p n) (as the C++ report; +inf sorts last), or None."""
    x = np.sort(np.asarray(values, dtype=float)[~np.isnan(values)])
    if x.size == 0:
        return None
    r = int(np.ceil(p * x.size - 1e-9))
    return float(x[min(max(r, 1), x.size) - 1])


def worst_index(values: np.ndarray, used: np.ndarray, worst: str):
    """Row index of the worst used value (+inf counts as the largest), or None."""
    v = np.where(used & ~np.isnan(values), values, np.nan)
    if not np.any(~np.isnan(v)):
        return None
    return int(np.nanargmax(v) if worst == "max" else np.nanargmin(v))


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


def _hist_ecdf(ax_h, ax_e, m: dict, d: dict, used: np.ndarray) -> dict:
    """Stacked histogram (ok / contact_lost) and ECDF of one metric; returns its summary."""
    values = m["values"]
    status = d["status"]
    sel = used & ~np.isnan(values)
    v = values[sel]
    finite = v[np.isfinite(v)]
    n_inf = int(np.count_nonzero(~np.isfinite(v)))
    is_mu = m["key"] == "mu_required"
    mu_limit = d["mu_limit"]
    unit = m["unit"]
    unit_txt = "" if _pretty_unit(unit) == "–" else " " + _pretty_unit(unit)
    xlabel = "%s [%s]" % (m["label"], _pretty_unit(unit))
    k = worst_index(values, used, m["worst"])

    for ax in (ax_h, ax_e):
        ax.grid(True, alpha=0.3)
        ax.set_xlabel(xlabel, fontsize=9)
        ax.tick_params(labelsize=8)
    ax_h.set_ylabel("samples", fontsize=9)
    ax_e.set_ylabel("ECDF", fontsize=9)

    if v.size == 0:
        for ax in (ax_h, ax_e):
            _note(ax, "no usable samples", color="darkred", loc="upper left")
        return dict(key=m["key"], n=0)

    log = _log_scale(finite, mu_limit if is_mu else None)
    edges = _bins(np.concatenate([finite, [mu_limit]]) if is_mu and finite.size else finite, log)
    ok_vals = values[sel & (status == 0) & np.isfinite(values)]
    lost_vals = values[sel & (status == 4) & np.isfinite(values)]
    counts_h, _, _ = ax_h.hist([ok_vals, lost_vals], bins=edges, stacked=True, color=[OK_COLOR, LOST_COLOR],
                               edgecolor="white", linewidth=0.5)
    ax_h.set_ylim(0.0, HEADROOM * max(1.0, float(np.max(counts_h[-1])) if np.size(counts_h) else 1.0))
    if log:
        ax_h.set_xscale("log")
        ax_e.set_xscale("log")

    xs, F = common.ecdf(v)
    fin = np.isfinite(xs)
    if fin.any():
        ax_e.step(xs[fin], F[fin], where="post", color="k", lw=1.4)
        ax_e.plot(xs[fin], F[fin], ".", color="k", ms=2.5)
    ax_e.set_ylim(0.0, 1.04)
    ax_e.axhline(1.0, color="0.6", lw=0.8, zorder=0)

    # worst value
    notes = []
    if k is not None:
        wv = float(values[k])
        ties = int(np.count_nonzero(v == wv))
        worst_txt = "worst = %s%s (sample #%d%s%s)" % (
            fmt(wv, 4), "" if not np.isfinite(wv) else unit_txt, k,
            ", %s" % m["argmax_actuator"][k] if m.get("argmax_actuator") and m["argmax_actuator"][k] else "",
            ", first of %d" % ties if ties > 1 else "")
        if np.isfinite(wv):
            for ax in (ax_h, ax_e):
                ax.axvline(wv, color=WORST_COLOR, lw=1.4, ls="--")
        notes.append(worst_txt)
    if is_mu:
        for ax in (ax_h, ax_e):
            ax.axvline(mu_limit, color=LIMIT_COLOR, lw=1.6, ls="-.")
        n_over = int(np.count_nonzero(v > mu_limit))  # +inf included
        notes.append(r"$\mu$_limit = %g: %d of %d exceed" % (mu_limit, n_over, v.size))
        if n_inf:
            notes.append("%d = inf (contact lost), not in the histogram" % n_inf)
    elif n_inf:
        notes.append("%d non-finite, not in the histogram" % n_inf)
    if m["worst"] == "min" and finite.size and finite.min() <= 0:
        ax_h.axvline(0.0, color="0.3", lw=1.0)
        notes.append("%d with F_y ≤ 0" % int(np.count_nonzero(v <= 0)))
    color = "darkred" if (n_inf or (is_mu and np.any(v > mu_limit))) else "black"
    _note(ax_h, "\n".join(notes), color=color, loc=("upper left" if m["worst"] == "min" else "upper right"))
    ecdf_note = "n = %d" % v.size
    if n_inf:
        ecdf_note += "\nECDF ends at %.3g\n(inf samples)" % (finite.size / v.size)
    if is_mu:
        ecdf_note += "\nP(μ ≤ %g) = %.3g" % (mu_limit, np.count_nonzero(v <= mu_limit) / v.size)
    _note(ax_e, ecdf_note, loc="lower right")
    ax_h.set_title(m["label"], fontsize=10)
    ax_e.set_title(m["label"] + " — ECDF", fontsize=10)

    return dict(
        key=m["key"], dataset=m["dataset"], unit=unit, n=int(v.size), n_infinite=n_inf,
        worst=None if k is None else float(values[k]), worst_kind=m["worst"], worst_sample=k,
        worst_sample_status=None if k is None else status_name(d, int(status[k])),
        worst_actuator=(m["argmax_actuator"][k] if (k is not None and m.get("argmax_actuator")) else None),
        n_at_worst=None if k is None else int(np.count_nonzero(v == values[k])),
        median=order_quantile(v, 0.5), p05=order_quantile(v, 0.05), p95=order_quantile(v, 0.95),
        mean_finite=float(finite.mean()) if finite.size else None,
    )


def fig_distributions(d: dict, metrics: list, used: np.ndarray, counts: dict, out: str, dpi: int) -> tuple:
    fig, axes = plt.subplots(4, 4, figsize=(16.0, 14.0), layout="constrained")
    summaries = []
    for i, m in enumerate(metrics):
        r, c = divmod(i, 2)
        summaries.append(_hist_ecdf(axes[r, 2 * c], axes[r, 2 * c + 1], m, d, used))

    # last slot: the sample accounting and the legend, in one panel
    gs = axes[0, 0].get_gridspec()
    for ax in axes[3, 2:]:
        ax.remove()
    ax = fig.add_subplot(gs[3, 2:])
    ax.axis("off")
    n_used = int(np.count_nonzero(used))
    lines = ["N = %d samples, %d used (status ok or contact_lost)" % (d["n"], n_used), "",
             "status counts:"]
    for name, count in counts.items():
        mark = "" if name in ("ok", "contact_lost") else "   (excluded)"
        lines.append("  %-20s %6d  %5.1f %%%s" % (name, count, 100.0 * count / d["n"], mark if count else ""))
    lines += ["", "design %s, seed %s, mode %s" % (d["design"], d["seed"], d["mode"]),
              "μ_limit = %g (/campaign attribute)" % d["mu_limit"]]
    if d.get("complete") in (0, False):
        lines.append("campaign file is NOT complete")
    ax.text(0.0, 1.0, "\n".join(lines), transform=ax.transAxes, ha="left", va="top", fontsize=10,
            family="monospace")
    handles = [Patch(color=OK_COLOR, label="ok"), Patch(color=LOST_COLOR, label="contact_lost"),
               Line2D([], [], color=WORST_COLOR, ls="--", label="worst sample"),
               Line2D([], [], color=LIMIT_COLOR, ls="-.", label=r"$\mu$_limit"),
               Line2D([], [], color="k", marker=".", label="ECDF (inf counted in n)")]
    ax.legend(handles=handles, loc="upper right", fontsize=10, frameon=False)
    fig.suptitle("%s — campaign: distributions of the headline metrics (%d of %d samples used)"
                 % (d["study_name"], n_used, d["n"]), fontsize=13)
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


def sensitivities(d: dict, metrics: list, used: np.ndarray, report: dict | None) -> list:
    X = d["perturbation"]
    params = list(d["params"])
    Xu = X[used]
    varying = [j for j in range(X.shape[1]) if Xu.shape[0] > 1 and np.ptp(Xu[:, j]) > 0]
    # constant over the used samples (e.g. a zero bound); meaningless without 2 samples
    skipped = [params[j] for j in range(X.shape[1]) if j not in varying] if Xu.shape[0] > 1 else []
    flat = _flatten_sensitivity(report.get("sensitivity")) if isinstance(report, dict) else {}

    out = []
    for m in metrics:
        y = m["values"][used]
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
            key=m["key"], label=m["label"], n=n,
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
        ax.set_title("%s\n(n = %d; %s)" % (s["label"], s["n"], src), fontsize=9.5)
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
            "Samples: status ok or contact_lost;",
            "+inf (μ, contact lost) ranks largest."]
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

def _ratio_panel(ax, values: np.ndarray, status: np.ndarray, used: np.ndarray, label: str,
                 bad_if: str, zero_meaning: str | None = None) -> dict:
    """Histogram of a ratio with a line at 1. bad_if = 'ge1' (nu) or 'lt1' (alpha margin)."""
    sel = used & ~np.isnan(values)
    v = values[sel]
    ax.grid(True, alpha=0.3)
    ax.tick_params(labelsize=8)
    ax.set_xlabel(label, fontsize=9)
    ax.set_ylabel("samples", fontsize=9)
    if v.size == 0:
        _note(ax, "no usable samples", color="darkred", loc="upper left")
        return dict(n=0)
    pos = v[np.isfinite(v) & (v > 0)]
    n_inf = int(np.count_nonzero(np.isinf(v)))
    n_zero = int(np.count_nonzero(v == 0))
    log = pos.size > 0 and np.all(v[np.isfinite(v)] >= 0) and \
        max(pos.max(), 1.0) / min(pos.min(), 1.0) > 10.0
    shown = pos if log else v[np.isfinite(v)]
    edges = _bins(np.concatenate([shown, [1.0]]) if shown.size else np.array([1.0]), log)
    ok_vals = values[sel & (status == 0)]
    lost_vals = values[sel & (status == 4)]
    keep = (lambda a: a[np.isfinite(a) & (a > 0)]) if log else (lambda a: a[np.isfinite(a)])
    counts_h, _, _ = ax.hist([keep(ok_vals), keep(lost_vals)], bins=edges, stacked=True,
                             color=[OK_COLOR, LOST_COLOR], edgecolor="white", linewidth=0.5)
    ax.set_ylim(0.0, HEADROOM * max(1.0, float(np.max(counts_h[-1])) if np.size(counts_h) else 1.0))
    if log:
        ax.set_xscale("log")
    ax.axvline(1.0, color=WORST_COLOR, lw=1.6, ls="-.")
    lo, hi = ax.get_xlim()
    bad_side = (1.0, max(hi, 1.0)) if bad_if == "ge1" else (min(lo, 1.0), 1.0)
    ax.axvspan(*bad_side, color=WORST_COLOR, alpha=0.07, lw=0, zorder=0)  # the violating side
    ax.set_xlim(lo, hi)
    n_bad = int(np.count_nonzero(v >= 1.0) if bad_if == "ge1" else np.count_nonzero(v < 1.0))
    worst_k = None
    idx = np.where(sel)[0]
    if bad_if == "ge1":
        worst_k = int(idx[np.argmax(v)])
        worst = float(np.max(v))
    else:
        worst_k = int(idx[np.argmin(v)])
        worst = float(np.min(v))
    ties = int(np.count_nonzero(v == worst))
    notes = ["worst = %s (sample #%d%s)" % (fmt(worst, 4), worst_k, ", first of %d" % ties if ties > 1 else ""),
             "%s 1: %d of %d" % ("≥" if bad_if == "ge1" else "<", n_bad, v.size)]
    if n_inf:
        notes.append("%d = inf, not in the histogram" % n_inf)
    if n_zero and log:
        notes.append("%d = 0%s, not in the histogram" % (n_zero, (" (%s)" % zero_meaning) if zero_meaning else ""))
    _note(ax, "\n".join(notes), color=("darkred" if n_bad else "black"), loc="upper right")
    return dict(n=int(v.size), worst=worst, worst_sample=worst_k, n_violating=n_bad, n_infinite=n_inf,
                n_zero=n_zero, median=order_quantile(v, 0.5))


def fig_lyapunov(d: dict, used: np.ndarray, out: str, dpi: int) -> tuple:
    fig, axes = plt.subplots(2, 3, figsize=(15.0, 8.5), layout="constrained")
    sym = {"x_h": "x_h", "y_h": "y_h", "theta_3": r"\theta_3"}
    nu, am = d["nu_realized"], d["alpha_margin"]
    names = nu.columns if len(nu.columns) == 3 else common.COORD_NAMES
    summary = {"nu_realized": {}, "alpha_margin": {}}
    for i, name in enumerate(names):
        s = sym.get(name, name)
        ax = axes[0, i]
        summary["nu_realized"][name] = _ratio_panel(
            ax, nu.data[:, i], d["status"], used, r"realized $\nu_{%s}$ of (20) [–]" % s, "ge1")
        ax.set_title(r"$\nu_{%s}$ (must be < 1)" % s, fontsize=10)
        ax = axes[1, i]
        summary["alpha_margin"][name] = _ratio_panel(
            ax, am.data[:, i], d["status"], used, r"$\alpha_{%s} / \alpha_{required}$ [–]" % s, "lt1",
            zero_meaning="ν ≥ 1")
        ax.set_title(r"$\alpha$ margin of %s ($\geq$ 1: the design holds)" % ("$%s$" % s), fontsize=10)
    handles = [Patch(color=OK_COLOR, label="ok"), Patch(color=LOST_COLOR, label="contact_lost"),
               Line2D([], [], color=WORST_COLOR, ls="-.", label="1")]
    axes[0, 0].legend(handles=handles, loc="upper left", fontsize=8, framealpha=0.9)
    fig.suptitle("%s — campaign: Lyapunov design, sliding condition (20) and α of (21) (%d samples used)"
                 % (d["study_name"], int(np.count_nonzero(used))), fontsize=12)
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
        if s and s.get("worst") is not None and np.isfinite(s["worst"]):
            for sign in (1, -1):
                ax.axhline(sign * s["worst"], color=WORST_COLOR, lw=1.0, ls="--")
            notes.append("campaign worst ±%s %s (sample #%d, dashed)" % (fmt(s["worst"], 3), unit, s["worst_sample"]))
        ax.set_title(";  ".join(notes), fontsize=8.5, loc="left")

    ax = axes[3]
    mu = np.asarray(w["mu_required"], dtype=float)
    ax.plot(t_ms, common.mask_nonfinite(mu), color="k", lw=1.8, label=r"$\mu_{required}$")
    ax.axhline(d["mu_limit"], color=LIMIT_COLOR, lw=1.4, ls="-.", label=r"$\mu$_limit = %g" % d["mu_limit"])
    s = by_key.get("mu_required")
    bad = ~np.isfinite(mu)
    notes = []
    if s and s.get("worst") is not None:
        if np.isfinite(s["worst"]):
            ax.axhline(s["worst"], color=WORST_COLOR, lw=1.0, ls="--",
                       label="campaign worst (#%d)" % s["worst_sample"])
        else:
            notes.append("campaign worst = inf (#%d)" % s["worst_sample"])
    if bad.any():
        dt = np.median(np.diff(t_ms)) if t_ms.size > 1 else 0.0
        for j, (a, b) in enumerate(common.true_runs(bad)):
            for axx in axes:
                axx.axvspan(t_ms[a] - dt / 2, t_ms[b] + dt / 2, color="0.5", alpha=0.2, lw=0,
                            label=("contact lost (inf)" if (j == 0 and axx is ax) else None))
        notes.append("contact lost at %d output time(s)" % int(bad.sum()))
    mu_max = common.finite_max(mu)
    ref = s["worst"] if (s and s.get("worst") is not None and np.isfinite(s["worst"])) else 0.0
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

def print_summary(s: dict) -> None:
    print("%s  (%s): %d samples, %d used (ok + contact_lost), mu_limit = %g"
          % (s["study_name"], os.path.basename(s["file"]), s["n_samples"], s["n_used"], s["mu_limit"]))
    print("status: " + ", ".join("%s %d" % (k, v) for k, v in s["status_counts"].items()))
    rows = []
    for m in s["metrics"]:
        if not m.get("n"):
            rows.append((m["key"], "-", "", "-", "", "-", "-"))
            continue
        rows.append((m["key"], fmt(m["worst"]), m["unit"], m["worst_sample"], m["worst_sample_status"],
                     fmt(m["median"]), fmt(m["p95"])))
    for group, per in s["lyapunov"].items():
        for name, v in per.items():
            if v.get("n"):
                rows.append(("%s_%s" % (group, name), fmt(v["worst"]), "-", v["worst_sample"],
                             "%d %s 1" % (v["n_violating"], ">=" if group == "nu_realized" else "<"),
                             fmt(v["median"]), ""))
    print(common.format_table(rows, header=("metric", "worst", "unit", "sample", "note", "median", "p95")))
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

    used = np.isin(d["status"], USED_STATUS)
    counts = status_counts(d)
    metrics = headline_metrics(d)
    base = common.output_base(args.file, args.outdir, args.prefix)

    fig1, dist_summaries = fig_distributions(d, metrics, used, counts, base + "_distributions.png", args.dpi)
    sens = sensitivities(d, metrics, used, report)
    fig2 = fig_sensitivity(d, sens, base + "_sensitivity.png", args.dpi)
    fig3, lyap = fig_lyapunov(d, used, base + "_lyapunov.png", args.dpi)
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
        "n_used": int(np.count_nonzero(used)),
        "used_status": [status_name(d, c) for c in USED_STATUS],
        "status_counts": counts,
        "mu_limit": d["mu_limit"],
        "metrics": dist_summaries,
        "lyapunov": lyap,
        "sensitivity": [{k: v for k, v in s.items() if k != "label"} for s in sens],
        "report": os.path.abspath(args.report) if args.report else None,
        "worst_file": worst_info,
        "figures": figures,
    }
    if report is not None and not any(s["spearman_source"] == "report" for s in sens):
        print("note: %s has no usable `sensitivity` entries; Spearman/PRCC computed here" % args.report)
    for s in sens:
        if s["max_abs_diff_report_vs_computed"] is not None and s["max_abs_diff_report_vs_computed"] > 1e-6:
            print("note: report Spearman of %s differs from the one computed here (ok + contact_lost samples) "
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
