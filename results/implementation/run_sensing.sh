#!/usr/bin/env bash
# Encoder resolution on the paper's case under sampled-data control (issue #14, "Sensing";
# src/sim/implementation.md): studies/paper.toml with dt_output = 1e-4 s (every control instant
# on the grid), [implementation] control_rate = RATE and encoder_counts = 2^12, 2^14, 2^17 on
# every link angle, the velocity measured exactly, by backward difference of the quantized
# angles, or by the difference filtered (time constant T).  The study files are written to
# results/implementation/sensing/ (one per case, committed), one `bipedmc simulate` each
# (summary beside it), then the table and figure.
# Usage: results/implementation/run_sensing.sh BUILD_DIR   (from the repository root)
set -euo pipefail
BIN=${1:-build}/bipedmc
OUT=results/implementation/sensing
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
mkdir -p "$OUT"
# Sampled-data control integrates the plant with Cash-Karp from control instant to instant at
# abs_tol, rel_tol, whatever `stepper` says: the fast path of issue #13 does not apply, so the
# derived studies keep the integrator these results were computed with (dopri5 1e-7, the
# reference right-hand side, also for the design's nu).
PREVIOUS='/^# stepper, rhs, tolerances: the default/d
/^\[integrator\]/a stepper = "dopri5"\nrhs = "reference"             # pinned with the stepper (default: the fast path, radau5 + fused)\nabs_tol = 1e-7                 # results/work_precision.md\nrel_tol = 1e-7'
case_study() { # NAME RATE COUNTS VELOCITY FILTER
  local study=$OUT/$1.toml
  sed -e 's/^dt_output = .*/dt_output = 1e-4/' -e "s/^name = .*/name = \"$1\"/" -e "$PREVIOUS" studies/paper.toml > "$study"
  printf '\n[implementation]\ncontrol_rate = %s\n' "$2" >> "$study"
  if [ "$3" != 0 ]; then printf 'encoder_counts = %s\n' "$3" >> "$study"; fi
  if [ "$4" != measured ]; then printf 'velocity = "%s"\n' "$4" >> "$study"; fi
  if [ "$5" != 0 ]; then printf 'velocity_filter = %s\n' "$5" >> "$study"; fi
  "$BIN" simulate "$study" -o "$WORK/$1.h5" > "$OUT/$1.txt" || true
}
for rate in 5000 10000; do
  k=$((rate / 1000))k
  case_study "${k}_exact" "$rate" 0 measured 0
  for bits in 12 14 17 20 24; do
    counts=$((1 << bits))
    case_study "${k}_c${bits}_measured" "$rate" "$counts" measured 0
    case_study "${k}_c${bits}_difference" "$rate" "$counts" difference 0
    for filter in 2e-4 5e-4 2e-3; do
      case_study "${k}_c${bits}_difference_T${filter}" "$rate" "$counts" difference "$filter"
    done
  done
  case_study "${k}_c0_difference" "$rate" 0 difference 0
done
/usr/bin/python3 results/implementation/sensing_table.py "$WORK" "$OUT/../sensing.png" > "$OUT/../sensing_table.md"
