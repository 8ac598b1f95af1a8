#!/usr/bin/env python3
"""Encoder resolution and velocity estimation on the paper's case (results/implementation/run_sensing.sh).

Reads DIR/<rate>k_<case>.h5 written by `bipedmc simulate`, prints a Markdown table (status,
max |e_i| of the true motion, the fraction of time s left its boundary layer, torque total
variation (chattering), peak |tau|, mu required, whether the paper's tracking and contact hold)
and draws the tracking error of theta_3 and the rear hip torque of the 5 kHz differenced cases;
a run that failed ends at its failure (the row that shows it), marked with an x at its failure
time, the legend saying "x = failed (status)".

Usage: sensing_table.py DIR OUT.png
"""
import glob
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "analysis"))
from plot_implementation import MU_LIMIT, failure_label, load, mark_failure, s_outside_fraction  # noqa: E402

CASE = re.compile(r"(\d+)k_(exact|c(\d+)_(measured|difference)(?:_T([0-9e.-]+))?)\.h5$")


def describe(match):
    rate = int(match.group(1))
    if match.group(2) == "exact":
        return rate, 0, "exact", 0.0
    return rate, int(match.group(3)), match.group(4), float(match.group(5) or 0.0)


def main():
    directory, png = sys.argv[1], sys.argv[2]
    runs = []
    for path in glob.glob(os.path.join(directory, "*.h5")):
        m = CASE.search(os.path.basename(path))
        if m:
            runs.append((describe(m), load(path)))
    order = {"exact": 0, "measured": 1, "difference": 2}
    runs.sort(key=lambda r: (r[0][0], order[r[0][2]], r[0][3], -r[0][1] if r[0][1] else -1e9))

    print("| f_c | encoders [counts/rev] | velocity | status | max abs e x_h, y_h [mm], theta_3 [mrad] |"
          " s outside layer [%] | torque TV sum [N m] | peak abs tau [N m] | mu required | tracking and contact hold |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (rate, bits, velocity, filt), d in runs:
        e_max = np.max(np.abs(d["e"]), axis=0)
        bound = 2.0 * d["epsilon"] / (math.e * d["Lambda"])
        outside = s_outside_fraction(d["s"], d["epsilon"])
        tv = float(np.sum(np.abs(np.diff(d["tau"], axis=0))))
        peak = float(np.max(np.abs(d["tau"])))
        mu = float(np.max(d["mu_required"]))
        holds = bool(np.all(e_max <= bound)) and max(outside) == 0.0 and d["status"] == "ok" and mu <= MU_LIMIT
        counts = "exact" if bits == 0 else f"2^{bits}"
        vel = {"exact": "exact", "measured": "exact"}.get(velocity, "difference")
        if filt > 0:
            vel += f", filter T = {1e3 * filt:g} ms"
        status = d["status"] if d["status"] == "ok" else f"{d['status']} ({d['message']})"
        print(f"| {rate:g} kHz | {counts} | {vel} | {status} |"
              f" {1e3 * e_max[0]:.3g}, {1e3 * e_max[1]:.3g}, {1e3 * e_max[2]:.3g} |"
              f" {', '.join(f'{100 * o:.3g}' for o in outside)} | {tv:.4g} | {peak:.4g} | {mu:.3g} |"
              f" {'yes' if holds else 'no'} |")

    # 2^12 and 2^14 counts (torques beyond +-1000 N m, contact lost within 0.4 ms) are in the table only.
    shown = [(c, d) for c, d in runs
             if c[0] == 5 and (c[2] == "exact" or (c[2] == "difference" and c[3] == 0.0 and c[1] in (0, 17, 20, 24)))]
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    cmap = plt.get_cmap("viridis")
    for n, ((rate, bits, velocity, filt), d) in enumerate(shown):
        if velocity == "exact":
            name = "exact sensing"
        else:
            name = ("exact angles" if bits == 0 else f"2^{bits} counts") + ", differenced velocity"
        color = "k" if velocity == "exact" else cmap(n / max(1, len(shown)))
        lw = 1.6 if velocity == "exact" else 0.8
        label = failure_label(name, d)
        axes[0].plot(d["t"], 1e3 * d["e"][:, 2], color=color, lw=lw, label=label)
        axes[1].step(d["t"], d["tau"][:, 2], where="post", color=color, lw=lw, label=label)
        mark_failure(axes[0], d, 1e3 * d["e"][:, 2], color)
        mark_failure(axes[1], d, d["tau"][:, 2], color)
    axes[0].set_ylabel("e theta_3 [mrad]")
    axes[1].set_ylabel("tau rear hip [N m]")
    axes[1].set_xlabel("t [s]")
    for a in axes:
        a.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Paper case at 5 kHz: encoder resolution with the velocity by backward difference\n"
                 "x = failed (status): the run ends at the output row that shows its failure")
    fig.tight_layout()
    fig.savefig(png, dpi=110)


if __name__ == "__main__":
    main()
