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
# Sampled-data control integrates the plant with Cash-Karp from control instant to instant at
# abs_tol, rel_tol, whatever `stepper` says: the fast path of issue #13 does not apply, so the
# derived studies (rate 0, continuous time, too: one integrator for the whole sweep) keep the
# integrator these results were computed with (dopri5 1e-7, the reference right-hand side,
# also for the design's nu).
PREVIOUS='/^# stepper, rhs, tolerances: the default/d
/^\[integrator\]/a stepper = "dopri5"\nrhs = "reference"             # pinned with the stepper (default: the fast path, radau5 + fused)\nabs_tol = 1e-7                 # results/work_precision.md\nrel_tol = 1e-7'
for rate in 0 500 1000 1500 2000 2050 2100 2150 2200 2400 2600 2800 3000 4000 5000 10000; do
  study=$WORK/paper_${rate}hz.toml
  sed -e 's/^dt_output = .*/dt_output = 1e-4/' -e "$PREVIOUS" studies/paper.toml > "$study"
  printf '\n[implementation]\ncontrol_rate = %s\n' "$rate" >> "$study"
  "$BIN" simulate "$study" -o "$WORK/paper_${rate}hz.h5" > "$OUT/paper_${rate}hz.txt" || true
done
/usr/bin/python3 analysis/plot_implementation.py "$WORK" "$OUT/rates.png" > "$OUT/table.md"
