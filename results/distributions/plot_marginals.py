#!/usr/bin/python3
"""Sampled marginals of two campaigns (uniform box vs a distribution inside it), one panel per
group m, I, l, d (link 2), and the m-I scatter of link 2 with the normal-scores correlation.

    /usr/bin/python3 results/distributions/plot_marginals.py UNIFORM.h5 DISTRIBUTED.h5 OUT.png

The densities are the configured ones (truncated normal or uniform on [0, E]), read from the
study stored in the file (attributes distribution_<g> and datasets sd_<g> of /uncertainty).
"""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from scipy import stats

GROUPS = ["m", "I", "l", "d"]
LINK = 1  # link 2 (0-based 1)


def load(path):
    with h5py.File(path, "r") as f:
        x = f["samples/perturbation"][()]
        u = f["uncertainty"]
        info = {}
        for g in GROUPS:
            kind = u.attrs.get("distribution_" + g, "uniform")
            kind = kind.decode() if isinstance(kind, bytes) else str(kind)
            info[g] = {"kind": kind, "E": u[g][()], "sd": u["sd_" + g][()] if "sd_" + g in u else None}
        side = u.attrs["side"]
        side = side.decode() if isinstance(side, bytes) else str(side)
    return x, info, side


def density(info, side, x):
    e = info["E"][LINK]
    lo = 0.0 if side == "one_sided" else -e
    if info["kind"] == "truncated_normal":
        sd = info["sd"][LINK] * e
        return stats.truncnorm.pdf(x, lo / sd, e / sd, loc=0.0, scale=sd)
    return np.where((x >= lo) & (x <= e), 1.0 / (e - lo), 0.0)


def main(uniform_path, dist_path, out):
    xu, iu, side_u = load(uniform_path)
    xd, idd, side_d = load(dist_path)
    fig, axes = plt.subplots(1, 5, figsize=(17, 3.4))
    for k, g in enumerate(GROUPS):
        ax = axes[k]
        c = 5 * k + LINK
        e = iu[g]["E"][LINK]
        bins = np.linspace(0.0 if side_u == "one_sided" else -e, e, 26)
        ax.hist(xu[:, c], bins=bins, density=True, alpha=0.45, color="tab:gray", label="uniform box")
        ax.hist(xd[:, c], bins=bins, density=True, alpha=0.55, color="tab:blue", label=idd[g]["kind"])
        grid = np.linspace(bins[0], bins[-1], 400)
        ax.plot(grid, density(idd[g], side_d, grid), color="tab:blue", lw=1.5, label="configured pdf")
        ax.plot(grid, density(iu[g], side_u, grid), color="k", lw=1.0, ls="--")
        ax.set_xlabel(f"relative error {g}{LINK + 1}")
        ax.set_title(f"{g}{LINK + 1}: N = {len(xd)}")
        if k == 0:
            ax.set_ylabel("density")
            ax.legend(fontsize=7)
    ax = axes[4]
    m, i = xd[:, LINK], xd[:, 5 + LINK]
    # Normal scores through the configured marginals.
    zm = stats.norm.ppf(np.clip(np.interp(m, np.sort(m), (np.arange(len(m)) + 0.5) / len(m)), 1e-12, 1 - 1e-12))
    zi = stats.norm.ppf(np.clip(np.interp(i, np.sort(i), (np.arange(len(i)) + 0.5) / len(i)), 1e-12, 1 - 1e-12))
    r = np.corrcoef(zm, zi)[0, 1]
    rho_s = stats.spearmanr(m, i).correlation
    ax.scatter(xu[:, LINK], xu[:, 5 + LINK], s=3, color="tab:gray", alpha=0.4, label="uniform box")
    ax.scatter(m, i, s=3, color="tab:blue", alpha=0.5, label=f"normal-scores r = {r:.3f}, Spearman {rho_s:.3f}")
    ax.set_xlabel(f"m{LINK + 1}")
    ax.set_ylabel(f"I{LINK + 1}")
    ax.set_title("m-I of the same link")
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"{out}: link {LINK + 1}, normal-scores r(m, I) = {r:.4f}, Spearman = {rho_s:.4f}")


if __name__ == "__main__":
    main(*sys.argv[1:4])
