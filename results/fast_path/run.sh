#!/usr/bin/env bash
# The committed studies on the default integrator (the fast path of issue #13: radau5, fused
# right-hand side, 1e-10, Jacobian rate 0.03) against the same studies on the integrator of the
# results committed before it (dopri5 1e-7, reference right-hand side: *_dopri5.toml), on the
# same samples: the paper's two campaigns (10 000 LHS samples each) and the regression study,
# whose committed baseline (results/regression_baseline.h5) was regenerated with the fast path.
# Run from the project root after the README's first command; about 2 minutes on 2 threads.
# Writes results/fast_path/*.md, *.json and times.txt; the campaign files (8 MB each) go to
# $TMP and are not committed.
set -euo pipefail
B=${B:-build/bipedmc}
D=results/fast_path
T=${TMP:-/tmp}/bipedmc_fast_path
mkdir -p "$T"
: > "$D/times.txt"
for s in paper paper_symmetric; do
  for v in dopri5 default; do
    study=$D/${s}_dopri5.toml
    [ $v = default ] && study=studies/$s.toml
    # exit 1 when samples fail (paper_symmetric: an infeasible design for part of the box)
    { $B campaign "$study" --samples 10000 --threads 2 --no-search --force --out "$T/${s}_$v.h5" 2>/dev/null || true; } \
      | grep -E 'samples/s' | sed "s|^|$s $v: |" >> "$D/times.txt"
  done
  # Paired (the same samples): any systematic shift, however small, is seen.
  $B compare "$T/${s}_dopri5.h5" "$T/${s}_default.h5" --json "$D/${s}_paired.json" > "$D/${s}_paired.md" || true
  # Equivalence: every metric's q50 and q90 within +-0.01 % of the previous integrator's.
  $B compare "$T/${s}_dopri5.h5" "$T/${s}_default.h5" --tolerance all=0.01% \
    --json "$D/${s}_tolerance_0.01pct.json" > "$D/${s}_tolerance_0.01pct.md" || true
done
# The statistical regression gate of tests/test_regression.cpp: the baseline as it was committed
# before (regression_dopri5.toml reproduces it bit for bit, wall times aside) against the
# regenerated one.
$B campaign $D/regression_dopri5.toml --no-search --force --quiet --out "$T/regression_dopri5.h5" || true
$B compare "$T/regression_dopri5.h5" results/regression_baseline.h5 --json "$D/regression.json" > "$D/regression.md" || true
grep -H -E '\*\*Verdict' "$D"/*.md
cat "$D/times.txt"
