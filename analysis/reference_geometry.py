#!/usr/bin/python3
"""Reach margin and knee flexion along a `bipedmc simulate` file (src/reference/README.md)."""
import argparse

import common  # noqa: F401  (sets the Agg backend and checks the interpreter)
import h5py
import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("file", help="HDF5 file written by bipedmc simulate")
    args = ap.parse_args()
    with h5py.File(args.file, "r") as f:
        theta = f["trajectory/theta"][:]
        p = f["trajectory/p"][:]
        p_dot = f["trajectory/p_dot"][:]
        l = f["params/true/l"][:]
        L = float(f.attrs["L"])
    knee_rear = np.degrees(np.abs(theta[:, 0] - theta[:, 1]))
    knee_front = np.degrees(np.abs(theta[:, 3] - theta[:, 4]))
    ext_rear = np.hypot(p[:, 0], p[:, 1]) / (l[0] + l[1])
    ext_front = np.hypot(L - p[:, 0], p[:, 1]) / (l[3] + l[4])
    print(f"leg extension   rear {ext_rear.min():.3f} .. {ext_rear.max():.3f}, "
          f"front {ext_front.min():.3f} .. {ext_front.max():.3f}  (1 = straight leg)")
    print(f"knee flexion    rear {knee_rear.min():.1f} .. {knee_rear.max():.1f} deg, "
          f"front {knee_front.min():.1f} .. {knee_front.max():.1f} deg")
    print(f"hip height      {p[:, 1].min():.3f} .. {p[:, 1].max():.3f} m")
    print(f"hip speed       {p_dot[:, 0].min():.2f} .. {p_dot[:, 0].max():.2f} m/s, "
          f"mean {p_dot[:, 0].mean():.3f} m/s")


if __name__ == "__main__":
    main()
