#!/usr/bin/python3
"""Yield (fraction of samples with status ok, and with every paper condition held) per
control-rate bin of a campaign whose [implementation_uncertainty] varies control_rate.

usage: yield_by_rate.py CAMPAIGN.h5 [--bins 10]   (prints a Markdown table)
Bins are equal in ln f_c between the stored factor range's lo and hi."""
import argparse
import math

import h5py
import numpy as np

p = argparse.ArgumentParser()
p.add_argument("campaign")
p.add_argument("--bins", type=int, default=10)
p.add_argument("--mu-limit", type=float, default=None, help="default: the file's campaign.mu_limit")
a = p.parse_args()

with h5py.File(a.campaign, "r") as f:
    fac = f["samples/implementation_factors"]
    cols = [c.decode() if isinstance(c, bytes) else c for c in fac.attrs["columns"]]
    j = cols.index("control_rate")
    lo, hi = float(fac.attrs["lo"][j]), float(fac.attrs["hi"][j])
    rate = fac[:, j]
    status = f["samples/status"][:]
    codes = [c.decode() if isinstance(c, bytes) else c for c in f["samples/status"].attrs["codes"]]
    mu = f["metrics/mu_required"][:]
    mu_limit = a.mu_limit if a.mu_limit is not None else float(f["campaign"].attrs["mu_limit"])

ok = status == codes.index("ok")
mu_ok = ok & (mu <= mu_limit)
edges = np.exp(np.linspace(math.log(lo), math.log(hi), a.bins + 1))
print(f"| f_c bin [Hz] | samples | ok | yield (ok) | ok and mu_required <= {mu_limit:g} | yield |")
print("|---|---|---|---|---|---|")
for b in range(a.bins):
    sel = (rate >= edges[b]) & ((rate < edges[b + 1]) if b + 1 < a.bins else (rate <= edges[b + 1]))
    n = int(sel.sum())
    k, m = int(ok[sel].sum()), int(mu_ok[sel].sum())
    y = f"{k / n:.3f}" if n else "-"
    ym = f"{m / n:.3f}" if n else "-"
    print(f"| {edges[b]:.0f} - {edges[b + 1]:.0f} | {n} | {k} | {y} | {m} | {ym} |")
n = len(rate)
print(f"| all | {n} | {int(ok.sum())} | {ok.sum() / n:.3f} | {int(mu_ok.sum())} | {mu_ok.sum() / n:.3f} |")
others = {codes[s]: int((status == s).sum()) for s in np.unique(status) if s >= 0 and codes[s] != "ok"}
print()
print("statuses other than ok: " + (", ".join(f"{k} {v}" for k, v in sorted(others.items())) or "none"))
if ok.any() and (~ok).any():
    print(f"lowest rate with status ok: {rate[ok].min():.0f} Hz; highest rate not ok: {rate[~ok].max():.0f} Hz")
