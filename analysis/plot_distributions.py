#!/usr/bin/python3
"""Torque distributions compared on the same campaign samples (common random numbers).

    /usr/bin/python3 analysis/plot_distributions.py BASELINE.h5 OTHER.h5 [OTHER2.h5 ...]
        [--outdir DIR] [--prefix NAME]

Every file is a `bipedmc campaign` of the same study except [controller] distribution
(same box, design, seed and N, so sample i has the same parameter error in every file;
the script refuses otherwise).  BASELINE is the paper's pseudo-inverse.  Writes
DIR/NAME.png (distribution of the required mu against the CoM lower bound, and of the
peak actuator torque) and DIR/NAME.md + NAME.json (the table), and prints the table.

Read per file (SI units): root attrs design, seed, samples; /controller attr distribution;
/campaign attr mu_limit (default 0.4); /samples/status (attrs codes, classes),
/samples/perturbation (N x 20); /metrics/mu_required, /metrics/mu_com_bound,
/metrics/peak_tau (N x 6), /metrics/min_normal_force (N x 2), /metrics/max_abs_e (N x 3).

Failures (src/campaign/README.md, "Failures (issue #27)"): the statistics are over the samples
with a controller, those that ended ok and the closed-loop failures (slip, contact_lost, ...),
a failure ranking beyond every ok value (censored: +inf, -inf for the min normal force).  So
n(mu > mu_limit) counts every failure, a quantile that falls among the failures reads "> v"
(v the worst ok value), and a worst is "failed (N)" with the worst ok value beside it.  Design
failures (no controller) are counted apart and enter no statistic.  The histograms show the ok
values and the failures as one hatched bar per file beyond the bad end.  Paired: over the
samples with a controller in both files, a sample that failed in one only is a change beyond
every finite one (+-inf), one that failed in both a tie.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

import common
from common import AnalysisError, fmt

MU_DEFAULT = 0.4  # used when /campaign has no mu_limit


def load(path: str) -> dict:
    """The statuses (with their classes) and the metrics the table needs of one campaign."""
    with common.open_h5(path) as f:
        st = common.read_statuses(f)
        d = {
            "path": path,
            "st": st,
            "mu_limit": float(common.read_attr(f["campaign"], "mu_limit", MU_DEFAULT)) if "campaign" in f
            else MU_DEFAULT,
            "name": common.study_name(f, os.path.basename(path)),
            "design": common.read_attr(f, "design"),
            "seed": common.read_attr(f, "seed"),
            "samples": int(common.read_attr(f, "samples")),
            "distribution": common.read_attr(f["controller"], "distribution", "pseudo_inverse")
            if "controller" in f else "pseudo_inverse",
            "status": st.status,
            "perturbation": np.asarray(f["samples/perturbation"][...]),
        }
        for key in ("mu_required", "mu_com_bound", "peak_tau", "min_normal_force", "max_abs_e"):
            if not common.has_dataset(f, "/metrics/" + key):
                raise AnalysisError("%s: no /metrics/%s (written by an older bipedmc: rerun the campaign)"
                                    % (path, key))
            d[key] = np.asarray(f["metrics/" + key][...], dtype=float)
    if np.any(st.pending):
        raise AnalysisError("%s: %d samples still pending: complete the campaign first"
                            % (path, int(np.sum(st.pending))))
    if st.n != d["samples"]:
        raise AnalysisError("%s: /samples/status has %d rows, the root attribute samples says %d"
                            % (path, st.n, d["samples"]))
    return d


def check_same_samples(base, other):
    for key in ("design", "seed", "samples"):
        if base[key] != other[key]:
            raise AnalysisError("%s and %s differ in %s (%s vs %s): not the same samples"
                                % (base["path"], other["path"], key, base[key], other[key]))
    if not np.array_equal(base["perturbation"], other["perturbation"]):
        raise AnalysisError("%s and %s have different perturbations: not the same box"
                            % (base["path"], other["path"]))


def _reduce(a: np.ndarray, n: int, low: bool = False) -> np.ndarray:
    """Per sample the max (min with `low`) over the columns; NaN when every column is NaN."""
    a = np.asarray(a, dtype=float).reshape(n, -1)
    with np.errstate(invalid="ignore"):
        filled = np.where(np.isnan(a), np.inf if low else -np.inf, a)
        r = filled.min(axis=1) if low else filled.max(axis=1)
    return np.where(np.isnan(a).all(axis=1), np.nan, r)


def _worst(ranked: np.ndarray, st: "common.Statuses", low: bool = False) -> dict:
    """{"value": +-inf when any sample failed in closed loop else the worst ok value,
    "censored": count, "worst_completed": the worst ok value, "text": "failed (N); ok v"}."""
    w = common.worst_of(ranked, st, low)
    text = fmt(w["worst_completed"]) if not w["censored"] else \
        "failed (%d); ok %s" % (w["censored"], fmt(w["worst_completed"]))
    return dict(value=w["worst"], censored=w["censored"], worst_completed=w["worst_completed"],
                sample=w["worst_sample"], status=w["worst_status"], text=text)


def _paired_change(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a - b over the samples where both have a value; a failure in one file only is +-inf,
    a failure in both a tie (0)."""
    both = ~np.isnan(a) & ~np.isnan(b)
    a, b = a[both], b[both]
    with np.errstate(invalid="ignore"):
        diff = a - b
    return np.where(np.isinf(a) & np.isinf(b) & (np.sign(a) == np.sign(b)), 0.0, diff)


