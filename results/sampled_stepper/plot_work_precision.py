#!/usr/bin/env python3
"""Work-precision diagram of the sampled-data loop (results/sampled_stepper/README.md).

Reads the CSV of bipedmc_sampled_work_precision --csv and draws, per variant, the CPU time per
campaign sample against the worst headline-metric error over the samples (relative, with
absolute floors; tests/metric_accuracy.hpp), one line per candidate, its points the tolerances
1e-6 .. 1e-12, and the ideal continuous loop's time (studies/paper.toml) as a dashed line.

    /usr/bin/python3 results/sampled_stepper/plot_work_precision.py results/sampled_stepper/work_precision.csv
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

FLOOR = 1e-13  # errors below (the reference's own rounding level, or exactly 0) drawn here


def main(path):
    d = pd.read_csv(path)
    variants = list(dict.fromkeys(d["variant"]))
    cols = 4
    rows = (len(variants) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.6 * rows), squeeze=False)
    styles = {
        "before (reference rhs, cash_karp)": ("k", "s"),
        "fused cash_karp": ("tab:blue", "o"),
        "fused dopri5": ("tab:orange", "^"),
        "fused fehlberg78": ("tab:green", "v"),
    }
    for ax, v in zip(axes.flat, variants):
        dv = d[d["variant"] == v]
        ideal = (dv["cpu_ms_per_sample"] / dv["ratio_to_ideal"]).median()
        for cand, (color, marker) in styles.items():
            dc = dv[dv["candidate"] == cand].sort_values("tol", ascending=False)
            if cand.startswith("before"):
                dc = dc[dc["tol"] > 1e-12]  # at 1e-12 it is the reference itself
            if dc.empty:
                continue
            err = dc["worst_bar_error"].clip(lower=FLOOR)
            ax.loglog(err, dc["cpu_ms_per_sample"], marker=marker, color=color, label=cand, lw=1.2, ms=4)
        ax.axhline(ideal, color="grey", ls="--", lw=1, label="ideal continuous loop")
        ax.axvline(1e-4, color="red", ls=":", lw=1, label="accuracy bar 1e-4")
        ax.set_title(v)
        ax.set_xlabel("worst headline-metric error vs reference 1e-12")
        ax.set_ylabel("CPU ms per sample (1 thread)")
        ax.grid(True, which="both", alpha=0.3)
    for ax in list(axes.flat)[len(variants):]:
        ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower right", fontsize=8)
    fig.suptitle(
        "Sampled-data loop: hold-interval steppers, tolerances 1e-6 .. 1e-12 (points), 200 campaign samples; "
        "error 0 (the reference's own bits) drawn at 1e-13"
    )
    fig.tight_layout()
    out = path.rsplit(".", 1)[0] + ".png"
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main(sys.argv[1])
