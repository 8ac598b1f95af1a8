#!/usr/bin/env bash
# The paper's case under sampled-data control (zero-order hold) at 500 Hz .. 10 kHz and in
# continuous time: study files generated from studies/paper.toml with dt_output = 1e-4 s (the
# output grid contains every control instant, so the torque's total variation on the grid is
# that of the held torque), one `bipedmc simulate` each, then the table and figure.
# Usage: results/implementation/run.sh BUILD_DIR   (from the repository root)
set -euo pipefail
BIN=${1:-build}/bipedmc
OUT=results/implementation
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
for rate in 0 500 1000 1500 2000 2050 2100 2150 2200 2400 2600 2800 3000 4000 5000 10000; do
  study=$WORK/paper_${rate}hz.toml
  sed 's/^dt_output = .*/dt_output = 1e-4/' studies/paper.toml > "$study"
  printf '\n[implementation]\ncontrol_rate = %s\n' "$rate" >> "$study"
  "$BIN" simulate "$study" -o "$WORK/paper_${rate}hz.h5" > "$OUT/paper_${rate}hz.txt" || true
done
/usr/bin/python3 analysis/plot_implementation.py "$WORK" "$OUT/rates.png" > "$OUT/table.md"