def summary(d: dict, base: dict) -> tuple:
    """The table row of one campaign, and its ranked mu, CoM bound and peak torque (censored_values)."""
    st, n = d["st"], d["samples"]
    mu = common.censored_values(d["mu_required"], st)
    bound = common.censored_values(d["mu_com_bound"], st)
    tau = common.censored_values(_reduce(d["peak_tau"], n), st)
    fn = common.censored_values(_reduce(d["min_normal_force"], n, low=True), st, low_is_bad=True)
    e = d["max_abs_e"].reshape(n, 3)
    ok = st.ok & np.isfinite(d["mu_required"]) & (d["mu_com_bound"] > 0)
    gap = (d["mu_required"][ok] - d["mu_com_bound"][ok]) / d["mu_com_bound"][ok]  # ok samples only
    cls = st.class_counts()
    k_over, n_ctrl = common.exceedance(mu, d["mu_limit"])
    row = {
        "distribution": d["distribution"],
        "ok": cls["ok"],
        "failures": cls["closed_loop"] + cls["design"],  # any status other than ok
        "closed_loop_failures": cls["closed_loop"],
        "design_failures": cls["design"],  # no controller: in no statistic
        "with_controller": cls["with_controller"],
        "closed_loop_by_status": st.counts_of_class("closed_loop"),
        "contact_lost": int(np.sum(st.status == st.codes.index("contact_lost"))) if "contact_lost" in st.codes else 0,
        "slip": int(np.sum(st.status == st.codes.index("slip"))) if "slip" in st.codes else 0,
        "mu_median": common.censored_quantile(mu, 0.5).as_dict(),
        "mu_p99": common.censored_quantile(mu, 0.99).as_dict(),
        "mu_worst": _worst(mu, st),
        "mu_limit": d["mu_limit"],
        "mu_above_limit": k_over,  # every closed-loop failure counted
        "mu_above_limit_fraction": k_over / n_ctrl if n_ctrl else None,
        "mu_com_bound_worst": _worst(bound, st),
        "gap_to_bound_median": float(np.median(gap)) if gap.size else None,
        "gap_to_bound_worst": float(np.max(gap)) if gap.size else None,
        "peak_tau_median": common.censored_quantile(tau, 0.5).as_dict(),
        "peak_tau_worst": _worst(tau, st),
        "min_normal_force": _worst(fn, st, low=True),
        "max_abs_e_worst": [_worst(common.censored_values(e[:, i], st), st) for i in range(3)],
    }
    # Paired against the baseline (same sample index = same parameter error).
    bst = base["st"]
    dmu = _paired_change(mu, common.censored_values(base["mu_required"], bst))
    dtau = _paired_change(tau, common.censored_values(_reduce(base["peak_tau"], base["samples"]), bst))
    row["paired_n"] = int(dmu.size)
    row["paired_mu_change_median"] = common.censored_quantile(dmu, 0.5).as_dict()
    row["paired_mu_lower_fraction"] = float(np.mean(dmu < 0)) if dmu.size else None
    row["paired_peak_tau_change_median"] = common.censored_quantile(dtau, 0.5).as_dict()
    return row, mu, bound, tau


