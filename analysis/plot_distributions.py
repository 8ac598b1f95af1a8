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
/samples/status, /samples/perturbation (N x 20); /metrics/mu_required, /metrics/mu_com_bound,
/metrics/peak_tau (N x 6), /metrics/min_normal_force (N x 2), /metrics/max_abs_e (N x 3).
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

import common
from common import AnalysisError, fmt

OK, CONTACT_LOST = 0, 4


def load(path):
    with common.open_h5(path) as f:
        d = {
            "path": path,
            "name": common.study_name(f, os.path.basename(path)),
            "design": common.read_attr(f, "design"),
            "seed": common.read_attr(f, "seed"),
            "samples": int(common.read_attr(f, "samples")),
            "distribution": common.read_attr(f["controller"], "distribution", "pseudo_inverse")
            if "controller" in f else "pseudo_inverse",
            "status": np.asarray(f["samples/status"][...]).reshape(-1),
            "perturbation": np.asarray(f["samples/perturbation"][...]),
        }
        for key in ("mu_required", "mu_com_bound", "peak_tau", "min_normal_force", "max_abs_e"):
            if not common.has_dataset(f, "/metrics/" + key):
                raise AnalysisError("%s: no /metrics/%s (written by an older bipedmc: rerun the campaign)"
                                    % (path, key))
            d[key] = np.asarray(f["metrics/" + key][...], dtype=float)
    if np.any(d["status"] < 0):
        raise AnalysisError("%s: %d samples still pending: complete the campaign first"
                            % (path, int(np.sum(d["status"] < 0))))
    return d


def check_same_samples(base, other):
    for key in ("design", "seed", "samples"):
        if base[key] != other[key]:
            raise AnalysisError("%s and %s differ in %s (%s vs %s): not the same samples"
                                % (base["path"], other["path"], key, base[key], other[key]))
    if not np.array_equal(base["perturbation"], other["perturbation"]):
        raise AnalysisError("%s and %s have different perturbations: not the same box"
                            % (base["path"], other["path"]))


def summary(d, base):
    complete = (d["status"] == OK) | (d["status"] == CONTACT_LOST)
    mu = d["mu_required"][complete]
    bound = d["mu_com_bound"][complete]
    tau = d["peak_tau"].reshape(d["samples"], -1)[complete].max(axis=1)
    fn = d["min_normal_force"].reshape(d["samples"], -1)[complete].min(axis=1)
    finite = np.isfinite(mu)
    gap = (mu[finite] - bound[finite]) / bound[finite]
    row = {
        "distribution": d["distribution"],
        "failures": int(np.sum(d["status"] != OK)),
        "contact_lost": int(np.sum(d["status"] == CONTACT_LOST)),
        "mu_median": float(np.median(mu[finite])),
        "mu_p99": float(np.quantile(mu[finite], 0.99)),
        "mu_worst": float(np.max(mu)),
        "mu_above_0.4": int(np.sum(mu > 0.4)),
        "mu_com_bound_worst": float(np.max(bound)),
        "gap_to_bound_median": float(np.median(gap)),
        "gap_to_bound_worst": float(np.max(gap)),
        "peak_tau_median": float(np.median(tau)),
        "peak_tau_worst": float(np.max(tau)),
        "min_normal_force": float(np.min(fn)),
        "max_abs_e_worst": [float(v) for v in np.nanmax(d["max_abs_e"].reshape(d["samples"], 3)[complete], axis=0)],
    }
    # Paired against the baseline (same sample index = same parameter error).
    both = complete & ((base["status"] == OK) | (base["status"] == CONTACT_LOST))
    dmu = d["mu_required"][both] - base["mu_required"][both]
    dtau = (d["peak_tau"].reshape(d["samples"], -1)[both].max(axis=1)
            - base["peak_tau"].reshape(base["samples"], -1)[both].max(axis=1))
    dmu = dmu[np.isfinite(dmu)]
    row["paired_mu_change_median"] = float(np.median(dmu))
    row["paired_mu_lower_fraction"] = float(np.mean(dmu < 0))
    row["paired_peak_tau_change_median"] = float(np.median(dtau))
    return row, mu, bound, tau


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

        header = ["distribution", "failures", "mu median", "mu 99 %", "mu worst", "n(mu > 0.4)",
                  "CoM bound worst", "gap to bound median", "gap worst", "peak tau median [N m]",
                  "peak tau worst [N m]", "min normal force [N]", "paired: mu lower", "paired: d peak tau median"]
        table = [[r["distribution"], r["failures"], fmt(r["mu_median"]), fmt(r["mu_p99"]), fmt(r["mu_worst"]),
                  r["mu_above_0.4"], fmt(r["mu_com_bound_worst"]), "%.1f %%" % (100 * r["gap_to_bound_median"]),
                  "%.1f %%" % (100 * r["gap_to_bound_worst"]), fmt(r["peak_tau_median"]),
                  fmt(r["peak_tau_worst"]), fmt(r["min_normal_force"]),
                  "%.1f %%" % (100 * r["paired_mu_lower_fraction"]), fmt(r["paired_peak_tau_change_median"])]
                 for r in rows]
        md = "| " + " | ".join(header) + " |\n|" + "---|" * len(header) + "\n"
        md += "".join("| " + " | ".join(str(c) for c in t) + " |\n" for t in table)
        outdir = a.outdir or os.path.dirname(os.path.abspath(a.baseline))
        base_path = os.path.join(outdir, a.prefix)
        with open(base_path + ".md", "w") as out:
            out.write("%d samples per campaign (%s, seed %s), files: %s\n\n"
                      % (base["samples"], base["design"], base["seed"],
                         ", ".join(os.path.basename(d["path"]) for d in files)))
            out.write(md)
        common.write_json(base_path + ".json", {"files": [d["path"] for d in files], "rows": rows})

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
        ax = axes[0]
        colors = ["tab:blue", "tab:green", "tab:red", "tab:purple", "tab:orange"]
        finite_all = np.concatenate([s[1][np.isfinite(s[1])] for s in series])
        bins = np.linspace(0.0, max(0.45, float(np.max(finite_all)) * 1.02), 90)
        for k, (name, mu, bound, tau) in enumerate(series):
            ax.hist(mu[np.isfinite(mu)], bins=bins, histtype="step", lw=1.6, color=colors[k % 5],
                    label="%s (worst %.3f)" % (name, np.max(mu)))
        b_all = np.concatenate([s[2] for s in series])
        ax.axvspan(float(np.min(b_all)), float(np.max(b_all)), color="gray", alpha=0.3,
                   label="CoM lower bound, range over samples [%.3f, %.3f]" % (np.min(b_all), np.max(b_all)))
        ax.axvline(0.4, color="k", ls="--", lw=1, label=r"$\mu = 0.4$")
        ax.set_xlabel("required friction coefficient (max over the DSP and both feet of |F_x| / F_y)")
        ax.set_ylabel("samples")
        ax.set_title("required friction, %d samples" % base["samples"])
        ax.set_ylim(0, ax.get_ylim()[1] * 1.45)  # room for the legend above the histograms
        ax.legend(fontsize=8, loc="upper center")
        ax = axes[1]
        tmax = max(float(np.max(s[3])) for s in series)
        tb = np.linspace(0.0, tmax * 1.02, 90)
        for k, (name, mu, bound, tau) in enumerate(series):
            ax.hist(tau, bins=tb, histtype="step", lw=1.6, color=colors[k % 5],
                    label="%s (worst %.1f N m)" % (name, np.max(tau)))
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
