#!/usr/bin/python3
"""A campaign from Python, without files in between: the paper's study, a small Monte Carlo
campaign on the engine's parallel loop, the sample with the largest tracking error, its replay
and a plot of the replay against the nominal closed loop.

    cmake --build build --target bipedmc_python
    PYTHONPATH=build/python /usr/bin/python3 analysis/example_python_campaign.py \
        [--study studies/paper.toml] [--samples 64] [--threads 2] [--out results/python_worst_sample.png]

Prints the campaign's headline numbers and writes the figure (and a JSON of the numbers beside
it, NAME.json).  The numbers follow the failure rules of src/campaign/README.md ("Failures"): the
statistics are over the samples with a controller, a closed-loop failure (slip, contact_lost, ...)
ranks beyond every ok value, so the worst sample is then the first failed one and a median that
falls among the failures reads "> v" (v the worst ok value); design failures are counted apart.
"""

import argparse
import json
import os
import pathlib
import sys
import time

sys.dont_write_bytecode = True  # keep analysis/__pycache__ out of the repository tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # find common.py from any cwd
try:
    import common  # selects the Agg backend before pyplot

    import matplotlib.pyplot as plt
    import numpy as np

    import bipedmc
except ImportError as e:  # the wrong interpreter, or PYTHONPATH not set
    sys.exit(f"{e}: run with /usr/bin/python3 and PYTHONPATH=build/python (src/python/README.md)")


def statuses(c) -> "common.Statuses":
    """The campaign's statuses with the class of every code (the module's STATUS_CLASSES, or
    derived from the names by common.status_classes with a module that has none)."""
    names = list(bipedmc.STATUS_NAMES)
    classes = common.status_classes(names, getattr(bipedmc, "STATUS_CLASSES", None))
    return common.Statuses(np.asarray(c.status), names, classes)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default="studies/paper.toml")
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="results/python_worst_sample.png")
    args = ap.parse_args()

    study = bipedmc.Study(args.study)
    t0 = time.perf_counter()
    c = bipedmc.campaign(study, samples=args.samples, threads=args.threads, progress=False)
    wall = time.perf_counter() - t0
    e = c.metrics["max_abs_e"]  # N x 3: max_t |e_i| of x_h, y_h [m], theta_3 [rad]
    st = statuses(c)
    ranked = common.censored_values(e[:, 0], st)  # ok as stored, closed-loop failures +inf, design NaN
    w = common.worst_of(ranked, st)  # largest hip tracking error x_h: the first failure when any failed
    if w["worst_sample"] is None:
        sys.exit("no sample of the campaign has a controller")
    worst = w["worst_sample"]
    median = common.censored_quantile(ranked, 0.5)
    replay = c.replay(worst)
    nominal = bipedmc.simulate(study)  # the study's own [perturbation]: the paper's case
    assert replay.metrics["max_abs_e"].tobytes() == e[worst].tobytes()  # the replay is the sample

    numbers = {
        "study": args.study,
        "samples": c.samples,
        "threads": args.threads,
        "wall_time_s": round(wall, 3),
        "status_counts": st.counts(),
        "class_counts": {k: v for k, v in st.class_counts().items() if k in ("ok", "closed_loop", "design", "pending")},
        # the order-statistic median over the samples with a controller; None (and "> v" in the
        # text) when it falls among the closed-loop failures
        "median_max_abs_e_x_h_mm": None if median.censored or median.value is None else median.value * 1e3,
        "median_max_abs_e_x_h_mm_text": median.text(scale=1e3),
        "worst_sample": worst,
        "worst_sample_status": w["worst_status"],
        # a failed sample's metrics are values up to its failure (censored), NaN for some failures
        "worst_max_abs_e_mm_mm_mrad": [float(x * 1e3) for x in e[worst]],
        "worst_ok_sample": w["worst_completed_sample"],
        "worst_ok_max_abs_e_x_h_mm": None if w["worst_completed"] is None else w["worst_completed"] * 1e3,
        "worst_sampled_values": {n: float(v) for n, v in zip(bipedmc.SAMPLED_NAMES, c.perturbation[worst]) if v != 0},
        "paper_case_max_abs_e_mm_mm_mrad": [float(x * 1e3) for x in nominal.metrics["max_abs_e"]],
    }
    print(json.dumps(common.json_safe(numbers), indent=2))

    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    labels = [("x_h", "mm"), ("y_h", "mm"), ("theta_3", "mrad")]
    for k, (name, unit) in enumerate(labels):
        ax = axes.flat[k]
        ax.plot(nominal.t * 1e3, nominal.e[:, k] * 1e3, color="0.5", label="paper case (study's perturbation)")
        ax.plot(replay.t * 1e3, replay.e[:, k] * 1e3, color="C3",
                label=f"worst of {c.samples} samples (#{worst}, {w['worst_status']})")
        ax.set_ylabel(f"e {name} [{unit}]")
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=8)
    ax = axes.flat[3]
    for j, name in enumerate(["rear_knee", "rear_hip", "front_hip", "front_knee", "front_ankle"], start=1):
        ax.plot(replay.t * 1e3, replay.tau[:, j], label=name)
    ax.set_ylabel("tau of the worst sample [N m]")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("t [ms]")
    fig.suptitle(
        f"{study.study.name}: {c.samples}-sample campaign from Python ({wall:.1f} s on {args.threads} threads); "
        f"worst x_h tracking sample #{worst} ({w['worst_status']}) replayed"
        + (f"; {w['censored']} failed in closed loop" if w["censored"] else "")
    )
    fig.tight_layout()
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    out.with_suffix(".json").write_text(json.dumps(common.json_safe(numbers), indent=2) + "\n")
    print(f"wrote {out} and {out.with_suffix('.json')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
