#!/usr/bin/env bash
# Torque limits 20 % above the nominal peaks (issue #14): the limits are 1.2 x max_t |tau_j| of the
# nominal run (results/nominal_simulate.h5: the Table 1 robot, exact model), the rear ankle passive.
# The paper's box (studies/paper.toml) is run with and without them, in continuous time, and the two
# campaigns (same samples: paired) are compared.  Usage: results/torque_limits/run.sh BUILD_DIR
# (from the repository root; about a minute on 2 threads).
set -euo pipefail
BIN=${1:-build}/bipedmc
OUT=results/torque_limits
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
LIMITS=$(/usr/bin/python3 -c '
import h5py, numpy as np
with h5py.File("results/nominal_simulate.h5", "r") as f:
    peak = np.abs(f["/trajectory/tau"][()]).max(axis=0)
print(", ".join("%.4f" % (1.2 * p) for p in peak))')
echo "torque_limit = [$LIMITS]  (1.2 x the nominal peaks, N m, rear ankle .. front ankle)" > "$OUT/limits.txt"
cp studies/paper.toml "$WORK/paper.toml"
{ cat studies/paper.toml; printf '\n[implementation]\ntorque_limit = [%s]\n' "$LIMITS"; } > "$OUT/paper_limited.toml"
sed -i 's/^name = "paper"/name = "paper_limited"/' "$OUT/paper_limited.toml"
"$BIN" campaign "$WORK/paper.toml" --out "$WORK/unlimited.h5" --threads 2 --quiet > "$OUT/unlimited.txt" || true
"$BIN" campaign "$OUT/paper_limited.toml" --out "$WORK/limited.h5" --threads 2 --quiet > "$OUT/limited.txt" || true
"$BIN" compare "$WORK/unlimited.h5" "$WORK/limited.h5" --json "$OUT/compare.json" > "$OUT/compare.md" || true
/usr/bin/python3 - "$WORK/limited.h5" "$WORK/unlimited.h5" > "$OUT/limit_active.md" <<'PY'
import sys, h5py, numpy as np
names = ["rear_ankle", "rear_knee", "rear_hip", "front_hip", "front_knee", "front_ankle"]
print("| actuator | limit [N m] | samples at the limit | mean fraction of time at it | q99 peak without limit [N m] |")
print("|---|---|---|---|---|")
with h5py.File(sys.argv[1], "r") as f, h5py.File(sys.argv[2], "r") as g:
    act = f["/metrics/torque_limit_active"][()]
    peak = g["/metrics/peak_tau"][()]
    lim = [float(x) for x in open("results/torque_limits/limits.txt").read().split("[")[1].split("]")[0].split(",")]
    for j, n in enumerate(names):
        a = act[:, j]
        ok = np.isfinite(a)
        print("| %s | %s | %d / %d | %.4f | %.1f |" % (n, "passive" if j == 0 else "%.1f" % lim[j],
              int((a[ok] > 0).sum()), int(ok.sum()), float(a[ok].mean()) if ok.any() else float("nan"),
              float(np.nanquantile(peak[:, j], 0.99))))
PY