def _pct(x) -> str:
    return "-" if x is None else "%.1f %%" % (100 * x)


def _failure_bars(ax, series_counts: list, edges: np.ndarray, colors: list) -> None:
    """One hatched bar per file, the closed-loop failures, beyond the right end of the bins."""
    if not any(c for c in series_counts):
        return
    w = edges[1] - edges[0] if edges.size > 1 else 1.0
    width = max(w, (edges[-1] - edges[0]) / 40.0)
    x0 = edges[-1] + 2 * width
    for k, c in enumerate(series_counts):
        ax.bar(x0 + k * width, c, width=width, align="edge", facecolor="none", edgecolor=colors[k % len(colors)],
               hatch="///", lw=1.4)
    ax.axvspan(x0 - 0.5 * width, x0 + (len(series_counts) + 0.5) * width, color="tab:purple", alpha=0.1, lw=0)
    ax.annotate("failed", xy=(x0 + 0.5 * len(series_counts) * width, max(series_counts)), xytext=(0, 3),
                textcoords="offset points", ha="center", va="bottom", fontsize=8, color="tab:purple")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("baseline")
    ap.add_argument("others", nargs="+")
    ap.add_argument("--outdir", default=None)
    ap.add_argument("--prefix", default="distributions")
    a = ap.parse_args(argv)
    try:
        base = load(a.baseline)
        files = [base] + [load(p) for p in a.others]
        for d in files[1:]:
            check_same_samples(base, d)
        rows, series = [], []
        for d in files:
            row, mu, bound, tau = summary(d, base)
            rows.append(row)
            series.append((d["distribution"], mu, bound, tau))

        limit = base["mu_limit"]
        header = ["distribution", "ok", "closed-loop failures", "no controller", "mu median", "mu 99 %",
                  "mu worst", "n(mu > %g)" % limit, "CoM bound worst", "gap to bound median (ok)", "gap worst (ok)",
                  "peak tau median [N m]", "peak tau worst [N m]", "min normal force [N]", "paired: mu lower",
                  "paired: d peak tau median"]
        table = [[r["distribution"], r["ok"],
                  "%d%s" % (r["closed_loop_failures"], " (%s)" % ", ".join("%s %d" % kv for kv in
                                                                        r["closed_loop_by_status"].items())
                            if r["closed_loop_failures"] else ""),
                  r["design_failures"], r["mu_median"]["text"], r["mu_p99"]["text"], r["mu_worst"]["text"],
                  r["mu_above_limit"], r["mu_com_bound_worst"]["text"], _pct(r["gap_to_bound_median"]),
                  _pct(r["gap_to_bound_worst"]), r["peak_tau_median"]["text"], r["peak_tau_worst"]["text"],
                  r["min_normal_force"]["text"], _pct(r["paired_mu_lower_fraction"]),
                  r["paired_peak_tau_change_median"]["text"]]
                 for r in rows]
        md = "| " + " | ".join(header) + " |\n|" + "---|" * len(header) + "\n"
        md += "".join("| " + " | ".join(str(c) for c in t) + " |\n" for t in table)
        outdir = a.outdir or os.path.dirname(os.path.abspath(a.baseline))
        base_path = os.path.join(outdir, a.prefix)
        with open(base_path + ".md", "w") as out:
            out.write("%d samples per campaign (%s, seed %s), files: %s\n\n"
                      % (base["samples"], base["design"], base["seed"],
                         ", ".join(os.path.basename(d["path"]) for d in files)))
            out.write("Statistics over the samples with a controller; a closed-loop failure ranks beyond every "
                      "ok value (\"> v\": not identifiable, v the worst ok value; src/campaign/README.md, "
                      "\"Failures\"); design failures (no controller) in no statistic.\n\n")
            out.write(md)
        common.write_json(base_path + ".json", {"files": [d["path"] for d in files], "rows": rows})

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
        ax = axes[0]
        colors = ["tab:blue", "tab:green", "tab:red", "tab:purple", "tab:orange"]
        limit = base["mu_limit"]
        failed = [int(np.count_nonzero(np.isinf(s[1]))) for s in series]  # closed-loop failures
        finite_all = np.concatenate([s[1][np.isfinite(s[1])] for s in series] + [np.zeros(0)])
        top = float(np.max(finite_all)) if finite_all.size else limit
        bins = np.linspace(0.0, max(limit + 0.05, top * 1.02), 90)
        for k, (name, mu, bound, tau) in enumerate(series):
            w = rows[k]["mu_worst"]
            ax.hist(mu[np.isfinite(mu)], bins=bins, histtype="step", lw=1.6, color=colors[k % 5],
                    label="%s (worst %s)" % (name, ("ok %.3f, failed %d" % (w["worst_completed"], w["censored"]))
                                             if w["censored"] else "%.3f" % w["worst_completed"]))
        _failure_bars(ax, failed, bins, colors)
        b_all = np.concatenate([s[2][np.isfinite(s[2])] for s in series] + [np.zeros(0)])  # ok samples
        if b_all.size:
            ax.axvspan(float(np.min(b_all)), float(np.max(b_all)), color="gray", alpha=0.3,
                       label="CoM lower bound, range over the ok samples [%.3f, %.3f]" % (np.min(b_all), np.max(b_all)))
        ax.axvline(limit, color="k", ls="--", lw=1, label=r"$\mu$_limit = %g" % limit)
        ax.set_xlabel("required friction coefficient (max over the DSP and both feet of |F_x| / F_y)")
        ax.set_ylabel("samples")
        ax.set_title("required friction, %d samples (ok; closed-loop failures hatched)" % base["samples"])
        ax.set_ylim(0, ax.get_ylim()[1] * 1.45)  # room for the legend above the histograms
        ax.legend(fontsize=8, loc="upper center")
        ax = axes[1]
        tau_all = np.concatenate([s[3][np.isfinite(s[3])] for s in series] + [np.zeros(0)])
        tmax = float(np.max(tau_all)) if tau_all.size else 1.0
        tb = np.linspace(0.0, tmax * 1.02, 90)
        for k, (name, mu, bound, tau) in enumerate(series):
            w = rows[k]["peak_tau_worst"]
            ax.hist(tau[np.isfinite(tau)], bins=tb, histtype="step", lw=1.6, color=colors[k % 5],
                    label="%s (worst %s)" % (name, ("ok %.1f N m, failed %d" % (w["worst_completed"], w["censored"]))
                                             if w["censored"] else "%.1f N m" % w["worst_completed"]))
        _failure_bars(ax, failed, tb, colors)
        ax.set_xlabel("peak actuator torque (max over the DSP and the joints of |tau_j|) [N m]")
        ax.set_ylabel("samples")
        ax.set_title("peak actuator torque")
        ax.set_ylim(0, ax.get_ylim()[1] * 1.35)
        ax.legend(fontsize=8, loc="upper left")
        fig.suptitle("%s: torque distribution in the null space of $\\hat C$ (same samples)" % base["name"])
        fig.tight_layout()
        common.save_figure(fig, base_path + ".png")
        print(md, end="")
        print("wrote %s.png, %s.md, %s.json" % (base_path, base_path, base_path))
        return 0
    except AnalysisError as e:
        print("error: %s" % e, file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
