#!/usr/bin/python3
"""Sobol' indices of every headline metric of a `bipedmc sensitivity` file (its attribute
`headlines`; three panels a row): per metric
the ten coordinates of largest total index, first-order S and total ST with their bootstrap
intervals, and the coordinate's |PRCC| rank written beside its bar.

    /usr/bin/python3 results/sensitivity_paper/plot_sobol.py FILE.h5 OUT.png
"""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def main(path, out, top=10):
    with h5py.File(path, "r") as f:
        names = [n.decode() if isinstance(n, bytes) else n for n in f.attrs["coordinates"]]
        headlines = [n.decode() if isinstance(n, bytes) else n for n in f.attrs["headlines"]]
        n = int(f["sobol"].attrs["N"])
        cost = int(f["sobol"].attrs["evaluations"])
        rows = (len(headlines) + 2) // 3
        fig, axes = plt.subplots(rows, 3, figsize=(15, 4 * rows), squeeze=False)
        for ax in axes.flat[len(headlines):]:
            ax.axis("off")
        for ax, h in zip(axes.flat, headlines):
            g = f[h]
            units = g.attrs["units"]
            units = units.decode() if isinstance(units, bytes) else units
            if not int(g.attrs["estimated"]):
                note = g.attrs.get("note", "")
                note = note.decode() if isinstance(note, bytes) else str(note)
                ax.set_title(f"{h}: not estimated", fontsize=10)
                ax.text(0.5, 0.5, note, ha="center", va="center", wrap=True, fontsize=9, transform=ax.transAxes)
                ax.axis("off")
                continue
            s, st = g["first"][:], g["total"][:]
            slo, shi, tlo, thi = g["first_lo"][:], g["first_hi"][:], g["total_lo"][:], g["total_hi"][:]
            prcc = g["prcc"][:]
            prcc_rank = np.empty(len(prcc), dtype=int)
            prcc_rank[np.argsort(-np.abs(prcc), kind="stable")] = np.arange(1, len(prcc) + 1)
            order = np.argsort(-st, kind="stable")[:top][::-1]
            y = np.arange(len(order))
            ax.barh(y + 0.2, st[order], height=0.4, color="tab:orange", label="ST (total)",
                    xerr=[st[order] - tlo[order], thi[order] - st[order]], capsize=2)
            ax.barh(y - 0.2, s[order], height=0.4, color="tab:blue", label="S (first order)",
                    xerr=[s[order] - slo[order], shi[order] - s[order]], capsize=2)
            ax.set_yticks(y)
            ax.set_yticklabels([f"{names[i]} (PRCC #{prcc_rank[i]})" for i in order], fontsize=8)
            ax.axvline(0, color="k", lw=0.5)
            ax.set_xlim(-0.1, 1.05)
            ax.set_title(f"{h} [{units}]", fontsize=10)
            ax.grid(axis="x", alpha=0.3)
        axes.flat[0].legend(loc="lower right", fontsize=8)
        fig.suptitle(f"Sobol' indices over the paper's box (Saltelli design, N = {n}, {cost} simulations; "
                     "95 % bootstrap intervals)")
        fig.tight_layout(rect=(0, 0, 1, 0.985))  # room for the title above the top row
        fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
