#!/usr/bin/python3
"""How far the float datasets of two bipedmc HDF5 files differ (e.g. the same simulate or campaign
run by a generic and an x86-64-v3 build; results/performance.md, "Issue #13, item 3").

Per dataset: the largest elementwise relative difference |a - b| / max(|a|, |b|) over the elements
larger than 1e-9 of the dataset's largest (not rounding noise around zero), and the normwise
max |a - b| / max |a|; the datasets sorted by the first, largest first."""
import argparse

import h5py
import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--skip", nargs="*", default=["wall_time", "metrics/wall_time"], help="datasets to leave out")
    ap.add_argument("--top", type=int, default=12)
    args = ap.parse_args()
    fa, fb = h5py.File(args.a, "r"), h5py.File(args.b, "r")
    rows = []

    def visit(name, obj):
        if not isinstance(obj, h5py.Dataset) or obj.dtype.kind != "f" or name in args.skip:
            return
        x, y = obj[()], fb[name][()]
        fin = np.isfinite(x) & np.isfinite(y)
        scale = np.maximum(np.abs(x), np.abs(y))
        top = float(np.max(scale[fin])) if fin.any() else 0.0
        big = fin & (scale > 1e-9 * top)
        rel = float(np.max(np.abs(x - y)[big] / scale[big])) if big.any() else 0.0
        norm = float(np.max(np.abs(x - y)[fin]) / top) if top > 0 else 0.0
        differ = int(np.count_nonzero(x[fin] != y[fin]))
        same_nonfinite = bool(np.array_equal(np.isfinite(x), np.isfinite(y)))
        rows.append((rel, name, norm, differ, int(fin.sum()), same_nonfinite))

    fa.visititems(visit)
    rows.sort(key=lambda r: -r[0])
    for rel, name, norm, differ, n, same_nonfinite in rows[: args.top]:
        print(f"{name:34s} rel {rel:.2e}  norm {norm:.2e}  {differ} of {n} values differ"
              f"{'' if same_nonfinite else '  (non-finite values differ)'}")
    identical = [r[1] for r in rows if r[3] == 0]
    print(f"{len(rows)} float datasets, {len(identical)} bit-identical: {' '.join(identical)}")


if __name__ == "__main__":
    main()
