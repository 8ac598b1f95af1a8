#!/usr/bin/env bash
# The paper's box with the controller at 1 kHz (zero-order hold, issue #14): the paper's gains
# against gains retuned for 1 kHz by `bipedmc tune`, as campaigns compared with `bipedmc compare`,
# and the minimum control rate of both gain sets over the whole box (`bipedmc margin --only
# control_rate`).  Usage: results/implementation_1khz/run.sh BUILD_DIR (from the repository root;
# about 10 minutes on 2 threads).
set -euo pipefail
BIN=${1:-build}/bipedmc
OUT=results/implementation_1khz
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
# Sampled-data control integrates the plant with Cash-Karp from control instant to instant at
# abs_tol, rel_tol, whatever `stepper` says: the fast path of issue #13 does not apply, so the
# derived studies keep the integrator these results were computed with (dopri5 1e-7, the
# reference right-hand side, also for the design's nu).  The copies are those studies as they
# were when the committed files were made from them (byte for byte but for comments), so the
# numbers come out the same; the files then name the copies ($WORK/paper_margin.toml,
# $WORK/paper.toml) where the committed ones name studies/paper_margin.toml, studies/paper.toml.
PREVIOUS='/^# stepper, rhs, tolerances: the default/d
/^\[integrator\]/a stepper = "dopri5"\nrhs = "reference"             # pinned with the stepper (default: the fast path, radau5 + fused)\nabs_tol = 1e-7                 # results/work_precision.md\nrel_tol = 1e-7'
sed -e "$PREVIOUS" studies/paper_margin.toml > "$WORK/paper_margin.toml"
sed -e "$PREVIOUS" studies/paper.toml > "$WORK/paper.toml"
# 1. Tune at 1 kHz: 81 gain sets x 200 common samples, every one a sampled-data simulation.
"$BIN" tune studies/paper_tune_1khz.toml --out "$WORK/tune.h5" --json "$OUT/tune.json" \
  --write-study "$OUT/paper_1khz_tuned.toml" --threads 2 --force > "$OUT/tune.txt" 2> "$WORK/tune.err"
# 2. Campaigns of the paper's box (1000 LHS samples, same seed: paired) at 1 kHz, both gain sets.
"$BIN" campaign studies/paper_1khz.toml --out "$WORK/paper_1khz.h5" --threads 2 --quiet \
  > "$OUT/paper_1khz_campaign.txt" || true
"$BIN" campaign "$OUT/paper_1khz_tuned.toml" --out "$WORK/tuned_1khz.h5" --threads 2 --quiet \
  > "$OUT/tuned_1khz_campaign.txt" || true
for c in paper_1khz tuned_1khz; do
  "$BIN" report "$WORK/$c.h5" > /dev/null || true
  cp "$WORK/$c.report.md" "$OUT/$c.report.md"
done
"$BIN" compare "$WORK/paper_1khz.h5" "$WORK/tuned_1khz.h5" --json "$OUT/compare.json" > "$OUT/compare.md" || true
# 3. Minimum control rate over the box against the requirements of studies/paper_margin.toml.
"$BIN" margin "$WORK/paper_margin.toml" --only control_rate --threads 2 --force --quiet \
  --json "$OUT/paper_rate_margin.json" --markdown "$OUT/paper_rate_margin.md" > "$OUT/paper_rate_margin.txt" || true
{ sed '/^\[margin\]/,$d' "$OUT/paper_1khz_tuned.toml"; sed -n '/^\[requirements\]/,$p' "$WORK/paper_margin.toml"; } \
  > "$WORK/tuned_margin.toml"
"$BIN" margin "$WORK/tuned_margin.toml" --only control_rate,delay --threads 2 --force --quiet \
  --json "$OUT/tuned_rate_margin.json" --markdown "$OUT/tuned_rate_margin.md" > "$OUT/tuned_rate_margin.txt" || true
# 4. The same rate margin on the paper's box scaled by 0.9 (masses, inertias +36 %, lengths, offsets
#    +9 %), where the continuous-time law meets the requirements at its worst case (k*_det = 0.977 of
#    results/margin_paper), so that the deterministic minimum rate exists.
sed -e 's/^m = 0.4$/m = 0.36/; s/^I = 0.4$/I = 0.36/; s/^l = 0.1$/l = 0.09/; s/^d = 0.1$/d = 0.09/' \
  "$WORK/paper_margin.toml" > "$WORK/paper_margin_09.toml"
"$BIN" margin "$WORK/paper_margin_09.toml" --only control_rate --threads 2 --force --quiet \
  --json "$OUT/paper09_rate_margin.json" --markdown "$OUT/paper09_rate_margin.md" > "$OUT/paper09_rate_margin.txt" || true
# 5. The closed-form estimate of bipedmc design for the designed gains of the paper's box.
"$BIN" design "$WORK/paper.toml" --json "$OUT/paper_design.json" --force > "$OUT/paper_design.txt"
