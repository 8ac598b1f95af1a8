#!/usr/bin/env bash
# The fast path (the default integrator: radau5, fused right-hand side, 1e-10, Jacobian rate
# 0.03) against the committed studies' pinned integrator (dopri5 1e-7, reference right-hand
# side) on the same samples: the paper's two campaigns (10 000 LHS samples each) and the
# regression study against the committed baseline.  Run from the project root after the
# README's first command; about 2 minutes on 2 threads.  Writes results/fast_path/*.md, *.json
# and times.txt; the campaign files (8 MB each) go to $TMP and are not committed.
set -euo pipefail
B=${B:-build/bipedmc}
D=results/fast_path
T=${TMP:-/tmp}/bipedmc_fast_path
mkdir -p "$T"
: > "$D/times.txt"
for s in paper paper_symmetric; do
  for v in pinned fast; do
    study=studies/$s.toml
    [ $v = fast ] && study=$D/${s}_fast.toml
    # exit 1 when samples fail (paper_symmetric: an infeasible design for part of the box)
    { $B campaign "$study" --samples 10000 --threads 2 --no-search --force --out "$T/${s}_$v.h5" 2>/dev/null || true; } \
      | grep -E 'samples/s' | sed "s|^|$s $v: |" >> "$D/times.txt"
  done
  # Paired (the same samples): any systematic shift, however small, is seen.
  $B compare "$T/${s}_pinned.h5" "$T/${s}_fast.h5" --json "$D/${s}_paired.json" > "$D/${s}_paired.md" || true
  # Equivalence: every metric's q50 and q90 within +-0.01 % of the pinned integrator's.
  $B compare "$T/${s}_pinned.h5" "$T/${s}_fast.h5" --tolerance all=0.01% \
    --json "$D/${s}_tolerance_0.01pct.json" > "$D/${s}_tolerance_0.01pct.md" || true
done
# The statistical regression gate of tests/test_regression.cpp with the fast path.
$B campaign $D/regression_fast.toml --no-search --force --quiet --out "$T/regression_fast.h5" || true
$B compare results/regression_baseline.h5 "$T/regression_fast.h5" --json "$D/regression.json" > "$D/regression.md" || true
grep -H -E '\*\*Verdict' "$D"/*.md
cat "$D/times.txt"
